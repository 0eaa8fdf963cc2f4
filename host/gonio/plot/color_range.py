"""The colour range of a BRTF view, chosen from the data: on a log scale the decades that
hold the flux -- from the value below which a small fraction (1 %) of the hemisphere's flux
lies up to the maximum -- so that a narrow ring or peak and the diffuse base both get
colours, and the noise floor's thousands of near-zero points do not take the bottom half of
the colour bar.  The static mountain plots and the interactive viewer share it.

Flux of a point: BRTF x |cos theta_out| x its solid angle (eq. 3.5's integrand)."""
from __future__ import annotations

import numpy as np

FLUX_BELOW_MIN = 0.01       # this fraction of the flux lies at values below the log range
MIN_DECADES = 1.0           # a flat BRTF (all values alike) still gets a decade of colours
MAX_DECADES = 6.0           # a delta peak over a base: never more decades than a person can read


def point_flux(brtf, theta_out_deg, solid_angle_sr) -> np.ndarray:
    """Each point's share of the hemisphere's flux (unnormalised); uniform cells if no solid angles."""
    v = np.clip(np.asarray(brtf, dtype=float), 0.0, None)
    cos = np.abs(np.cos(np.radians(np.asarray(theta_out_deg, dtype=float))))
    sa = np.ones_like(v) if solid_angle_sr is None else np.asarray(solid_angle_sr, dtype=float)
    return v * cos * sa


def flux_log_range(brtf, flux, below: float = FLUX_BELOW_MIN) -> tuple[float, float]:
    """(vmin, vmax) of a log colour scale: vmin the value below which `below` of the flux lies."""
    v = np.asarray(brtf, dtype=float)
    f = np.asarray(flux, dtype=float)
    if v.shape != f.shape:
        raise ValueError(f"brtf has shape {v.shape} but flux {f.shape}; expected one flux per value")
    positive = v > 0
    if not positive.any():
        raise ValueError("a log colour scale needs positive values; this hemisphere has none")
    vmax = float(v[positive].max())
    order = np.argsort(v[positive])
    values, cum = v[positive][order], np.cumsum(f[positive][order])
    if cum[-1] > 0:
        vmin = float(values[min(np.searchsorted(cum, below * cum[-1], side="right"), values.size - 1)])
    else:
        vmin = float(values[0])
    vmin = min(vmin, vmax * 10.0 ** -MIN_DECADES)
    return max(vmin, vmax * 10.0 ** -MAX_DECADES), vmax


def linear_range(brtf) -> tuple[float, float]:
    """(vmin, vmax) of a linear scale: from 0 (or a negative noise value) to the maximum."""
    v = np.asarray(brtf, dtype=float)
    if v.size == 0 or not np.isfinite(v).all():
        raise ValueError("a colour scale needs finite values; got none or a non-finite one")
    return min(0.0, float(v.min())), float(v.max())


__all__ = ["point_flux", "flux_log_range", "linear_range", "FLUX_BELOW_MIN"]
