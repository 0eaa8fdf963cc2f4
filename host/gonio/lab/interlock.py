"""The host's reaction to the door interlock and the emergency stop (GPIO inputs, lines.py):
at once, quick-stop every axis with one frame (the controlword RPDO of axes.py, so all
four stop at one instant), close the shutter, switch the beacon on; the run pauses until
both are cleared, then resume() enables the axes again and the beacon goes off.

This is the second line of defence.  The firmware's own interlock input (the board's
interlock loop, firmware/app/io.c) closes the shutter by itself and raises EMCY 0x9000,
whatever the host does; it does not stop the axes.  The host adds the axis stop, the
emergency stop (which reaches only the host) and the beacon (docs/hardware.md).
"""
from __future__ import annotations

import dataclasses
import threading

from ..driver.acquisition import set_shutter
from ..driver.axes import all_axes
from ..od_names import AXIS_CONTROLWORD, AXIS_TARGET_POSITION
from .lines import LabLines, LineEvent

QUICK_STOP = 0x0002         # CiA 402 controlword: quick stop (transition 11)
GUARDED = ("door_interlock", "emergency_stop")
WHAT = {"door_interlock": "the door is open", "emergency_stop": "the emergency stop is pressed"}


@dataclasses.dataclass(frozen=True)
class Trip:
    role: str
    event_s: float       # the edge's time stamp
    reacted_s: float     # the rig's time when the stop frame and the shutter command had gone out


class InterlockGuard:
    def __init__(self, device, lines: LabLines, rpdo_cob: int | None = None, say=print):
        self.dev, self.lines, self.rpdo_cob, self.say = device, lines, rpdo_cob, say
        self.has_beacon = "beacon" in lines.roles
        self.trips: list[Trip] = []
        self.active: set[str] = set()
        self.cond = threading.Condition()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    # -- state ----------------------------------------------------------------------------------
    @property
    def tripped(self) -> bool:
        with self.cond:
            return bool(self.active)

    def reason(self) -> str:
        with self.cond:
            return " and ".join(WHAT[r] for r in sorted(self.active)) or "clear"

    def check_clear(self) -> None:
        """Before a run: trips on what is asserted already (edges only report changes)."""
        for role in GUARDED:
            if role in self.lines.roles and self.lines.asserted(role):
                self._trip(LineEvent(role, True, self.dev.rig_time_s()))

    # -- the reaction -------------------------------------------------------------------------------
    def _stop_axes(self) -> None:
        if self.rpdo_cob is not None:      # one frame: every axis stops at the same instant
            self.dev.send_frame(self.rpdo_cob, QUICK_STOP.to_bytes(2, "little") * 4)
        else:
            for n in (1, 2, 3, 4):
                self.dev.write(*AXIS_CONTROLWORD.of(n), QUICK_STOP)

    def _trip(self, e: LineEvent) -> None:
        with self.cond:
            first = not self.active
            self.active.add(e.role)
        if first:
            self._stop_axes()
            set_shutter(self.dev, False)
            if self.has_beacon:
                self.lines.set("beacon", True)
            with self.cond:
                self.trips.append(Trip(e.role, e.time_s, self.dev.rig_time_s()))
                self.cond.notify_all()
        self.say(f"run paused: {WHAT[e.role]}; the axes are stopped and the shutter is closed; "
                 f"it resumes when cleared")

    def _clear(self, e: LineEvent) -> None:
        with self.cond:
            self.active.discard(e.role)
            clear = not self.active
            self.cond.notify_all()
        self.say(f"{e.role.replace('_', ' ')} cleared" + ("" if clear else f"; still {self.reason()}"))

    def handle(self, events: list[LineEvent]) -> None:
        for e in events:
            if e.role in GUARDED:
                (self._trip if e.asserted else self._clear)(e)

    def poll(self, timeout_s: float | None = 0.0) -> list[LineEvent]:
        """Reacts to the edges that have come (waiting up to timeout_s wall-clock for one)."""
        if not self.lines.wait(timeout_s):
            return []
        events = self.lines.events()
        self.handle(events)
        return events

    def resume(self) -> None:
        """After the trip is cleared: the axes enabled again, the beacon off.  The
        interrupted sweep is the caller's to measure again."""
        if self.tripped:
            raise RuntimeError(f"cannot resume: {self.reason()}")
        for a in all_axes(self.dev).values():
            a.enable()
            # the firmware keeps the set-point acknowledge of the move the quick stop cut
            # short, so the next new set-point would be ignored: one empty set-point (the
            # target is where the axis stands) hands the profile-position handshake back
            a.write(AXIS_TARGET_POSITION, a.position())
            a.write(AXIS_CONTROLWORD, 0x1F)
            a.write(AXIS_CONTROLWORD, 0x0F)
        if self.has_beacon:
            self.lines.set("beacon", False)

    def wait_reacted(self, count: int = 1, timeout_s: float | None = None) -> bool:
        """Waits (wall clock) until the reaction to the count-th trip has gone out."""
        with self.cond:
            return self.cond.wait_for(lambda: len(self.trips) >= count, timeout_s)

    def wait_cleared(self, timeout_s: float | None = None) -> bool:
        with self.cond:
            return self.cond.wait_for(lambda: not self.active, timeout_s)

    # -- watching in the background ---------------------------------------------------------------------
    def start(self) -> None:
        self.check_clear()
        self._stop.clear()
        self._thread = threading.Thread(target=self._watch, name="gonio-interlock", daemon=True)
        self._thread.start()

    def _watch(self) -> None:
        while not self._stop.is_set():
            self.poll(0.05)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
