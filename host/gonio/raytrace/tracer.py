"""The vectorised 2.5-D tracer of translation-invariant profiles.

Every ray carries its full 3-D direction d (sample frame, d = -x_in at the start) but is
intersected in the (y, z) profile plane only: the profile does not change along x, so the
in-plane part (d_y, d_z) decides what it hits, and t, the 3-D path parameter, is the same
for both.  Surface normals lie in the profile plane, so a mirror keeps d_x (the along-axis
component is conserved) and refraction is done with the 3-D Snell law, which keeps the
tangential momentum n d_x -- that is the "projected index" done properly.

Interfaces: Fresnel reflectance for the ray's polarisation, the ray reflecting or
refracting by Russian roulette (weights stay 1, so counts are binomial); total internal
reflection where Snell has no solution.  Each ray is s or p polarised (drawn half and
half) and keeps that label at every interface: exact where all planes of incidence
coincide (a flat pane; any profile lit in its profile plane), an approximation for rays
out of it.  Mirrors: the angle-independent reflectance multiplies the ray's weight and
the rest is absorbed, booked by the number of that metal reflection (1, 2, 3+).

Start points are jittered: one ray per equal stratum of the period on the top plane.
The period wraps at y = 0 and y = period; the geometry is intersected together with its
copies one period to either side, so elements may reach over the cell's edges.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .profile import INTERFACE, MIRROR, Profile

MAX_EVENTS = 2000      # interactions per ray before it is booked as lost (a trapped ray)
CHUNK = 20000          # rays traced together (memory: rays x segments x 3 copies)


@dataclasses.dataclass
class TraceResult:
    """Per ray: its exit direction (unit, sample frame; zeros if absorbed whole or lost),
    the weight it leaves with, the side it leaves through ('R' top, 'T' bottom, '' none),
    its number of metal reflections and interface reflections; and per ray the weight
    absorbed at the 1st, 2nd and 3rd-or-later metal reflection, and the weight lost."""

    direction: np.ndarray          # (N, 3)
    weight: np.ndarray             # (N,)
    side: np.ndarray               # (N,) '<U1'
    metal_reflections: np.ndarray  # (N,) int
    fresnel_reflections: np.ndarray  # (N,) int
    absorbed: np.ndarray           # (N, 3) by metal reflection 1, 2, 3+
    lost: np.ndarray               # (N,)
    start_y: np.ndarray            # (N,) where the ray entered the top plane, mm
    start_x: np.ndarray | None = None  # (N,) for cells (cell.py), traced in x too

    @property
    def n_rays(self) -> int:
        return len(self.weight)


def _mean_sigma(per_ray: np.ndarray) -> tuple[float, float]:
    """The mean over rays and its standard error (binomial for weights 0/1)."""
    n = len(per_ray)
    m = float(per_ray.mean())
    return m, float(np.sqrt(max(float((per_ray ** 2).mean()) - m * m, 0.0) / n))


def summary(res: TraceResult) -> dict:
    """tau, rho, absorbed (total and by metal reflection 1, 2, 3+) and lost, each with
    its one-sigma from the ray counts."""
    out = {}
    for key, per_ray in (("tau", np.where(res.side == "T", res.weight, 0.0)),
                         ("rho", np.where(res.side == "R", res.weight, 0.0)),
                         ("absorbed", res.absorbed.sum(axis=1)),
                         ("absorbed_1", res.absorbed[:, 0]), ("absorbed_2", res.absorbed[:, 1]),
                         ("absorbed_3plus", res.absorbed[:, 2]), ("lost", res.lost)):
        m, s = _mean_sigma(per_ray)
        out[key], out[key + "_sigma"] = m, s
    out["n_rays"] = res.n_rays
    return out


def incident_direction(theta_in_deg: float, phi_in_deg: float) -> np.ndarray:
    t, p = np.radians(theta_in_deg), np.radians(phi_in_deg)
    return np.array([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])


def _geometry(prof: Profile):
    """The lines and arcs of the cell and of its neighbours one period to each side."""
    shifts = np.array([-1.0, 0.0, 1.0]) * prof.period
    def rep(a):
        return np.concatenate([a] * 3)
    ls = np.concatenate([prof.line_start + [s, 0.0] for s in shifts])
    ac = np.concatenate([prof.arc_centre + [s, 0.0] for s in shifts])
    return (ls, rep(prof.line_vec), rep(prof.line_kind), rep(prof.line_left), rep(prof.line_right),
            ac, rep(prof.arc_radius), rep(prof.arc_start), rep(prof.arc_span), rep(prof.arc_kind),
            rep(prof.arc_left), rep(prof.arc_right))


def _fresnel(n1, n2, cos_i, cos_t, s_pol):
    rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t)
    rp = (n2 * cos_i - n1 * cos_t) / (n2 * cos_i + n1 * cos_t)
    return np.where(s_pol, rs * rs, rp * rp)


def _trace_chunk(prof, geo, x_in, y0, rng):
    (ls, lv, lk, lleft, lright, ac, ar, a0, asp, ak, aleft, aright) = geo
    n = len(y0)
    L, A = len(lk), len(ak)
    p = prof.period
    eps = 1e-9 * p
    pos = np.stack([y0, np.full(n, prof.z_top)], axis=1)
    d = np.tile(-np.asarray(x_in, float), (n, 1))
    w = np.ones(n)
    s_pol = rng.random(n) < 0.5
    n_metal = np.zeros(n, int)
    n_fres = np.zeros(n, int)
    last = np.full(n, -1)
    absorbed = np.zeros((n, 3))
    out_d = np.zeros((n, 3))
    out_w = np.zeros(n)
    side = np.full(n, "", dtype="<U1")
    lost = np.zeros(n)
    active = np.arange(n)
    for _ in range(MAX_EVENTS):
        if active.size == 0:
            break
        o, dd = pos[active], d[active, 1:]
        m = len(active)
        t_best = np.full(m, np.inf)
        hit = np.full(m, -1)                  # segment id: lines 0..L-1, arcs L..L+A-1
        if L:
            denom = dd[:, :1] * lv[None, :, 1] - dd[:, 1:] * lv[None, :, 0]
            qy, qz = ls[None, :, 0] - o[:, :1], ls[None, :, 1] - o[:, 1:]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (qy * lv[None, :, 1] - qz * lv[None, :, 0]) / denom
                s = (qy * dd[:, 1:] - qz * dd[:, :1]) / denom
            ok = (np.abs(denom) > 1e-14) & (t > eps) & (s >= 0) & (s <= 1) & (np.arange(L)[None, :] != last[active, None])
            t = np.where(ok, t, np.inf)
            j = np.argmin(t, axis=1)
            t_best = t[np.arange(m), j]
            hit = np.where(np.isfinite(t_best), j, -1)
        if A:
            ocy, ocz = o[:, :1] - ac[None, :, 0], o[:, 1:] - ac[None, :, 1]
            qa = (dd ** 2).sum(axis=1)[:, None]
            qb = 2 * (dd[:, :1] * ocy + dd[:, 1:] * ocz)
            qc = ocy ** 2 + ocz ** 2 - ar[None, :] ** 2
            disc = qb * qb - 4 * qa * qc
            sq = np.sqrt(np.maximum(disc, 0.0))
            best_arc = np.full((m, A), np.inf)
            for sign in (-1.0, 1.0):
                t = (-qb + sign * sq) / (2 * qa)
                py, pz = ocy + t * dd[:, :1], ocz + t * dd[:, 1:]
                ang = np.mod(np.arctan2(pz, py) - a0[None, :], 2 * np.pi)
                ok = (disc > 0) & (t > eps) & (ang <= asp[None, :])
                best_arc = np.minimum(best_arc, np.where(ok, t, np.inf))
            j = np.argmin(best_arc, axis=1)
            ta = best_arc[np.arange(m), j]
            better = ta < t_best
            t_best = np.where(better, ta, t_best)
            hit = np.where(better, L + j, hit)
        # leaving the cell: through the top or bottom plane, or across a period boundary
        with np.errstate(divide="ignore", invalid="ignore"):
            t_z = np.where(dd[:, 1] > 0, (prof.z_top - o[:, 1]) / dd[:, 1],
                           np.where(dd[:, 1] < 0, (prof.z_bottom - o[:, 1]) / dd[:, 1], np.inf))
            t_y = np.where(dd[:, 0] > 0, (p - o[:, 0]) / dd[:, 0],
                           np.where(dd[:, 0] < 0, -o[:, 0] / dd[:, 0], np.inf))
        t_y = np.maximum(t_y, 0.0)
        # a surface on the period boundary itself (a slat at y = 0) must win over the wrap,
        # else the ray reappears on the other side already past it
        exits = (t_z <= t_best) & (t_z <= t_y)
        wraps = ~exits & (t_y < t_best - 4 * eps)
        surf = ~exits & ~wraps & (hit >= 0)
        # exits
        ie = active[exits]
        out_d[ie] = d[ie]
        out_w[ie] = w[ie]
        side[ie] = np.where(d[ie, 2] > 0, "R", "T")
        # period wraps
        iw = active[wraps]
        pos[iw] = o[wraps] + t_y[wraps, None] * dd[wraps]
        pos[iw, 0] = np.where(dd[wraps, 0] > 0, 0.0, p)
        last[iw] = -1
        # surface hits
        isf = active[surf]
        h = hit[surf]
        ts = t_best[surf]
        hp = o[surf] + ts[:, None] * dd[surf]
        pos[isf] = hp
        last[isf] = np.where(h < L, h, -1)      # a line cannot be hit again at once; an arc can
        is_line = h < L
        hl, ha = np.where(is_line, h, 0), np.where(is_line, 0, h - L)
        if L:
            nl = np.stack([-lv[hl, 1], lv[hl, 0]], axis=1)
            nl /= np.linalg.norm(nl, axis=1)[:, None]
        else:
            nl = np.zeros((len(h), 2))
        if A:
            na = (ac[ha] - hp) / ar[ha, None]   # an arc's left, counter-clockwise, is its inside
            nl = np.where(is_line[:, None], nl, na)
        kind = np.where(is_line, lk[hl] if L else 0, ak[ha] if A else 0)
        left_v = np.where(is_line, lleft[hl] if L else 0, aleft[ha] if A else 0)
        right_v = np.where(is_line, lright[hl] if L else 0, aright[ha] if A else 0)
        dsf = d[isf]
        dn = dsf[:, 1] * nl[:, 0] + dsf[:, 2] * nl[:, 1]
        from_left = dn < 0
        nrm = np.where(from_left[:, None], nl, -nl)      # toward the side the ray comes from
        n3 = np.stack([np.zeros(len(h)), nrm[:, 0], nrm[:, 1]], axis=1)
        cos_i = -(dsf * n3).sum(axis=1)
        mirror = kind == MIRROR
        # metal: weight times reflectance, the rest absorbed at this reflection number
        im = isf[mirror]
        r = np.where(from_left, left_v, right_v)[mirror]
        n_metal[im] += 1
        k = np.minimum(n_metal[im], 3) - 1
        absorbed[im, k] += w[im] * (1.0 - r)
        w[im] *= r
        d[im] = dsf[mirror] + 2 * cos_i[mirror, None] * n3[mirror]
        # interfaces: Fresnel by Russian roulette, total internal reflection
        ifc = kind == INTERFACE
        ii = isf[ifc]
        n1 = np.where(from_left, left_v, right_v)[ifc]
        n2 = np.where(from_left, right_v, left_v)[ifc]
        ci = cos_i[ifc]
        eta = n1 / n2
        kk = 1.0 - eta ** 2 * (1.0 - ci ** 2)
        ct = np.sqrt(np.maximum(kk, 0.0))
        refl = np.where(kk <= 0, 1.0, _fresnel(n1, n2, ci, ct, s_pol[ii]))
        bounce = rng.random(len(ii)) < refl
        dn3 = n3[ifc]
        d_r = d[ii] + 2 * ci[:, None] * dn3
        d_t = eta[:, None] * d[ii] + (eta * ci - ct)[:, None] * dn3
        d[ii] = np.where(bounce[:, None], d_r, d_t)
        n_fres[ii] += bounce
        d[isf] /= np.linalg.norm(d[isf], axis=1)[:, None]
        # rays with nothing left to carry stop here (a mirror of reflectance 0)
        still = np.ones(m, bool)
        still[exits] = False
        nxt = active[still]
        active = nxt[w[nxt] > 0]
    lost[active] = w[active]
    return out_d, out_w, side, n_metal, n_fres, absorbed, lost


def trace(prof: Profile, x_in, n_rays: int, seed: int = 0) -> TraceResult:
    """Trace n_rays rays of a parallel beam from x_in (unit vector toward the source,
    front side: x_in_z > 0) through one period of the profile."""
    x_in = np.asarray(x_in, float)
    if not (x_in.shape == (3,) and np.all(np.isfinite(x_in)) and x_in[2] > 0 and abs(np.hypot(*x_in[1:])) > 1e-9):
        raise ValueError(f"x_in {x_in}: expected a unit vector toward the source on the front side (z > 0), "
                         f"not along the profile's axis x")
    if int(n_rays) < 1:
        raise ValueError(f"n_rays={n_rays}: expected at least 1 ray")
    x_in = x_in / np.linalg.norm(x_in)
    n_rays = int(n_rays)
    rng = np.random.default_rng(seed)
    # jittered start points: one ray per stratum of the period
    y0 = (np.arange(n_rays) + rng.random(n_rays)) / n_rays * prof.period
    rng.shuffle(y0)
    geo = _geometry(prof)
    parts = [_trace_chunk(prof, geo, x_in, y0[i:i + CHUNK], rng) for i in range(0, n_rays, CHUNK)]
    cat = [np.concatenate(c) for c in zip(*parts)]
    return TraceResult(direction=cat[0], weight=cat[1], side=cat[2], metal_reflections=cat[3],
                       fresnel_reflections=cat[4], absorbed=cat[5], lost=cat[6], start_y=y0)
