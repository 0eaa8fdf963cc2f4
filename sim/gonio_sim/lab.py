"""The lab around the simulated rig: door, emergency stop, lamp relay, lamp-ready and
beacon, wired to a GPIO chip of the host computer (lab_gpio.py offers that chip with
gpiod's interface).

Wiring modelled (docs/hardware.md): the door contact and the emergency-stop button are
normally-closed contacts to ground with a pull-up on the GPIO line, so the line reads high
(1) when the door is open, the button pressed or the wire broken; lamp-ready is high when
the lamp's supply reports the arc struck; the relay and the beacon are on at 1.  The door
contact is also in the board's own interlock loop (door_in_board_loop), so the firmware
sees it at the same instant; the emergency stop reaches only the host.

Every change of an input is a time-stamped event in the rig's virtual time, possibly with
contact bounce; the chip resolves the line's value lazily at the rig's present instant.
The host finds the lab as bus.rig.lab and its chip as bus.rig.lab.gpio (it never imports
gonio_sim).
"""
from __future__ import annotations

import bisect
import threading

from .lamp_supply import LampSupply

LINES = ("LAMP_RELAY", "LAMP_READY", "DOOR", "ESTOP", "BEACON")   # offsets 0..4 of the chip
OUTPUTS = ("LAMP_RELAY", "BEACON")
BOUNCE_TOGGLES = 5   # a bouncing contact toggles this many times before it rests


class InputLine:
    """One contact's level over virtual time: (t_us, level) changes in time order."""

    def __init__(self, level: int):
        self.initial = level
        self.changes: list[tuple[int, int]] = []

    def add(self, t_us: int, level: int, bounce_us: int = 0) -> None:
        """The contact goes to `level` at t_us, bouncing for bounce_us before it rests."""
        steps = [t_us + bounce_us * k // BOUNCE_TOGGLES for k in range(BOUNCE_TOGGLES)] if bounce_us else []
        for k, t in enumerate(steps):   # odd number of toggles ending on level
            self._insert(t, level if k % 2 == 0 else 1 - level)
        self._insert(t_us + bounce_us, level)

    def _insert(self, t_us: int, level: int) -> None:
        bisect.insort(self.changes, (int(t_us), int(level)))

    def level(self, t_us: int) -> int:
        i = bisect.bisect_right(self.changes, (int(t_us), 2))
        return self.changes[i - 1][1] if i else self.initial


class Lab:
    def __init__(self, rig, door_in_board_loop: bool = True):
        self.rig = rig
        self.lock = threading.Lock()
        self.door_in_board_loop = door_in_board_loop
        self.supply = LampSupply()
        if hasattr(rig.plant, "lamp_supply"):   # a plant with a lamp takes its power from the supply
            rig.plant.lamp_supply = self.supply
        self.inputs = {"DOOR": InputLine(0), "ESTOP": InputLine(0)}
        self.outputs = {"LAMP_RELAY": 1, "BEACON": 0}   # the lamp starts on and warm (lamp_supply.py)
        self.output_log: list[tuple[int, str, int]] = []   # (virtual us, line, level) of every output change
        self._gpio = None

    @property
    def gpio(self):
        """The host computer's GPIO chip with gpiod's interface (lab_gpio.LabGpio)."""
        if self._gpio is None:
            from .lab_gpio import LabGpio
            self._gpio = LabGpio(self)
        return self._gpio

    def now_us(self) -> int:
        return self.rig.now_us

    # -- the lines as the chip sees them (physical levels) ---------------------------------
    def input_changes(self, name: str, t_us: int) -> tuple[int, list[tuple[int, int]]]:
        """(initial level, changes up to t_us) of an input line."""
        if name == "LAMP_READY":
            return 1, self._lamp_ready_changes(t_us)   # the lamp starts on and warm
        line = self.inputs[name]
        with self.lock:
            return line.initial, [c for c in line.changes if c[0] <= t_us]

    def _lamp_ready_changes(self, t_us: int) -> list[tuple[int, int]]:
        with self.lock:
            return [(t, v) for t, v in self._ready_log if t <= t_us]

    @property
    def _ready_log(self) -> list[tuple[int, int]]:
        log, level = [], 1   # ready since long ago
        for t, name, v in self.output_log:
            if name != "LAMP_RELAY":
                continue
            if v and not level:
                log.append((t + self.supply.strike_us, 1))
                level = 1
            elif not v and level:
                log.append((t, 0))
                level = 0
        return log

    def set_output(self, name: str, level: int) -> None:
        """The host drives an output line to `level` now."""
        t = self.now_us()
        with self.lock:
            if self.outputs[name] == level:
                return
            self.outputs[name] = level
            self.output_log.append((t, name, level))
        if name == "LAMP_RELAY":
            self.supply.switch(bool(level), t)
            if level:
                self.rig.schedule_fault("lamp_ready", at_s=self.supply.ready_at_us() / 1e6, ready=True)
            else:
                self.rig.set_inputs(lamp_ready=False)

    # -- what happens in the room ---------------------------------------------------------------
    def _contact(self, name: str, level: int, at_s: float | None, bounce_ms: float) -> int:
        t = self.now_us() if at_s is None else round(at_s * 1e6)
        bounce_us = round(bounce_ms * 1e3)
        with self.lock:
            self.inputs[name].add(t, level, bounce_us)
        return t + bounce_us

    def open_door(self, at_s: float | None = None, bounce_ms: float = 0.0) -> None:
        t = self._contact("DOOR", 1, at_s, bounce_ms)
        if self.door_in_board_loop:
            self.rig.schedule_fault("interlock", at_s=t / 1e6, closed=False)

    def close_door(self, at_s: float | None = None, bounce_ms: float = 0.0) -> None:
        t = self._contact("DOOR", 0, at_s, bounce_ms)
        if self.door_in_board_loop:
            self.rig.schedule_fault("interlock", at_s=t / 1e6, closed=True)

    def press_estop(self, at_s: float | None = None, bounce_ms: float = 0.0) -> None:
        self._contact("ESTOP", 1, at_s, bounce_ms)

    def release_estop(self, at_s: float | None = None, bounce_ms: float = 0.0) -> None:
        self._contact("ESTOP", 0, at_s, bounce_ms)
