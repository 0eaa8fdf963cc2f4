"""Delta-M scaling (Wiscombe 1977): the part f = chi_M of a forward-peaked phase function
that its first M moments cannot represent is treated as unscattered, which leaves a
smooth phase function with moments (chi_l - f)/(1 - f), a smaller optical thickness
(1 - omega f) T and albedo omega (1 - f)/(1 - omega f).  Exact for a delta peak;
with M = number of streams the peak no longer rings through the quadrature."""
from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Scaled:
    chi: np.ndarray       # chi'_0..chi'_{M-1}
    omega: float
    tau: float
    f: float              # fraction moved into the forward peak


def delta_m_scale(chi_full: np.ndarray, omega: float, tau: float, n_moments: int) -> Scaled:
    """Scale with f = chi_{n_moments} (needs len(chi_full) > n_moments)."""
    if chi_full.size <= n_moments:
        raise ValueError(f"delta-M with {n_moments} moments needs chi_0..chi_{n_moments}, "
                         f"got {chi_full.size} moments")
    f = float(chi_full[n_moments])
    if f <= 0.0:       # nothing to truncate (e.g. Rayleigh, isotropic)
        return Scaled(chi_full[:n_moments].copy(), omega, tau, 0.0)
    chi = (chi_full[:n_moments] - f) / (1.0 - f)
    scale = 1.0 - omega * f
    return Scaled(chi, omega * (1.0 - f) / scale, tau * scale, f)


def unscaled(chi_full: np.ndarray, omega: float, tau: float, n_moments: int) -> Scaled:
    """No scaling: the first n_moments moments as they are."""
    return Scaled(np.array(chi_full[:n_moments], dtype=float), omega, tau, 0.0)
