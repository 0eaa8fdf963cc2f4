"""Where a measured line crosses a narrow structure: its narrow peaks.

A ring, a band or the side of a delta-like peak is narrow across and long along its
path; every line that crosses it at a fair angle shows a peak of the tau density
d = f |cos theta_out| cos e a degree or two wide, standing out from what the line sees
beside it.  Such a peak is a crossing: a point on the structure's path (its centroid),
its width along the line and its integral (above the line's level beside it), which
the feature-following strategy tracks from line to line (feature_paths.py).  Broad
light (a diffuser, a wide lobe) makes no crossings: its peaks are too wide or too flat.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.signal import find_peaks, peak_widths

from .line_errors import MeasuredLine

GRID_DEG = 0.05            # profiles are resampled this finely along the line
NARROW_DEG = 3.0           # a crossing is at most this wide at half its height, along the line
PROMINENCE = 0.5           # ... and stands out by at least this fraction of its height
MIN_HEIGHT = 1e-3          # ... of at least this fraction of the largest density on any line
NOISE_FACTOR = 10.0        # ... and this many times the line's noise there


@dataclasses.dataclass(frozen=True)
class Crossing:
    """A narrow peak on one line: u, e of its centroid (deg), its full width at half
    height along the line (deg), its height (density) and the line it is on."""

    family: str
    c_deg: float
    s_deg: float
    width_deg: float
    height: float
    line: int

    @property
    def u_deg(self) -> float:
        return self.c_deg if self.family == "E" else self.s_deg

    @property
    def e_deg(self) -> float:
        return self.s_deg if self.family == "E" else self.c_deg


def _profile(line: MeasuredLine) -> tuple[np.ndarray, np.ndarray]:
    """The density on a uniform grid over each covered interval of the line; NaN in the
    gaps between intervals, so that no peak is made of a gap's edges."""
    lo, hi = line.intervals[0][0], line.intervals[-1][1]
    s = np.arange(lo, hi + GRID_DEG / 2, GRID_DEG)
    d = np.interp(s, line.s_deg, line.f * line.w)
    inside = np.zeros(len(s), bool)
    for a, b in line.intervals:
        inside |= (s >= a) & (s <= b)
    return s, np.where(inside, d, np.nan)


def line_crossings(line: MeasuredLine, index: int, top: float, noise: float = 0.0) -> list[Crossing]:
    """The narrow peaks of one line (top: the largest density of all lines; noise: the
    noise of the density on this line, absolute)."""
    if len(line.s_deg) < 5:
        return []
    s, d = _profile(line)
    out = []
    for seg in np.split(np.arange(len(s)), np.flatnonzero(np.isnan(d)) + 0):
        seg = seg[~np.isnan(d[seg])]
        if len(seg) < 5:
            continue
        ds = d[seg]
        height = max(MIN_HEIGHT * top, NOISE_FACTOR * noise)
        peaks, props = find_peaks(ds, height=height, prominence=0.0)
        if not len(peaks):
            continue
        keep = props["prominences"] >= PROMINENCE * ds[peaks]
        peaks = peaks[keep]
        if not len(peaks):
            continue
        widths, _, left, right = peak_widths(ds, peaks, rel_height=0.5)
        for p, wd, a, b in zip(peaks, widths, left, right):
            width = wd * GRID_DEG
            if width > NARROW_DEG:
                continue
            i0, i1 = int(np.floor(a)), int(np.ceil(b)) + 1
            x, y = s[seg][i0:i1], ds[i0:i1]
            w = np.clip(y - 0.5 * ds[p], 0.0, None)
            centre = float(np.sum(x * w) / w.sum()) if w.sum() > 0 else float(s[seg][p])
            out.append(Crossing(line.family, line.c_deg, centre, float(width), float(ds[p]), index))
    return out


def all_crossings(lines: list[MeasuredLine], noise_of=None) -> list[Crossing]:
    """The crossings of every line; noise_of(line) gives a line's density noise (or 0)."""
    top = max((float(np.nanmax(ln.f * ln.w)) for ln in lines if len(ln.f)), default=0.0)
    if not top > 0:
        return []
    out = []
    for k, ln in enumerate(lines):
        out += line_crossings(ln, k, top, noise_of(ln) if noise_of else 0.0)
    return out
