"""Sweeps, gain and shutter: acquisition as the host commands it.

A sweep is one command to the controller (object 0x2140): the firmware runs up, keeps
the samples whose latched position lies between start and end, and reports its end in
TPDO 4 after the last stream frame.  The stream is decoded from the protocol
description (gonio.stream); the positions of the axes that stand still are read
before the sweep.
"""
from __future__ import annotations

import dataclasses

from ..od_names import (ACQUISITION_CONVERSION_PERIOD, ACQUISITION_SAMPLE_RATE, AXIS_POSITION_ACTUAL_VALUE, GAIN_MANUAL_STAGE,
                        GAIN_MODE, INPUTS_INTERLOCK_CLOSED, SHUTTER_COMMAND, SWEEP_AXIS, SWEEP_CONTROL, SWEEP_COUNTER,
                        SWEEP_END_POSITION, SWEEP_SAMPLES, SWEEP_START_POSITION, SWEEP_STATE, SWEEP_VELOCITY)
from ..stream import DecodedStream, decode
from .device import Device, DeviceError, Emergency, ReportLost, TransientDeviceError

SWEEP_DONE, SWEEP_ABORTED = 5, 6
BUS_BITRATE = 1_000_000
BUS_SHARE = 0.9  # of the bus the stream may take; the rest is for SDO, heartbeats, EMCY
# The sweep's end (TPDO 4) is one frame, which a burst of lost frames may take: once the
# rig time (of the frames that do arrive, heartbeats among them) is this far past the
# sweep's nominal end, the host asks the controller by SDO instead of waiting on
SWEEP_END_MARGIN_S = 5.0


def worst_case_frame_bits(dlc: int) -> int:
    """Longest classic CAN data frame with dlc bytes (maximal stuffing), intermission included."""
    stuffable = 34 + 8 * dlc
    return stuffable + (stuffable - 1) // 4 + 13


def max_sample_rate_hz(device: Device) -> int:
    bits = sum(worst_case_frame_bits(fl.length) for fl in device.layout.frames)
    return int(BUS_SHARE * BUS_BITRATE / bits)


@dataclasses.dataclass
class SweepResult:
    axis: int
    start: int          # increments
    end: int
    velocity: int       # increments/s
    rate_hz: int
    counter: int
    kept: int           # samples the firmware kept in the sweep window
    positions: dict     # axis -> increments before the sweep
    stream: DecodedStream
    period_us: int
    rig_time_s: tuple[float, float]
    emergencies: list[Emergency]

    @property
    def missing(self) -> int:
        """Samples the firmware kept that did not arrive whole."""
        return self.kept - len(self.stream)


def set_sample_rate(device: Device, rate_hz: int) -> int:
    limit = max_sample_rate_hz(device)
    if not 1 <= rate_hz <= limit:
        raise DeviceError(f"sample rate {rate_hz} Hz: the stream of {len(device.layout.frames)} frames per sample "
                          f"fits the 1 Mbit/s bus only up to {limit} Hz (worst-case stuffing, {BUS_SHARE:.0%} of it)")
    if device.read(*ACQUISITION_SAMPLE_RATE) != rate_hz:
        device.write(*ACQUISITION_SAMPLE_RATE, rate_hz)
    return device.read(*ACQUISITION_CONVERSION_PERIOD)


def set_gain(device: Device, stage: int | None) -> None:
    """stage None: auto-ranging; 0..7: that stage fixed."""
    if stage is None:
        device.write(*GAIN_MODE, 0)
        return
    if not 0 <= stage <= 7:
        raise DeviceError(f"gain stage {stage}: expected 0..7 (1e3..1e10 V/A) or auto")
    device.write(*GAIN_MANUAL_STAGE, stage)
    device.write(*GAIN_MODE, 1)


def set_shutter(device: Device, open_: bool) -> None:
    if open_ and not device.read(*INPUTS_INTERLOCK_CLOSED):
        raise DeviceError("the shutter cannot open: the safety interlock is open")
    device.write(*SHUTTER_COMMAND, 1 if open_ else 0)


def sweep_state_by_sdo(device: Device, want: int) -> tuple[int, int, int]:
    """(state, counter, samples kept) of sweep `want` read over SDO, when its end report
    did not come; TransientDeviceError when the controller is not at that sweep's end."""
    counter, state = device.read(*SWEEP_COUNTER), device.read(*SWEEP_STATE)
    if counter != want or state not in (SWEEP_DONE, SWEEP_ABORTED):
        raise TransientDeviceError(f"sweep {want}'s end was not reported and the controller shows sweep {counter} "
                                   f"in state {state}")
    return state, counter, device.read(*SWEEP_SAMPLES)


def run_sweep(device: Device, axis: int, start: int, end: int, velocity: int, rate_hz: int,
              timeout_s: float | None = None) -> SweepResult:
    """One sweep of `axis` from `start` to `end` increments at `velocity` increments/s."""
    if start == end:
        raise DeviceError(f"sweep of axis {axis}: start and end are both {start}")
    period_us = set_sample_rate(device, rate_hz)
    L = device.listener
    positions = {n: device.read(*AXIS_POSITION_ACTUAL_VALUE.of(n)) for n in (1, 2, 3, 4)}
    for entry, v in ((SWEEP_AXIS, axis), (SWEEP_START_POSITION, start), (SWEEP_END_POSITION, end),
                     (SWEEP_VELOCITY, velocity)):
        device.write(*entry, v)
    counter = device.read(*SWEEP_COUNTER)
    with L.cond:
        L.collecting = {c: [] for c in device.layout.cob_ids}
        first_state = len(L.sweep_states)
        first_emcy = len(L.emergencies)
    t0 = device.rig_time_s()
    duration = abs(end - start) / velocity
    try:
        want = (counter + 1) & 0xFFFF
        # the start is an event: sent again after a lost answer only if the counter shows it never came
        device.write(*SWEEP_CONTROL, 1, arrived=lambda: device.read(*SWEEP_COUNTER) == want)

        late = t0 + duration + SWEEP_END_MARGIN_S

        def ended():
            for st in L.sweep_states[first_state:]:
                if st[1] == want and st[0] in (SWEEP_DONE, SWEEP_ABORTED):
                    return st
            return "late" if L.last_timestamp > late else None
        try:
            got = L.wait(ended, timeout_s or (30.0 + 3.0 * duration), f"the end of sweep {want} of axis {axis}")
        except ReportLost:
            got = "late"
        if got == "late":   # a silent or restarted device is said as such, before it is asked
            device.check_health(f"the end of sweep {want} of axis {axis}", first_emcy)
            got = sweep_state_by_sdo(device, want)
        state, _, kept = got
    finally:
        with L.cond:
            frames, L.collecting = L.collecting, None
    emergencies = device.check_faults(first_emcy)
    if state == SWEEP_ABORTED:
        raise DeviceError(f"sweep {want} of axis {axis} was aborted by the controller"
                          + (f" ({'; '.join(e.describe() for e in emergencies)})" if emergencies else ""))
    stream = decode(device.layout, frames, period_us=period_us)
    return SweepResult(axis, start, end, velocity, rate_hz, want, kept, positions, stream, period_us,
                       (t0, device.rig_time_s()), emergencies)
