"""What the controller reports about itself: identity, inputs, shutter, stream and axes
(`gonio status`), read in one pass over SDO."""
from __future__ import annotations

import dataclasses

from ..od_names import (ACQUISITION_SAMPLE_RATE, AXIS_MODES_OF_OPERATION_DISPLAY, ERROR_REGISTER,
                        INPUTS_INTERLOCK_CLOSED, INPUTS_LAMP_READY, SHUTTER_STATE)
from .acquisition import max_sample_rate_hz
from .axes import all_axes
from .device import Device


def controller_status(dev: Device) -> dict:
    """A JSON-able snapshot of the connected controller; positions in degrees."""
    axes = {n: {"name": a.name, "statusword": a.statusword(), "position_deg": a.position_deg(),
                "homed": a.homed(), "mode": a.read(AXIS_MODES_OF_OPERATION_DISPLAY)}
            for n, a in all_axes(dev).items()}
    return {"identity": dataclasses.asdict(dev.identity) | {"dictionary_digest": dev.identity.dictionary_digest.hex()},
            "axes": axes, "error_register": dev.read(*ERROR_REGISTER),
            "interlock_closed": bool(dev.read(*INPUTS_INTERLOCK_CLOSED)),
            "lamp_ready": bool(dev.read(*INPUTS_LAMP_READY)),
            "shutter_open": bool(dev.read(*SHUTTER_STATE)), "sample_rate_hz": dev.read(*ACQUISITION_SAMPLE_RATE),
            "max_sample_rate_hz": max_sample_rate_hz(dev), "simulated": dev.spec.simulated}
