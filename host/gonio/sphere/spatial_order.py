"""Spatially coherent ordering of points: a Z-order (Morton) curve.

Qhull builds the hull faster from points that arrive in spatial order (measured:
1e5 rig-pattern points 1.1 s -> 0.7 s), and scipy's simplex search walks from the
previous query's triangle, so ordered queries keep each walk short.
"""
from __future__ import annotations

import numpy as np


def _spread_bits(x: np.ndarray) -> np.ndarray:
    """Interleave zeros between the 16 low bits of x (for the Morton key)."""
    x = (x | (x << np.uint64(8))) & np.uint64(0x00FF00FF)
    x = (x | (x << np.uint64(4))) & np.uint64(0x0F0F0F0F)
    x = (x | (x << np.uint64(2))) & np.uint64(0x33333333)
    return (x | (x << np.uint64(1))) & np.uint64(0x55555555)


def z_order(uv: np.ndarray) -> np.ndarray:
    """Permutation ordering (N, 2) points in [-1, 1]^2 along a Z-order curve (16 bits per axis)."""
    q = np.clip(((np.asarray(uv, dtype=float) + 1.0) * 0.5 * 65535.0), 0, 65535).astype(np.uint64)
    return np.argsort(_spread_bits(q[:, 0]) | (_spread_bits(q[:, 1]) << np.uint64(1)), kind="stable")
