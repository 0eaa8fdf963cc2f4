"""The project's strategy, "refine": spend rig time where the error of tau_dh and of the
interpolated BRTF is largest, until the estimated error is below a stated target.

1. Pre-scan: elevation sweeps over each hemisphere scanned (`sides`: transmission by
   default, reflection or both) every `prescan_spacing_deg` of azimuth, anchored on the
   side's delta direction -- straight through, -x_in, in transmission, the specular
   direction in reflection (the places where the physics puts a delta or a lobe for any
   sample) -- and one azimuth sweep along the plane of incidence (elevation 0, where the
   forward and redirected light of most samples lies), which crosses any feature that
   runs along the elevation lines there.  Serpentine, one crossing of the azimuth seam.
   No line enters the detector's shadow about the lamp (detector_space.line_sweeps).
2. Error model (line_errors.py): the data are lines; between two neighbouring lines of a
   family the reduction interpolates across, and the second differences of three
   neighbouring profiles estimate, cell by cell (a gap times a 2-degree window along the
   lines), the error of tau_dh and the error of the interpolated BRTF.  Where azimuth and
   elevation lines overlap, the finer family's estimate counts.
3. Stop when the estimated error of tau_dh is below `target` of tau_dh and the
   interpolation error below `target_brtf` of it (or the pass or spacing limit).
4. Otherwise refine the cells that hold the excess: a new line of the same family
   halfway across the gap, over the cell's window widened by one window each side (lines
   at the same position merged); and where a cell's data change more across the gap than
   along the lines (a feature that runs along them, like the side of a ring), a probe of
   lines of the other family across it, whose own cells take over where they are better.
   Short lines run at the speed that covers them fastest; samples along a line are a
   third of its gap apart (at most the pre-scan's spacing), so a dense raster over a
   delta-like peak is dense in both directions.  Every pass is one plan, routed
   (route.py) to keep the moves between sweeps short.

Each side is refined on its own samples, in its own detector coordinates, until its
own targets are met; a pass holds the new lines of every side not yet done.
Everything comes from the Look and the incidence: the same data give the same plans.
The estimates of every pass are kept in `history` (per incidence, in order; each names
its side).
"""
from __future__ import annotations

import numpy as np

from .detector_space import (EDGE_MARGIN_DEG, SWEEP_VELOCITY_MAX_DEG_S, Frame, Line, line_sweeps,
                             reach_elevation_deg, sweep_velocity_deg_s, travel_middle_deg)
from .retro_shadow import RETRO_EXCLUSION_DEG, check_radius_deg
from .line_errors import WINDOW_DEG, Cells, MeasuredLine, all_cells, combine
from .plan import Plan
from .route import end_position_deg, order_sweeps
from .strategy import Incidence, Look, Strategy, side_look, sides_name, sides_of

START_POSITION_DEG = (180.0, 0.0)   # the lag calibration leaves the detector on the beam
BRIDGE = 1.0                        # join stretches of one gap up to this many gap widths apart
LIT_FRACTION = 0.01                 # "lit": f |cos theta_out| cos e above this fraction of its maximum
ELONGATED_DEG = 4.0                 # a lit stretch this long that the next line misses runs along the lines


class Refine(Strategy):
    name = "refine"
    adaptive = True

    def __init__(self, prescan_spacing_deg: float = 15.0, target: float = 3e-3, target_brtf: float = 0.05,
                 min_spacing_deg: float = 0.05, max_passes: int = 30, velocity_deg_s: float = 30.0,
                 rate_hz: int = 500, plane_line: bool = True,
                 max_sweeps_per_pass: int = 400, spacing_deg: float | None = None, sides="transmission",
                 retro_exclusion_deg: float = RETRO_EXCLUSION_DEG):
        if spacing_deg is not None:
            prescan_spacing_deg = spacing_deg
        if not 1.0 <= prescan_spacing_deg <= 45.0:
            raise ValueError(f"pre-scan spacing {prescan_spacing_deg} deg: expected 1..45")
        if not (0 < target < 1 and 0 < target_brtf):
            raise ValueError(f"targets {target}, {target_brtf}: expected 0 < target < 1 and target_brtf > 0")
        if not 0 < velocity_deg_s <= SWEEP_VELOCITY_MAX_DEG_S:
            raise ValueError(f"velocity {velocity_deg_s} deg/s: expected 0..{SWEEP_VELOCITY_MAX_DEG_S}")
        self.spacing, self.target, self.target_brtf = float(prescan_spacing_deg), float(target), float(target_brtf)
        self.min_spacing, self.max_passes = float(min_spacing_deg), int(max_passes)
        self.velocity, self.rate_hz, self.plane_line = float(velocity_deg_s), int(rate_hz), bool(plane_line)
        self.max_sweeps = int(max_sweeps_per_pass)
        self.sides, self.retro_exclusion_deg = sides_of(sides), check_radius_deg(retro_exclusion_deg)
        self.along_deg = self.velocity / self.rate_hz
        self.history: list[list[dict]] = []

    def parameters(self) -> dict:
        return {"prescan_spacing_deg": self.spacing, "target": self.target, "target_brtf": self.target_brtf,
                "min_spacing_deg": self.min_spacing, "max_passes": self.max_passes,
                "velocity_deg_s": self.velocity, "rate_hz": self.rate_hz, "plane_line": self.plane_line,
                "sides": sides_name(self.sides), "retro_exclusion_deg": self.retro_exclusion_deg}

    # -- the pre-scan ----------------------------------------------------------------------
    def prescan_lines(self, frame: Frame) -> list[Line]:
        u_st = frame.delta_u_deg
        h = self.spacing
        lim = 90.0 - h / 3.0
        k = np.arange(-int(np.ceil(180.0 / h)), int(np.ceil(180.0 / h)) + 1)
        us = u_st + k * h
        us = us[np.abs(us) <= lim]
        reach = reach_elevation_deg(self.velocity)
        lines = [Line("E", float(u), -reach, reach) for u in us]
        if self.plane_line:
            lines.append(Line("A", 0.0, -90.0 + EDGE_MARGIN_DEG, 90.0 - EDGE_MARGIN_DEG))
        return lines

    def _sweeps(self, lines: list[tuple[Frame, Line, float]], tag: str, start,
                one_side: bool = False) -> list:
        """Routed sweeps for (frame, line, along-spacing) triples.  one_side: lines that only the far
        side of the azimuth seam reaches wait for a later pass while this side has work, so
        that a pass crosses the seam (about 18 s) only when it must; a line measured in two
        parts across the seam is kept whole."""
        per_line = []
        for k, (frame, ln, along) in enumerate(lines):
            v = min(self.velocity, sweep_velocity_deg_s(ln.length_deg))
            parts = line_sweeps(frame, ln, v, along, f"{tag}:{ln.family}{k}")
            if parts:
                per_line.append(parts)
        if one_side:
            side = 1 if start[0] >= travel_middle_deg() else -1
            here = [p for p in per_line if len(p) > 1 or any(_side(s) == side for s in p[0])]
            if any(len(p) == 1 for p in here):
                per_line = here
        return order_sweeps([alts for parts in per_line for alts in parts], *start)

    # -- refinement ------------------------------------------------------------------------
    def _select(self, cells: Cells, score: np.ndarray, eff_tau, eff_int, t_tau, t_int) -> np.ndarray:
        """The cells, worst first, whose refinement brings both errors below half their targets."""
        order = np.argsort(-score, kind="stable")
        order = order[score[order] > 0]
        rest_tau = eff_tau.sum() - np.cumsum(eff_tau[order])
        rest_int = eff_int.sum() - np.cumsum(eff_int[order])
        enough = np.flatnonzero((rest_tau <= 0.5 * t_tau) & (rest_int <= 0.5 * t_int))
        n = (enough[0] + 1) if len(enough) else len(order)
        return order[:n]

    def _split_lines(self, cells: Cells, sel: np.ndarray, lines: list[MeasuredLine]) -> list[tuple[Line, float]]:
        """New lines halfway across the selected gaps: per position the selected windows,
        widened by one window each side, joined with what the gap's two lines see lit
        nearby (within BRIDGE gap widths), then merged into stretches."""
        top = max((float(np.max(ln.f * ln.w)) for ln in lines), default=0.0)
        by_pos: dict = {}
        for i in sel:
            h = cells.c_hi[i] - cells.c_lo[i]
            if h / 2 < self.min_spacing:
                continue
            fam = "E" if cells.family[i] == 0 else "A"
            c = round(0.5 * (cells.c_lo[i] + cells.c_hi[i]), 6)
            entry = by_pos.setdefault((fam, c), [h, [], (int(cells.line_lo[i]), int(cells.line_hi[i]))])
            entry[1].append((cells.s_lo[i] - WINDOW_DEG, cells.s_hi[i] + WINDOW_DEG))
        out = []
        for (fam, c), (h, iv, pair) in sorted(by_pos.items()):
            # a feature that the two lines see at different places (a ring crossing the gap
            # at a slant, or running along it) lies between them where neither line sees it:
            # the new line covers the lit stretches of both lines near what was selected
            lit = [r for k in pair for r in _lit_ranges(lines[k], LIT_FRACTION * top)]
            near = [(a, b) for a, b in lit if any(a <= y + BRIDGE * h and b >= x - BRIDGE * h for x, y in iv)]
            merged = []
            for a, b in sorted(iv + near):
                if merged and a <= merged[-1][1] + BRIDGE * h:
                    merged[-1][1] = max(merged[-1][1], b)
                else:
                    merged.append([a, b])
            along = float(np.clip(h / 6.0, 0.02, self.along_deg))
            lim = 90.0 - (EDGE_MARGIN_DEG if fam == "A" else 0.0)
            for a, b in merged:
                a, b = max(a, -lim), min(b, lim)
                if b - a > 1e-3:
                    out.append((Line(fam, c, a, b), along))
        return out

    def _probe_lines(self, cells: Cells, sel: np.ndarray, lines: list[MeasuredLine]) -> list[tuple[Line, float]]:
        """Lines of the other family across a feature that runs along a line: a lit stretch
        of one of a selected gap's lines, longer than ELONGATED_DEG, that the gap's other
        line does not see within a gap width (the side of a ring seen by a meridian).
        Lines parallel to such a feature see it all or not at all; lines across it see
        its profile, and their own cells take over where they are better."""
        top = max((float(np.max(ln.f * ln.w)) for ln in lines), default=0.0)
        level = LIT_FRACTION * top
        lit = {}
        rects = {0: [], 1: []}
        for i in sel:
            h = float(cells.c_hi[i] - cells.c_lo[i])
            for k, other in ((int(cells.line_lo[i]), int(cells.line_hi[i])),
                             (int(cells.line_hi[i]), int(cells.line_lo[i]))):
                for kk in (k, other):
                    if kk not in lit:
                        lit[kk] = _lit_ranges(lines[kk], level)
                for a, b in lit[k]:
                    if b - a < ELONGATED_DEG or b < cells.s_lo[i] or a > cells.s_hi[i]:
                        continue
                    if any(x <= b + h and y >= a - h for x, y in lit[other]):
                        continue
                    ck = lines[k].c_deg
                    rects[int(cells.family[i])].append((ck - h, ck + h, a - WINDOW_DEG, b + WINDOW_DEG))
        out = []
        for fam, rs in rects.items():
            if not rs:
                continue
            other = "A" if fam == 0 else "E"
            crossing = [ln for ln in lines if ln.family == other]
            for c0, c1, s0, s1, h in _boxes(rs):
                n_cross = sum(1 for ln in crossing if s0 <= ln.c_deg <= s1 and
                              any(a <= c0 and b >= c1 for a, b in ln.intervals))
                if n_cross >= 3:
                    continue
                step = min((s1 - s0) / 4.0, h)
                n = int(np.ceil((s1 - s0) / step))
                step = (s1 - s0) / n
                if step < self.min_spacing:
                    continue
                along = float(np.clip(step / 6.0, 0.02, self.along_deg))
                lim = 90.0 - (EDGE_MARGIN_DEG if other == "A" else 0.0)
                lo, hi = max(c0, -lim), min(c1, lim)
                for k in range(n):
                    pos = s0 + (k + 0.5) * step
                    if abs(pos) < 90.0 and hi - lo > 1e-3:
                        out.append((Line(other, round(pos, 6), lo, hi), along))
        return out

    def _follow_lines(self, lines: list[MeasuredLine], frame: Frame) -> list[tuple[Line, float]]:
        """Where a narrow lit feature leaves the measured lines, follow it: a line whose lit
        stretch reaches one of its ends goes on beyond that end, and the outermost line of
        a local raster (no line of its family beyond it there) that sees it gets a
        neighbour on that side, as far away as its neighbour on the other side.  Only for features lit on less than half of the line, so
        broad, smooth light is left to the error estimates."""
        top = max((float(np.max(ln.f * ln.w)) for ln in lines), default=0.0)
        level = LIT_FRACTION * top
        out = []
        by_family = {f: sorted((ln for ln in lines if ln.family == f), key=lambda ln: ln.c_deg) for f in ("E", "A")}
        for fam, group in by_family.items():
            lim = 90.0 - (EDGE_MARGIN_DEG if fam == "A" else 0.0)
            if fam == "E":
                reach = reach_elevation_deg(sweep_velocity_deg_s(2 * WINDOW_DEG))
            else:
                reach = lim
            for ln in group:
                covered = sum(b - a for a, b in ln.intervals)
                lit = _lit_ranges(ln, level)
                if not lit or sum(b - a for a, b in lit) > 0.5 * covered:
                    continue
                along = float(np.clip(np.median(np.diff(ln.s_deg)) if len(ln.s_deg) > 1 else self.along_deg,
                                      0.02, self.along_deg))
                # along: a lit stretch at an end of a covered interval
                for a, b in ln.intervals:
                    step = max(2 * WINDOW_DEG, 0.5 * (b - a))
                    if any(x <= a + 0.5 for x, _ in lit) and a > -reach + 0.5:
                        out.append((Line(fam, ln.c_deg, max(a - step, -reach), a + WINDOW_DEG), along))
                    if any(y >= b - 0.5 for _, y in lit) and b < reach - 0.5:
                        out.append((Line(fam, ln.c_deg, b - WINDOW_DEG, min(b + step, reach)), along))
                # across: the edge of a local raster that sees the feature
                for x, y in lit:
                    near = [o.c_deg - ln.c_deg for o in group if o is not ln and
                            any(p <= y and q >= x for p, q in o.intervals)]
                    above = [d for d in near if d > 1e-6]
                    below = [-d for d in near if d < -1e-6]
                    for side, mine, theirs in ((1, above, below), (-1, below, above)):
                        if not theirs:
                            continue
                        d = min(theirs)
                        if not mine and abs(ln.c_deg + side * d) < 90.0 - d / 2:
                            out.append((Line(fam, round(ln.c_deg + side * d, 6), max(x - 2 * WINDOW_DEG, -lim),
                                             min(y + 2 * WINDOW_DEG, lim)), along))
        return out

    def plans(self, inc: Incidence):
        frames = [Frame(inc, side, self.retro_exclusion_deg) for side in self.sides]
        history: list[dict] = []
        self.history.append(history)
        params = self.parameters()
        sweeps = self._sweeps([(f, ln, self.along_deg) for f in frames for ln in self.prescan_lines(f)], "prescan",
                              START_POSITION_DEG)
        look: Look = yield Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, params)
        here = end_position_deg(sweeps, START_POSITION_DEG)
        active = list(frames)
        for k in range(1, self.max_passes + 1):
            new, pass_estimates = [], []
            for frame in list(active):
                lines, cells = all_cells(side_look(look, frame), frame)
                est = self.estimate(cells)
                est["side"] = frame.side
                history.append(est)
                if est["done"]:
                    active.remove(frame)
                    continue
                pass_estimates.append(est)
                sel = est.pop("_selected")
                new += [(frame, ln, along) for ln, along in
                        _novel(self._split_lines(cells, sel, lines) + self._probe_lines(cells, sel, lines) +
                               self._follow_lines(lines, frame), lines, frame)]
            if not active:
                return
            sweeps = self._pass_sweeps(new, f"refine{k}", here, pass_estimates)
            if not sweeps:
                return
            look = yield Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, params)
            here = end_position_deg(sweeps, here)
        for est in pass_estimates:
            est["stopped"] = "pass limit"

    def _pass_sweeps(self, new, tag: str, here, pass_estimates: list[dict]) -> list:
        """The routed sweeps of one pass (at most max_sweeps), each estimate told how many;
        none left: every estimate says it stopped at the spacing limit."""
        sweeps = self._sweeps(new, tag, here, one_side=True)[:self.max_sweeps]
        for est in pass_estimates:
            est["sweeps"] = len(sweeps)
            if not sweeps:
                est["stopped"] = "nothing left to refine (spacing limit)"
        return sweeps

    def estimate(self, cells: Cells) -> dict:
        """The error estimates of a Look's cells and which cells to refine."""
        tau = float(np.sum(cells.tau[cells.family == 0])) if len(cells) else 0.0
        if not tau > 0:
            return {"tau": tau, "err_tau": 0.0, "err_brtf": 0.0, "done": True, "stopped": "no light seen"}
        t_tau, t_int = self.target * tau, self.target_brtf * tau
        score = np.maximum(cells.err_tau / t_tau, cells.err_interp / t_int)
        share = combine(cells, score)
        eff_tau, eff_int = cells.err_tau * share, cells.err_interp * share
        est = {"tau": tau, "err_tau": float(eff_tau.sum() / tau), "err_brtf": float(eff_int.sum() / tau),
               "cells": len(cells)}
        est["done"] = est["err_tau"] <= self.target and est["err_brtf"] <= self.target_brtf
        if est["done"]:
            est["stopped"] = "target reached"
        else:
            est["_selected"] = self._select(cells, score * share, eff_tau, eff_int, t_tau, t_int)
            est["selected"] = len(est["_selected"])
        return est


def _novel(proposed: list[tuple[Line, float]], lines: list[MeasuredLine], frame: Frame | None = None,
           tol_deg: float = 1e-3) -> list[tuple[Line, float]]:
    """The proposed lines less what is measured already (same family and position), less
    the shadow about the lamp (frame.shadow_deg: never measured, so never proposed) and
    less each other's overlaps: what remains of each, in pieces of at least a window."""
    covered: dict = {}
    for ln in lines:
        covered.setdefault((ln.family, round(ln.c_deg / tol_deg)), []).extend(ln.intervals)
    out = []
    for ln, along in sorted(proposed, key=lambda p: (p[0].family, p[0].c_deg, p[0].s0_deg)):
        key = (ln.family, round(ln.c_deg / tol_deg))
        pieces = [(ln.s0_deg, ln.s1_deg)]
        shadow = frame.shadow_deg(ln.family, ln.c_deg) if frame is not None else None
        for a, b in sorted(covered.get(key, []) + ([shadow] if shadow else [])):
            nxt = []
            for x, y in pieces:
                if b <= x or a >= y:
                    nxt.append((x, y))
                    continue
                if a > x:
                    nxt.append((x, a))
                if b < y:
                    nxt.append((b, y))
            pieces = nxt
        for x, y in pieces:
            if y - x >= 0.5 * WINDOW_DEG:
                out.append((Line(ln.family, ln.c_deg, x, y), along))
                covered.setdefault(key, []).append((x, y))
    return out


def _lit_ranges(line: MeasuredLine, level: float, join_deg: float = 1.0) -> list[tuple[float, float]]:
    """Stretches of a line where f w is above level (stretches closer than join_deg joined)."""
    hot = line.f * line.w >= level
    if not hot.any():
        return []
    s = line.s_deg[hot]
    cut = np.flatnonzero(np.diff(s) > join_deg)
    starts = np.r_[0, cut + 1]
    ends = np.r_[cut, len(s) - 1]
    return [(float(s[a]), float(s[b])) for a, b in zip(starts, ends)]


def _side(s) -> int:
    """+1 / -1: the side of the azimuth seam a sweep runs on."""
    az = s.fixed[3] if s.axis == 4 else 0.5 * (s.start_deg + s.end_deg)
    return 1 if az >= travel_middle_deg() else -1


def _boxes(rects: list[tuple[float, float, float, float]]) -> list[tuple[float, float, float, float, float]]:
    """Connected groups of rectangles (c0, c1, s0, s1) that touch, as bounding boxes with
    the median gap of their members: (c0, c1, s0, s1, gap)."""
    r = np.array(rects, dtype=float)
    n = len(r)
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    tol = 1e-6
    for i in range(n):
        touch = np.flatnonzero((r[:, 0] <= r[i, 1] + tol) & (r[:, 1] >= r[i, 0] - tol) &
                               (r[:, 2] <= r[i, 3] + tol) & (r[:, 3] >= r[i, 2] - tol))
        for j in touch:
            a, b = find(i), find(int(j))
            if a != b:
                parent[b] = a
    groups: dict = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    out = []
    for g in sorted(groups.values()):
        m = r[g]
        out.append((float(m[:, 0].min()), float(m[:, 1].max()), float(m[:, 2].min()), float(m[:, 3].max()),
                    float(np.median(m[:, 1] - m[:, 0]))))
    return out
