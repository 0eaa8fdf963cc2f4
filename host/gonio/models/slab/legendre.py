"""Normalised associated Legendre functions Lambda_l^m = sqrt((l-m)!/(l+m)!) P_l^m, the
form in which the addition theorem reads P_l(cos Theta) = sum_m (2 - delta_m0)
Lambda_l^m(mu) Lambda_l^m(mu') cos m(phi - phi'); the recurrence (as in DISORT's LEPOLY)
stays finite for the high orders that plain P_l^m would overflow."""
from __future__ import annotations

import numpy as np


def normalised_assoc_legendre(m: int, l_max: int, mu) -> np.ndarray:
    """Lambda_l^m(mu) for l = 0..l_max as an array (l_max + 1, *mu.shape); rows l < m are 0."""
    mu = np.asarray(mu, dtype=float)
    out = np.zeros((l_max + 1,) + mu.shape)
    if m > l_max:
        return out
    sin_theta = np.sqrt(np.clip(1.0 - mu * mu, 0.0, None))
    diag = np.ones_like(mu)
    for k in range(1, m + 1):
        diag = -np.sqrt((2.0 * k - 1.0) / (2.0 * k)) * sin_theta * diag
    out[m] = diag
    if m + 1 <= l_max:
        out[m + 1] = np.sqrt(2.0 * m + 1.0) * mu * diag
    for l in range(m + 2, l_max + 1):
        out[l] = ((2.0 * l - 1.0) * mu * out[l - 1]
                  - np.sqrt((l - 1.0) ** 2 - m * m) * out[l - 2]) / np.sqrt(l * l - m * m)
    return out
