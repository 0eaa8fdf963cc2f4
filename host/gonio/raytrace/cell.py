"""Cells that are not translation-invariant along the sample: honeycombs (square,
hexagonal, round capillaries), traced in 3-D.

A cell is a tube along the sample normal z, `depth_mm` long, whose cross-section in the
(x, y) plane is closed by mirror walls (polylines and arcs, the elements of profile.py
with points [x, y]).  The walls are parallel to z, so their normals lie in the (x, y)
plane: a reflection keeps d_z, and the ray is traced in the cross-section with a budget
of depth -- it leaves through the bottom (transmitted, d_z unchanged, so theta_out =
180 - theta_in: the honeycomb's ring) once it has gone depth / |d_z| along its path.
Rays start uniformly over the open cross-section (jittered on a grid over the bounding
box, those outside the walls drawn again); the walls' thickness and tops are not traced
(open fraction 1).  The cells of a honeycomb are all alike and light never crosses a
wall, so one cell is the whole sample.

    {"name": "square honeycomb", "depth_mm": 35, "elements": [
      {"type": "mirror", "polyline": [[0, 0], [3.5, 0], [3.5, 3.5], [0, 3.5], [0, 0]],
       "reflectance": 0.96}]}
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .profile import INTERFACE, Profile, ProfileError, _number, profile_from_dict
from .tracer import MAX_EVENTS, TraceResult


@dataclasses.dataclass
class Cell:
    name: str
    depth: float
    walls: Profile          # the cross-section's walls: profile.py arrays with points (x, y)


def cell_from_dict(data: dict, source: str = "cell") -> Cell:
    if not isinstance(data, dict) or "depth_mm" not in data:
        raise ProfileError(f"{source}: a cell needs 'depth_mm' (its length along the normal, mm) and 'elements'")
    depth = _number(f"{source}: depth_mm", data["depth_mm"], positive=True)
    walls = profile_from_dict({"period_mm": 1.0, "elements": data.get("elements"), "name": data.get("name", source)},
                              source)
    if np.any(walls.line_kind == INTERFACE) or np.any(walls.arc_kind == INTERFACE):
        raise ProfileError(f"{source}: a cell's walls must be mirrors (interfaces and prisms are traced in "
                           f"translation-invariant profiles only)")
    return Cell(name=walls.name, depth=depth, walls=walls)


def _hits(w: Profile, o, dd, last, eps):
    """Nearest wall along each 2-D ray: (t, segment id, left normal at the hit)."""
    m = len(o)
    L, A = len(w.line_kind), len(w.arc_kind)
    t_best = np.full(m, np.inf)
    hit = np.full(m, -1)
    if L:
        ls, lv = w.line_start, w.line_vec
        denom = dd[:, :1] * lv[None, :, 1] - dd[:, 1:] * lv[None, :, 0]
        qa, qb = ls[None, :, 0] - o[:, :1], ls[None, :, 1] - o[:, 1:]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (qa * lv[None, :, 1] - qb * lv[None, :, 0]) / denom
            s = (qa * dd[:, 1:] - qb * dd[:, :1]) / denom
        ok = (np.abs(denom) > 1e-14) & (t > eps) & (s >= 0) & (s <= 1) & (np.arange(L)[None, :] != last[:, None])
        t = np.where(ok, t, np.inf)
        j = np.argmin(t, axis=1)
        t_best = t[np.arange(m), j]
        hit = np.where(np.isfinite(t_best), j, -1)
    if A:
        ocx, ocy = o[:, :1] - w.arc_centre[None, :, 0], o[:, 1:] - w.arc_centre[None, :, 1]
        a = (dd ** 2).sum(axis=1)[:, None]
        b = 2 * (dd[:, :1] * ocx + dd[:, 1:] * ocy)
        c = ocx ** 2 + ocy ** 2 - w.arc_radius[None, :] ** 2
        disc = b * b - 4 * a * c
        sq = np.sqrt(np.maximum(disc, 0.0))
        best = np.full((m, A), np.inf)
        for sign in (-1.0, 1.0):
            t = (-b + sign * sq) / (2 * a)
            ang = np.mod(np.arctan2(ocy + t * dd[:, 1:], ocx + t * dd[:, :1]) - w.arc_start[None, :], 2 * np.pi)
            best = np.minimum(best, np.where((disc > 0) & (t > eps) & (ang <= w.arc_span[None, :]), t, np.inf))
        j = np.argmin(best, axis=1)
        ta = best[np.arange(m), j]
        better = ta < t_best
        t_best = np.where(better, ta, t_best)
        hit = np.where(better, L + j, hit)
    return t_best, hit


def _inside(w: Profile, pts: np.ndarray) -> np.ndarray:
    """Points inside the walls: an odd number of wall crossings along a fixed direction."""
    d = np.tile([0.8191520442889918, 0.5735764363510461], (len(pts), 1))   # 35 deg: along no wall of a grid
    count = np.zeros(len(pts), int)
    o = pts.copy()
    last = np.full(len(pts), -1)
    alive = np.ones(len(pts), bool)
    for _ in range(64):
        t, h = _hits(w, o[alive], d[alive], last[alive], 1e-12)
        idx = np.flatnonzero(alive)
        got = np.isfinite(t)
        count[idx[got]] += 1
        o[idx[got]] = o[idx[got]] + t[got, None] * d[idx[got]]
        last[idx[got]] = np.where(h[got] < len(w.line_kind), h[got], -1)
        alive[idx[~got]] = False
        if not alive.any():
            break
    return count % 2 == 1


def _start_points(cell: Cell, n: int, rng) -> np.ndarray:
    w = cell.walls
    pts = [w.line_start, w.line_start + w.line_vec] + [w.arc_centre + s * w.arc_radius[:, None] for s in (-1, 1)]
    allp = np.concatenate([p.reshape(-1, 2) for p in pts])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    out = np.zeros((0, 2))
    for _ in range(100):
        k = int(np.ceil(np.sqrt(2 * (n - len(out)) + 16)))
        g = (np.stack(np.meshgrid(np.arange(k), np.arange(k), indexing="ij"), -1).reshape(-1, 2)
             + rng.random((k * k, 2))) / k
        cand = lo + g * (hi - lo)
        out = np.concatenate([out, cand[_inside(w, cand)]])
        if len(out) >= n:
            break
    else:
        raise ProfileError(f"{cell.name}: the walls enclose no open cross-section to start rays in")
    return out[rng.permutation(len(out))[:n]]


def trace_cell(cell: Cell, x_in, n_rays: int, seed: int = 0) -> TraceResult:
    """Trace n_rays rays of a parallel beam from x_in (front side) through the cell."""
    x_in = np.asarray(x_in, float)
    if not (x_in.shape == (3,) and np.all(np.isfinite(x_in)) and x_in[2] > 0):
        raise ValueError(f"x_in {x_in}: expected a unit vector toward the source on the front side (z > 0)")
    if int(n_rays) < 1:
        raise ValueError(f"n_rays={n_rays}: expected at least 1 ray")
    n = int(n_rays)
    x_in = x_in / np.linalg.norm(x_in)
    rng = np.random.default_rng(seed)
    w = cell.walls
    start = _start_points(cell, n, rng)
    pos = start.copy()
    d = np.tile(-x_in, (n, 1))
    weight = np.ones(n)
    budget = np.full(n, cell.depth / abs(x_in[2]))        # path length left before the bottom
    n_metal = np.zeros(n, int)
    last = np.full(n, -1)
    absorbed = np.zeros((n, 3))
    lost = np.zeros(n)
    active = np.arange(n)
    scale = float(np.max(np.abs(start))) + 1.0
    L = len(w.line_kind)
    for _ in range(MAX_EVENTS):
        if active.size == 0:
            break
        dd = d[active, :2]
        t, h = _hits(w, pos[active], dd, last[active], 1e-12 * scale)
        leave = t >= budget[active]
        active_hit = active[~leave]
        t, h = t[~leave], h[~leave]
        hp = pos[active_hit] + t[:, None] * d[active_hit, :2]
        pos[active_hit] = hp
        budget[active_hit] -= t
        last[active_hit] = np.where(h < L, h, -1)
        is_line = h < L
        hl, ha = np.where(is_line, h, 0), np.where(is_line, 0, h - L)
        nl = np.zeros((len(h), 2))
        if L:
            v = w.line_vec[hl]
            nl = np.stack([-v[:, 1], v[:, 0]], 1) / np.linalg.norm(v, axis=1)[:, None]
        if len(w.arc_kind):
            nl = np.where(is_line[:, None], nl, (w.arc_centre[ha] - hp) / w.arc_radius[ha, None])
        left = np.where(is_line, w.line_left[hl] if L else 0, w.arc_left[ha] if len(w.arc_kind) else 0)
        right = np.where(is_line, w.line_right[hl] if L else 0, w.arc_right[ha] if len(w.arc_kind) else 0)
        dn = (d[active_hit, :2] * nl).sum(axis=1)
        r = np.where(dn < 0, left, right)
        n_metal[active_hit] += 1
        k = np.minimum(n_metal[active_hit], 3) - 1
        absorbed[active_hit, k] += weight[active_hit] * (1 - r)
        weight[active_hit] *= r
        d[active_hit, :2] -= 2 * dn[:, None] * nl
        d[active_hit] /= np.linalg.norm(d[active_hit], axis=1)[:, None]
        active = active_hit[weight[active_hit] > 0]
    lost[active] = weight[active]
    weight[active] = 0.0
    side = np.where(weight > 0, "T", "")
    return TraceResult(direction=np.where(weight[:, None] > 0, d, 0.0), weight=weight, side=side.astype("<U1"),
                       metal_reflections=n_metal, fresnel_reflections=np.zeros(n, int), absorbed=absorbed,
                       lost=lost, start_y=start[:, 1], start_x=start[:, 0])
