"""The run's own noise model: sigma^2 = sigma_dark(stage)^2 + (c I)^2.

The dark term comes from the dark sweeps.  The proportional term c (lamp flicker the
reference cannot follow, detector non-uniformity) is found on the run itself, as the
dissertation found it from repeated sweeps binned on 0.25 deg: samples scatter about
the smooth signal by their noise; the excess over the dark noise, against the signal,
gives c.

The smooth signal is a quadratic through WINDOW consecutive settled samples of one
stage (a few hundredths of a degree at the rig's sample rates), not a line through a
0.25-deg bin: on a peak narrower than a degree (clear glass, honeycomb) a line across
a bin leaves the peak's own shape as "noise" (c came out at 14 % on clear glass,
1e-4 on a Lambertian).  Windows where the signal changes by more than MAX_CHANGE
across them, or that the dark noise dominates, carry no information on c and are
skipped; c is the median over the rest.
"""
from __future__ import annotations

import numpy as np

WINDOW = 8
MAX_CHANGE = 0.05       # relative change of the signal across a window
MIN_SNR = 20.0          # signal over dark noise


def _windows(n: int, w: int) -> np.ndarray:
    starts = np.arange(0, n - w + 1, w)
    return starts[:, None] + np.arange(w)[None, :]


def proportional_noise(samples, window: int = WINDOW) -> tuple[float, int]:
    """Relative noise c and the number of windows it rests on (0: not determined, c = 0)."""
    u = np.arange(window) - 0.5 * (window - 1)
    A = np.column_stack([np.ones(window), u, u * u])
    proj = A @ np.linalg.pinv(A)            # fit of a quadratic: residual = (1 - proj) y
    resid_op = np.eye(window) - proj
    ratios = []
    for s in samples:
        m = np.flatnonzero(s.usable)
        if len(m) < window:
            continue
        idx = _windows(len(m), window)
        rows = m[idx]                                        # (K, W) sample indices
        contiguous = np.all(np.diff(rows, axis=1) == 1, axis=1)
        one_stage = np.all(s.stage[rows] == s.stage[rows][:, :1], axis=1)
        y = s.current_a[rows]
        sd2 = np.mean(s.sigma_dark_a[rows] ** 2, axis=1)
        level = np.mean(y, axis=1)
        change = np.ptp(y, axis=1) / np.where(level > 0, level, np.inf)
        ok = contiguous & one_stage & (level > MIN_SNR * np.sqrt(sd2)) & (change < MAX_CHANGE)
        if not np.any(ok):
            continue
        r = y[ok] @ resid_op.T
        var = np.sum(r * r, axis=1) / (window - 3)
        ratios.append(np.maximum(var - sd2[ok], 0.0) / level[ok] ** 2)
    if not ratios:
        return 0.0, 0
    allr = np.concatenate(ratios)
    return float(np.sqrt(np.median(allr))), int(allr.size)
