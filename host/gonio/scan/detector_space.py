"""The transmission hemisphere in the detector's own coordinates, and lines drawn on it.

The sample normal always lies in the lab's horizontal plane (the swivel turns about
Z_lab, the rotation about the normal itself), so in detector angles the transmission
hemisphere of an incidence is the half of the sphere around the back normal -z, which
sits at elevation 0 and azimuth a0 = swivel + 180.  Strategies work in

    u = azimuth - a0, wrapped into (-180, 180]   (transmission: |u| < 90)
    e = elevation                                  (-90 .. 90; e = +-90 is grazing)

with the area element cos(e) du de.  The boundary |u| = 90 is the sample's plane
(grazing exit), and so are the lab's poles e = +-90.  The straight-through direction
-x_in is at azimuth 180, elevation 0 for every incidence (DESIGN.md 3).

Two families of lines: elevation sweeps ("E", meridians: u fixed, e runs) and azimuth
sweeps ("A", parallels: e fixed, u runs).  The azimuth axis stops at +-185 deg, so the
hemisphere, which always contains azimuth 180, is split by the seam at +-180: a
direction with |azimuth| > 175 can be reached from either side, an A-line across the
seam is measured as two sweeps, and going from one side to the other is a move of about
360 deg (12 s at the positioning speed, 30 deg/s).
"""
from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

from .plan import Sweep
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


def reach_azimuth_deg(velocity_deg_s: float) -> float:
    """Largest |azimuth| an azimuth sweep at this speed may start or end at."""
    return limit_deg(AZIMUTH_AXIS) - planned_run_up_deg(velocity_deg_s, AZIMUTH_AXIS)


def sweep_velocity_deg_s(length_deg: float, v_max: float = SWEEP_VELOCITY_MAX_DEG_S) -> float:
    """The speed that covers a window of this length fastest: a sweep of length L at v takes
    about L/v + 2 v/a (acceleration, run-up and run-out), least at v = sqrt(a L / 2)."""
    a = detector_kinematics(ELEVATION_AXIS).acceleration_deg_s2
    v = math.sqrt(a * max(length_deg, 0.0) / 2.0)
    return float(min(max(v, SWEEP_VELOCITY_MIN_DEG_S), v_max))


@dataclasses.dataclass(frozen=True)
class Frame:
    """The detector coordinates (u, e) of one incidence."""

    inc: Incidence

    @property
    def a0_deg(self) -> float:
        """Azimuth of the back normal -z."""
        return wrap_deg(self.inc.swivel_deg + 180.0)

    @property
    def straight_through_u_deg(self) -> float:
        """u of the straight-through direction -x_in (azimuth 180)."""
        return self.u_of_azimuth(180.0)

    def u_of_azimuth(self, azimuth_deg):
        """u of detector azimuths (scalar or array)."""
        import numpy as np
        a = np.asarray(azimuth_deg, dtype=float) - self.a0_deg
        return np.mod(a + 180.0, 360.0) - 180.0 if a.ndim else wrap_deg(float(a))

    def azimuths_of_u(self, u_deg: float, reach_deg: float | None = None) -> list[float]:
        """The axis azimuths (within +-reach, by default the axis' limits) that point at u:
        one, or two near the seam."""
        if reach_deg is None:
            reach_deg = limit_deg(AZIMUTH_AXIS)
        a = wrap_deg(self.a0_deg + u_deg)
        out = [x for x in (a - 360.0, a, a + 360.0) if -reach_deg <= x <= reach_deg]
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


def line_sweeps(frame: Frame, line: Line, velocity_deg_s: float, along_deg: float, tag: str,
                max_rate_hz: int = 2000) -> list[list[Sweep]]:
    """What measures a line, clipped to what the axes reach at this speed, sampled every
    along_deg (the rate is v / along_deg): a list of parts, each a list of equivalent
    sweeps (the same part from either side of the seam, where both reach it).  An
    elevation line is one part; an azimuth line one part, or two where it crosses the
    seam.  Empty if nothing of the line is reachable."""
    v = float(velocity_deg_s)
    rate = int(min(max(round(v / along_deg), 1), max_rate_hz))
    inc = frame.inc.index
    if line.family == "E":
        reach = reach_elevation_deg(v)
        e0, e1 = max(line.s0_deg, -reach), min(line.s1_deg, reach)
        if e1 - e0 < 1e-3 or abs(line.c_deg) >= 90.0:
            return []
        return [[Sweep(4, e0, e1, v, rate, "measure", frame.fixed(3, a), incidence=inc, tag=tag)
                 for a in frame.azimuths_of_u(line.c_deg)]]
    if abs(line.c_deg) > reach_elevation_deg(v):
        return []
    reach = reach_azimuth_deg(v)
    u0 = max(line.s0_deg, -90.0 + EDGE_MARGIN_DEG)
    u1 = min(line.s1_deg, 90.0 - EDGE_MARGIN_DEG)
    if u1 - u0 < 1e-3:
        return []
    start = frame.a0_deg + u0
    # each side of the seam reaches the line, or most of it: the ends beyond the reach
    # are dropped there (a few degrees at most) rather than crossing the seam for them
    fits = []
    for k in (-360.0, 0.0, 360.0):
        a, b = max(start + k, -reach), min(start + k + (u1 - u0), reach)
        if b - a >= CLIP_KEEP * (u1 - u0):
            fits.append((a, b))
    if fits:
        parts = [fits]
    else:
        # it crosses azimuth 180 (wrapped, it starts on the + side and ends beyond +180,
        # which the axis cannot reach): up to the seam from the + side, on from the - side
        a = wrap_deg(start)
        b = a + (u1 - u0)
        parts = [[(p, q)] for p, q in ((a, 180.0), (-180.0, b - 360.0)) if q - p > 1e-3]
    fixed = frame.fixed(4, line.c_deg)
    return [[Sweep(3, p, q, v, rate, "measure", fixed, incidence=inc, tag=tag if len(parts) == 1 else f"{tag}.{k}")
             for p, q in alts] for k, alts in enumerate(parts)]
