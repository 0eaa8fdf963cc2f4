"""Four-axis CiA 402 control, alongside canopen's single-axis BaseNode402.

Every command is given at rest and every wait is on TPDO 3 (the statuswords on
change), never on polling in the middle of a motion, so a simulated rig gives the same
result whatever the machine's speed.  The profile-position handshake drops bit 4 before
it raises it; the motion has ended when the statusword shows set-point acknowledge and
target reached together.
"""
from __future__ import annotations

from fractions import Fraction

from ..od_names import (AXIS_CONTROLWORD, AXIS_ERROR_CODE, AXIS_HOMING_METHOD, AXIS_MAX_PROFILE_VELOCITY,
                        AXIS_MODES_OF_OPERATION, AXIS_MODES_OF_OPERATION_DISPLAY, AXIS_POSITION_ACTUAL_VALUE,
                        AXIS_PROFILE_ACCELERATION, AXIS_PROFILE_DECELERATION, AXIS_PROFILE_VELOCITY,
                        AXIS_SOFTWARE_POSITION_LIMIT, AXIS_STATUSWORD, AXIS_TARGET_POSITION, NumberedEntry,
                        RPDO_COMMUNICATION_PARAMETER_COB_ID_USED_BY_RPDO, RPDO_MAPPING_PARAMETER_HIGHEST_SUB)
from .device import Device, DeviceError, ReportLost, TransientDeviceError
from .kinematics import Kinematics

AXIS_NAMES = {1: "sample rotation", 2: "sample swivel", 3: "detector azimuth", 4: "detector elevation"}
MODE_PP, MODE_PV, MODE_HM = 1, 3, 6
# A move's end is one statusword frame (TPDO 3), which a burst of lost frames may take:
# once the rig time (of the frames that do arrive) is this far past the command, longer
# than any move of the rig takes, the host reads the statusword by SDO instead
MOVE_REPORT_LATE_S = 60.0


class Axis:
    def __init__(self, device: Device, n: int):
        self.dev, self.n = device, n
        self.name = AXIS_NAMES[n]
        self.scale = device.scales[n]

    # -- this axis's entries of the per-axis objects (AXIS_* of od_names) ----------------
    def read(self, e: NumberedEntry):
        return self.dev.read(*e.of(self.n))

    def write(self, e: NumberedEntry, value) -> None:
        self.dev.write(*e.of(self.n), value)

    # -- units ---------------------------------------------------------------------------
    def to_increments(self, deg: float) -> int:
        return round(Fraction(deg).limit_denominator(10**9) * self.scale)

    def to_degrees(self, inc) -> float:
        return float(inc) / float(self.scale)

    def kinematics(self) -> Kinematics:
        r = self.read
        lo, hi = (r(e) for e in AXIS_SOFTWARE_POSITION_LIMIT)
        f = float(self.scale)
        return Kinematics(self.scale, r(AXIS_MAX_PROFILE_VELOCITY) / f, r(AXIS_PROFILE_ACCELERATION) / f,
                          r(AXIS_PROFILE_DECELERATION) / f, (lo / f, hi / f) if lo < hi else None,
                          min(r(AXIS_PROFILE_VELOCITY), r(AXIS_MAX_PROFILE_VELOCITY)) / f)

    # -- state ----------------------------------------------------------------------------
    def statusword(self) -> int:
        return self.read(AXIS_STATUSWORD)

    def position(self) -> int:
        return self.read(AXIS_POSITION_ACTUAL_VALUE)

    def position_deg(self) -> float:
        return self.to_degrees(self.position())

    def homed(self) -> bool:
        return bool(self.statusword() & 0x4000)

    def _history_len(self) -> int:
        with self.dev.listener.cond:
            return len(self.dev.listener.statuswords)

    def _wait_sw(self, start: int, mask: int, value: int, timeout_s: float, what: str,
                 late_s: float | None = None) -> int:
        """The first statusword since history index `start` with (sw & mask) == value;
        with late_s, once the rig time is that far past the call without it, the
        statusword read by SDO (its report lost), TransientDeviceError if it is not so."""
        L = self.dev.listener
        late = None if late_s is None else self.dev.rig_time_s() + late_s

        def seen():
            for sw in L.statuswords[start:]:
                if sw[self.n - 1] & mask == value:
                    return sw[self.n - 1] | 0x10000  # non-zero even for a zero statusword
            return -1 if late is not None and L.last_timestamp > late else 0
        try:
            got = L.wait(seen, timeout_s, f"axis {self.n} ({self.name}) {what}")
        except ReportLost:
            if late is None:
                raise
            got = -1
        if got != -1:
            return got & 0xFFFF
        self.dev.check_health(f"axis {self.n} ({self.name}) {what}")   # a silent device is said as such
        sw = self.statusword()
        if sw & mask != value:
            raise TransientDeviceError(f"axis {self.n} ({self.name}): {what} was not reported and the statusword "
                                       f"reads 0x{sw:04X}")
        return sw

    # -- commands -----------------------------------------------------------------------------
    def enable(self) -> None:
        sw = self.statusword()
        if sw & 0x4F == 0x08:
            raise DeviceError(f"axis {self.n} ({self.name}) is in FAULT (error 0x{self.read(AXIS_ERROR_CODE):04X}); "
                              f"reset the fault first")
        if sw & 0x6F == 0x27:
            return
        for cw in (0x06, 0x07, 0x0F):  # shutdown, switch on, enable operation
            self.write(AXIS_CONTROLWORD, cw)
        sw = self.statusword()
        if sw & 0x6F != 0x27:
            raise DeviceError(f"axis {self.n} ({self.name}) did not reach OPERATION ENABLED (statusword 0x{sw:04X})")

    def fault_reset(self) -> None:
        self.write(AXIS_CONTROLWORD, 0x00)
        self.write(AXIS_CONTROLWORD, 0x80)
        if self.statusword() & 0x4F == 0x08:
            raise DeviceError(f"axis {self.n} ({self.name}) stays in FAULT after a fault reset")

    def set_mode(self, mode: int) -> None:
        if self.read(AXIS_MODES_OF_OPERATION_DISPLAY) != mode:
            self.write(AXIS_MODES_OF_OPERATION, mode)

    def home(self, method: int | None = None, timeout_s: float = 120.0) -> int:
        """Homes the axis (method from 0x6098 unless given); returns the position after it."""
        if method is not None:
            self.write(AXIS_HOMING_METHOD, method)
        self.set_mode(MODE_HM)
        self.write(AXIS_CONTROLWORD, 0x0F)
        start = self._history_len()
        self.write(AXIS_CONTROLWORD, 0x1F)
        sw = self._wait_sw(start, 0x3400, 0x1400, timeout_s, "homing attained", MOVE_REPORT_LATE_S)
        self.set_mode(MODE_PP)
        if not sw & 0x1000:
            raise DeviceError(f"axis {self.n} ({self.name}) homing failed (statusword 0x{sw:04X})")
        return self.position()

    def move_to(self, target: int, timeout_s: float = 120.0) -> int:
        """Profile-position move to `target` increments; returns the position actual."""
        self.set_mode(MODE_PP)
        self.write(AXIS_TARGET_POSITION, int(target))
        self.write(AXIS_CONTROLWORD, 0x0F)
        start = self._history_len()
        self.write(AXIS_CONTROLWORD, 0x1F)
        self._wait_sw(start, 0x1400, 0x1400, timeout_s, f"the end of the move to {target}", MOVE_REPORT_LATE_S)
        pos = self.position()
        lo, hi = (self.read(e) for e in AXIS_SOFTWARE_POSITION_LIMIT)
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
    cob = 0x200 + 0x100 * (CONTROLWORD_RPDO - 1) + device.node_id
    cob_entry = RPDO_COMMUNICATION_PARAMETER_COB_ID_USED_BY_RPDO.of(CONTROLWORD_RPDO)
    mapping = RPDO_MAPPING_PARAMETER_HIGHEST_SUB.of(CONTROLWORD_RPDO)   # sub 0 the count, 1.. the entries
    device.write(*cob_entry, 0x80000000 | cob)        # invalid while the mapping changes
    device.write(*mapping, 0)
    for n in (1, 2, 3, 4):
        cw = AXIS_CONTROLWORD.of(n)
        device.write(mapping.index, n, (cw.index << 16) | (cw.sub << 8) | 16)
    device.write(*mapping, 4)
    device.write(*cob_entry, cob)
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
        a.write(AXIS_TARGET_POSITION, t)
        a.write(AXIS_CONTROLWORD, 0x0F)
    words = [dev.read(*AXIS_CONTROLWORD.of(n)) for n in (1, 2, 3, 4)]
    for a in moving:
        words[a.n - 1] = 0x1F
    start = next(iter(moving))._history_len()
    dev.send_frame(rpdo_cob, b"".join(w.to_bytes(2, "little") for w in words))
    for a, t in moving.items():
        a._wait_sw(start, 0x1400, 0x1400, timeout_s, f"the end of the move to {t}", MOVE_REPORT_LATE_S)
        pos = a.position()
        if pos != t:
            raise DeviceError(f"axis {a.n} ({a.name}) stopped at {pos}, not at its target {t} "
                              f"(statusword 0x{a.statusword():04X})")


def all_axes(device: Device) -> dict[int, Axis]:
    return {n: Axis(device, n) for n in (1, 2, 3, 4)}
