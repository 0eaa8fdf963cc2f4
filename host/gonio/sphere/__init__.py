"""Sphere numerics of the host: directions, merging of repeated directions, Voronoi
solid angles, tau_dh / rho_dh with their error budget, interpolation on the sphere
and resampling onto (theta, phi) grids.

Conventions (DESIGN.md 3): sample frame, theta from the front normal +z in [0, 180]
deg, theta > 90 is transmission, phi counter-clockwise from +x seen from the front.
Degrees at these interfaces, radians inside.  The numerical core works in the
*hemisphere frame* of directions.py (z = cos alpha >= 0 on the side in question).

Typical use by the reduction (one incidence, arrays over all measured points):

    from gonio import sphere
    inc = sphere.integrate_incidence(inc, rel_sigma_reference_beam=2e-3,
                                     rel_sigma_lamp_reference=1e-3)
    inc.tau                                  # gonio.brtf.TauBudget

or, keeping the prepared hemisphere for areas, tau and grids alike:

    hemi = sphere.prepare_hemisphere(theta, phi, brtf, sigma, "transmission")
    res = sphere.integrate_hemisphere(hemi, rel_sigma_reference_beam=2e-3)
    grid = sphere.resample_hemispheres([hemi], theta_grid_deg, phi_grid_deg)
"""
from ..geometry.directions import (REFLECTION, SIDES, TRANSMISSION, angles_deg_from_unit_vectors,
                                   unit_vectors_from_angles_deg)
from .directions import from_hemisphere_frame, hemisphere_mask, on_equator_mask, polar_angle_rad, to_hemisphere_frame
from .grid import SphereGrid, resample_hemispheres, resample_to_grid
from .hemisphere import EmptyHemisphereError, Hemisphere, prepare_hemisphere
from .integrate import (HemisphereIntegral, halving_reach, halving_sigma, hemisphere_integral, hemisphere_value,
                        hemisphere_values,
                        incidence_values, integrate_hemisphere, integrate_incidence, rho_dh, tau_dh)
from .interpolate import interpolate
from .locate import locate_directions
from .merge import MergedDirections, merge_directions
from .missing_band import MissingBand, estimate_missing_band
from .trapezoid import trapezoid_cos_weights_sr
from .triangulation import DegenerateDirectionsError, HemisphereTriangulation, triangulate_hemisphere
from .voronoi import hemisphere_solid_angles_sr, voronoi_solid_angles_sr

__all__ = [
    "REFLECTION", "SIDES", "TRANSMISSION", "angles_deg_from_unit_vectors", "from_hemisphere_frame",
    "hemisphere_mask", "on_equator_mask", "polar_angle_rad", "to_hemisphere_frame",
    "unit_vectors_from_angles_deg", "SphereGrid", "resample_hemispheres", "resample_to_grid",
    "EmptyHemisphereError", "Hemisphere", "prepare_hemisphere", "HemisphereIntegral", "hemisphere_integral",
    "hemisphere_value", "hemisphere_values", "halving_reach", "halving_sigma", "incidence_values", "integrate_hemisphere", "integrate_incidence",
    "rho_dh", "tau_dh", "interpolate",
    "locate_directions", "MergedDirections", "merge_directions", "MissingBand",
    "estimate_missing_band", "trapezoid_cos_weights_sr", "DegenerateDirectionsError",
    "HemisphereTriangulation", "triangulate_hemisphere", "hemisphere_solid_angles_sr",
    "voronoi_solid_angles_sr",
]
