"""Input checks of arrays of numbers and of directions, for the geometry and the sphere
numerics above it.

A check returns its input as a float array or raises ValueError naming the argument,
what was wrong and what was expected, so that a bad input never turns into a silent NaN
further down.
"""
from __future__ import annotations

import numpy as np

# Directions computed from angles are normalised to ~1e-16; 1e-9 leaves room for
# float32 round trips through files while catching vectors that were never
# normalised (those are off by far more).
UNIT_NORM_TOL = 1e-9


def _first_bad(mask: np.ndarray) -> tuple[int, ...]:
    """Index of the first True of `mask`."""
    return tuple(int(i) for i in np.unravel_index(int(np.flatnonzero(mask.ravel())[0]), mask.shape))


def _element(name: str, index: tuple[int, ...]) -> str:
    """name[i, j] of an element, or name of a single one."""
    return f"{name}{list(index)}" if index else name


def as_finite_array(values, name: str, shape: tuple | None = None) -> np.ndarray:
    """Return `values` as a float array after checking it is finite (and of `shape` if given)."""
    a = np.asarray(values, dtype=float)
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name} has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        bad = _first_bad(~np.isfinite(a))
        raise ValueError(f"{_element(name, bad)} = {a[bad]} is not finite, expected finite numbers")
    return a


def as_unit_vectors(vectors, name: str = "vectors", tol: float = UNIT_NORM_TOL) -> np.ndarray:
    """Return `vectors` as a float (..., 3) array after checking shape, finiteness and unit norm."""
    v = np.asarray(vectors, dtype=float)
    if v.ndim == 0 or v.shape[-1] != 3:
        raise ValueError(f"{name} has shape {v.shape}, expected (..., 3) unit vectors")
    finite = np.all(np.isfinite(v), axis=-1)
    if not np.all(finite):
        bad = _first_bad(~finite)
        raise ValueError(f"{_element(name, bad)} = {v[bad]} is not finite, expected finite unit vectors")
    if v.size:
        err = np.abs(np.linalg.norm(v, axis=-1) - 1.0)
        if err.max() > tol:
            bad = tuple(int(i) for i in np.unravel_index(int(np.argmax(err)), err.shape))
            raise ValueError(f"{_element(name, bad)} has norm {np.linalg.norm(v[bad]):.12g}, "
                             f"expected unit vectors (|norm - 1| <= {tol:g})")
    return v
