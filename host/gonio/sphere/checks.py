"""Input checks shared by the sphere numerics.

Every public function of gonio.sphere validates what it is given and raises
ValueError naming the argument, what was wrong and what was expected; a bad
input never turns into a silent NaN further down.  The checks of finite arrays and of
directions of any shape are the geometry's (geometry/checks.py); the sphere's own
take directions as (N, 3) lists.
"""
from __future__ import annotations

import numpy as np

from ..geometry import checks as geometry_checks
from ..geometry.checks import UNIT_NORM_TOL, as_finite_array  # noqa: F401  (used by the sphere modules)


def as_unit_vectors(vectors, name: str = "vectors", tol: float = UNIT_NORM_TOL) -> np.ndarray:
    """Return `vectors` as a float (N, 3) array after checking shape, finiteness and unit norm."""
    v = np.asarray(vectors, dtype=float)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"{name} has shape {v.shape}, expected (N, 3) unit vectors")
    return geometry_checks.as_unit_vectors(v, name, tol)


def as_sigmas(sigmas, name: str, shape: tuple) -> np.ndarray:
    """Return one-sigma uncertainties as a float array: finite, >= 0, of `shape`."""
    s = as_finite_array(sigmas, name, shape)
    if np.any(s < 0):
        bad = int(np.flatnonzero(s.ravel() < 0)[0])
        raise ValueError(f"{name}[{bad}] = {s.ravel()[bad]} is negative, expected one-sigma values >= 0")
    return s


def as_nonnegative_scalar(x, name: str) -> float:
    """Return `x` as a float after checking it is a finite number >= 0."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {x!r} is not a number, expected a finite number >= 0") from None
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"{name} = {v} is not a finite number >= 0")
    return v
