"""The rig configuration file: which GPIO chip and lines the lab is wired to, and the
lamp's warm-up criterion (docs/hardware.md).

    [gpio]
    chip = "/dev/gpiochip0"        # or "sim": the simulated lab of the in-process simulator
    debounce_ms = 5                # for the door and emergency-stop inputs

    [gpio.lines]                   # a line name (as gpioinfo shows it) or an offset
    lamp_relay     = { line = "GPIO17", active = "high" }   # output: the lamp's power relay
    lamp_ready     = { line = "GPIO27", active = "high" }   # input: the supply's lamp-ready
    door_interlock = { line = "GPIO22", active = "high" }   # input: active = door open
    emergency_stop = { line = "GPIO23", active = "high" }   # input: active = button pressed
    beacon         = { line = "GPIO24", active = "high" }   # output, optional

    [lamp]
    drift_pct_per_min = 0.1        # settled when the reference drifts less than this ...
    window_min = 2.0               # ... over this long
    timeout_min = 20.0             # give up after this long

`active` is the electrical level at which the line's function is asserted (relay on,
lamp ready, door open, button pressed, beacon on).
"""
from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

REQUIRED_LINES = ("lamp_relay", "lamp_ready", "door_interlock", "emergency_stop")
OPTIONAL_LINES = ("beacon",)
OUTPUT_LINES = ("lamp_relay", "beacon")
SAFETY_LINES = ("door_interlock", "emergency_stop")


class LabConfigError(ValueError):
    """A rig configuration file that cannot be used; lists every problem found."""

    def __init__(self, path, problems: list[str]):
        self.path, self.problems = path, problems
        super().__init__(f"{path}: " + "; ".join(problems))


@dataclasses.dataclass(frozen=True)
class LineConfig:
    role: str            # lamp_relay, lamp_ready, door_interlock, emergency_stop, beacon
    line: str | int      # name on the chip, or offset
    active_low: bool

    @property
    def output(self) -> bool:
        return self.role in OUTPUT_LINES


@dataclasses.dataclass(frozen=True)
class WarmupCriterion:
    drift_pct_per_min: float = 0.1
    window_s: float = 120.0
    timeout_s: float = 1200.0


@dataclasses.dataclass(frozen=True)
class LabConfig:
    path: str
    chip: str
    debounce_s: float
    lines: dict[str, LineConfig]
    warmup: WarmupCriterion

    def describe(self) -> list[str]:
        out = [f"chip {self.chip}, debounce {self.debounce_s * 1e3:g} ms"]
        for role in REQUIRED_LINES + OPTIONAL_LINES:
            c = self.lines.get(role)
            out.append(f"{role:15s} " + (f"line {c.line!r}, active {'low' if c.active_low else 'high'}, "
                                         f"{'output' if c.output else 'input'}" if c else "not wired"))
        w = self.warmup
        out.append(f"lamp settled below {w.drift_pct_per_min:g} %/min over {w.window_s / 60:g} min, "
                   f"timeout {w.timeout_s / 60:g} min")
        return out


def _number(table: dict, key: str, default: float, lo: float, hi: float, where: str, problems: list) -> float:
    v = table.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo < v <= hi:
        problems.append(f"{where}.{key} = {v!r}: expected a number in ({lo:g}, {hi:g}]")
        return default
    return float(v)


def _line(role: str, entry, problems: list) -> LineConfig | None:
    where = f"gpio.lines.{role}"
    if isinstance(entry, (str, int)) and not isinstance(entry, bool):
        entry = {"line": entry}
    if not isinstance(entry, dict):
        problems.append(f"{where}: expected a table {{ line = NAME or OFFSET, active = \"high\" or \"low\" }}")
        return None
    unknown = sorted(set(entry) - {"line", "active"})
    if unknown:
        problems.append(f"{where}: unknown key(s) {unknown}; expected line, active")
    line = entry.get("line")
    if isinstance(line, bool) or not (isinstance(line, str) and line.strip() or isinstance(line, int) and line >= 0):
        problems.append(f"{where}.line = {line!r}: expected a line name (e.g. \"GPIO17\") or an offset >= 0")
        return None
    active = entry.get("active", "high")
    if active not in ("high", "low"):
        problems.append(f"{where}.active = {active!r}: expected \"high\" or \"low\"")
        return None
    return LineConfig(role, line, active == "low")


def parse_lab_config(text: str, path: str = "<config>") -> LabConfig:
    """The configuration in `text`; LabConfigError naming every problem at once."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise LabConfigError(path, [f"not valid TOML ({e})"]) from e
    problems: list[str] = []
    gpio = doc.get("gpio")
    if not isinstance(gpio, dict):
        raise LabConfigError(path, ["no [gpio] table: expected chip = \"/dev/gpiochipN\" (or \"sim\") and "
                                    "[gpio.lines] with " + ", ".join(REQUIRED_LINES)])
    chip = gpio.get("chip")
    if not isinstance(chip, str) or not chip.strip():
        problems.append(f"gpio.chip = {chip!r}: expected a chip path such as \"/dev/gpiochip0\", or \"sim\"")
    debounce_ms = _number(gpio, "debounce_ms", 5.0, -1e-9, 1000.0, "gpio", problems)
    table = gpio.get("lines", {})
    lines: dict[str, LineConfig] = {}
    if not isinstance(table, dict):
        problems.append("gpio.lines: expected a table of lines")
        table = {}
    missing = [r for r in REQUIRED_LINES if r not in table]
    if missing:
        problems.append(f"gpio.lines: missing {', '.join(missing)} (required: {', '.join(REQUIRED_LINES)}; "
                        f"optional: {', '.join(OPTIONAL_LINES)})")
    unknown = sorted(set(table) - set(REQUIRED_LINES) - set(OPTIONAL_LINES))
    if unknown:
        problems.append(f"gpio.lines: unknown line role(s) {unknown}; expected "
                        f"{', '.join(REQUIRED_LINES + OPTIONAL_LINES)}")
    for role in REQUIRED_LINES + OPTIONAL_LINES:
        if role in table:
            c = _line(role, table[role], problems)
            if c is not None:
                lines[role] = c
    seen: dict = {}
    for c in lines.values():
        if c.line in seen:
            problems.append(f"gpio.lines: {seen[c.line]} and {c.role} are both on line {c.line!r}")
        seen[c.line] = c.role
    lamp = doc.get("lamp", {})
    if not isinstance(lamp, dict):
        problems.append("lamp: expected a table")
        lamp = {}
    warmup = WarmupCriterion(_number(lamp, "drift_pct_per_min", 0.1, 0.0, 100.0, "lamp", problems),
                             60.0 * _number(lamp, "window_min", 2.0, 0.0, 600.0, "lamp", problems),
                             60.0 * _number(lamp, "timeout_min", 20.0, 0.0, 6000.0, "lamp", problems))
    if warmup.timeout_s < warmup.window_s:
        problems.append(f"lamp.timeout_min = {warmup.timeout_s / 60:g} is shorter than lamp.window_min = "
                        f"{warmup.window_s / 60:g}: the lamp could never be judged settled")
    if problems:
        raise LabConfigError(path, problems)
    return LabConfig(path, chip.strip(), debounce_ms / 1e3, lines, warmup)


def load_lab_config(path) -> LabConfig:
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise LabConfigError(str(p), [f"cannot read it ({e.strerror or e})"]) from e
    return parse_lab_config(text, str(p))
