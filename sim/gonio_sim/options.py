"""Options of the physical rig, as they arrive from can.Bus(...) keyword arguments or a
URI query (`sim?sample=aerogel&seed=3&ideal=1`): converted from strings, checked, and
rejected by name when unknown."""
from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class Option:
    kind: type
    default: object
    lo: float | None = None
    hi: float | None = None
    doc: str = ""


OPTIONS: dict[str, Option] = {
    "seed": Option(int, 0, 0, 2**63 - 1, "seed of every random stream (noise, offsets, gains, lamp)"),
    "ideal": Option(bool, False, doc="noise-free, drift-free, nominal gains and time constants, no offsets"),
    "beam_diameter_mm": Option(float, 10.0, 5.0, 25.0, "1/e^2 diameter of the Gaussian beam"),
    "misalign_az_deg": Option(float, 0.0, -0.3, 0.3, "detector azimuth zero offset (true minus motor)"),
    "misalign_el_deg": Option(float, 0.0, -0.3, 0.3, "detector elevation zero offset (true minus motor)"),
    "tilt_deg": Option(float, 0.0, -0.3, 0.3, "tilt of the sample normal against the rotation axis"),
    "tilt_azimuth_deg": Option(float, 0.0, -360.0, 360.0, "sample-frame azimuth toward which the normal tilts"),
    "lamp_drift_pct": Option(float, 2.0, 0.0, 10.0, "bound of the lamp's slow drift"),
    "arc_jump_interval_s": Option(float, 300.0, 1.0, 1e7, "mean time between arc jumps"),
    "arc_jump_pct": Option(float, 1.0, 0.0, 5.0, "rms power change of an arc jump"),
    "flicker_pct": Option(float, 0.05, 0.0, 1.0, "rms lamp flicker per conversion"),
    "lag": Option(bool, True, doc="amplifier bandwidth (0: no lag, for tests of the static transfer)"),
}

_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


def _convert(name: str, value, opt: Option):
    if opt.kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value)
        if isinstance(value, str) and value.strip().lower() in _TRUE | _FALSE:
            return value.strip().lower() in _TRUE
        raise ValueError(f"option {name}={value!r}: expected a boolean (1/0, true/false, yes/no, on/off)")
    if opt.kind is int:
        if isinstance(value, bool):
            raise ValueError(f"option {name}={value!r}: expected an integer")
        try:
            out = int(value) if not isinstance(value, float) or value.is_integer() else None
        except (TypeError, ValueError):
            out = None
        if out is None:
            raise ValueError(f"option {name}={value!r}: expected an integer")
    else:
        try:
            out = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"option {name}={value!r}: expected a number") from None
        if not math.isfinite(out):
            raise ValueError(f"option {name}={value!r}: expected a finite number")
    if (opt.lo is not None and out < opt.lo) or (opt.hi is not None and out > opt.hi):
        raise ValueError(f"option {name}={value!r}: expected {opt.lo:g}..{opt.hi:g}")
    return out


def parse(options: dict) -> dict:
    """Checked, converted options with defaults filled in."""
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise ValueError(f"unknown gonio_sim option(s) {unknown}; the physical rig accepts sample, node_id, "
                         f"bitrate and {sorted(OPTIONS)}")
    out = {k: o.default for k, o in OPTIONS.items()}
    for k, v in options.items():
        out[k] = _convert(k, v, OPTIONS[k])
    return out
