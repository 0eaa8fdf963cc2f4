"""The feature-following strategy, "features": find the narrow structures of the pre-scan
(rings, bands, the sides of peaks), fit their paths from where the lines cross them,
measure them by short dense lines across their paths, and stop when what the reduction
makes of their light agrees with the cross-sections' own flux; the smooth rest is
refine's (refine.py).

1. Pre-scan: refine's (meridians every prescan_spacing_deg anchored on the delta
   direction, and the plane-of-incidence parallel).
2. Crossings (crossings.py): the narrow peaks of every measured line.  Paths
   (feature_paths.py): small circles on the sphere that at least four crossings lie on
   -- a ring about the normal, a band about the slats' axis -- fitted again every pass
   to all crossings near them, those of the cross-sections included.
3. Along each path, every path_spacing_deg of arc, a short line across it: a parallel
   where the path runs more along the meridians, else a meridian, long enough to cover
   the structure's width either side at the angle it crosses; sampled densely.  Where a
   measured line runs along a path (the meridian through the straight-through direction
   is tangent to a honeycomb's ring), lines parallel to it across the strip.
4. Two estimates of the same light: the cross-sections' flux F (feature_paths.flux, with
   its own error from the interleaved halves) and what the reduction makes of the
   strip's points (strip_value.py: its trapezoid rule and P2 correction, which across a
   thin ring can be off by percent where F is not).  A path's error is |reduction - F|
   plus F's error; cross-sections are added halfway across the gaps where the two
   differ most and where G changes most (as far as min_path_spacing_deg).
5. The rest of the hemisphere is refine's: its cells (line_errors.py) on the data with
   the strips' light taken out (without_paths) -- the second differences across a thin
   ring overstate its error about 8 times -- and its proposals for what is left, less
   those that would follow a path's light (the path does).  A delta-like peak on a path
   (peak_block.find_peak_box: the straight-through part of a short honeycomb lies on
   its ring) is refine's too: its box keeps its light, gets no cross-section, and the
   path's flux runs across it.
6. Stop when the rest's estimate and the paths' errors, together, are below `target` of
   tau_dh and the interpolation error below `target_brtf` (or at the pass or spacing
   limit).

Where the pre-scan shows no path (a diffuser, a lobe, a delta, a short band), this is
refine.  Everything comes from the Look and the incidence.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .crossings import all_crossings
from .detector_space import EDGE_MARGIN_DEG, Frame, Line, reach_elevation_deg, sweep_velocity_deg_s
from .feature_paths import Path, find_paths, flux, sections, ue_of
from .line_errors import MeasuredLine, all_cells
from .peak_block import find_peak_box
from .plan import Plan
from .refine import START_POSITION_DEG, Refine, _novel
from .route import end_position_deg
from .strategy import Incidence, Look, side_look
from .strip_value import detector_to_sample, point_shares

PATH_SPACING_DEG = 3.0       # first cross-sections this far apart along a path (deg of arc)
MIN_PATH_SPACING_DEG = 0.25  # ... and never closer than this
CROSS_ALONG_DEG = 0.05       # samples along a cross-section
GRAZING_DEG = 87.0           # no cross-section beyond this |u| or |e| (the reduction's grazing cut)
ALONG_MIN_DEG = 4.0          # a line inside a strip this long runs along the path
ALONG_RASTER_DEG = 0.25      # ... and gets neighbours this far apart across the strip


def _in_box(box, u, e):
    if box is None:
        return np.zeros(np.shape(u), bool)
    return (u >= box.u_deg[0]) & (u <= box.u_deg[1]) & (e >= box.e_deg[0]) & (e <= box.e_deg[1])


def without_paths(look: Look, frame: Frame, paths: list[Path], box=None) -> Look:
    """The Look with the light of the paths' strips taken out: along each sweep, the
    samples within a strip get the level the sweep sees beside it (linear across the
    strip), so that refine's cells (second differences across lines) see the background
    only; the strips' errors are the paths' own."""
    u = frame.u_of_azimuth(look.azimuth_deg)
    inside = np.zeros(len(look.brtf), bool)
    for p in paths:
        inside |= p.distance_deg(u, look.elevation_deg) <= p.half_width_deg
    inside &= ~_in_box(box, u, look.elevation_deg)      # a delta on the path stays refine's
    if not inside.any():
        return look
    f = look.brtf.copy()
    for k in np.unique(look.sweep[inside]):
        idx = np.flatnonzero(look.sweep == k)
        hit = inside[idx]
        if hit.all():
            f[idx] = 0.0
            continue
        pos = np.arange(len(idx))
        f[idx[hit]] = np.interp(pos[hit], pos[~hit], f[idx[~hit]])
    return dataclasses.replace(look, brtf=f)


class Features(Refine):
    name = "features"
    adaptive = True

    def __init__(self, path_spacing_deg: float = PATH_SPACING_DEG,
                 min_path_spacing_deg: float = MIN_PATH_SPACING_DEG, **refine_options):
        super().__init__(**refine_options)
        if not 0 < min_path_spacing_deg <= path_spacing_deg <= 30.0:
            raise ValueError(f"path spacings {path_spacing_deg}, {min_path_spacing_deg} deg: "
                             f"expected 0 < min <= first <= 30")
        self.path_spacing, self.min_path_spacing = float(path_spacing_deg), float(min_path_spacing_deg)

    def parameters(self) -> dict:
        return super().parameters() | {"path_spacing_deg": self.path_spacing,
                                       "min_path_spacing_deg": self.min_path_spacing}

    # -- cross-sections ----------------------------------------------------------------------
    def cross_line(self, path: Path, t: float, frame: Frame) -> tuple[Line, float] | None:
        """The short line across the path at angle t: a parallel where the path runs more
        along the meridians, else a meridian; None where it would be grazing or out of reach."""
        v = path.point(t)
        u, e = (float(x) for x in ue_of(v))
        if abs(u) > GRAZING_DEG or abs(e) > GRAZING_DEG:
            return None
        tan = path.tangent(t)
        ur, er = math.radians(u), math.radians(e)
        along_e = abs(float(tan @ np.array([-math.sin(er) * math.cos(ur), -math.sin(er) * math.sin(ur), math.cos(er)])))
        along_u = abs(float(tan @ np.array([-math.sin(ur), math.cos(ur), 0.0])))
        reach = path.half_width_deg + 0.5
        if along_e > along_u:          # a parallel across it
            half = reach / max(along_e, 0.5) / max(math.cos(er), 0.05)
            lo, hi = u - half, u + half
            lim = 90.0 - EDGE_MARGIN_DEG
            if lo < -lim or hi > lim:
                return None
            return Line("A", round(e, 6), lo, hi), CROSS_ALONG_DEG
        half = reach / max(along_u, 0.5)
        r = reach_elevation_deg(sweep_velocity_deg_s(2 * half))
        lo, hi = e - half, e + half
        if lo < -r or hi > r:
            return None
        return Line("E", round(u, 6), lo, hi), CROSS_ALONG_DEG

    def _first_ts(self, path: Path) -> np.ndarray:
        n = max(8, int(math.ceil(path.length_deg / self.path_spacing)))
        return 2 * math.pi * np.arange(n) / n

    def path_lines(self, path: Path, lines: list[MeasuredLine], frame: Frame, first: bool,
                   target_abs: float, shares, box=None) -> tuple[list[tuple[Line, float]], dict]:
        """The cross-sections to add on one path, and its estimates: the cross-sections'
        flux F (feature_paths.flux) and what the reduction makes of the same light
        (strip_value.py: the shares of the points within the path's reach, over the arcs
        the cross-sections cover).  The error: |reduction - F| plus F's own error;
        refinement halves the gaps where the two differ most, and where G changes most."""
        # a delta-like peak on the path (peak_block.find_peak_box) is refine's: the path's
        # flux runs across its box from the cross-sections either side
        secs = [sc for sc in sections(path, lines) if not _in_box(box, sc.u_deg, sc.e_deg)]
        max_gap = 2.5 * self.path_spacing
        fl = flux(path, secs, max_gap_deg=max_gap)
        full = flux(path, secs, max_gap_deg=max_gap, full=True)
        info = {"radius_deg": path.radius_deg, "flux": fl.value, "err_flux": fl.error, "sections": fl.sections}
        rs = math.sin(math.radians(path.radius_deg))
        gap_disc = np.zeros(len(full.gaps))
        if shares is not None and full.gaps:
            x, share, rot = shares
            n_s = rot @ path.n
            dist = np.abs(np.degrees(np.arccos(np.clip(x @ n_s, -1.0, 1.0))) - path.radius_deg)
            near = dist <= path.half_width_deg
            if box is not None:
                pu, pe = ue_of(x @ rot)
                near &= ~_in_box(box, pu, pe)
            t = path.angle_of(x[near] @ rot)
            sh = share[near]
            lo = np.array([g[1] for g in full.gaps])
            hi = np.array([g[2] for g in full.gaps])
            reduction = 0.0
            for i in range(len(lo)):
                inside = (np.mod(t - lo[i], 2 * math.pi) < (hi[i] - lo[i]))
                v = float(sh[inside].sum())
                reduction += v
                gap_disc[i] = v - full.gaps[i][3]
            info["reduction"] = reduction
            info["reduction_minus_flux"] = reduction - full.value
            err = abs(reduction - full.value) + fl.error
        else:
            err = fl.error
        info["err"] = err
        if first:
            ts = self._first_ts(path)
        elif err <= target_abs:
            return [], info
        else:
            score = np.abs(gap_disc) + np.array([g[0] for g in full.gaps]) / 6.0
            order = np.argsort(-score)
            cum = np.cumsum(score[order])
            n = int(np.searchsorted(cum, 0.5 * cum[-1])) + 1 if len(cum) else 0
            ts = []
            for i in order[:n]:
                a, b = full.gaps[i][1], full.gaps[i][2]
                if (b - a) * rs < 2 * math.radians(self.min_path_spacing):
                    continue
                ts.append(0.5 * (a + b))
            ts = np.array(ts)
        out = [x for t in ts if (x := self.cross_line(path, float(t), frame)) is not None]
        if box is not None:
            out = [(ln, a) for ln, a in out if not _in_box(box, *(
                (ln.c_deg, 0.5 * (ln.s0_deg + ln.s1_deg)) if ln.family == "E" else (0.5 * (ln.s0_deg + ln.s1_deg), ln.c_deg)))]
        return out, info

    def along_lines(self, path: Path, lines: list[MeasuredLine]) -> list[tuple[Line, float]]:
        """Where a measured line runs along the path (inside its strip for more than
        ALONG_MIN_DEG, as the meridian through the straight-through direction runs along a
        honeycomb's ring), lines parallel to it across the strip, ALONG_RASTER_DEG apart:
        beside a line that sees the structure along its length the reduction's triangles
        would otherwise spread that light out to the next line that does not."""
        out = []
        for ln in lines:
            s = np.arange(ln.intervals[0][0], ln.intervals[-1][1], 0.1)
            if len(s) < 2:
                continue
            u, e = (np.full(len(s), ln.c_deg), s) if ln.family == "E" else (s, np.full(len(s), ln.c_deg))
            inside = path.distance_deg(u, e) <= path.half_width_deg
            if not inside.any():
                continue
            for run in np.split(np.flatnonzero(inside), np.flatnonzero(np.diff(np.flatnonzero(inside)) > 1) + 1):
                a, b = float(s[run[0]]), float(s[run[-1]])
                if b - a < ALONG_MIN_DEG:
                    continue
                mid = 0.5 * (a + b)
                scale = 1.0 / max(math.cos(math.radians(mid)), 0.05) if ln.family == "E" else 1.0
                step = ALONG_RASTER_DEG * scale
                if any(o is not ln and o.family == ln.family and 0 < abs(o.c_deg - ln.c_deg) <= 1.5 * step and
                       any(p <= b and q >= a for p, q in o.intervals) for o in lines):
                    continue    # a raster along the path is there already
                k_max = int(math.ceil((path.half_width_deg + 0.5) / ALONG_RASTER_DEG))
                lo, hi = a - 2.0, b + 2.0
                for k in range(-k_max, k_max + 1):
                    if k == 0:
                        continue
                    c = round(ln.c_deg + k * step, 6)
                    if abs(c) >= 90.0 - EDGE_MARGIN_DEG:
                        continue
                    out.append((Line(ln.family, c, max(lo, -89.0), min(hi, 89.0)), CROSS_ALONG_DEG))
        return out

    # -- the rest: refine's cells less the strips -------------------------------------------
    def _crosses(self, ln: Line, paths: list[Path]) -> bool:
        s = np.linspace(ln.s0_deg, ln.s1_deg, max(3, int(ln.length_deg / 0.2)))
        u, e = (np.full(len(s), ln.c_deg), s) if ln.family == "E" else (s, np.full(len(s), ln.c_deg))
        return any(np.any(p.distance_deg(u, e) <= p.half_width_deg) for p in paths)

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
        paths: dict = {}
        for k in range(1, self.max_passes + 1):
            new, pass_estimates = [], []
            for frame in list(active):
                sl = side_look(look, frame)
                lines, cells = all_cells(sl, frame)
                crossings = all_crossings(lines)
                first = frame.side not in paths
                if first:
                    paths[frame.side] = find_paths(crossings)
                else:
                    paths[frame.side] = [p.refit(crossings) for p in paths[frame.side]]
                mine = paths[frame.side]
                rest = cells
                box = find_peak_box(sl, frame) if mine else None
                if mine:
                    _, bare = all_cells(without_paths(sl, frame, mine, box), frame)
                    if len(bare) == len(cells):      # the same lines, so the same cells
                        # errors of the background alone, relative to the whole tau_dh
                        rest = dataclasses.replace(bare, tau=cells.tau)
                est = self.estimate(rest)
                if len(rest):
                    worst = np.argsort(-rest.err_tau)[:3]
                    est["worst_rest"] = [("EA"[int(rest.family[i])], round(float(rest.c_lo[i]), 2),
                                          round(float(rest.c_hi[i]), 2), round(float(rest.s_lo[i]), 1),
                                          float(rest.err_tau[i])) for i in worst]
                tau = est["tau"]
                est["side"] = frame.side
                # what the target leaves for the paths once the rest has its error
                share = max(self.target - est["err_tau"], 0.0) * tau / max(1, len(mine))
                proposed, infos = [], []
                shares = None
                if mine and not first:
                    x, sh, _ = point_shares(sl, frame.side)
                    shares = (x, sh, detector_to_sample(sl, frame))
                for p in mine:
                    more, info = self.path_lines(p, lines, frame, first, share, shares, box)
                    proposed += more + self.along_lines(p, lines)
                    infos.append(info)
                err_paths = sum(i["err"] for i in infos)
                est["paths"] = infos
                est["err_rest"] = est["err_tau"]
                if tau > 0:
                    est["err_tau"] = est["err_tau"] + err_paths / tau
                done = est["err_tau"] <= self.target and est["err_brtf"] <= self.target_brtf and not proposed
                history.append(est)
                if done or (est.get("done") and not proposed and est["err_tau"] <= self.target):
                    est["done"], est["stopped"] = True, "target reached"
                    active.remove(frame)
                    continue
                est["done"] = False
                pass_estimates.append(est)
                sel = est.pop("_selected", np.zeros(0, int))
                theirs = (self._split_lines(rest, sel, lines) + self._probe_lines(rest, sel, lines)
                          if len(sel) else [])
                theirs += [(ln, a) for ln, a in self._follow_lines(lines, frame) if not self._crosses(ln, mine)]
                new += [(frame, ln, along) for ln, along in _novel(proposed + theirs, lines, frame)]
            if not active:
                return
            sweeps = self._pass_sweeps(new, f"features{k}", here, pass_estimates)
            if not sweeps:
                return
            look = yield Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, params)
            here = end_position_deg(sweeps, here)
        for est in pass_estimates:
            est["stopped"] = "pass limit"
