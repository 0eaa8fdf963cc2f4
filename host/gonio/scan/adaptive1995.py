"""The 1995 adaptive scheme (dissertation 3.2.6, REFERENCE.md 2), as it was:

1. pre-scan: elevation sweeps over the hemisphere at coarse azimuth steps;
2. a trigger threshold marks the "high" points: a fixed fraction of the pre-scan
   maximum, or (criterion "derivative") the slope along the sweep above a fraction of
   its largest value;
3. between two neighbouring sweeps the union of their high elevation ranges, widened
   to the first point outside on each side, becomes a fine-scan range, swept by
   several fine strips at azimuths between the two;
4. ranges at the same azimuth are merged;
5. the scheme recurses on the fine strips (fine-fine scans) to a depth limit.
"""
from __future__ import annotations

import numpy as np

from .detector_space import reach_elevation_deg
from .plan import Plan, Sweep
from .strategy import Incidence, Look, Strategy, transmission_azimuths_deg

NOISE_FLOOR_SIGMAS = 5.0


def high_ranges(el_deg: np.ndarray, value: np.ndarray, threshold: float, criterion: str) -> list[tuple[float, float]]:
    """Elevation intervals of one sweep where the trigger fires, widened to the first
    point outside on each side."""
    order = np.argsort(el_deg)
    e, v = el_deg[order], value[order]
    if len(e) < 2:
        return []
    if criterion == "derivative":
        d = np.abs(np.gradient(v, e))
        hot = d >= threshold
    else:
        hot = v >= threshold
    out = []
    i = 0
    n = len(e)
    while i < n:
        if not hot[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and hot[j + 1]:
            j += 1
        out.append((float(e[max(i - 1, 0)]), float(e[min(j + 1, n - 1)])))  # widened by one point
        i = j + 1
    return merge_intervals(out)


def merge_intervals(iv: list[tuple[float, float]], gap: float = 0.0) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for a, b in sorted((min(a, b), max(a, b)) for a, b in iv):
        if out and a <= out[-1][1] + gap:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


class Adaptive1995(Strategy):
    name = "adaptive"
    adaptive = True

    def __init__(self, prescan_spacing_deg: float = 5.0, threshold: float = 0.05, criterion: str = "fraction",
                 strips: int = 4, depth: int = 2, prescan_velocity_deg_s: float = 30.0,
                 fine_velocity_deg_s: float = 10.0, rate_hz: int = 2000, spacing_deg: float | None = None):
        if criterion not in ("fraction", "derivative"):
            raise ValueError(f"criterion {criterion!r}: expected 'fraction' or 'derivative'")
        if not 0 < threshold < 1:
            raise ValueError(f"threshold {threshold}: expected a fraction between 0 and 1")
        self.spacing = spacing_deg or prescan_spacing_deg
        self.threshold, self.criterion = threshold, criterion
        self.strips, self.depth = strips, depth
        self.v_pre, self.v_fine, self.rate_hz = prescan_velocity_deg_s, fine_velocity_deg_s, rate_hz

    def _fixed(self, inc: Incidence, az: float):
        return ((1, inc.rotation_deg), (2, inc.swivel_deg), (3, float(az)))

    def parameters(self) -> dict:
        return {"prescan_spacing_deg": self.spacing, "threshold": self.threshold, "criterion": self.criterion,
                "strips": self.strips, "depth": self.depth, "rate_hz": self.rate_hz}

    def plans(self, inc: Incidence):
        azimuths = transmission_azimuths_deg(inc.swivel_deg, self.spacing)
        hi = reach_elevation_deg(max(self.v_pre, self.v_fine))
        lo = -hi
        pre = [Sweep(4, *((lo, hi) if k % 2 == 0 else (hi, lo)), self.v_pre, self.rate_hz, "measure",
                     self._fixed(inc, az), incidence=inc.index, tag=f"prescan:{k}")
               for k, az in enumerate(azimuths)]
        look: Look = yield Plan(pre, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, self.parameters())
        # the trigger is a fraction of the pre-scan's cos-weighted signal (what integrates to tau)
        weight = np.abs(look.x_out[:, 2]) * look.brtf
        if self.criterion == "derivative":
            slopes = []
            for k in np.unique(look.sweep):
                m = look.sweep == k
                if m.sum() > 2:
                    o = np.argsort(look.elevation_deg[m])
                    slopes.append(np.max(np.abs(np.gradient(weight[m][o], look.elevation_deg[m][o]))))
            trigger = self.threshold * (max(slopes) if slopes else 0.0)
        else:
            trigger = self.threshold * float(np.max(weight)) if len(weight) else 0.0
        # A trigger must stand above the noise: when the pre-scan saw nothing (it passed
        # beside a delta-like peak), a fraction of its largest noise spike marks noise
        # everywhere as "high" and the fine scan covers the hemisphere in fragments
        # (18,000 s of rig time on clear glass).  5 sigma of the median point is the floor.
        if len(weight):
            trigger = max(trigger, NOISE_FLOOR_SIGMAS * float(np.median(np.abs(look.x_out[:, 2]) * look.sigma)))
        level_az = np.sort(azimuths)
        spacing = self.spacing
        for level in range(1, self.depth + 1):
            # high ranges of every sweep measured so far (the Look grows with every level),
            # by its azimuth; the trigger stays the pre-scan's
            weight = np.abs(look.x_out[:, 2]) * look.brtf
            order = np.argsort(look.sweep, kind="stable")
            bounds = np.flatnonzero(np.diff(look.sweep[order])) + 1
            ranges: dict[float, list[tuple[float, float]]] = {}
            for m in np.split(order, bounds):
                az = float(np.round(np.median(look.azimuth_deg[m]), 6))
                ranges.setdefault(az, []).extend(
                    high_ranges(look.elevation_deg[m], weight[m], trigger, self.criterion))
            fine: dict[float, list[tuple[float, float]]] = {}
            for a, b in zip(level_az[:-1], level_az[1:]):
                ra, rb = ranges.get(float(np.round(a, 6)), []), ranges.get(float(np.round(b, 6)), [])
                union = merge_intervals(ra + rb)
                if not union:
                    continue
                for j in range(1, self.strips + 1):
                    az = float(np.round(a + (b - a) * j / (self.strips + 1), 6))
                    fine.setdefault(az, []).extend(union)
            if not fine:
                return
            sweeps = []
            for k, az in enumerate(sorted(fine)):
                for r, (e0, e1) in enumerate(merge_intervals(fine[az])):
                    e0, e1 = max(e0, lo), min(e1, hi)
                    if e1 - e0 < 0.05:
                        continue
                    start, end = (e0, e1) if (k + r) % 2 == 0 else (e1, e0)  # serpentine
                    sweeps.append(Sweep(4, start, end, self.v_fine, self.rate_hz, "measure", self._fixed(inc, az),
                                        incidence=inc.index, tag=f"fine{level}:{k}"))
            if not sweeps:
                return
            look = yield Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, self.parameters())
            spacing = spacing / (self.strips + 1)
            level_az = np.sort(np.concatenate([level_az, np.array(sorted(fine))]))
