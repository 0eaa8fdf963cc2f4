"""The path of a narrow structure on the sphere, fitted to where lines cross it, and
its flux measured from cross-sections along it.

A honeycomb's ring is a circle about the sample normal, a lamella's or a prism's band a
circle about the slats' axis, a great circle where the band runs through the
straight-through direction: each is a small circle on the sphere, {v : v . n = cos r}.
In the detector coordinates of a hemisphere (detector_space.py), a direction is
v(u, e) = (cos e cos u, cos e sin u, sin e), a rigid map of the sphere, so a circle in
the sample's frame is a circle here too, and the points where lines cross it
(crossings.py) lie on a plane: three crossings fix a candidate, and the candidates that
hold the most crossings within PATH_TOL_DEG are the paths (a consensus, so that the
crossings of other features do not pull a fit).

Along a path, at arc length sigma, the structure's flux per unit length is
G(sigma) = integral of f |cos theta_out| d rho across it (rho: the distance from the
path), and its flux is the integral of G along the path.  A line crossing the path at
an angle phi measures G / sin(phi) as its integral of f |cos theta_out| along its own
length (a meridian's length element is de, a parallel's cos e du); so every
cross-section, a planned one or any other line that crosses the path, gives one value
of G.  The flux is G integrated by the trapezoid rule in sigma over the cross-sections;
its error comes from the two interleaved halves of the cross-sections (each a trapezoid
rule on twice the spacing: two independent estimates, each off by about half their
spread, and the whole rule, at half their spacing, 2^2 times less for an O(h^2) rule:
spread / 6).
"""
from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from .crossings import Crossing
from .line_errors import MeasuredLine

PATH_TOL_DEG = 0.4          # a crossing lies on a path within this distance
MIN_CROSSINGS = 4           # a path holds at least this many crossings (three fix any circle)
MIN_SIN = 0.35              # a line this oblique to the path (20 deg) gives no cross-section
HALF_WIDTH_MIN_DEG = 1.5    # a cross-section reaches at least this far either side of the path


def vec(u_deg, e_deg) -> np.ndarray:
    u, e = np.radians(u_deg), np.radians(e_deg)
    return np.stack([np.cos(e) * np.cos(u), np.cos(e) * np.sin(u), np.sin(e)], axis=-1)


def ue_of(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(v, float)
    return np.degrees(np.arctan2(v[..., 1], v[..., 0])), np.degrees(np.arcsin(np.clip(v[..., 2], -1.0, 1.0)))


def _plane(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The plane n . v = c (|n| = 1, c >= 0) nearest the points (least squares)."""
    m = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - m)
    n = vt[-1]
    c = float(n @ m)
    if c < 0:
        n, c = -n, -c
    return n, min(c, 1.0)


@dataclasses.dataclass
class Path:
    """A small circle {v . n = cos(radius)} in one hemisphere's detector coordinates,
    the crossings that found it and how wide the structure is across it."""

    n: np.ndarray
    radius_deg: float
    half_width_deg: float
    crossings: list = dataclasses.field(default_factory=list)

    def distance_deg(self, u_deg, e_deg) -> np.ndarray:
        """Angular distance from the path of directions (u, e)."""
        v = vec(u_deg, e_deg)
        return np.abs(np.degrees(np.arccos(np.clip(v @ self.n, -1.0, 1.0))) - self.radius_deg)

    def _basis(self) -> tuple[np.ndarray, np.ndarray]:
        helper = np.array([0.0, 0.0, 1.0]) if abs(self.n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        a = np.cross(self.n, helper)
        a /= np.linalg.norm(a)
        return a, np.cross(self.n, a)

    @property
    def length_deg(self) -> float:
        """The circumference (deg of arc)."""
        return 360.0 * math.sin(math.radians(self.radius_deg))

    def point(self, t_rad) -> np.ndarray:
        """The direction at angle t about the axis."""
        a, b = self._basis()
        r = math.radians(self.radius_deg)
        t = np.asarray(t_rad, float)[..., None]
        return math.cos(r) * self.n + math.sin(r) * (np.cos(t) * a + np.sin(t) * b)

    def tangent(self, t_rad) -> np.ndarray:
        a, b = self._basis()
        t = np.asarray(t_rad, float)[..., None]
        return -np.sin(t) * a + np.cos(t) * b

    def angle_of(self, v: np.ndarray) -> np.ndarray:
        """t of the path point nearest each direction v."""
        a, b = self._basis()
        return np.arctan2(v @ b, v @ a)

    def refit(self, crossings: list[Crossing]) -> "Path":
        """The path fitted again to its crossings and to new ones within PATH_TOL_DEG."""
        near = [c for c in crossings if self.distance_deg(c.u_deg, c.e_deg) <= max(PATH_TOL_DEG, self.half_width_deg)]
        if len(near) < MIN_CROSSINGS:
            return self
        pts = vec([c.u_deg for c in near], [c.e_deg for c in near])
        n, c = _plane(pts)
        if n @ self.n < 0:
            n, c = -n, -c
        r = math.degrees(math.acos(float(np.clip(c, -1.0, 1.0))))
        p = Path(n, r, self.half_width_deg, near)
        ok = p.distance_deg([x.u_deg for x in near], [x.e_deg for x in near]).max() <= 2 * PATH_TOL_DEG
        return p if ok else self


def find_paths(crossings: list[Crossing], max_paths: int = 4) -> list[Path]:
    """Small circles through at least MIN_CROSSINGS crossings each (greedy consensus:
    the circle through three crossings that most crossings lie on, fitted to them, its
    crossings removed, and again)."""
    left = list(crossings)
    paths = []
    while len(left) >= MIN_CROSSINGS and len(paths) < max_paths:
        pts = vec([c.u_deg for c in left], [c.e_deg for c in left])
        best, best_in = None, None
        for i, j, k in itertools.combinations(range(len(left)), 3):
            tri = pts[[i, j, k]]
            n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            norm = np.linalg.norm(n)
            if norm < 1e-9:
                continue
            n = n / norm
            c = float(n @ tri[0])
            if c < 0:
                n, c = -n, -c
            r = math.acos(min(c, 1.0))
            dist = np.abs(np.arccos(np.clip(pts @ n, -1.0, 1.0)) - r)
            inl = np.flatnonzero(dist <= math.radians(PATH_TOL_DEG))
            if best_in is None or len(inl) > len(best_in):
                best, best_in = (n, c), inl
        if best is None or len(best_in) < MIN_CROSSINGS:
            break
        members = [left[i] for i in best_in]
        n, c = _plane(pts[best_in])
        r = math.degrees(math.acos(float(np.clip(c, -1.0, 1.0))))
        half = max(HALF_WIDTH_MIN_DEG, 2.0 * float(np.median([m.width_deg for m in members])))
        p = Path(n, r, half, members)
        if p.distance_deg([m.u_deg for m in members], [m.e_deg for m in members]).max() > 2 * PATH_TOL_DEG:
            break
        paths.append(p)
        left = [c for i, c in enumerate(left) if i not in set(best_in.tolist())]
    return paths


@dataclasses.dataclass(frozen=True)
class Section:
    """One cross-section of a path: where (t, rad; u, e deg), G there (flux per radian of
    path), by which line, at what angle (sin phi)."""

    t_rad: float
    u_deg: float
    e_deg: float
    g: float
    line: int
    sin_phi: float
    g_full: float = 0.0     # G without the level beside the structure taken off


def _line_direction(family: str, u_deg: float, e_deg: float) -> np.ndarray:
    """Unit vector along a line of `family` at (u, e): a meridian runs in e, a parallel in u."""
    u, e = math.radians(u_deg), math.radians(e_deg)
    if family == "E":
        return np.array([-math.sin(e) * math.cos(u), -math.sin(e) * math.sin(u), math.cos(e)])
    return np.array([-math.sin(u), math.cos(u), 0.0])


def line_path_crossings(path: Path, line: MeasuredLine) -> list[tuple[float, float]]:
    """(s_deg, t_rad) where a measured line crosses the path, within its covered intervals."""
    s = line.s_deg
    if len(s) < 2:
        return []
    grid = np.arange(s[0], s[-1], 0.05)
    if len(grid) < 2:
        return []
    u, e = (np.full(len(grid), line.c_deg), grid) if line.family == "E" else (grid, np.full(len(grid), line.c_deg))
    v = vec(u, e)
    g = np.degrees(np.arccos(np.clip(v @ path.n, -1.0, 1.0))) - path.radius_deg
    out = []
    for i in np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0):
        x = grid[i] - g[i] * (grid[i + 1] - grid[i]) / (g[i + 1] - g[i])
        if any(a <= x <= b for a, b in line.intervals):
            vv = vec(*((line.c_deg, x) if line.family == "E" else (x, line.c_deg)))
            out.append((float(x), float(path.angle_of(vv))))
    return out


def sections(path: Path, lines: list[MeasuredLine]) -> list[Section]:
    """Every cross-section of the path the measured lines give: for each line that crosses
    it at sin(phi) >= MIN_SIN and covers the structure's width either side, G from
    the line's integral of f |cos theta_out| over the crossing, less the level at its
    two ends (what lies beside the structure)."""
    out = []
    for k, ln in enumerate(lines):
        for s0, t in line_path_crossings(path, ln):
            tan = path.tangent(t)
            uu, ee = (ln.c_deg, s0) if ln.family == "E" else (s0, ln.c_deg)
            sin_phi = math.sqrt(max(0.0, 1.0 - float(tan @ _line_direction(ln.family, uu, ee)) ** 2))
            if sin_phi < MIN_SIN:
                continue
            reach = path.half_width_deg / sin_phi
            if ln.family == "A":
                reach /= max(math.cos(math.radians(ln.c_deg)), 1e-3)
            a, b = s0 - reach, s0 + reach
            if not any(p <= a and q >= b for p, q in ln.intervals):
                continue
            m = (ln.s_deg >= a) & (ln.s_deg <= b)
            if m.sum() < 5:
                continue
            x, f, w = ln.s_deg[m], ln.f[m], ln.w[m]
            # f |cos theta_out| per radian of the line's own length
            dens = f * w / np.cos(np.radians(x)) if ln.family == "E" else f * w
            n_end = max(2, len(x) // 20)
            lo, hi = float(np.mean(dens[:n_end])), float(np.mean(dens[-n_end:]))
            base = lo + (hi - lo) * (x - x[0]) / (x[-1] - x[0])
            g = float(np.trapezoid(dens - base, np.radians(x))) * sin_phi
            g_full = float(np.trapezoid(dens, np.radians(x))) * sin_phi
            out.append(Section(t, uu, ee, g, k, sin_phi, g_full))
    return sorted(out, key=lambda sc: sc.t_rad)


def _arcs(ts: np.ndarray, max_gap_rad: float) -> list[np.ndarray]:
    """Indices of sections grouped into arcs: runs around the circle without a gap wider
    than max_gap_rad (a closed circle is one arc that wraps)."""
    n = len(ts)
    if n == 0:
        return []
    gaps = np.diff(np.r_[ts, ts[0] + 2 * math.pi])
    big = np.flatnonzero(gaps > max_gap_rad)
    if len(big) == 0:
        return [np.arange(n)]
    start = (big[0] + 1) % n
    order = np.r_[np.arange(start, n), np.arange(0, start)]
    cuts = [i for i, k in enumerate(order[:-1]) if gaps[k] > max_gap_rad]
    return [a for a in np.split(order, [c + 1 for c in cuts]) if len(a)]


@dataclasses.dataclass(frozen=True)
class Flux:
    """A path's flux (units of tau), its error estimate and the intervals that hold it."""

    value: float
    error: float
    sections: int
    gaps: list           # per gap: (|G's change| x its length, t_lo, t_hi, its flux)


def flux(path: Path, secs: list[Section], max_gap_deg: float, full: bool = False) -> Flux:
    """The trapezoid rule along the path over its cross-sections, per arc (sections no
    more than max_gap_deg of arc apart; a whole circle wraps), and the spread between
    the two interleaved halves of every arc as its error."""
    if len(secs) < 2:
        return Flux(0.0, float("inf"), len(secs), [])
    t = np.array([s.t_rad for s in secs])
    g = np.array([s.g_full if full else s.g for s in secs])
    rs = math.sin(math.radians(path.radius_deg))
    total, err, contrib = 0.0, 0.0, []
    for idx in _arcs(t, math.radians(max_gap_deg) / rs):
        tt, gg = t[idx], g[idx]
        closed = len(idx) == len(t) and np.all(np.diff(np.r_[t, t[0] + 2 * math.pi]) <= math.radians(max_gap_deg) / rs)
        tt = np.unwrap(tt)
        if closed:
            tt, gg = np.r_[tt, tt[0] + 2 * math.pi], np.r_[gg, gg[0]]
        whole = float(np.trapezoid(gg, tt)) * rs
        halves = []
        for off in (0, 1):
            sel = np.arange(off, len(tt), 2)
            if closed and off == 0 and sel[-1] != len(tt) - 1:
                sel = np.r_[sel, len(tt) - 1]
            if len(sel) >= 2:
                # a half covers the arc's ends by its own nearest sections
                halves.append(float(np.trapezoid(gg[sel], tt[sel])) * rs +
                              0.5 * rs * (gg[sel[0]] * (tt[sel[0]] - tt[0]) + gg[sel[-1]] * (tt[-1] - tt[sel[-1]])))
        spread = abs(halves[0] - halves[1]) if len(halves) == 2 else abs(whole)
        total += whole
        err += spread
        # per gap of the whole rule: |G's change| times its length (where the halves
        # disagree), and the gap's share of the flux
        for i in range(len(tt) - 1):
            contrib.append((abs(gg[i + 1] - gg[i]) * (tt[i + 1] - tt[i]) * rs, float(tt[i]), float(tt[i + 1]),
                            0.5 * (gg[i] + gg[i + 1]) * (tt[i + 1] - tt[i]) * rs))
    return Flux(total, err / (2 * (2**2 - 1)), len(secs), contrib)
