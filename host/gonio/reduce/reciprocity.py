"""Reciprocity checked on the measured data (Helmholtz: a path of light and its reverse
carry the same BRTF), pair by pair, with its sigma -- reported, never assumed.

Directions point away from the sample (DESIGN.md 3), each incidence's in the frame of
its lit face (gonio.brtf); M = diag(-1, 1, -1) takes a direction between the two faces'
frames (the back frame is the front frame turned 180 deg about y; M is its own inverse;
geometry.directions.in_other_face_frame).  In one frame reciprocity reads
f(x_in, x_out) = f(x_out, x_in).  What a run can compare:

  reflection, within one face: incidences a and b on the same face, lit from x_a and
      x_b.  Incidence a seen at x_b and incidence b seen at x_a are one path and its
      reverse: f_a(x_b) = f_b(x_a).
  transmission, between the faces: a on the front face lit from x_a (front frame), b on
      the back face lit from x_b (back frame).  The light of a that leaves behind the
      sample toward x_out = M x_b (front frame: the direction of b's source) came in
      from x_a; its reverse comes in from that source, on the back face, and leaves
      toward x_a, which is M x_a in the back frame.  So f_a(M x_b) = f_b(M x_a): front
      lit from x_a seen at M x_b against back lit from x_b = M x_out seen at M x_a; in
      angles, a read at (180 - theta_b, 180 - phi_b), b at (180 - theta_a, 180 - phi_a).
      (Transmission within one face has no reverse on that face: the reverse path always
      starts on the other one.)

Each value is read off its incidence's measured points by linear interpolation on the
spherical Delaunay triangles of its hemisphere (sphere.interpolate), with
  sigma_stat   sqrt(sum lambda_k^2 sigma_k^2) of the three vertices' sigmas, and
  sigma_interp |smooth - linear| (Clough-Tocher on the nearest measured points against
               linear): the interpolation's own error where the BRTF curves between
               the measured points;
and the pair's scale terms: each incidence's relative uncertainty of its scale
(rel_sigma_scale, scale_uncertainty: the reference beam's Sigma, common to every
incidence of a run, cancels in the ratio and is left out).  deviation = (f_a - f_b) /
sigma_diff; the pair fails where |deviation| > 3, which the reduction reports as a
warning.
A direction outside an incidence's measured region (the grazing band, the detector's
shadow, a hemisphere not scanned) leaves the pair unmeasured, listed with why.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.interpolate import CloughTocher2DInterpolator

from .. import sphere
from ..sphere.interpolate import stereographic
from ..brtf import IncidenceBRTF, ReducedRun
from ..geometry.directions import (REFLECTION, TRANSMISSION, in_other_face_frame, unit_vectors_from_angles_deg)

FAIL_SIGMAS = 3.0
LOCAL_POINTS = 400           # measured directions the smooth interpolant of a reading is built on
SAME_DIRECTION_DEG = 1e-3    # two incidences closer than this are one (no pair)


@dataclasses.dataclass(frozen=True)
class Reading:
    """One incidence's BRTF read at one direction of its lit face's frame."""
    incidence: int
    face: str
    theta_out_deg: float
    phi_out_deg: float
    brtf: float
    sigma_stat: float
    sigma_interp: float
    rel_sigma_scale: float

    @property
    def sigma(self) -> float:
        return float(np.sqrt(self.sigma_stat**2 + self.sigma_interp**2 + (self.rel_sigma_scale * self.brtf)**2))


@dataclasses.dataclass(frozen=True)
class ReciprocityPair:
    kind: str                 # "reflection" (within a face) or "transmission" (between the faces)
    a: Reading
    b: Reading

    @property
    def difference_sigma(self) -> float:
        return float(np.hypot(self.a.sigma, self.b.sigma))

    @property
    def deviation(self) -> float:
        """(f_a - f_b) in units of its sigma."""
        s = self.difference_sigma
        return float((self.a.brtf - self.b.brtf) / s) if s > 0 else (0.0 if self.a.brtf == self.b.brtf else math.inf)

    @property
    def ratio(self) -> float:
        return float(self.a.brtf / self.b.brtf) if self.b.brtf > 0 else math.nan

    @property
    def ratio_sigma(self) -> float:
        if not (self.a.brtf > 0 and self.b.brtf > 0):
            return math.nan
        return float(self.ratio * np.hypot(self.a.sigma / self.a.brtf, self.b.sigma / self.b.brtf))

    @property
    def holds(self) -> bool:
        return abs(self.deviation) <= FAIL_SIGMAS

    def describe(self, run: ReducedRun | None = None) -> str:
        def name(r: Reading) -> str:
            inc = run.incidences[r.incidence] if run is not None else None
            lit = f" theta_in {inc.theta_in_deg:g} phi_in {inc.phi_in_deg:g}" if inc is not None else ""
            return f"{r.face}{lit} at ({r.theta_out_deg:.1f}, {r.phi_out_deg:.1f})"
        return (f"{self.kind} {name(self.a)} / {name(self.b)}: ratio {self.ratio:.4f} +- {self.ratio_sigma:.4f} "
                f"({self.deviation:+.1f} sigma)")

    def to_dict(self) -> dict:
        return {"kind": self.kind, "a": dataclasses.asdict(self.a) | {"sigma": self.a.sigma},
                "b": dataclasses.asdict(self.b) | {"sigma": self.b.sigma}, "ratio": self.ratio,
                "ratio_sigma": self.ratio_sigma, "deviation_sigma": self.deviation, "holds": self.holds}


@dataclasses.dataclass
class ReciprocityCheck:
    pairs: list[ReciprocityPair]
    unmeasured: list[dict]     # {"kind", "a", "b", "why"}: pairs whose directions the data do not cover

    @property
    def failures(self) -> list[ReciprocityPair]:
        return [p for p in self.pairs if not p.holds]

    def warnings(self, run: ReducedRun | None = None) -> list[str]:
        return [f"reciprocity fails beyond {FAIL_SIGMAS:g} sigma: {p.describe(run)}" for p in self.failures]

    def to_dict(self) -> dict:
        return {"fail_sigmas": FAIL_SIGMAS, "pairs": [p.to_dict() for p in self.pairs],
                "unmeasured": self.unmeasured, "failures": len(self.failures)}


class _Reader:
    """An incidence's hemispheres, prepared once, read at directions of its face's frame."""

    def __init__(self, k: int, inc: IncidenceBRTF, rel_sigma_scale: float):
        self.k, self.inc, self.rel_sigma_scale = k, inc, rel_sigma_scale
        self._hemi: dict[str, object] = {}

    def _hemisphere(self, side: str):
        if side not in self._hemi:
            try:
                hemi = sphere.prepare_hemisphere(self.inc.theta_out_deg, self.inc.phi_out_deg, self.inc.brtf,
                                                 self.inc.sigma, side)
                hemi.require_triangulation()
            except ValueError as e:   # no point on this side, or too few to span it
                hemi = str(e)
            self._hemi[side] = hemi
        return self._hemi[side]

    def read(self, x_out: np.ndarray) -> Reading | str:
        """The reading at x_out (3,), or why there is none."""
        side = TRANSMISSION if x_out[2] < 0 else REFLECTION
        hemi = self._hemisphere(side)
        if isinstance(hemi, str):
            return f"incidence {self.k} ({self.inc.face}): {hemi}"
        tri = hemi.triangulation
        q = sphere.to_hemisphere_frame(x_out[None, :], side)
        t, bary = sphere.locate_directions(tri, q)
        if t[0] < 0:
            return f"incidence {self.k} ({self.inc.face}): the direction lies outside its measured {side} region"
        idx = tri.triangles[t[0]]
        values, sigmas = hemi.merged.values[idx], hemi.merged.sigmas[idx]
        linear = float(bary[0] @ values)
        smooth = _local_smooth(tri, hemi.merged.values, q[0])
        # where the neighbourhood does not surround the direction, half the triangle's spread
        sigma_interp = abs(smooth - linear) if math.isfinite(smooth) else 0.5 * float(np.ptp(values))
        theta, phi = sphere.angles_deg_from_unit_vectors(x_out)
        return Reading(self.k, self.inc.face, float(theta), float(phi), linear,
                       float(np.sqrt(np.sum(bary[0]**2 * sigmas**2))), sigma_interp, self.rel_sigma_scale)


def _local_smooth(tri, values: np.ndarray, query: np.ndarray) -> float:
    """The smooth (Clough-Tocher, C1) interpolant at one hemisphere-frame direction, built
    on the LOCAL_POINTS measured directions nearest to it in the stereographic plane, as
    sphere.interpolate's smooth method does over all of them (its cubic patches and
    gradient estimates are local; the whole hemisphere costs seconds per reading).  NaN
    where those points do not surround the direction."""
    k = min(LOCAL_POINTS, len(tri.vertices))
    _, idx = tri.tree.query(query, k=k)
    uv = stereographic(tri.vertices[idx])
    try:
        ct = CloughTocher2DInterpolator(uv, values[idx], fill_value=np.nan)
    except (ValueError, RuntimeError):        # a degenerate neighbourhood (all on one line)
        return math.nan
    return float(ct(stereographic(query[None, :]))[0])


def scale_uncertainty(inc: IncidenceBRTF, rel_sigma_common: float = 0.0) -> float:
    """Relative uncertainty of an incidence's scale as a pair sees it: its budget's
    reference term (Sigma, the gain ratios, the lamp between the rasters and the
    incidence) less Sigma's own, which every incidence of the run shares and which
    cancels in the ratio.  The gain ratios' part stays whole, though two incidences of a
    run share some of it (their mixes of stages differ): the pair's sigma errs high."""
    b = inc.tau if inc.tau is not None and inc.tau.value > 0 else inc.rho
    if b is None or not b.value > 0:
        return 0.0
    rel = b.sigma_reference / b.value
    return float(np.sqrt(max(rel * rel - rel_sigma_common**2, 0.0)))


def check_reciprocity(run: ReducedRun, rel_sigma_common: float = 0.0) -> ReciprocityCheck:
    """Every reciprocal pair the run's incidences make (module docstring), compared.
    rel_sigma_common: the relative uncertainty shared by every incidence's scale (the
    reference beam's Sigma), which cancels between them."""
    incs = run.incidences
    readers = [_Reader(k, inc, scale_uncertainty(inc, rel_sigma_common)) for k, inc in enumerate(incs)]
    x_in = [unit_vectors_from_angles_deg(inc.theta_in_deg, inc.phi_in_deg) for inc in incs]
    pairs, unmeasured = [], []
    same = math.cos(math.radians(SAME_DIRECTION_DEG))
    for a in range(len(incs)):
        for b in range(a + 1, len(incs)):
            if incs[a].face == incs[b].face:
                if float(x_in[a] @ x_in[b]) > same:
                    continue
                kind, at_a, at_b = "reflection", x_in[b], x_in[a]
            else:
                kind, at_a, at_b = "transmission", in_other_face_frame(x_in[b]), in_other_face_frame(x_in[a])
            ra, rb = readers[a].read(at_a), readers[b].read(at_b)
            if isinstance(ra, str) or isinstance(rb, str):
                unmeasured.append({"kind": kind, "a": a, "b": b, "why": ra if isinstance(ra, str) else rb})
                continue
            # the front face first in a transmission pair, as the docstring writes it
            if kind == "transmission" and incs[a].face != "front":
                ra, rb = rb, ra
            pairs.append(ReciprocityPair(kind, ra, rb))
    return ReciprocityCheck(pairs, unmeasured)
