"""Every other line: the two halves of an incidence's sweeps that say how wrong the P2
value of the whole is.

tau_dh's value is the trapezoid rule corrected by the quadratic (P2) rule's estimate of
its error (sphere/integrate.py); what is left is the P2 rule's own error, which falls as
h^2 with the spacing h between lines on the rig's patterns.  The same rule on every
other line (h doubled) is off by ~2^2 times as much, so the spread of the two halves'
values about the whole's estimates the whole's error (sphere.halving_sigma, which says
why h^2) -- where the halves see the curvature at all (sphere.halving_reach: their
trapezoid rules must move by about the 3 |Q - T| the correction predicts; else the
budget keeps |Q - T|).  |Q - T|, the size of the correction made, kept everywhere would
be a bound ~4x the error on the simulated aerogel (coverage 100 %, pull rms 0.22).

Lines are the sweeps of one detector axis (elevation sweeps at a fixed azimuth,
azimuth sweeps at a fixed elevation), ordered by that fixed angle; sweeps at the same
angle (a line swept again, a serpentine's return) are one line.  Alternate lines go to
alternate halves, so a region refined to spacing h gets 2h in each half and a coarse
region twice its own spacing.  The two outermost lines of each axis go into both
halves, so that a half covers the same region as the whole (a half that lost the
hemisphere's edge would differ by the band it lost, not by its spacing), and so does a
line whose neighbours do not span 90 % of it: a full line between two refinement
strips, whose removal would open a hole beyond the strips' ends (on the simulated
lamella that hole, not the spacing, makes the halves differ by 1.7e-3 where the value is
right to 1e-4).  The peak block's raster (scan/peak_block.py) has its own halves
(reference.raster_integral): its lines go into both.
"""
from __future__ import annotations

import numpy as np

# fixed angles closer than this (deg) are one line swept more than once
SAME_LINE_DEG = 1e-6
# an axis with fewer lines than this is left whole in both halves (nothing to alternate)
MIN_LINES = 3
# a line leaves a half only where the lines beside it span this share of its extent:
# else the half would lose the line's ends, which its neighbours never measured
COVERED_SHARE = 0.9


def _fixed_angle(sweep: dict) -> float | None:
    """The detector angle a sweep holds fixed (azimuth for an elevation sweep and the
    reverse), None for a sweep of another axis."""
    other = {3: 4, 4: 3}.get(int(sweep["axis"]))
    if other is None:
        return None
    for axis, value in sweep["fixed_deg"]:
        if int(axis) == other:
            return float(value)
    return None


def _unwrapped(angles_deg: np.ndarray) -> np.ndarray:
    """Angles on a circle, shifted so that the largest gap between them is where they
    wrap: lines at 350 and 10 deg are neighbours, not the ends of a 340-deg span."""
    a = np.mod(angles_deg, 360.0)
    order = np.sort(np.unique(a))
    if len(order) < 2:
        return a
    gaps = np.diff(np.concatenate([order, order[:1] + 360.0]))
    start = order[(int(np.argmax(gaps)) + 1) % len(order)]
    return np.mod(a - start, 360.0)


def line_halves(sweeps: list[dict], in_both=frozenset()) -> tuple[frozenset, frozenset] | None:
    """Two sets of sweep indices (positions in `sweeps`, the raw file's sweep
    descriptors of one incidence), every other line each, the outermost lines of each
    axis and the indices in `in_both` in both.  None if no axis has MIN_LINES lines:
    there is no coarser version of the incidence to compare with."""
    a, b = set(in_both), set(in_both)
    halved = False
    for axis in (3, 4):
        members = [(k, _fixed_angle(s)) for k, s in enumerate(sweeps)
                   if int(s["axis"]) == axis and k not in in_both]
        members = [(k, v) for k, v in members if v is not None]
        if not members:
            continue
        fixed = np.array([v for _, v in members])
        angle = _unwrapped(fixed) if axis == 4 else fixed      # elevation sweeps hold an azimuth
        levels = np.unique(np.round(angle / SAME_LINE_DEG) * SAME_LINE_DEG)
        line_of = np.searchsorted(levels, np.round(angle / SAME_LINE_DEG) * SAME_LINE_DEG)
        n = len(levels)
        lo, hi = np.full(n, np.inf), np.full(n, -np.inf)
        for (k, _), line in zip(members, line_of):
            s0, s1 = sorted((float(sweeps[k]["start_deg"]), float(sweeps[k]["end_deg"])))
            lo[line], hi[line] = min(lo[line], s0), max(hi[line], s1)

        def covered(i, j):      # line j spans (nearly) all of line i's extent
            return max(0.0, min(hi[i], hi[j]) - max(lo[i], lo[j])) >= COVERED_SHARE * (hi[i] - lo[i])

        for (k, _), line in zip(members, line_of):
            if (n < MIN_LINES or line == 0 or line == n - 1
                    or not (covered(line, line - 1) and covered(line, line + 1))):
                a.add(k)
                b.add(k)
            else:
                (a if line % 2 == 0 else b).add(k)
        halved = halved or n >= MIN_LINES
    others = {k for k, s in enumerate(sweeps) if int(s["axis"]) not in (3, 4) or _fixed_angle(s) is None}
    a |= others
    b |= others
    return (frozenset(a), frozenset(b)) if halved else None
