"""The order in which a plan's sweeps run: least positioning time between them.

Sweep time does not depend on the order; the moves between sweeps do.  The executor
positions the standing detector axis and brings the swept axis to the run-up point at
once, each at its positioning speed (plan.estimate_cost), so the cost of going from
one sweep to the next is the longer of those two moves.  Each sweep may run either way
(reversing it makes rasters serpentine: the next line starts where the last one ended)
and, near the seam, from either side of azimuth 180 (sweeps given as alternatives).

Greedy nearest neighbour, one side of the seam at a time: crossing the seam is a move
of about 360 deg, so all sweeps that can run on the side the detector is on go first,
then the rest; both orders of the sides are tried and the cheaper one kept.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .detector_space import detector_kinematics, planned_run_up_deg, travel_middle_deg
from .plan import Sweep


def move_time_s(distance_deg, velocity_deg_s, accel_deg_s2):
    """Trapezoidal (or triangular) move time, vectorised (braking as fast as it
    accelerates); as driver.kinematics.Kinematics."""
    d = np.abs(np.asarray(distance_deg, dtype=float))
    v, a = velocity_deg_s, accel_deg_s2
    ramps = v * v / a
    full = v / a * 2 + (d - ramps) / v
    tri = 2 * np.sqrt(np.maximum(d, 0.0) / a)
    return np.where(d == 0, 0.0, np.where(d >= ramps, full, tri))


@dataclasses.dataclass(frozen=True)
class _Options:
    """Every way of running the candidate sweeps: index, reversed?, and the end points."""

    cand: np.ndarray
    sweep: list
    axis: np.ndarray
    fixed_deg: np.ndarray       # the standing detector axis' angle
    start_deg: np.ndarray       # the swept axis at the run-up point
    end_deg: np.ndarray         # ... and after the run-out
    side: np.ndarray            # +1 / -1: the side of the seam the azimuth is on
    fixed_motion: np.ndarray    # (velocity, acceleration) of the standing axis' positioning
    swept_motion: np.ndarray    # ... and of the swept axis'


def positioning_motion(axis: int) -> tuple[float, float]:
    """(velocity, acceleration) of a detector axis' positioning moves (profile velocity,
    0x6081, at most its maximum)."""
    k = detector_kinematics(axis)
    return min(k.profile_velocity_deg_s or k.max_velocity_deg_s, k.max_velocity_deg_s), k.acceleration_deg_s2


def _options(candidates: list[list[Sweep]]) -> _Options:
    cand, sweeps, axis, fixed, start, end, side, fixed_motion, swept_motion = [], [], [], [], [], [], [], [], []
    middle = travel_middle_deg()
    for i, alts in enumerate(candidates):
        for s in alts:
            for rev in (False, True):
                t = dataclasses.replace(s, start_deg=s.end_deg, end_deg=s.start_deg) if rev else s
                sign = 1.0 if t.end_deg > t.start_deg else -1.0
                r = planned_run_up_deg(t.velocity_deg_s, t.axis)
                other = 3 if t.axis == 4 else 4
                cand.append(i)
                sweeps.append(t)
                axis.append(t.axis)
                fixed.append(t.fixed[other])
                start.append(t.start_deg - sign * r)
                end.append(t.end_deg + sign * r)
                az = t.fixed[3] if t.axis == 4 else 0.5 * (t.start_deg + t.end_deg)
                side.append(1 if az >= middle else -1)
                fixed_motion.append(positioning_motion(other))
                swept_motion.append(positioning_motion(t.axis))
    return _Options(np.array(cand), sweeps, np.array(axis), np.array(fixed), np.array(start), np.array(end),
                    np.array(side), np.array(fixed_motion).reshape(-1, 2), np.array(swept_motion).reshape(-1, 2))


def _cost(o: _Options, az_deg: float, el_deg: float, idx: np.ndarray) -> np.ndarray:
    """Positioning time from the detector at (az, el) to the start of each option in idx."""
    is_e = o.axis[idx] == 4
    here_fixed = np.where(is_e, az_deg, el_deg)
    here_swept = np.where(is_e, el_deg, az_deg)
    fm, sm = o.fixed_motion[idx], o.swept_motion[idx]
    return np.maximum(move_time_s(o.fixed_deg[idx] - here_fixed, fm[:, 0], fm[:, 1]),
                      move_time_s(o.start_deg[idx] - here_swept, sm[:, 0], sm[:, 1]))


def _greedy(o: _Options, n_cand: int, az: float, el: float, sides: tuple[int, ...]):
    done = np.zeros(n_cand, dtype=bool)
    order, total = [], 0.0
    for side in sides:
        while True:
            idx = np.flatnonzero(~done[o.cand] & (o.side == side))
            if len(idx) == 0:
                break
            c = _cost(o, az, el, idx)
            k = idx[int(np.argmin(c))]
            total += float(c.min())
            order.append(k)
            done[o.cand[k]] = True
            if o.axis[k] == 4:
                az, el = o.fixed_deg[k], o.end_deg[k]
            else:
                az, el = o.end_deg[k], o.fixed_deg[k]
    return order, total, done


def order_sweeps(candidates: list[list[Sweep]], start_az_deg: float, start_el_deg: float) -> list[Sweep]:
    """One sweep per candidate (a list of equivalent alternatives), in the order and
    direction that keeps the positioning time short."""
    if not candidates:
        return []
    o = _options(candidates)
    best = None
    for sides in ((1, -1), (-1, 1)):
        order, total, done = _greedy(o, len(candidates), start_az_deg, start_el_deg, sides)
        if not done.all():
            raise ValueError("route: a sweep is on neither side of the seam")
        if best is None or total < best[1]:
            best = (order, total)
    return [o.sweep[k] for k in best[0]]


def end_position_deg(sweeps: list[Sweep], default: tuple[float, float]) -> tuple[float, float]:
    """(azimuth, elevation) of the detector after the last sweep (after its run-out)."""
    if not sweeps:
        return default
    s = sweeps[-1]
    sign = 1.0 if s.end_deg > s.start_deg else -1.0
    r = planned_run_up_deg(s.velocity_deg_s, s.axis)
    if s.axis == 4:
        return s.fixed[3], s.end_deg + sign * r
    return s.end_deg + sign * r, s.fixed[4]
