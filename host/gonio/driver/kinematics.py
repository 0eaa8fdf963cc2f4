"""How an axis moves, as the planner needs it: speeds, ramps and limits in degrees, the
firmware's run-up of a sweep, and the axes' kinematics as protocol/gonio.eds sets
them by default (what plans are made and costed for without a rig).

The run-up mirrors motion/sweep.c run_up: a sweep starts, at rest, far enough before
its window to be at speed when the window opens (v^2 / 2a), plus 5 ms at speed and
RUN_UP_SPARE_INCREMENTS; the run-out after the window is as long.
"""
from __future__ import annotations

import dataclasses
import functools
from fractions import Fraction
from types import MappingProxyType
from typing import Mapping

import canopen

from ..od_names import (AXIS_MAX_PROFILE_VELOCITY, AXIS_PROFILE_ACCELERATION, AXIS_PROFILE_DECELERATION,
                        AXIS_PROFILE_VELOCITY, AXIS_SCALE_DEGREES, AXIS_SCALE_INCREMENTS, AXIS_SOFTWARE_POSITION_LIMIT)
from ..protocol_files import EDS_PATH

RUN_UP_SPARE_INCREMENTS = 16


def run_up_increments(velocity: int, acceleration: int) -> int:
    """The firmware's run-up distance in increments for a sweep at `velocity`
    (increments/s) on an axis of `acceleration` (increments/s^2), in its integer
    arithmetic."""
    return (velocity * velocity) // (2 * acceleration) + velocity // 200 + RUN_UP_SPARE_INCREMENTS


@dataclasses.dataclass(frozen=True)
class Kinematics:
    """What the planner needs to cost a motion of one axis, in degrees."""

    increments_per_degree: Fraction
    max_velocity_deg_s: float          # sweeps run up at this (0x607F)
    acceleration_deg_s2: float
    deceleration_deg_s2: float
    limits_deg: tuple[float, float] | None
    profile_velocity_deg_s: float = 0.0  # positioning moves (0x6081); 0: the maximum

    def move_time_s(self, distance_deg: float, velocity_deg_s: float | None = None) -> float:
        """Trapezoidal (or triangular) move time."""
        d = abs(distance_deg)
        if d == 0:
            return 0.0
        v = min(velocity_deg_s or self.max_velocity_deg_s, self.max_velocity_deg_s)
        a, b = self.acceleration_deg_s2, self.deceleration_deg_s2
        d_ramps = v * v / (2 * a) + v * v / (2 * b)
        if d >= d_ramps:
            return v / a + v / b + (d - d_ramps) / v
        vp = (2 * d * a * b / (a + b)) ** 0.5
        return vp / a + vp / b

    def run_up_deg(self, velocity_deg_s: float, spare_increments: int = 0) -> float:
        """run_up_increments in degrees, before its rounding down to whole increments,
        with spare_increments more room (a planner's margin)."""
        return (velocity_deg_s**2 / (2 * self.acceleration_deg_s2) + velocity_deg_s / 200
                + (RUN_UP_SPARE_INCREMENTS + spare_increments) / float(self.increments_per_degree))


@functools.cache
def eds_kinematics() -> Mapping[int, Kinematics]:
    """Kinematics of the four axes from the defaults of protocol/gonio.eds, which the
    firmware's dictionary is generated from (for planning and costing without a rig)."""
    od = canopen.import_od(str(EDS_PATH), 0x10)

    def default(entry, n: int) -> int:
        return od.get_variable(*entry.of(n)).default

    out = {}
    for n in (1, 2, 3, 4):
        scale = Fraction(default(AXIS_SCALE_INCREMENTS, n), default(AXIS_SCALE_DEGREES, n))
        f = float(scale)
        lo, hi = (default(e, n) for e in AXIS_SOFTWARE_POSITION_LIMIT)
        v_max = default(AXIS_MAX_PROFILE_VELOCITY, n)
        out[n] = Kinematics(scale, v_max / f, default(AXIS_PROFILE_ACCELERATION, n) / f,
                            default(AXIS_PROFILE_DECELERATION, n) / f, (lo / f, hi / f) if lo < hi else None,
                            min(default(AXIS_PROFILE_VELOCITY, n), v_max) / f)
    return MappingProxyType(out)
