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

from .detector_space import Frame, elevation_stretches_deg, reach_elevation_deg, travel_middle_deg
from .plan import Plan, Sweep
from .retro_shadow import RETRO_EXCLUSION_DEG, check_radius_deg
from .strategy import Incidence, Look, Strategy, hemisphere_u_deg, sides_name, sides_of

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
                 fine_velocity_deg_s: float = 10.0, rate_hz: int = 2000, spacing_deg: float | None = None,
                 sides="transmission", retro_exclusion_deg: float = RETRO_EXCLUSION_DEG):
        if criterion not in ("fraction", "derivative"):
            raise ValueError(f"criterion {criterion!r}: expected 'fraction' or 'derivative'")
        if not 0 < threshold < 1:
            raise ValueError(f"threshold {threshold}: expected a fraction between 0 and 1")
        self.spacing = spacing_deg or prescan_spacing_deg
        self.threshold, self.criterion = threshold, criterion
        self.strips, self.depth = strips, depth
        self.v_pre, self.v_fine, self.rate_hz = prescan_velocity_deg_s, fine_velocity_deg_s, rate_hz
        self.sides, self.retro_exclusion_deg = sides_of(sides), check_radius_deg(retro_exclusion_deg)

    def _fixed(self, inc: Incidence, az: float):
        return ((1, inc.rotation_deg), (2, inc.swivel_deg), (3, float(az)))

    def parameters(self) -> dict:
        return {"prescan_spacing_deg": self.spacing, "threshold": self.threshold, "criterion": self.criterion,
                "strips": self.strips, "depth": self.depth, "rate_hz": self.rate_hz,
                "sides": sides_name(self.sides), "retro_exclusion_deg": self.retro_exclusion_deg}

    def _strip(self, inc: Incidence, az: float, e0: float, e1: float, v: float, tag: str, down: bool) -> list[Sweep]:
        """The elevation strip at az from e0 to e1 (e0 < e1) as sweeps outside the shadow
        about the lamp (one, or two where the shadow cuts it), downward if `down`."""
        parts = elevation_stretches_deg(az, e0, e1, self.retro_exclusion_deg)
        tags = [tag] if len(parts) == 1 else [f"{tag}.{j}" for j in range(len(parts))]
        sweeps = [Sweep(4, a, b, v, self.rate_hz, "measure", self._fixed(inc, az), incidence=inc.index, tag=t)
                  for (a, b), t in zip(parts, tags)]
        return [Sweep(4, s.end_deg, s.start_deg, v, self.rate_hz, "measure", s.fixed_deg, incidence=inc.index,
                      tag=s.tag) for s in sweeps[::-1]] if down else sweeps

    def plans(self, inc: Incidence):
        # each line at the axis azimuth that reaches it (of two near the seam, the one
        # nearest the middle of the travel)
        azimuths = np.array([min(alts, key=lambda a: abs(a - travel_middle_deg()))
                             for side in self.sides for u in hemisphere_u_deg(self.spacing)
                             if (alts := Frame(inc, side).azimuths_of_u(float(u)))])
        hi = reach_elevation_deg(max(self.v_pre, self.v_fine))
        lo = -hi
        pre = [s for k, az in enumerate(azimuths)
               for s in self._strip(inc, float(az), lo, hi, self.v_pre, f"prescan:{k}", k % 2 == 1)]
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
                    sweeps += self._strip(inc, az, e0, e1, self.v_fine, f"fine{level}:{k}",
                                          (k + r) % 2 == 1)   # serpentine
            if not sweeps:
                return
            look = yield Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, self.parameters())
            spacing = spacing / (self.strips + 1)
            level_az = np.sort(np.concatenate([level_az, np.array(sorted(fine))]))
