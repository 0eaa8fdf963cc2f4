"""Incidences chosen adaptively: after the first ones, the next theta_in to measure is
where the interpolation between the measured neighbours (gonio.bsdf.theta_in, the one
rule between incidences) is least certain, until its estimated error is below the
tolerance everywhere in [0, theta_max].

    theta = suggest_incidences(theta_in_deg, values, sigmas, tolerance=0.01, theta_max_deg=80)
    # -> the next theta_in (deg) to measure, or None when the tolerance is met

values are the per-incidence hemispherical values (tau_dh, rho_dh: shape (n,) or
(n, k), one column per quantity; the worst column decides).  The criterion is the
interpolation error alone (sigma_interpolation): adding incidences cannot lower the data's
own sigma.  Its leave-one-out part sees the data's noise too (about half the measured
sigma at the middle of an interval), so a tolerance well below the measured relative
sigma is not met; the rule then stops when every open candidate lies within
min_separation_deg of a measured incidence, and also returns None.  With relative=True (the default) the error is taken relative
to max(|value|, floor * the largest measured |value|), so a value falling towards zero
at grazing incidence does not demand incidences without end; floor=0 is strictly
relative.  The candidates are a grid of step_deg in [0, theta_max_deg], kept at least
min_separation_deg from the incidences already measured.

START_INCIDENCES_DEG are the first incidences of an adaptive measurement: normal
incidence (where an even quantity is flat), one near the end of the range so the rest is
interpolation, and one between them.
"""
from __future__ import annotations

import numpy as np

from ..bsdf.theta_in import interpolate_theta_in_parts

START_INCIDENCES_DEG = (0.0, 40.0, 70.0)
DEFAULT_THETA_MAX_DEG = 80.0


def start_incidences(theta_max_deg: float = DEFAULT_THETA_MAX_DEG) -> list[float]:
    """The first incidences: 0, and two within [0, theta_max] (0, 40, 70 for 80 deg)."""
    _check_theta_max(theta_max_deg)
    scale = theta_max_deg / DEFAULT_THETA_MAX_DEG
    return sorted({round(t * scale, 1) for t in START_INCIDENCES_DEG})


def _check_theta_max(theta_max_deg):
    if not (0.0 < float(theta_max_deg) < 90.0):
        raise ValueError(f"theta_max must lie in (0, 90) deg, got {theta_max_deg}")


def interpolation_error(theta_in_deg, values, sigmas, theta_query_deg, *, relative: bool = True,
                        floor: float = 0.1, grazing_value=None) -> np.ndarray:
    """The estimated interpolation error at the queries (relative, as suggest_incidences
    judges it), the worst quantity where values has columns."""
    v = np.asarray(values, dtype=float)
    parts = interpolate_theta_in_parts(theta_in_deg, v, sigmas, theta_query_deg, grazing_value=grazing_value)
    err = parts.sigma_interpolation
    if relative:
        scale = np.maximum(np.abs(parts.value), floor * np.max(np.abs(v), axis=0))
        err = err / np.maximum(scale, np.finfo(float).tiny)
    if err.ndim > np.ndim(theta_query_deg):
        err = err.reshape(np.shape(theta_query_deg) + (-1,)).max(axis=-1)
    return err


def suggest_incidences(theta_in_deg, values, sigmas, tolerance: float = 0.01,
                       theta_max_deg: float = DEFAULT_THETA_MAX_DEG, *, relative: bool = True,
                       floor: float = 0.1, step_deg: float = 1.0, min_separation_deg: float = 2.0,
                       grazing_value=None) -> float | None:
    """The next theta_in (deg) to measure, or None when the estimated interpolation error
    is below tolerance everywhere in [0, theta_max_deg] (see the module docstring)."""
    _check_theta_max(theta_max_deg)
    if not tolerance > 0:
        raise ValueError(f"tolerance must be > 0, got {tolerance}")
    if not (0 < step_deg <= theta_max_deg):
        raise ValueError(f"step_deg must lie in (0, theta_max], got {step_deg}")
    measured = np.abs(np.asarray(theta_in_deg, dtype=float).ravel())
    grid = np.unique(np.append(np.arange(0.0, theta_max_deg, step_deg), theta_max_deg))
    err = interpolation_error(measured, values, sigmas, grid, relative=relative, floor=floor,
                              grazing_value=grazing_value)
    if np.max(err) < tolerance:
        return None
    distance = np.min(np.abs(grid[:, None] - measured[None, :]), axis=1)
    open_ = (distance >= min_separation_deg) & (err >= tolerance)
    if not np.any(open_):
        return None     # the error left sits between incidences closer than min_separation_deg
    candidates = np.where(open_, err, -np.inf)
    return float(grid[int(np.argmax(candidates))])
