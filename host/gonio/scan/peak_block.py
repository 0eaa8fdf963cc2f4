"""A narrow peak re-measured in one lamp state, and checked to be so.

An arc jump of the xenon lamp moves the beam: its direction by ~0.01 deg and its
footprint by ~0.3 mm (0.017 deg seen from the detector at 1 m), at instants nobody
chooses.  The reference cell sees the power change, not the pointing.  A delta-like
peak (clear glass, a honeycomb or a lamella at normal incidence) is integrated from the
lines that raster it; when some of those lines were measured before a jump and the
rest after it, the lines describe two peaks a shift d apart, and where the two sets
meet the raster counts a strip of width d twice or not at all: an error of about
d / (sqrt(2 pi) s) of tau_dh for a peak of width s (0.25 deg here), 1-3 % per jump.  A
strategy that refines the peak over a minute or more (the lines are added pass by
pass) runs into a jump about every fifth incidence (jumps come every ~300 s).

So, after the strategy is done with an incidence, the lines it measured across the
peak are measured again as one block, short in time (~20 s), with its steepest flank
line first and again last.  Within one lamp state the two agree to the noise; a jump
inside the block shifts the flank line's integral by (dI/dc) d and its centroid along
the line by the along-line part of d, so a disagreement beyond the tolerances means
the block is measured again (up to MAX_ATTEMPTS).  The reduction then takes the
peak's box from the accepted block alone (gonio.reduce.pipeline): every line there
belongs to one beam, and tau_dh, a ratio of two complete integrals of one beam each
(the reference raster's and this), does not depend on where the beam pointed.

Broad features (an aerogel's or a polymer's lobe, a honeycomb's ring at oblique
incidence) are left alone: a 0.02-deg shift is nothing against their degrees of width.

Each hemisphere has its block: the straight-through peak in transmission, the specular
peak of a pane in reflection (its Frame's side; record_attr names the raw-file
attribute).  A specular peak usually sits on diffuse reflection (an aerogel's or a
polymer's surface scatters ~0.1 of the beam over the hemisphere, ~1e-4 of the peak's
density per sr), which at LIT_FRACTION alone would join the peak into one wide feature
and leave it without a block: there a sample is lit only where it also stands
background_factor times above the side's median density.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..geometry.directions import REFLECTION, TRANSMISSION
from .detector_space import Frame, Line, line_sweeps, sweep_velocity_deg_s
from .line_errors import MeasuredLine, measured_lines
from .plan import Plan
from .route import order_sweeps
from .strategy import Incidence, Look

LIT_FRACTION = 1e-4        # the peak: samples above this fraction of the largest tau density
CONNECT_DEG = 0.6          # lit samples this close belong to one feature
MARGIN_DEG = 0.5           # the box reaches this far beyond the lit samples
MAX_PEAK_DEG = 6.0         # a lit feature wider than this is not delta-like: no block
MAX_LINES = 80             # a block longer than this would itself span too much time
MAX_ATTEMPTS = 3
# the check: the flank line measured first and last agrees to this (no jump in between)
# Measured without arc jumps (clear seed 26 after its last jump, honeycomb seed 3): the
# check line repeats to 1e-5 of its integral and 0.4 mdeg of its centroid; an arc jump's
# shift, ~0.02 deg, changes the steepest flank line's integral by ~5 % (2.4 per deg of
# shift across the lines).  Only the shift across the lines biases tau (the integral);
# the centroid catches a jump along them, which would put the BRTF's peak in two places.
CHECK_REL = 5e-4           # relative change of its integral (a 0.2-mdeg shift), beyond 5 sigma of noise
CHECK_CENTROID_DEG = 3e-3  # shift of its centroid along the line
CHECK_REL_REFERENCE = 2e-3 # the reference raster's check runs on nominal gains (the run's own
                           # gain ratios come later), so its passes may switch stages apart
CHECK_LIT = 1e-3           # the check compares the line where it is above this of its maximum
BLOCK_SPACING_DEG = 0.1    # the block's lines, as the reference raster's (scan/standard.py)
ALONG_DEG = 0.0025           # samples along the block's lines: dense, so that the samples
                           # set aside while the amplifier settles after a gain switch (seven
                           # decades in a degree for a delta) leave no holes in the check line


# a reflection sample is lit only this many times above the side's median density: the
# peak's kernel falls from ~1e4 times a diffuse background to it within ~0.9 deg, so at
# 30 times the lit samples reach ~0.75 deg from the centre, and the box's margin beyond
REFLECTION_BACKGROUND_FACTOR = 30.0
RECORD_ATTRS = {TRANSMISSION: "peak_block", REFLECTION: "peak_block_reflection"}


def record_attr(side: str) -> str:
    """The incidence group's attribute that holds the side's accepted block."""
    return RECORD_ATTRS[side]


def background_factor(side: str) -> float | None:
    """How far above the side's median density a sample must be to be lit (None: no such
    floor; the transmission peaks have no diffuse floor that near them)."""
    return REFLECTION_BACKGROUND_FACTOR if side == REFLECTION else None


@dataclasses.dataclass(frozen=True)
class PeakBox:
    """A box in detector coordinates: u = azimuth - a0 (wrapped), e = elevation."""

    a0_deg: float
    u_deg: tuple[float, float]
    e_deg: tuple[float, float]

    def contains(self, azimuth_deg, elevation_deg) -> np.ndarray:
        u = np.mod(np.asarray(azimuth_deg, dtype=float) - self.a0_deg + 180.0, 360.0) - 180.0
        e = np.asarray(elevation_deg, dtype=float)
        return (u >= self.u_deg[0]) & (u <= self.u_deg[1]) & (e >= self.e_deg[0]) & (e <= self.e_deg[1])

    def to_dict(self) -> dict:
        return {"a0_deg": self.a0_deg, "u_deg": list(self.u_deg), "e_deg": list(self.e_deg)}

    @classmethod
    def from_dict(cls, d: dict) -> "PeakBox":
        return cls(float(d["a0_deg"]), (float(d["u_deg"][0]), float(d["u_deg"][1])),
                   (float(d["e_deg"][0]), float(d["e_deg"][1])))


def _density(look: Look) -> np.ndarray:
    """f |cos theta_out| cos e: how much each sample's direction weighs in tau per du de."""
    return look.brtf * np.abs(look.x_out[:, 2]) * np.cos(np.radians(look.elevation_deg))


def find_peak_box(look: Look, frame: Frame, background_factor: float | None = None) -> PeakBox | None:
    """The box around the brightest feature if it is delta-like (lit over at most
    MAX_PEAK_DEG in u and in e), else None.  background_factor: a sample is lit only if
    also this many times above the median density (a peak on a diffuse floor)."""
    if len(look.brtf) == 0:
        return None
    d = _density(look)
    top = float(np.max(d))
    if not top > 0:
        return None
    level = LIT_FRACTION * top
    if background_factor is not None:
        level = max(level, background_factor * float(np.median(d)))
    lit = np.flatnonzero(d >= level)
    if len(lit) == 0:   # a flat floor: its median times the factor is above its maximum, no peak
        return None
    u = frame.u_of_azimuth(look.azimuth_deg[lit])
    e = look.elevation_deg[lit]
    # the lit samples connected to the brightest one: flood fill on a grid of CONNECT_DEG
    # cells, neighbours up to one cell away (the lines of a raster are closer than that)
    cu, ce = np.floor(u / CONNECT_DEG).astype(int), np.floor(e / CONNECT_DEG).astype(int)
    cells = set(zip(cu.tolist(), ce.tolist()))
    k = int(np.argmax(d[lit]))
    start = (int(cu[k]), int(ce[k]))
    seen, todo = {start}, [start]
    while todo:
        a, b = todo.pop()
        for da in (-1, 0, 1):
            for db in (-1, 0, 1):
                n = (a + da, b + db)
                if n in cells and n not in seen:
                    seen.add(n)
                    todo.append(n)
    member = np.array([(a, b) in seen for a, b in zip(cu.tolist(), ce.tolist())])
    u0, u1 = float(u[member].min()), float(u[member].max())
    e0, e1 = float(e[member].min()), float(e[member].max())
    if u1 - u0 > MAX_PEAK_DEG or e1 - e0 > MAX_PEAK_DEG:
        return None
    return PeakBox(frame.a0_deg, (max(u0 - MARGIN_DEG, -89.5), min(u1 + MARGIN_DEG, 89.5)),
                   (max(e0 - MARGIN_DEG, -89.5), min(e1 + MARGIN_DEG, 89.5)))


def _in_box(line: MeasuredLine, box: PeakBox) -> tuple[float, float] | None:
    """The stretch of a measured line inside the box, or None."""
    across = box.u_deg if line.family == "E" else box.e_deg
    along = box.e_deg if line.family == "E" else box.u_deg
    if not across[0] <= line.c_deg <= across[1]:
        return None
    lo = max(along[0], min(a for a, _ in line.intervals))
    hi = min(along[1], max(b for _, b in line.intervals))
    return (lo, hi) if hi - lo > 0.05 else None


def line_integral(s_deg: np.ndarray, density: np.ndarray) -> tuple[float, float]:
    """Integral of the tau density along a line (per radian) and its centroid (deg)."""
    o = np.argsort(s_deg)
    s, v = s_deg[o], density[o]
    if len(s) < 2:
        return 0.0, float(s[0]) if len(s) else 0.0
    integral = float(np.trapezoid(v, np.radians(s)))
    w = np.clip(v, 0.0, None)
    centroid = float(np.sum(s * w) / w.sum()) if w.sum() > 0 else float(np.mean(s))
    return integral, centroid


def _steepest(lines: list[tuple[MeasuredLine, tuple[float, float]]]) -> int:
    """Index of the line whose integral changes fastest with its position across: a shift
    of the beam across the lines shows there most."""
    fam = max(("E", "A"), key=lambda f: sum(1 for ln, _ in lines if ln.family == f))
    idx = sorted((k for k, (ln, _) in enumerate(lines) if ln.family == fam), key=lambda k: lines[k][0].c_deg)
    if len(idx) < 3:
        return idx[0]
    vals = []
    for k in idx:
        ln, (a, b) = lines[k]
        m = (ln.s_deg >= a) & (ln.s_deg <= b)
        vals.append(line_integral(ln.s_deg[m], ln.f[m] * ln.w[m])[0])
    c = np.array([lines[k][0].c_deg for k in idx])
    slope = np.abs(np.gradient(np.array(vals), c))
    return idx[int(np.argmax(slope))]


def grid_lines(box: PeakBox, spacing_deg: float = BLOCK_SPACING_DEG) -> list[float]:
    """u of the block's elevation lines: evenly spaced across the box, centred on it."""
    n = int(math.floor((box.u_deg[1] - box.u_deg[0]) / spacing_deg + 1e-9)) + 1
    mid = 0.5 * (box.u_deg[0] + box.u_deg[1])
    return [mid + (k - 0.5 * (n - 1)) * spacing_deg for k in range(n)]


def _flank_u(look: Look, frame: Frame, found, box: PeakBox) -> float:
    """u of the steepest flank: from the measured elevation lines across the box where
    there are enough of them (_steepest), else one density-weighted sigma off the centroid."""
    if sum(1 for ln, _ in found if ln.family == "E") >= 3:
        k = _steepest([(ln, iv) for ln, iv in found if ln.family == "E"])
        return [ln for ln, _ in found if ln.family == "E"][k].c_deg
    u = frame.u_of_azimuth(look.azimuth_deg)
    m = box.contains(look.azimuth_deg, look.elevation_deg)
    w = np.clip(_density(look)[m], 0.0, None)
    uc = float(np.sum(w * u[m]) / w.sum())
    return uc - float(np.sqrt(np.sum(w * (u[m] - uc) ** 2) / w.sum()))


def block_plan(look: Look, inc: Incidence, box: PeakBox, attempt: int = 1,
               start_deg: tuple[float, float] = (180.0, 0.0), max_rate_hz: int = 2000,
               frame: Frame | None = None) -> Plan | None:
    """The box measured again in one go, as a raster of evenly spaced elevation lines
    (grid_lines), the steepest flank line first and, as the check, last; the rest
    routed between them.  None when the strategy's data show no lines across the box
    or the raster would have more than MAX_LINES lines.

    Evenly spaced, because the trapezoid rule across lines is then as accurate on a
    smooth peak as it is on the reference raster's (the rule's h^2 terms cancel over a
    peak that vanishes at both ends), while the strategy's own lines, refined where they
    were, are not: re-measuring those left tau_dh of clear glass -2.4e-4 off with a 5-mm
    beam and an empty holder -2.0e-4 off with the 10-mm beam, on an ideal rig.
    frame: the side's detector coordinates (default transmission's)."""
    frame = frame or Frame(inc)
    found = [(ln, iv) for ln in measured_lines(look, frame) if (iv := _in_box(ln, box)) is not None]
    us = grid_lines(box)
    if len(found) < 2 or len(us) > MAX_LINES:
        return None
    flank = _flank_u(look, frame, found, box)
    first = int(np.argmin([abs(u - flank) for u in us]))
    tag = f"block{attempt}"
    e0, e1 = box.e_deg
    v = min(sweep_velocity_deg_s(e1 - e0), ALONG_DEG * max_rate_hz)

    def sweeps_of(k: int, name: str):
        return line_sweeps(frame, Line("E", us[k], e0, e1), v, ALONG_DEG, name, max_rate_hz)

    check = sweeps_of(first, f"{tag}:check")
    if not check:
        return None
    # of the check line's alternatives (either side of the azimuth seam) the one on the
    # side the detector is on: crossing the seam is a move of ~18 s
    head = min(check[0], key=lambda sw: abs(sw.fixed[3] - start_deg[0]))
    rest = [alts for k in range(len(us)) if k != first for alts in sweeps_of(k, f"{tag}:E{k}")]
    middle = order_sweeps(rest, head.fixed[3], head.end_deg)
    tail = dataclasses.replace(head, tag=f"{tag}:check-again")
    return Plan([head] + middle + [tail], [(inc.theta_in_deg, inc.phi_in_deg)], "peak-block",
                {"box": box.to_dict(), "attempt": attempt, "spacing_deg": BLOCK_SPACING_DEG})


@dataclasses.dataclass(frozen=True)
class BlockCheck:
    """The flank line measured first and last in a block: did the beam stay put?"""

    integral_first: float
    integral_last: float
    sigma_integral: float
    centroid_first_deg: float
    centroid_last_deg: float

    @property
    def change_rel(self) -> float:
        return (self.integral_last - self.integral_first) / self.integral_first if self.integral_first else np.inf

    @property
    def shift_deg(self) -> float:
        return self.centroid_last_deg - self.centroid_first_deg

    rel: float = CHECK_REL

    @property
    def stable(self) -> bool:
        tol = 5.0 * self.sigma_integral + self.rel * abs(self.integral_first)
        return (abs(self.integral_last - self.integral_first) <= tol
                and abs(self.shift_deg) <= CHECK_CENTROID_DEG)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self) | {"change_rel": self.change_rel, "shift_deg": self.shift_deg,
                                           "stable": self.stable}


def _pass(s_deg: np.ndarray, density: np.ndarray, sigma: np.ndarray, what: str) -> tuple[float, float, float]:
    """One pass of the check line: where it is lit (CHECK_LIT of its maximum), the
    integral of the density along it, its centroid and the integral's noise variance."""
    if len(density):
        lit = density >= CHECK_LIT * float(np.max(density))
        s_deg, density, sigma = s_deg[lit], density[lit], sigma[lit]
    if len(density) < 3:
        raise ValueError(f"{what} has {len(density)} usable samples; expected >= 3")
    integ, cen = line_integral(s_deg, density)
    o = np.argsort(s_deg)
    ds = np.gradient(np.radians(s_deg[o]))
    return integ, cen, float(np.sum((ds * sigma[o]) ** 2))


def _compare(first, last, rel: float) -> BlockCheck:
    return BlockCheck(first[0], last[0], float(np.sqrt(first[2] + last[2])), first[1], last[1], rel)


def check_block(look: Look, first: int, last: int) -> BlockCheck:
    """Compares sweep `first` with sweep `last` of a Look (the same line, same direction)."""
    dens = _density(look)
    weight = np.abs(look.x_out[:, 2]) * np.cos(np.radians(look.elevation_deg))
    passes = []
    for k in (first, last):
        m = look.sweep == k
        along_elevation = m.any() and np.ptp(look.elevation_deg[m]) >= np.ptp(look.azimuth_deg[m])
        s = look.elevation_deg[m] if along_elevation else look.azimuth_deg[m]
        passes.append(_pass(s, dens[m], weight[m] * look.sigma[m], f"peak block check: sweep {k}"))
    return _compare(*passes, CHECK_REL)


def check_sweeps(first, last, rel: float = CHECK_REL) -> BlockCheck:
    """The same check on two passes of one elevation line given as reduce.samples.SweepSamples
    (the reference raster's flank line, before and after the raster): the integral of
    the current times cos(e) along the line, and its centroid."""
    passes = []
    for s in (first, last):
        m = s.usable
        e = s.angles_deg[4][m]
        c = np.cos(np.radians(e))
        passes.append(_pass(e, s.current_a[m] * c, s.sigma_dark_a[m] * c, "reference check: a pass of the flank line"))
    return _compare(*passes, rel)
