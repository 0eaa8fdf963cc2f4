"""Input checks shared by the sphere numerics.

Every public function of gonio.sphere validates what it is given and raises
ValueError naming the argument, what was wrong and what was expected; a bad
input never turns into a silent NaN further down.
"""
from __future__ import annotations

import numpy as np

# Directions computed from angles are normalised to ~1e-16; 1e-9 leaves room for
# float32 round trips through files while catching vectors that were never
# normalised (those are off by far more).
UNIT_NORM_TOL = 1e-9


def as_unit_vectors(vectors, name: str = "vectors", tol: float = UNIT_NORM_TOL) -> np.ndarray:
    """Return `vectors` as a float (N, 3) array after checking shape, finiteness and unit norm."""
    v = np.asarray(vectors, dtype=float)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"{name} has shape {v.shape}, expected (N, 3) unit vectors")
    if not np.all(np.isfinite(v)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(v), axis=1))[0])
        raise ValueError(f"{name}[{bad}] = {v[bad]} is not finite, expected finite unit vectors")
    if len(v):
        err = np.abs(np.linalg.norm(v, axis=1) - 1.0)
        if err.max() > tol:
            bad = int(np.argmax(err))
            raise ValueError(f"{name}[{bad}] has norm {np.linalg.norm(v[bad]):.12g}, "
                             f"expected unit vectors (|norm - 1| <= {tol:g})")
    return v


def as_finite_array(values, name: str, shape: tuple | None = None) -> np.ndarray:
    """Return `values` as a float array after checking it is finite (and of `shape` if given)."""
    a = np.asarray(values, dtype=float)
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name} has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        bad = tuple(int(i) for i in np.unravel_index(int(np.flatnonzero(~np.isfinite(a).ravel())[0]), a.shape))
        raise ValueError(f"{name}{list(bad)} = {a[bad]} is not finite, expected finite numbers")
    return a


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
