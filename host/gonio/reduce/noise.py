"""The run's own noise model: sigma^2 = sigma_dark(stage)^2 + (c I)^2.

The dark term comes from the dark sweeps.  The proportional term c (lamp flicker the
reference cannot follow, detector non-uniformity) is found on the run itself, as the
dissertation found it from repeated sweeps binned on 0.25 deg: within 0.25-deg bins
along each sweep the samples scatter about a local line by their noise; the excess over
the dark noise, against the signal, gives c."""
from __future__ import annotations

import numpy as np

BIN_DEG = 0.25


def proportional_noise(samples, min_per_bin: int = 8) -> tuple[float, int]:
    """Relative noise c and the number of bins it rests on."""
    ratios = []
    for s in samples:
        a = s.angles_deg[s.sweep_axis]
        m = s.usable
        if m.sum() < min_per_bin:
            continue
        a, i, sd = a[m], s.current_a[m], s.sigma_dark_a[m]
        bins = np.floor(a / BIN_DEG).astype(np.int64)
        order = np.argsort(bins, kind="stable")
        bins, a, i, sd = bins[order], a[order], i[order], sd[order]
        edges = np.flatnonzero(np.diff(bins)) + 1
        for lo, hi in zip(np.r_[0, edges], np.r_[edges, len(bins)]):
            if hi - lo < min_per_bin:
                continue
            x, y = a[lo:hi], i[lo:hi]
            level = np.mean(y)
            if level <= 20 * np.mean(sd[lo:hi]):
                continue  # the dark noise dominates: no information on c
            A = np.vstack([x - x.mean(), np.ones_like(x)]).T
            coef, *_ = np.linalg.lstsq(A, y, rcond=None)
            resid = y - A @ coef
            excess = resid.var(ddof=2) - np.mean(sd[lo:hi] ** 2)
            ratios.append(max(excess, 0.0) / level**2)
    if not ratios:
        return 0.0, 0
    return float(np.sqrt(np.median(ratios))), len(ratios)
