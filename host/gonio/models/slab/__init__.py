"""Multiple-scattering slab model: the radiative transfer equation of a plane-parallel
slab solved by discrete ordinates (REFERENCE.md 4, dissertation 2.1.3 and 6.2).

    quadrature.py          double-Gauss nodes per hemisphere
    phase.py               phase functions as Legendre moments (Rayleigh, HG, two-term HG,
                           the aerogel mixture, a tabulated one)
    delta_m.py             delta-M scaling of forward-peaked phase functions
    interfaces.py          Fresnel reflectance of the slab's faces, with optional glass panes
    legendre.py            normalised associated Legendre functions
    discrete_ordinates.py  one Fourier mode: eigen-decomposition, beam particular solutions,
                           boundary conditions
    source_function.py     intensity at arbitrary exit directions by integrating the source
                           function of a solved mode
    solver.py              the slab's BRTF, hemispherical and collimated fractions
"""
from .solver import SlabSolution, SlabSpec, solve_slab

__all__ = ["SlabSolution", "SlabSpec", "solve_slab"]
