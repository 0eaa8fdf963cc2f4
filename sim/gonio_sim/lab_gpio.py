"""The lab's GPIO chip (lab.py) with the interface of libgpiod's Python bindings 2.x:
LabGpio.request_lines(path, config, consumer=...) -> a request with get_value,
set_value, get_values, set_values, wait_edge_events, read_edge_events, release, as
gpiod.request_lines gives for a kernel chip.  It takes gpiod's own LineSettings and
returns gpiod's own Value and EdgeEvent objects, so host code written against gpiod runs
on it unchanged.

What the kernel does and this chip imitates: line lookup by name or offset, active-low
inversion of values and of edge types, software debounce (an edge is reported once the
line has been stable for the debounce period, time-stamped then), edge detection per
line.  Time is the rig's virtual clock: event time stamps are rig time in ns.  What it
does not imitate: bias, drive, the event buffer's overflow, file descriptors.
"""
from __future__ import annotations

import time
from datetime import timedelta

import gpiod
from gpiod.line import Direction, Edge, Value

from .lab import LINES, OUTPUTS

CHIP_PATH = "sim"        # the path a rig configuration names for this chip
POLL_S = 0.001           # how often a waiting request looks at the rig's clock (wall time)


def debounced(initial: int, changes: list[tuple[int, int]], period_us: int, now_us: int) -> list[tuple[int, int]]:
    """The transitions (t_us, level) a debounced line reports up to now_us: a level counts
    once it has held for period_us; it is reported at that instant."""
    out, level = [], initial
    for i, (t, v) in enumerate(changes):
        settle = t + period_us
        nxt = changes[i + 1][0] if i + 1 < len(changes) else None
        if settle > now_us or (nxt is not None and nxt < settle and period_us > 0):
            continue
        if v != level:
            out.append((settle, v))
            level = v
    return out


class LabLineRequest:
    def __init__(self, lab, offsets: dict[int, gpiod.LineSettings], names: list, consumer: str | None):
        self._lab, self._settings, self._names, self.consumer = lab, offsets, names, consumer
        self._delivered = {o: 0 for o in offsets}
        self._seq = 0
        self._line_seq = {o: 0 for o in offsets}
        self._released = False
        self._since_us = lab.now_us()   # as in the kernel: a request sees only edges after it is made
        for o, s in offsets.items():
            if s.direction == Direction.OUTPUT:
                self.set_value(o, s.output_value)

    # -- gpiod.LineRequest -------------------------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()

    def release(self) -> None:
        self._released = True

    def _check(self) -> None:
        if self._released:
            raise gpiod.RequestReleasedError()

    def _offset(self, line: int | str) -> int:
        o = LINES.index(line) if isinstance(line, str) and line in LINES else line
        if o not in self._settings:
            raise ValueError(f"line {line!r} is not part of this request")
        return o

    @property
    def offsets(self) -> list[int]:
        return list(self._settings)

    @property
    def lines(self) -> list:
        return list(self._names)

    @property
    def chip_name(self) -> str:
        return "gonio-sim-lab"

    @property
    def num_lines(self) -> int:
        return len(self._settings)

    def get_value(self, line: int | str) -> Value:
        self._check()
        o = self._offset(line)
        name, s = LINES[o], self._settings[o]
        if name in OUTPUTS:
            level = self._lab.outputs[name]
        else:
            now = self._lab.now_us()
            initial, changes = self._lab.input_changes(name, now)
            moves = debounced(initial, changes, _us(s.debounce_period), now)
            level = moves[-1][1] if moves else initial
        return Value(level ^ int(s.active_low))

    def get_values(self, lines=None) -> list[Value]:
        return [self.get_value(x) for x in (lines if lines is not None else self.offsets)]

    def set_value(self, line: int | str, value: Value) -> None:
        self._check()
        o = self._offset(line)
        if self._settings[o].direction != Direction.OUTPUT:
            raise PermissionError(f"line {LINES[o]} is requested as an input")
        self._lab.set_output(LINES[o], Value(value).value ^ int(self._settings[o].active_low))

    def set_values(self, values: dict) -> None:
        for line, v in values.items():
            self.set_value(line, v)

    def _pending(self) -> list[tuple[int, int, int]]:
        """Undelivered edges (t_us, offset, logical level) up to now, in time order."""
        now = self._lab.now_us()
        out = []
        for o, s in self._settings.items():
            if s.edge_detection == Edge.NONE or LINES[o] in OUTPUTS:
                continue
            initial, changes = self._lab.input_changes(LINES[o], now)
            for k, (t, v) in enumerate(debounced(initial, changes, _us(s.debounce_period), now)):
                if k < self._delivered[o] or t < self._since_us:
                    continue
                logical = v ^ int(s.active_low)
                if (s.edge_detection == Edge.BOTH or (s.edge_detection == Edge.RISING) == bool(logical)):
                    out.append((t, o, logical, k))
                else:
                    self._delivered[o] = k + 1
        return sorted(out)

    def wait_edge_events(self, timeout: timedelta | float | None = None) -> bool:
        self._check()
        wait_s = timeout.total_seconds() if isinstance(timeout, timedelta) else timeout
        end = None if wait_s is None else time.monotonic() + wait_s
        while True:
            if self._pending():
                return True
            if end is not None and time.monotonic() >= end:
                return False
            time.sleep(POLL_S)

    def read_edge_events(self, max_events: int | None = None) -> list[gpiod.EdgeEvent]:
        self._check()
        events = []
        for t, o, logical, k in self._pending()[:max_events]:
            self._delivered[o] = k + 1
            self._seq += 1
            self._line_seq[o] += 1
            kind = gpiod.EdgeEvent.Type.RISING_EDGE if logical else gpiod.EdgeEvent.Type.FALLING_EDGE
            events.append(gpiod.EdgeEvent(kind.value, t * 1000, o, self._seq, self._line_seq[o]))
        return events


def _us(period: timedelta) -> int:
    return round(period.total_seconds() * 1e6)


class LabGpio:
    """Stands in for the gpiod module where the host asks for a chip: request_lines and the
    types the host builds its request from."""
    LineSettings = gpiod.LineSettings
    EdgeEvent = gpiod.EdgeEvent
    line = gpiod.line

    def __init__(self, lab):
        self.lab = lab

    def request_lines(self, path: str, config: dict, consumer: str | None = None, event_buffer_size=None,
                      output_values: dict | None = None) -> LabLineRequest:
        if path != CHIP_PATH:
            raise FileNotFoundError(f"{path}: the simulated lab has only the chip {CHIP_PATH!r}")
        offsets, names = {}, []
        for key, settings in config.items():
            for line in (key if isinstance(key, tuple) else (key,)):
                if isinstance(line, str):
                    if line not in LINES:
                        raise ValueError(f"line name {line!r} not found on chip {CHIP_PATH!r} "
                                         f"(lines: {', '.join(LINES)})")
                    o = LINES.index(line)
                else:
                    if not 0 <= int(line) < len(LINES):
                        raise ValueError(f"offset {line} out of range on chip {CHIP_PATH!r} (0..{len(LINES) - 1})")
                    o = int(line)
                s = settings or gpiod.LineSettings()
                if output_values and line in output_values:
                    s = gpiod.LineSettings(**{**s.__dict__, "output_value": output_values[line]})
                # an input cannot be driven; an output may be read AS_IS (its relay keeps its state)
                if s.direction == Direction.OUTPUT and LINES[o] not in OUTPUTS:
                    raise ValueError(f"line {LINES[o]} of the simulated lab is an input: it cannot be driven")
                if s.direction == Direction.INPUT and LINES[o] in OUTPUTS:
                    raise ValueError(f"line {LINES[o]} of the simulated lab drives a relay: request it as an "
                                     f"output, or AS_IS to read it")
                offsets[o] = s
                names.append(line)
        return LabLineRequest(self.lab, offsets, names, consumer)
