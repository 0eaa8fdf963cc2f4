"""Double-Gauss quadrature: Gauss-Legendre on each hemisphere mu in (0, 1) separately, so
the jump of the intensity at mu = 0 (the horizon) falls on a panel edge [2.21]."""
from __future__ import annotations

import functools

import numpy as np


@functools.lru_cache(maxsize=32)
def double_gauss(n_per_hemisphere: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes mu_i in (0, 1), ascending, and weights w_i (sum 1) for one hemisphere."""
    if int(n_per_hemisphere) != n_per_hemisphere or n_per_hemisphere < 1:
        raise ValueError(f"nodes per hemisphere must be a positive integer, got {n_per_hemisphere!r}")
    x, w = np.polynomial.legendre.leggauss(int(n_per_hemisphere))
    mu, weight = 0.5 * (x + 1.0), 0.5 * w
    mu.flags.writeable = weight.flags.writeable = False
    return mu, weight


def gauss_on_interval(n: int, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [lo, hi]."""
    x, w = np.polynomial.legendre.leggauss(int(n))
    half = 0.5 * (hi - lo)
    return lo + half * (x + 1.0), half * w


@functools.lru_cache(maxsize=64)
def split_gauss(n_per_hemisphere: int, mu_split: float) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre on [0, mu_split] and on [mu_split, 1] with half the nodes each: a
    face with index mismatch reflects totally below the critical cosine mu_split, and a
    rule that straddles that jump loses the trapped light (R + T < 1 at omega = 1)."""
    if not 0.0 < mu_split < 1.0:
        return double_gauss(n_per_hemisphere)
    if n_per_hemisphere < 2:
        raise ValueError(f"a split quadrature needs >= 2 nodes per hemisphere, got {n_per_hemisphere}")
    n_low = n_per_hemisphere // 2
    mu_a, w_a = gauss_on_interval(n_low, 0.0, mu_split)
    mu_b, w_b = gauss_on_interval(n_per_hemisphere - n_low, mu_split, 1.0)
    mu, weight = np.concatenate([mu_a, mu_b]), np.concatenate([w_a, w_b])
    mu.flags.writeable = weight.flags.writeable = False
    return mu, weight
