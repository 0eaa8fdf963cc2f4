"""The two hemispheres of an incidence in the detector's own coordinates, and lines drawn on them.

The sample normal always lies in the lab's horizontal plane (the swivel turns about
Z_lab, the rotation about the normal itself), so in detector angles each hemisphere of
an incidence is the half of the sphere around one normal, at elevation 0: the
transmission hemisphere around the back normal -z, at azimuth a0 = swivel + 180, the
reflection hemisphere around the front normal +z, at a0 = swivel.  Strategies work in

    u = azimuth - a0, wrapped into (-180, 180]   (inside the hemisphere: |u| < 90)
    e = elevation                                  (-90 .. 90; e = +-90 is grazing)

with the area element cos(e) du de.  The boundary |u| = 90 is the sample's plane
(grazing exit), and so are the lab's poles e = +-90.  The straight-through direction
-x_in is at azimuth 180, elevation 0 for every incidence, the lamp x_in at azimuth 0
(DESIGN.md 3), and the specular direction, x_in mirrored in the normal, at azimuth
2 swivel, elevation 0.  Around the lamp the detector shadows the beam
(retro_shadow.py): lines stop short of it.

Two families of lines: elevation sweeps ("E", meridians: u fixed, e runs) and azimuth
sweeps ("A", parallels: e fixed, u runs).  The azimuth axis reaches what its software
limits allow (the EDS: detector_kinematics): where they span more than a turn, a
direction near the seam -- the azimuth opposite the middle of the travel -- can be
reached from either side; an A-line across the seam is measured as two sweeps (where
the travel spans less than a turn, without the stretch it cannot reach), and going from
one side to the other is a move of nearly a turn (12 s at the positioning speed, 30
deg/s).
"""
from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

from ..geometry.directions import TRANSMISSION, check_side
from .plan import Sweep
from .retro_shadow import LAMP_AZIMUTH_DEG, RETRO_EXCLUSION_DEG, excluded_half_width_deg
from .strategy import Incidence

if TYPE_CHECKING:
    from ..driver.kinematics import Kinematics

AZIMUTH_AXIS, ELEVATION_AXIS = 3, 4
# planned sweeps keep this much room beyond the firmware's run-up, so that rounding
# their ends and speed to whole increments never takes the run-up past a limit
REACH_SPARE_INCREMENTS = 24
SWEEP_VELOCITY_MAX_DEG_S = 30.0    # the detector axes' maximum (0x607F)
SWEEP_VELOCITY_MIN_DEG_S = 2.0
EDGE_MARGIN_DEG = 0.5              # keep lines this far inside the grazing boundary |u| = 90
CLIP_KEEP = 0.85                   # an azimuth line may lose this much less than 15 % at the seam
FAMILIES = ("E", "A")


def wrap_deg(x: float) -> float:
    """An angle in (-180, 180]."""
    y = math.fmod(x + 180.0, 360.0)
    if y <= 0.0:
        y += 360.0
    return y - 180.0


def detector_kinematics(axis: int) -> Kinematics:
    """Kinematics of detector axis 3 (azimuth) or 4 (elevation) as protocol/gonio.eds
    sets them: what plans are made for."""
    # imported here: the driver package loads python-can and canopen, which the
    # reduction (importing this module through peak_block) does not need
    from ..driver.kinematics import eds_kinematics
    return eds_kinematics()[axis]


def limit_deg(axis: int) -> float:
    """Largest |angle| within the software limits of a detector axis."""
    lo, hi = detector_kinematics(axis).limits_deg
    return min(-lo, hi)


def planned_run_up_deg(velocity_deg_s: float, axis: int) -> float:
    """Run-up (and run-out) of a sweep of a detector axis as plans reckon it: the
    firmware's, with REACH_SPARE_INCREMENTS more."""
    return detector_kinematics(axis).run_up_deg(velocity_deg_s, REACH_SPARE_INCREMENTS)


def reach_elevation_deg(velocity_deg_s: float) -> float:
    """Largest |elevation| a sweep at this speed may start or end at."""
    return limit_deg(ELEVATION_AXIS) - planned_run_up_deg(velocity_deg_s, ELEVATION_AXIS)


def azimuth_range_deg(velocity_deg_s: float | None = None) -> tuple[float, float]:
    """The azimuths (lo, hi) the axis may stand at (velocity None) or an azimuth sweep at
    this speed may start or end at: its software limits, less the run-up."""
    lo, hi = detector_kinematics(AZIMUTH_AXIS).limits_deg
    r = 0.0 if velocity_deg_s is None else planned_run_up_deg(velocity_deg_s, AZIMUTH_AXIS)
    return lo + r, hi - r


def travel_middle_deg() -> float:
    """The middle of the azimuth axis' travel: the sides of the seam are the azimuths
    below it and those at or above it."""
    lo, hi = detector_kinematics(AZIMUTH_AXIS).limits_deg
    return 0.5 * (lo + hi)


def seam_azimuth_deg() -> float:
    """The azimuth opposite the middle of the axis' travel, wrapped: where an azimuth line
    is cut in two (180 for a travel of -185..185, the lamp's 0 for 5..355)."""
    lo, hi = detector_kinematics(AZIMUTH_AXIS).limits_deg
    return wrap_deg(0.5 * (lo + hi) + 180.0)


def sweep_velocity_deg_s(length_deg: float, v_max: float = SWEEP_VELOCITY_MAX_DEG_S) -> float:
    """The speed that covers a window of this length fastest: a sweep of length L at v takes
    about L/v + 2 v/a (acceleration, run-up and run-out), least at v = sqrt(a L / 2)."""
    a = detector_kinematics(ELEVATION_AXIS).acceleration_deg_s2
    v = math.sqrt(a * max(length_deg, 0.0) / 2.0)
    return float(min(max(v, SWEEP_VELOCITY_MIN_DEG_S), v_max))


@dataclasses.dataclass(frozen=True)
class Frame:
    """The detector coordinates (u, e) of one hemisphere (side) of one incidence;
    exclusion_deg: the radius about the lamp that lines keep out of (retro_shadow.py)."""

    inc: Incidence
    side: str = TRANSMISSION
    exclusion_deg: float = RETRO_EXCLUSION_DEG

    def __post_init__(self):
        check_side(self.side)

    @property
    def a0_deg(self) -> float:
        """Azimuth of the side's normal: -z for transmission, +z for reflection."""
        return wrap_deg(self.inc.swivel_deg + (180.0 if self.side == TRANSMISSION else 0.0))

    @property
    def straight_through_u_deg(self) -> float:
        """u of the straight-through direction -x_in (azimuth 180)."""
        return self.u_of_azimuth(180.0)

    @property
    def specular_u_deg(self) -> float:
        """u of the specular direction (x_in mirrored in the normal: azimuth 2 swivel)."""
        return self.u_of_azimuth(2.0 * self.inc.swivel_deg)

    @property
    def lamp_u_deg(self) -> float:
        """u of the lamp x_in, the centre of the detector's shadow."""
        return self.u_of_azimuth(LAMP_AZIMUTH_DEG)

    @property
    def delta_u_deg(self) -> float:
        """u where this side's delta of a clear pane lies (elevation 0): straight through
        in transmission, the specular direction in reflection."""
        return self.straight_through_u_deg if self.side == TRANSMISSION else self.specular_u_deg

    def shadow_deg(self, family: str, c_deg: float) -> tuple[float, float] | None:
        """The stretch (along the line) of a line of `family` at c_deg that lies in the
        shadow about the lamp, or None where it passes beside it."""
        if family == "E":
            h = excluded_half_width_deg(wrap_deg(c_deg - self.lamp_u_deg), self.exclusion_deg)
            return (-h, h) if h > 0 else None
        h = excluded_half_width_deg(c_deg, self.exclusion_deg)
        return (self.lamp_u_deg - h, self.lamp_u_deg + h) if h > 0 else None

    def contains(self, azimuth_deg, elevation_deg):
        """Whether detector directions lie in this side's hemisphere (|u| < 90)."""
        import numpy as np
        u = np.asarray(self.u_of_azimuth(np.asarray(azimuth_deg, dtype=float)))
        return (np.abs(u) < 90.0) & (np.abs(np.asarray(elevation_deg, dtype=float)) < 90.0)

    def u_of_azimuth(self, azimuth_deg):
        """u of detector azimuths (scalar or array)."""
        import numpy as np
        a = np.asarray(azimuth_deg, dtype=float) - self.a0_deg
        return np.mod(a + 180.0, 360.0) - 180.0 if a.ndim else wrap_deg(float(a))

    def azimuths_of_u(self, u_deg: float, reach_deg: float | None = None) -> list[float]:
        """The axis azimuths (within +-reach if given, else the axis' limits) that point
        at u: one, or two near the seam, or none in a gap of the travel."""
        lo, hi = (-reach_deg, reach_deg) if reach_deg is not None else azimuth_range_deg()
        a = wrap_deg(self.a0_deg + u_deg)
        out = [x for x in (a - 360.0, a, a + 360.0) if lo <= x <= hi]
        return sorted(out)

    def fixed(self, axis: int, deg: float) -> tuple[tuple[int, float], ...]:
        """The standing axes of a sweep: sample rotation, swivel, and the other detector axis."""
        return ((1, self.inc.rotation_deg), (2, self.inc.swivel_deg), (axis, float(deg)))


@dataclasses.dataclass(frozen=True)
class Line:
    """A line to measure: family E (u = c fixed, e from s0 to s1) or A (e = c, u from s0 to s1)."""

    family: str
    c_deg: float
    s0_deg: float
    s1_deg: float

    def __post_init__(self):
        if self.family not in FAMILIES:
            raise ValueError(f"line family {self.family!r}: expected one of {FAMILIES}")
        if not self.s1_deg > self.s0_deg:
            raise ValueError(f"line {self.family} at {self.c_deg}: empty range {self.s0_deg}..{self.s1_deg}")

    @property
    def length_deg(self) -> float:
        return self.s1_deg - self.s0_deg


def _cut(lo: float, hi: float, hole: tuple[float, float] | None, min_deg: float = 1e-3) -> list[tuple[float, float]]:
    """[lo, hi] less the open interval `hole`: up to two stretches, each longer than min_deg."""
    parts = [(lo, hi)] if hole is None else [(lo, min(hi, hole[0])), (max(lo, hole[1]), hi)]
    return [(a, b) for a, b in parts if b - a >= min_deg]


def elevation_stretches_deg(azimuth_deg: float, e0_deg: float, e1_deg: float,
                            exclusion_deg: float = RETRO_EXCLUSION_DEG) -> list[tuple[float, float]]:
    """The stretches of the elevation line at azimuth_deg from e0 to e1 (e0 < e1)
    outside the shadow about the lamp."""
    h = excluded_half_width_deg(wrap_deg(azimuth_deg - LAMP_AZIMUTH_DEG), exclusion_deg)
    return _cut(e0_deg, e1_deg, (-h, h) if h > 0 else None)


def _azimuth_parts(start: float, length: float, reach: tuple[float, float]) -> list[list[tuple[float, float]]]:
    """How the axis measures the azimuths start .. start + length (continuous, in deg):
    one part with its alternatives (each side of the seam that reaches the line, or
    most of it: the ends beyond the reach are dropped there, a few degrees at most,
    rather than crossing the seam for them), or the line cut at the seam into parts,
    each within the reach (a stretch in a gap of the travel is left out)."""
    lo, hi = reach
    fits = []
    for k in (-360.0, 0.0, 360.0):
        a, b = max(start + k, lo), min(start + k + length, hi)
        if b - a >= CLIP_KEEP * length:
            fits.append((a, b))
    if fits:
        return [fits]
    seam = seam_azimuth_deg()
    cuts = [seam + 360.0 * m for m in range(-3, 4) if start < seam + 360.0 * m < start + length]
    edges = [start] + cuts + [start + length]
    parts = []
    for p, q in zip(edges[:-1], edges[1:]):
        shift = 360.0 * round((0.5 * (lo + hi) - 0.5 * (p + q)) / 360.0)
        a, b = max(p + shift, lo), min(q + shift, hi)
        if b - a > 1e-3:
            parts.append([(a, b)])
    return parts


def line_sweeps(frame: Frame, line: Line, velocity_deg_s: float, along_deg: float, tag: str,
                max_rate_hz: int = 2000) -> list[list[Sweep]]:
    """What measures a line, clipped to what the axes reach at this speed and to the
    outside of the shadow about the lamp (frame.shadow_deg), sampled every along_deg
    (the rate is v / along_deg): a list of parts, each a list of equivalent sweeps (the
    same part from either side of the seam, where both reach it).  An elevation line is
    one part, or two where the shadow cuts it; an azimuth line one part, or more where
    the seam or the shadow cut it.  Empty if nothing of the line is reachable."""
    v = float(velocity_deg_s)
    rate = int(min(max(round(v / along_deg), 1), max_rate_hz))
    inc = frame.inc.index
    if line.family == "E":
        reach = reach_elevation_deg(v)
        e0, e1 = max(line.s0_deg, -reach), min(line.s1_deg, reach)
        if e1 - e0 < 1e-3 or abs(line.c_deg) >= 90.0:
            return []
        stretches = _cut(e0, e1, frame.shadow_deg("E", line.c_deg))
        alts = frame.azimuths_of_u(line.c_deg)
        if not alts:
            return []
        return [[Sweep(4, p, q, v, rate, "measure", frame.fixed(3, a), incidence=inc,
                       tag=tag if len(stretches) == 1 else f"{tag}.{j}") for a in alts]
                for j, (p, q) in enumerate(stretches)]
    if abs(line.c_deg) > reach_elevation_deg(v):
        return []
    reach = azimuth_range_deg(v)
    u0 = max(line.s0_deg, -90.0 + EDGE_MARGIN_DEG)
    u1 = min(line.s1_deg, 90.0 - EDGE_MARGIN_DEG)
    if u1 - u0 < 1e-3:
        return []
    parts = [alts for p, q in _cut(u0, u1, frame.shadow_deg("A", line.c_deg))
             for alts in _azimuth_parts(frame.a0_deg + p, q - p, reach)]
    fixed = frame.fixed(4, line.c_deg)
    return [[Sweep(3, p, q, v, rate, "measure", fixed, incidence=inc, tag=tag if len(parts) == 1 else f"{tag}.{k}")
             for p, q in alts] for k, alts in enumerate(parts)]
