"""What the measured lines of an incidence say about the error of tau_dh and of the
interpolated BRTF, cell by cell (the error model of the refine strategy).

Every sweep is a line in the detector coordinates (u, e) of detector_space.py, sampled
densely along its length (hundredths of a degree) and far more coarsely across, where
the next line may be degrees away.  The reduction integrates the linear interpolant of
the BRTF f on the spherical Delaunay triangles with the cosine weight exact
(gonio.sphere.trapezoid), so between two neighbouring lines of a family f is, to first
order, interpolated linearly across the gap, and

    error of the gap = -(h^3 / 12) * integral f_cc(s) w(s) ds       (c across, s along)

with h the gap, f_cc the second derivative across the lines and w = |cos theta_out|
cos(e) the weight with which f enters tau per du de.  f_cc is estimated pointwise along
the lines from the second divided differences of the profiles of three neighbouring
lines, resampled on a common grid; of the two estimates a gap has (at its left and its
right line) the smaller in magnitude is taken, which puts the error of a narrow peak or a
step into the gaps beside it and not into the gaps beyond.  Per cell -- a gap times a
window of WINDOW_DEG along the lines --

    err_tau    = (h^3 / 12) |integral f_cc w ds|   the error of tau_dh (a ridge that moves
                                                  between the lines cancels here), and
    err_interp = (h^3 / 12) integral |f_cc| w ds  the L1 error of the interpolated BRTF
                                                  weighted like tau (it does not cancel),

both in units of tau (dimensionless).  A window that only two lines cover has no second
difference; there the bound h/2 integral |f_2 - f_1| w ds stands for both.

A family's cells tile the region its lines cover; where cells of both families overlap,
the data of the finer family decide the interpolation there, so each overlap counts
with the smaller error density of the two (`combine`).  Anisotropy of a cell: the
change of f across the gap per degree against its change along the lines; a feature
that runs along the lines (the side of a ring) shows as a large ratio.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .detector_space import FAMILIES, Frame
from .strategy import Look

WINDOW_DEG = 2.0        # cells are this long along the lines
RESAMPLE_DEG = 0.05     # profiles are compared on a grid this fine
COVER_FRACTION = 0.95   # a line takes part in a window it covers this much of
DEG2 = (np.pi / 180.0) ** 2
_GRID = np.arange(-90.0 + RESAMPLE_DEG / 2, 90.0, RESAMPLE_DEG)
_EDGES = np.arange(-90.0, 90.0 + WINDOW_DEG / 2, WINDOW_DEG)
_PER_WINDOW = int(round(WINDOW_DEG / RESAMPLE_DEG))


@dataclasses.dataclass
class MeasuredLine:
    """One line of the data: its family, position across (u for E, e for A) and its profile."""

    family: str
    c_deg: float
    s_deg: np.ndarray          # along the line, sorted
    f: np.ndarray              # BRTF (1/sr)
    w: np.ndarray              # |cos theta_out| cos(e)
    intervals: list            # [(lo, hi)] ranges of s the line covers
    sweeps: list               # sweep indices of the Look that make it


def _merge_intervals(iv, gap):
    out = []
    for a, b in sorted(iv):
        if out and a <= out[-1][1] + gap:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def measured_lines(look: Look, frame: Frame, merge_tol_deg: float = 1e-3) -> list[MeasuredLine]:
    """The lines of a Look: its sweeps by family and position, repeated lines joined."""
    groups: dict = {}
    if len(look.brtf) == 0:
        return []
    order = np.argsort(look.sweep, kind="stable")
    sw = look.sweep[order]
    cuts = np.flatnonzero(np.diff(sw)) + 1
    for idx in np.split(order, cuts):
        if len(idx) < 2:
            continue
        az, el = look.azimuth_deg[idx], look.elevation_deg[idx]
        u = frame.u_of_azimuth(az)
        if np.ptp(el) >= np.ptp(u):
            fam, c, s = "E", float(np.median(u)), el
            w = np.abs(look.x_out[idx, 2]) * np.cos(np.radians(el))
        else:
            fam, c, s = "A", float(np.median(el)), u
            w = np.abs(look.x_out[idx, 2]) * np.cos(np.radians(c))
        key = (fam, round(c / merge_tol_deg))
        groups.setdefault(key, []).append((c, s, look.brtf[idx], w, int(look.sweep[idx[0]])))
    out = []
    for (fam, _), parts in sorted(groups.items()):
        s = np.concatenate([p[1] for p in parts])
        o = np.argsort(s, kind="stable")
        spacing = max(float(np.median(np.abs(np.diff(np.sort(p[1]))))) for p in parts) if parts else 0.0
        iv = _merge_intervals([(float(p[1].min()), float(p[1].max())) for p in parts], 2 * spacing + 1e-9)
        out.append(MeasuredLine(fam, float(np.mean([p[0] for p in parts])), s[o],
                                np.concatenate([p[2] for p in parts])[o], np.concatenate([p[3] for p in parts])[o],
                                iv, [p[4] for p in parts]))
    return out


@dataclasses.dataclass
class Cells:
    """The cells of one or both families, as arrays (one entry per cell)."""

    family: np.ndarray         # 0: E, 1: A
    c_lo: np.ndarray           # the gap across (deg of u for E, of e for A)
    c_hi: np.ndarray
    s_lo: np.ndarray           # the window along
    s_hi: np.ndarray
    err_tau: np.ndarray
    err_interp: np.ndarray
    tau: np.ndarray            # the cell's trapezoid share of tau
    ratio: np.ndarray          # anisotropy: change across per degree / change along per degree
    line_lo: np.ndarray        # indices into the line list of the gap's two lines
    line_hi: np.ndarray

    @property
    def area_deg2(self) -> np.ndarray:
        return (self.c_hi - self.c_lo) * (self.s_hi - self.s_lo)

    def __len__(self) -> int:
        return len(self.err_tau)

    @classmethod
    def concat(cls, parts: list["Cells"]) -> "Cells":
        f = [fld.name for fld in dataclasses.fields(cls)]
        if not parts:
            return cls(*[np.zeros(0, dtype=int if n in ("family", "line_lo", "line_hi") else float) for n in f])
        return cls(*[np.concatenate([getattr(p, n) for p in parts]) for n in f])


def _coverage(line: MeasuredLine) -> np.ndarray:
    """Fraction of every window the line covers."""
    lo, hi = _EDGES[:-1], _EDGES[1:]
    cov = np.zeros(len(lo))
    for a, b in line.intervals:
        cov += np.clip(np.minimum(hi, b) - np.maximum(lo, a), 0.0, None)
    return cov / WINDOW_DEG


def family_cells(lines: list[MeasuredLine], family: str) -> Cells:
    """The cells between neighbouring lines of one family, window by window."""
    fam_index = FAMILIES.index(family)
    members = [i for i, ln in enumerate(lines) if ln.family == family]
    if len(members) < 2:
        return Cells.concat([])
    cov = np.array([_coverage(lines[i]) for i in members])                  # (L, J)
    c = np.array([lines[i].c_deg for i in members])
    prof_f = np.array([np.interp(_GRID, lines[i].s_deg, lines[i].f) for i in members])   # (L, G)
    prof_w = np.array([np.interp(_GRID, lines[i].s_deg, lines[i].w) for i in members])
    parts = []
    for j in range(len(_EDGES) - 1):
        inside = np.flatnonzero(cov[:, j] >= COVER_FRACTION)
        if len(inside) < 2:
            continue
        inside = inside[np.argsort(c[inside], kind="stable")]
        cj = c[inside]
        cols = slice(j * _PER_WINDOW, (j + 1) * _PER_WINDOW)
        F, W = prof_f[inside, cols], prof_w[inside, cols]
        h = np.diff(cj)
        ok = h > 1e-6
        m = len(cj)
        # second divided differences at the interior lines, pointwise along the window
        d2 = np.full((m, F.shape[1]), np.nan)
        if m >= 3:
            slope = np.diff(F, axis=0) / np.where(ok, h, np.inf)[:, None]
            d2[1:-1] = 2.0 * np.diff(slope, axis=0) / (h[:-1] + h[1:])[:, None]
        left, right = d2[:-1], d2[1:]
        # interpolation: the smaller estimate pointwise (a peak's or a step's error stays in
        # the gaps beside it); tau: their mean, which is linear in the data, so the ghost
        # ridges of a ridge crossing the lines obliquely cancel once summed along the gap
        d_int = np.where(np.isnan(left), right, np.where(np.isnan(right), left,
                         np.where(np.abs(left) <= np.abs(right), left, right)))
        d_tau = np.where(np.isnan(left), right, np.where(np.isnan(right), left, 0.5 * (left + right)))
        wbar = 0.5 * (W[:-1] + W[1:])
        ds = RESAMPLE_DEG
        k12 = h**3 / 12.0
        no_d2 = np.isnan(d_int).all(axis=1)
        e_tau = -np.sum(np.nan_to_num(d_tau) * wbar, axis=1) * ds * k12       # signed: trapezoid - truth
        e_int = np.sum(np.abs(np.nan_to_num(d_int)) * wbar, axis=1) * ds * k12
        bound = 0.5 * h * np.sum(np.abs(np.diff(F, axis=0)) * wbar, axis=1) * ds
        e_tau = np.where(no_d2, bound, e_tau)
        e_int = np.where(no_d2, bound, e_int)
        tau = h * np.sum(0.5 * (F[:-1] * W[:-1] + F[1:] * W[1:]), axis=1) * ds
        along = 0.5 * (np.sum(np.abs(np.diff(F[:-1], axis=1)), axis=1) +
                       np.sum(np.abs(np.diff(F[1:], axis=1)), axis=1)) / WINDOW_DEG
        across = np.sum(np.abs(np.diff(F, axis=0)), axis=1) / np.where(ok, h, np.inf) / F.shape[1]
        ratio = across / np.maximum(along, 1e-30)
        n = m - 1
        parts.append(Cells(np.full(n, fam_index), cj[:-1], cj[1:], np.full(n, _EDGES[j]), np.full(n, _EDGES[j + 1]),
                           DEG2 * e_tau * ok, DEG2 * e_int * ok, DEG2 * tau, np.where(ok, ratio, 0.0),
                           np.array(members)[inside[:-1]], np.array(members)[inside[1:]]))
    cells = Cells.concat(parts)
    cells.err_tau = _cancel_along_gaps(cells)
    return cells


def _cancel_along_gaps(cells: Cells) -> np.ndarray:
    """|tau error| per cell after summing the signed estimates along each gap in blocks
    as long as the gap is wide (at least one window): a ridge that moves by up to a gap
    width from one line to the next leaves errors of both signs within a block, which the
    trapezoid rule does not make (it integrates the lines' integrals, which vary
    smoothly); a block's |sum| is shared among its cells by their |estimate|."""
    if len(cells) == 0:
        return cells.err_tau
    signed = cells.err_tau
    h = cells.c_hi - cells.c_lo
    per_block = np.maximum(1, np.ceil(h / WINDOW_DEG)).astype(np.int64)
    window = np.round((cells.s_lo + 90.0) / WINDOW_DEG).astype(np.int64)
    key = np.stack([cells.family, cells.line_lo, cells.line_hi, window // per_block], axis=1)
    _, group = np.unique(key, axis=0, return_inverse=True)
    group = group.ravel()
    total = np.bincount(group, weights=signed)
    mag = np.bincount(group, weights=np.abs(signed))
    share = np.abs(signed) / np.where(mag[group] > 0, mag[group], 1.0)
    return np.abs(total[group]) * share


def combine(cells: Cells, weight: np.ndarray) -> np.ndarray:
    """Share (0..1) of every cell's error that counts, where cells of the two families
    overlap: each overlap goes to the family with the smaller error density, measured by
    `weight` (a cell's combined error score) per area."""
    share = np.ones(len(cells))
    e = np.flatnonzero(cells.family == 0)
    a = np.flatnonzero(cells.family == 1)
    if len(e) == 0 or len(a) == 0:
        return share
    area = np.maximum(cells.area_deg2, 1e-12)
    dens = weight / area
    # an E cell spans u in [c_lo, c_hi], e in [s_lo, s_hi]; an A cell e in [c_lo, c_hi], u in [s_lo, s_hi]
    du = np.clip(np.minimum(cells.c_hi[e][:, None], cells.s_hi[a][None, :]) -
                 np.maximum(cells.c_lo[e][:, None], cells.s_lo[a][None, :]), 0.0, None)
    de = np.clip(np.minimum(cells.s_hi[e][:, None], cells.c_hi[a][None, :]) -
                 np.maximum(cells.s_lo[e][:, None], cells.c_lo[a][None, :]), 0.0, None)
    overlap = du * de                                                        # (nE, nA) deg^2
    e_loses = dens[e][:, None] > dens[a][None, :]
    lost_e = np.sum(np.where(e_loses, overlap, 0.0), axis=1)
    lost_a = np.sum(np.where(~e_loses, overlap, 0.0), axis=0)
    share[e] = np.clip(1.0 - lost_e / area[e], 0.0, 1.0)
    share[a] = np.clip(1.0 - lost_a / area[a], 0.0, 1.0)
    return share


def cross_check(lines: list[MeasuredLine], cells: Cells) -> Cells:
    """Adds to every cell what a line of the other family that crosses it measured there.
    Along the crossing line the truth across the gap is known: where it differs from the
    linear interpolation between the gap's two lines (a band between two meridians that
    an azimuth sweep runs through), the triangles on either side of the crossing line
    carry that difference out into the gap, about half a gap width each way; the
    integral of |difference| w across the gap times h/2 is added to both errors."""
    if len(cells) == 0:
        return cells
    add = np.zeros(len(cells))
    for fam in (0, 1):
        crossing = [ln for ln in lines if ln.family == FAMILIES[1 - fam]]
        if not crossing:
            continue
        idx = np.flatnonzero(cells.family == fam)
        for ln in crossing:
            # the cells whose window holds the crossing line and whose gap it covers
            hit = idx[(cells.s_lo[idx] <= ln.c_deg) & (ln.c_deg < cells.s_hi[idx])]
            for i in hit:
                a, b = float(cells.c_lo[i]), float(cells.c_hi[i])
                if not any(p <= a and q >= b for p, q in ln.intervals):
                    continue
                n = max(8, int(np.ceil((b - a) / RESAMPLE_DEG)))
                x = a + (np.arange(n) + 0.5) * (b - a) / n
                f = np.interp(x, ln.s_deg, ln.f)
                w = np.interp(x, ln.s_deg, ln.w)
                lo, hi = lines[int(cells.line_lo[i])], lines[int(cells.line_hi[i])]
                f_lo = float(np.interp(ln.c_deg, lo.s_deg, lo.f))
                f_hi = float(np.interp(ln.c_deg, hi.s_deg, hi.f))
                lin = f_lo + (f_hi - f_lo) * (x - a) / (b - a)
                add[i] += DEG2 * np.sum(np.abs(f - lin) * w) * (b - a) / n * 0.5 * (b - a)
    cells.err_tau = cells.err_tau + add
    cells.err_interp = cells.err_interp + add
    return cells


def all_cells(look: Look, frame: Frame) -> tuple[list[MeasuredLine], Cells]:
    lines = measured_lines(look, frame)
    return lines, cross_check(lines, Cells.concat([family_cells(lines, f) for f in FAMILIES]))
