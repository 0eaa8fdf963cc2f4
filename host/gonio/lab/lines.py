"""The lab's GPIO lines by role (config.py), through libgpiod's Python bindings: a kernel
chip through gpiod itself, or the simulated lab's chip (chip = "sim"), which the
in-process simulator offers with gpiod's interface as bus.rig.lab.gpio.  Everything above
this module speaks roles and booleans ("door_interlock asserted"), never levels."""
from __future__ import annotations

import dataclasses
import os
from datetime import timedelta

from .config import SAFETY_LINES, LabConfig

SIM_CHIP = "sim"


class LabLinesError(RuntimeError):
    """The lab's lines cannot be reached (no chip, no permission, a line not on the chip)."""


@dataclasses.dataclass(frozen=True)
class LineEvent:
    role: str
    asserted: bool       # after the edge: door open / button pressed / lamp ready
    time_s: float        # the event's time stamp (the rig's time on the simulated lab)


def gpio_module(config: LabConfig, device=None):
    """gpiod, or the simulated lab's stand-in for it when the configuration names "sim"."""
    if config.chip == SIM_CHIP:
        rig = getattr(device, "simulated_rig", None) if device is not None else None
        lab = getattr(rig, "lab", None) if rig is not None else None
        if lab is None:
            raise LabLinesError(f"{config.path}: chip \"sim\" is the simulated lab, which only the in-process "
                                f"simulator has (--bus sim); this bus is not it")
        return lab.gpio
    try:
        import gpiod
    except ImportError as e:   # pinned in requirements.lock; a stripped install may lack it
        raise LabLinesError("the Python bindings of libgpiod (gpiod 2.x) are not installed: pip install gpiod") from e
    if not os.path.exists(config.chip):
        raise LabLinesError(f"{config.path}: no GPIO chip at {config.chip} (gpiodetect lists the chips this "
                            f"computer has; on a machine without GPIO use chip = \"sim\" with --bus sim)")
    if not gpiod.is_gpiochip_device(config.chip):
        raise LabLinesError(f"{config.path}: {config.chip} is not a GPIO character device")
    return gpiod


class LabLines:
    """One request for some of the lab's lines (by role)."""

    def __init__(self, config: LabConfig, roles, device=None, outputs: dict[str, bool] | None = None,
                 consumer: str = "gonio"):
        self.config = config
        gpio = self.gpio = gpio_module(config, device)
        Direction, Edge, Value = gpio.line.Direction, gpio.line.Edge, gpio.line.Value
        outputs = outputs or {}
        missing = [r for r in roles if r not in config.lines]
        if missing:
            raise LabLinesError(f"{config.path}: no line configured for {', '.join(missing)}")
        self.roles = list(roles)
        self._line_of = {r: config.lines[r].line for r in self.roles}
        request = {}
        for r in self.roles:
            c = config.lines[r]
            if c.output and r in outputs:
                s = gpio.LineSettings(direction=Direction.OUTPUT, active_low=c.active_low,
                                      output_value=Value.ACTIVE if outputs[r] else Value.INACTIVE)
            elif c.output:     # read it as it is: requesting it as an input would let the relay drop
                s = gpio.LineSettings(direction=Direction.AS_IS, active_low=c.active_low)
            elif r in SAFETY_LINES:
                s = gpio.LineSettings(direction=Direction.INPUT, active_low=c.active_low, edge_detection=Edge.BOTH,
                                      debounce_period=timedelta(seconds=config.debounce_s))
            else:
                s = gpio.LineSettings(direction=Direction.INPUT, active_low=c.active_low, edge_detection=Edge.BOTH)
            request[c.line] = s
        try:
            self.request = gpio.request_lines(config.chip, config=request, consumer=consumer)
        except PermissionError as e:
            raise LabLinesError(f"no permission to use {config.chip}: add the user to the group that owns it "
                                f"(e.g. gpio) or install the udev rule of docs/hardware.md") from e
        except (OSError, ValueError) as e:
            raise LabLinesError(f"{config.path}: requesting lines {sorted(map(str, request))} on {config.chip} "
                                f"failed: {e}") from e
        self._role_of_offset = dict(zip(self.request.offsets, self.roles))
        self._Value = Value

    def close(self) -> None:
        self.request.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def asserted(self, role: str) -> bool:
        return self.request.get_value(self._line_of[role]) == self._Value.ACTIVE

    def set(self, role: str, on: bool) -> None:
        self.request.set_value(self._line_of[role], self._Value.ACTIVE if on else self._Value.INACTIVE)

    def wait(self, timeout_s: float | None) -> bool:
        """True when edge events are ready (within timeout_s of wall-clock time)."""
        return self.request.wait_edge_events(timeout_s)

    def events(self) -> list[LineEvent]:
        out = []
        for e in self.request.read_edge_events():
            rising = e.event_type == e.Type.RISING_EDGE
            out.append(LineEvent(self._role_of_offset[e.line_offset], rising, e.timestamp_ns * 1e-9))
        return out
