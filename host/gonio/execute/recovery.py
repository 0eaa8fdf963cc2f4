"""Getting back to a known state after a transient fault, before a sweep is done again.

A sweep that failed on a lost answer, report or heartbeat may have left the controller
in the middle of it: the sweep still running, an axis still moving to where the sweep
was to start.  Nothing is commanded until the device is heard again (a fresh heartbeat)
and has come to rest: no sweep active and every axis's target reached.  What is then
sent is the whole sweep again, from its positioning on (executor.py).
"""
from __future__ import annotations

import time

from ..driver.acquisition import SWEEP_ABORTED, SWEEP_DONE
from ..driver.device import Device, TransientDeviceError
from ..od_names import SWEEP_STATE

SWEEP_ATTEMPTS = 3          # a sweep is done at most this often in all
RECOVERY_GRACE_S = 30.0     # wall clock: how long the device may stay unheard (a gateway reconnecting)
REST_POLL_S = 0.05
SWEEP_IDLE = 0
TARGET_REACHED = 0x0400


def settle_after_fault(dev: Device, axes: dict, grace_s: float) -> None:
    """Returns when the device is heard and at rest; TransientDeviceError after grace_s
    (wall clock) if it is not, DeviceError if it restarted meanwhile."""
    end = time.monotonic() + grace_s
    dev.wait_heard(grace_s)
    while True:
        busy = at_work(dev, axes)
        if not busy:
            return
        if time.monotonic() > end:
            raise TransientDeviceError(f"the controller did not come to rest within {grace_s:g} s after a transient "
                                       f"fault ({busy})")
        time.sleep(REST_POLL_S)


def with_recovery(dev: Device, axes: dict, step, on_fault, attempts: int = SWEEP_ATTEMPTS):
    """step() until it gets through a transient fault, at most `attempts` times: after
    each, on_fault(error, attempt) (an event in the raw file) and settle_after_fault.
    For steps that are safe to do again from their start (homing an axis, a sweep)."""
    for attempt in range(1, attempts + 1):
        try:
            return step()
        except TransientDeviceError as e:
            on_fault(e, attempt)
            if attempt == attempts:
                raise
            settle_after_fault(dev, axes, RECOVERY_GRACE_S)
    raise AssertionError("unreachable")


def at_work(dev: Device, axes: dict) -> str:
    """What the controller is still doing ('' when at rest), read over SDO."""
    state = dev.read(*SWEEP_STATE)
    if state not in (SWEEP_IDLE, SWEEP_DONE, SWEEP_ABORTED):
        return f"sweep state {state}"
    moving = [a.name for a in axes.values() if not a.statusword() & TARGET_REACHED]
    return f"{', '.join(moving)} moving" if moving else ""
