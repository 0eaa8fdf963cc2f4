"""SDO transfers that survive a lost frame: which ones may be sent again, how often,
and how the wait for an answer is timed on the in-process simulator.

A request or its answer lost on the way (an adapter overrun, a gateway reconnecting)
costs one timeout; the transfer is then made again, a bounded number of times with a
growing pause between.  That is safe for a read, and for a write whose second arrival
leaves the device as the first did (a target position, a mode, a rate, a gain stage).
It is not safe for a write that is an event rather than a value: a controlword (its
bit 4 edge starts a motion, bit 7 resets a fault) or the sweep's start command.  A
write of that kind is not sent again blind; its object is read back instead, and the
write is made again only when the device shows that the first never arrived.
"""
from __future__ import annotations

import dataclasses
import queue
import struct
import time

import canopen

from ..od_names import AXIS_CONTROLWORD, SWEEP_CONTROL

# (index, sub) of the objects whose write is an event, not a value
EVENT_WRITES = frozenset({AXIS_CONTROLWORD.of(n) for n in (1, 2, 3, 4)} | {tuple(SWEEP_CONTROL)})


@dataclasses.dataclass(frozen=True)
class RetryPolicy:
    """attempts: transfers in all (the first included); backoff_s: the pause before the
    second, doubled before each one after it up to max_pause_s.  The default rides out
    about 4 s of silence (plus a timeout per attempt) before the caller hears of it."""
    attempts: int = 10
    backoff_s: float = 0.02
    max_pause_s: float = 0.5

    def pauses_s(self):
        """The pause before each attempt after the first."""
        return [min(self.backoff_s * 2 ** k, self.max_pause_s) for k in range(self.attempts - 1)]


DEFAULT_POLICY = RetryPolicy()


def idempotent_write(index: int, sub: int) -> bool:
    """True when writing the object twice leaves the device as writing it once."""
    return (index, sub) not in EVENT_WRITES


# How often the wait for an answer looks whether it can still come, and how many looks
# in a row must say no (wall clock)
POLL_S = 0.01
STALLED_LOOKS = 3


class StallAwareSdoClient(canopen.sdo.SdoClient):
    """canopen's SDO client whose wait for an answer also ends when the in-process
    simulator shows that none can come: its clock stands still while it has nothing to
    do, so a lost answer would otherwise cost the whole wall-clock timeout (10 s) and
    virtual time would not pass meanwhile.  stalled() is Device.rig_stalled."""

    stalled = None

    @classmethod
    def adopt(cls, sdo: canopen.sdo.SdoClient, stalled) -> None:
        sdo.__class__ = cls
        sdo.stalled = stalled

    def read_response(self):
        wall_end = time.monotonic() + self.RESPONSE_TIMEOUT
        looks = 0
        while True:
            try:
                response = self.responses.get(block=True, timeout=POLL_S)
                break
            except queue.Empty:
                looks = looks + 1 if self.stalled() else 0
                if looks >= STALLED_LOOKS or time.monotonic() > wall_end:
                    raise canopen.SdoCommunicationError("No SDO response received") from None
        command, = struct.unpack_from("B", response)
        if command == canopen.sdo.constants.RESPONSE_ABORTED:
            code, = struct.unpack_from("<L", response, 4)
            raise canopen.SdoAbortedError(code)
        return response
