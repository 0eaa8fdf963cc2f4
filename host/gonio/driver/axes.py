"""Four-axis CiA 402 control, alongside canopen's single-axis BaseNode402.

Every command is given at rest and every wait is on TPDO 3 (the statuswords on
change), never on polling in the middle of a motion, so a simulated rig gives the same
result whatever the machine's speed.  The profile-position handshake drops bit 4 before
it raises it; the motion has ended when the statusword shows set-point acknowledge and
target reached together.
"""
from __future__ import annotations

import dataclasses
from fractions import Fraction

from .device import Device, DeviceError

AXIS_NAMES = {1: "sample rotation", 2: "sample swivel", 3: "detector azimuth", 4: "detector elevation"}
MODE_PP, MODE_PV, MODE_HM = 1, 3, 6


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


class Axis:
    def __init__(self, device: Device, n: int):
        self.dev, self.n = device, n
        self.name = AXIS_NAMES[n]
        self.base = 0x800 * (n - 1)
        self.scale = device.scales[n]

    def obj(self, local: int) -> int:
        return local + self.base

    # -- units ---------------------------------------------------------------------------
    def to_increments(self, deg: float) -> int:
        return round(Fraction(deg).limit_denominator(10**9) * self.scale)

    def to_degrees(self, inc) -> float:
        return float(inc) / float(self.scale)

    def kinematics(self) -> Kinematics:
        r = self.dev.read
        lo, hi = r(self.obj(0x607D), 1), r(self.obj(0x607D), 2)
        f = float(self.scale)
        return Kinematics(self.scale, r(self.obj(0x607F)) / f, r(self.obj(0x6083)) / f, r(self.obj(0x6084)) / f,
                          (lo / f, hi / f) if lo < hi else None, min(r(self.obj(0x6081)), r(self.obj(0x607F))) / f)

    # -- state ----------------------------------------------------------------------------
    def statusword(self) -> int:
        return self.dev.read(self.obj(0x6041))

    def position(self) -> int:
        return self.dev.read(self.obj(0x6064))

    def position_deg(self) -> float:
        return self.to_degrees(self.position())

    def homed(self) -> bool:
        return bool(self.statusword() & 0x4000)

    def _history_len(self) -> int:
        with self.dev.listener.cond:
            return len(self.dev.listener.statuswords)

    def _wait_sw(self, start: int, mask: int, value: int, timeout_s: float, what: str) -> int:
        L = self.dev.listener

        def seen():
            for sw in L.statuswords[start:]:
                if sw[self.n - 1] & mask == value:
                    return sw[self.n - 1] | 0x10000  # non-zero even for a zero statusword
            return 0
        return L.wait(seen, timeout_s, f"axis {self.n} ({self.name}) {what}") & 0xFFFF

    # -- commands -----------------------------------------------------------------------------
    def enable(self) -> None:
        sw = self.statusword()
        if sw & 0x4F == 0x08:
            raise DeviceError(f"axis {self.n} ({self.name}) is in FAULT (error 0x{self.dev.read(self.obj(0x603F)):04X}); "
                              f"reset the fault first")
        if sw & 0x6F == 0x27:
            return
        for cw in (0x06, 0x07, 0x0F):  # shutdown, switch on, enable operation
            self.dev.write(self.obj(0x6040), 0, cw)
        sw = self.statusword()
        if sw & 0x6F != 0x27:
            raise DeviceError(f"axis {self.n} ({self.name}) did not reach OPERATION ENABLED (statusword 0x{sw:04X})")

    def fault_reset(self) -> None:
        self.dev.write(self.obj(0x6040), 0, 0x00)
        self.dev.write(self.obj(0x6040), 0, 0x80)
        if self.statusword() & 0x4F == 0x08:
            raise DeviceError(f"axis {self.n} ({self.name}) stays in FAULT after a fault reset")

    def set_mode(self, mode: int) -> None:
        if self.dev.read(self.obj(0x6061)) != mode:
            self.dev.write(self.obj(0x6060), 0, mode)

    def home(self, method: int | None = None, timeout_s: float = 120.0) -> int:
        """Homes the axis (method from 0x6098 unless given); returns the position after it."""
        if method is not None:
            self.dev.write(self.obj(0x6098), 0, method)
        self.set_mode(MODE_HM)
        self.dev.write(self.obj(0x6040), 0, 0x0F)
        start = self._history_len()
        self.dev.write(self.obj(0x6040), 0, 0x1F)
        sw = self._wait_sw(start, 0x3400, 0x1400, timeout_s, "homing attained")
        self.set_mode(MODE_PP)
        if not sw & 0x1000:
            raise DeviceError(f"axis {self.n} ({self.name}) homing failed (statusword 0x{sw:04X})")
        return self.position()

    def move_to(self, target: int, timeout_s: float = 120.0) -> int:
        """Profile-position move to `target` increments; returns the position actual."""
        self.set_mode(MODE_PP)
        self.dev.write(self.obj(0x607A), 0, int(target))
        self.dev.write(self.obj(0x6040), 0, 0x0F)
        start = self._history_len()
        self.dev.write(self.obj(0x6040), 0, 0x1F)
        self._wait_sw(start, 0x1400, 0x1400, timeout_s, f"the end of the move to {target}")
        pos = self.position()
        lo, hi = self.dev.read(self.obj(0x607D), 1), self.dev.read(self.obj(0x607D), 2)
        if pos != target and not (lo < hi and not lo <= target <= hi):
            raise DeviceError(f"axis {self.n} ({self.name}) stopped at {pos}, not at its target {target} "
                              f"(statusword 0x{self.statusword():04X})")
        return pos

    def move_to_deg(self, deg: float, timeout_s: float = 120.0) -> float:
        return self.to_degrees(self.move_to(self.to_increments(deg), timeout_s))


CONTROLWORD_RPDO = 1   # RPDO 1 carries the four controlwords: one frame starts every axis


def map_controlword_rpdo(device: Device) -> int:
    """Maps RPDO 1 to the four axes' controlwords (0x6040 + 0x800 (n-1), 16 bits each) and
    returns its COB-ID.  One frame then gives every axis its new set-point at one
    instant, with the rig at rest: on the simulated rig, whose clock runs free while an
    axis moves, a second start sent by SDO would land wherever the simulation had got to
    (docs/simulator.md 7), and a run would not repeat bit for bit."""
    n = CONTROLWORD_RPDO - 1
    cob = 0x200 + 0x100 * n + device.node_id
    device.write(0x1400 + n, 1, 0x80000000 | cob)        # invalid while the mapping changes
    device.write(0x1600 + n, 0, 0)
    for k in range(4):
        device.write(0x1600 + n, k + 1, ((0x6040 + 0x800 * k) << 16) | 16)
    device.write(0x1600 + n, 0, 4)
    device.write(0x1400 + n, 1, cob)
    return cob


def move_together(targets: dict[Axis, int], timeout_s: float = 120.0, rpdo_cob: int | None = None) -> None:
    """Profile-position moves of several axes at once (each at its profile velocity,
    0x6081); returns when every one has reached its target.  Everything is set up at
    rest (mode, target, controlword with bit 4 low), then one RPDO (rpdo_cob, from
    map_controlword_rpdo) raises bit 4 of every moving axis together, the standing axes'
    controlwords as they were; without an RPDO the axes move one after the other."""
    moving = {a: int(t) for a, t in targets.items() if a.position() != int(t)}
    if not moving:
        return
    if rpdo_cob is None or len(moving) == 1:
        for a, t in moving.items():
            a.move_to(t, timeout_s)
        return
    dev = next(iter(moving)).dev
    for a, t in moving.items():
        a.set_mode(MODE_PP)
        dev.write(a.obj(0x607A), 0, t)
        dev.write(a.obj(0x6040), 0, 0x0F)
    words = [dev.read(0x6040 + 0x800 * k) for k in range(4)]
    for a in moving:
        words[a.n - 1] = 0x1F
    start = next(iter(moving))._history_len()
    dev.send_frame(rpdo_cob, b"".join(w.to_bytes(2, "little") for w in words))
    for a, t in moving.items():
        a._wait_sw(start, 0x1400, 0x1400, timeout_s, f"the end of the move to {t}")
        pos = a.position()
        if pos != t:
            raise DeviceError(f"axis {a.n} ({a.name}) stopped at {pos}, not at its target {t} "
                              f"(statusword 0x{a.statusword():04X})")


def run_up_increments(velocity: int, acceleration: int) -> int:
    """The firmware's run-up distance in increments (motion/sweep.c run_up): v^2/(2a),
    5 ms at speed and 16 increments, in its integer arithmetic."""
    return (velocity * velocity) // (2 * acceleration) + velocity // 200 + 16


def all_axes(device: Device) -> dict[int, Axis]:
    return {n: Axis(device, n) for n in (1, 2, 3, 4)}
