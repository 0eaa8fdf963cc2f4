"""The simulated rig: a virtual board running the firmware, its plant, and the host
side of the CAN bus, all on one virtual clock.

Time (DESIGN.md 6): the clock advances only while the rig has something to do
(motion, conversions, frames on the bus) and a host frame takes effect at the
virtual instant it is sent, so the same host commands with the same seed give the
same raw data whatever the machine's speed.  Host periodic frames (the host
heartbeat) are scheduled in virtual time.  In lockstep use the clock is advanced by
whoever waits for a frame (SimBus.recv); advance() lets idle time pass explicitly.

Clock modes: "free" (default) runs the clock whenever the rig is busy, as fast as the
machine allows, so a move or sweep completes while the host waits for it; a host
command sent in the middle of a motion lands wherever the simulation has got to.
"manual" runs it only to carry frames (a request and its answer) and when advance()
is called, so a test can put a command at a chosen instant of a motion.
"""
from __future__ import annotations

import collections
import heapq
import itertools
import threading
import time
from typing import Callable

from . import faults as _faults
from .plant import Plant
from .signal_plant import TestSignalPlant
from .sil import BUSY_BUS, BUSY_CONVERTING, Sil

DEFAULT_NODE_ID = 0x10
SLICE_US = 2000  # virtual time simulated between two looks at the host side


class RigError(RuntimeError):
    """The simulation itself failed (a plant raised, the library misbehaved)."""


class PeriodicFrame:
    """A host frame sent every period in virtual time (python-can's send_periodic)."""

    def __init__(self, rig: "Rig", can_id: int, data: bytes, period_us: int, end_us: int | None):
        self.rig, self.can_id, self.data = rig, can_id, bytes(data)
        self.period_us, self.end_us = max(1, period_us), end_us
        self.active = True


def corrupted(data: bytes) -> bytes:
    """A payload as a faulty adapter or gateway delivers it: every data bit inverted (the
    length kept; CAN's CRC would catch this on the wire, an adapter's firmware does not)."""
    return bytes(b ^ 0xFF for b in data)


class Operator:
    """The simulated operator's hands: what a person does at the rig between commands
    (the host finds this as bus.rig.operator; a real rig has a person instead)."""

    def __init__(self, rig: "Rig"):
        self._rig = rig
        self.holder_empty = False   # the rig starts with its sample in the holder
        self.face = "front"         # the sample's face toward the lamp (turn_sample)
        self.log: list[tuple[int, str]] = []   # (virtual us, action) of every hand movement

    def _plant_call(self, name: str) -> None:
        fn = getattr(self._rig.plant, name, None)
        if fn is None:
            raise RigError(f"the plant {type(self._rig.plant).__name__} has no sample holder ({name})")
        with self._rig.cond:
            fn()
            self.holder_empty = name == "remove_sample"
            self.log.append((self._rig.now_us, name))

    def remove_sample(self) -> None:
        """Empties the sample holder: the detector sees the reference beam itself."""
        self._plant_call("remove_sample")

    def insert_sample(self) -> None:
        """Puts the rig's sample back into the holder."""
        self._plant_call("insert_sample")

    def turn_sample(self) -> None:
        """Turns the sample in the holder over, so that its other face meets the beam
        (the plant's turn_sample: a half turn about the sample's own y axis)."""
        fn = getattr(self._rig.plant, "turn_sample", None)
        if fn is None:
            raise RigError(f"the plant {type(self._rig.plant).__name__} has no sample holder (turn_sample)")
        with self._rig.cond:
            if self.holder_empty:
                raise RigError("the sample holder is empty: insert the sample before turning it over")
            self.face = fn()
            self.log.append((self._rig.now_us, "turn_sample"))


class Rig:
    def __init__(self, plant: Plant | None = None, node_id: int = DEFAULT_NODE_ID,
                 clock_offset_us: int = 0, library=None, clock: str = "free"):
        if clock not in ("free", "manual"):
            raise ValueError(f"clock={clock!r}: expected 'free' or 'manual'")
        self.clock = clock
        self.clock_offset_us = clock_offset_us
        self.inputs = {"interlock_closed": True, "lamp_ready": True}
        self._faults: list[tuple[int, int, _faults.Fault]] = []
        self.fault_log: list[str] = []
        self.sil = Sil(library)
        self.plant = plant or TestSignalPlant()
        self.node_id = node_id
        self.cond = threading.Condition(threading.RLock())
        self._listeners: list[Callable[[float, int, bytes], None]] = []
        self._periodic: list[tuple[int, int, PeriodicFrame]] = []
        self._seq = itertools.count()
        self._error: BaseException | None = None
        self.closed = False
        self.frames_to_host = 0
        # faults at the host's adapter (gonio_sim.faults): frames to the host held back
        # (release_us, t_us, can_id, data), and how many frames each way arrive corrupted
        self.delay_to_host_us = 0
        self._held: collections.deque[tuple[int, int, int, bytes]] = collections.deque()
        self.corrupt_to_host = 0
        self.corrupt_from_host = 0
        self.drop_to_host_per_mille = 0    # random losses at the adapter (faults drop_to_host_rate)
        self.drop_rng = None
        self.operator = Operator(self)
        self.plant.attach(self)
        self.sil.set_inputs(**self.inputs)
        self.sil.set_adc(self._convert)
        self.sil.power_on(node_id, clock_offset_us)

    # -- plant callback (runs inside sil_run_until) ----------------------------------
    def _convert(self, t_us, steps_ptr, gain_stage, shutter_open, det_ptr, ref_ptr):
        try:
            det, ref = self.plant.convert(t_us, (steps_ptr[0], steps_ptr[1], steps_ptr[2], steps_ptr[3]),
                                          gain_stage, bool(shutter_open))
            det_ptr[0] = det
            ref_ptr[0] = ref
        except BaseException as e:  # an exception must not vanish inside ctypes
            if self._error is None:
                self._error = e
            det_ptr[0] = ref_ptr[0] = 0

    def _check(self) -> None:
        if self._error is not None:
            e, self._error = self._error, None
            raise RigError(f"the plant failed during a conversion: {e!r}") from e

    # -- host side --------------------------------------------------------------------
    @property
    def now_us(self) -> int:
        return self.sil.now()

    @property
    def lab(self):
        """The room around the rig: door, emergency stop, lamp relay, beacon and the host
        computer's GPIO chip (gonio_sim.lab), made on first use."""
        if getattr(self, "_lab", None) is None:
            from .lab import Lab
            self._lab = Lab(self)
        return self._lab

    def add_listener(self, fn: Callable[[float, int, bytes], None]) -> None:
        """fn(timestamp_s, can_id, data) receives every frame the host side receives."""
        with self.cond:
            self._listeners.append(fn)

    def remove_listener(self, fn) -> None:
        with self.cond:
            if fn in self._listeners:
                self._listeners.remove(fn)

    def send(self, can_id: int, data: bytes) -> None:
        """A host frame, on the bus at the present virtual instant."""
        with self.cond:
            if self.corrupt_from_host and data:
                self.corrupt_from_host -= 1
                data = corrupted(data)
            if not self.sil.host_send(can_id, data):
                raise RigError("the host transmit queue of the simulated bus is full")
            self.cond.notify_all()

    def send_periodic(self, can_id: int, data: bytes, period_s: float, duration_s: float | None = None):
        with self.cond:
            now = self.now_us
            end = None if duration_s is None else now + round(duration_s * 1e6)
            task = PeriodicFrame(self, can_id, data, round(period_s * 1e6), end)
            heapq.heappush(self._periodic, (now, next(self._seq), task))
            self.cond.notify_all()
            return task

    def busy(self) -> bool:
        """True while the rig has something to do (frames held back for the host count)."""
        return self.sil.busy() != 0 or bool(self._held)

    def set_inputs(self, interlock_closed: bool | None = None, lamp_ready: bool | None = None) -> None:
        """Safety interlock and lamp-ready inputs of the board, now."""
        with self.cond:
            if interlock_closed is not None:
                self.inputs["interlock_closed"] = bool(interlock_closed)
            if lamp_ready is not None:
                self.inputs["lamp_ready"] = bool(lamp_ready)
            self.sil.set_inputs(**self.inputs)
            self.cond.notify_all()

    def schedule_fault(self, kind: str, at_s: float | None = None, **params) -> None:
        """Injects a fault at virtual time at_s (now if None); see gonio_sim.faults."""
        with self.cond:
            at = self.now_us if at_s is None else round(at_s * 1e6)
            f = _faults.make_fault(kind, at, params)
            heapq.heappush(self._faults, (at, next(self._seq), f))
            if at <= self.now_us:
                self._apply_faults()
            self.cond.notify_all()

    def _apply_faults(self) -> None:
        while self._faults and self._faults[0][0] <= self.now_us:
            _, _, f = heapq.heappop(self._faults)
            _faults.apply(self, f)
            self.fault_log.append(f.describe())

    def bus_report(self) -> dict:
        """Frames and bus load so far (load = share of the elapsed time the bus was busy)."""
        st = self.sil.bus_stats()
        t = max(1, self.now_us)
        return {"rig_time_s": self.now_us / 1e6, "frames_device": st.frames_device, "frames_host": st.frames_host,
                "bits_device": st.bits_device, "bits_host": st.bits_host,
                "bus_load": (st.bits_device + st.bits_host) / t, "error_frames": st.error_frames,
                "dropped_to_host": st.dropped_to_host, "dropped_from_host": st.dropped_from_host,
                "device_error_state": ("active", "passive", "bus-off")[min(st.error_state, 2)]}

    # -- advancing the clock ------------------------------------------------------------
    def _fire_periodic(self) -> None:
        now = self.now_us
        while self._periodic and self._periodic[0][0] <= now:
            t, _, task = heapq.heappop(self._periodic)
            if not task.active or (task.end_us is not None and t > task.end_us):
                continue
            self.sil.host_send(task.can_id, task.data)
            heapq.heappush(self._periodic, (t + task.period_us, next(self._seq), task))

    def _deliver(self) -> int:
        frames = self.sil.host_take()
        if self.delay_to_host_us or self._held:
            for t_us, can_id, data in frames:
                release = t_us + self.delay_to_host_us
                if self._held:   # an adapter's queue: first in, first out
                    release = max(release, self._held[-1][0])
                self._held.append((release, t_us, can_id, data))
            frames = []
            now = self.now_us
            while self._held and self._held[0][0] <= now:
                release, _, can_id, data = self._held.popleft()
                frames.append((release, can_id, data))
        if self.drop_to_host_per_mille:
            frames = [fr for fr in frames if self.drop_rng.random() * 1000 >= self.drop_to_host_per_mille]
        for t_us, can_id, data in frames:
            if self.corrupt_to_host and data:
                self.corrupt_to_host -= 1
                data = corrupted(data)
            ts = t_us * 1e-6
            for fn in self._listeners:
                fn(ts, can_id, data)
        self.frames_to_host += len(frames)
        return len(frames)

    def step(self, max_us: int = SLICE_US) -> int:
        """Simulates up to max_us of virtual time: less if a periodic host frame is due,
        and, unless the sample stream is flowing, only up to the first frame that
        reaches the host, so that the host answers at the virtual instant it would."""
        with self.cond:
            self._apply_faults()
            self._fire_periodic()
            t_end = self.now_us + max_us
            if self._periodic:
                t_end = min(t_end, max(self._periodic[0][0], self.now_us))
            if self._faults:
                t_end = min(t_end, max(self._faults[0][0], self.now_us))
            if self._held:
                t_end = min(t_end, max(self._held[0][0], self.now_us))
            streaming = bool(self.sil.busy() & BUSY_CONVERTING)
            self.sil.run_until(t_end, stop_at_host_rx=not streaming)
            self._check()
            self._apply_faults()
            self._fire_periodic()
            return self._deliver()

    def advance(self, seconds: float) -> None:
        """Lets `seconds` of virtual time pass whether or not the rig is busy."""
        with self.cond:
            end = self.now_us + round(seconds * 1e6)
            while self.now_us < end:
                self.step(min(SLICE_US, end - self.now_us))

    def run_while_busy(self, timeout_s: float | None = None) -> None:
        """Simulates until the rig has nothing left to do (or timeout_s of virtual time)."""
        with self.cond:
            end = None if timeout_s is None else self.now_us + round(timeout_s * 1e6)
            while self.busy() and (end is None or self.now_us < end):
                self.step()

    def wait_for_traffic(self, has_frame: Callable[[], bool], timeout_s: float | None) -> None:
        """Lockstep pump for a receiver: simulates while the rig is busy and the receiver
        has no frame; when idle, waits (wall clock) for the host to send something."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        with self.cond:
            while not has_frame() and not self.closed:
                busy = self.sil.busy()
                if self.clock == "manual":
                    busy &= BUSY_BUS
                busy = busy or bool(self._held)
                if busy:
                    self.step()
                    continue
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return
                self.cond.wait(remaining if remaining is not None else 0.5)

    def close(self) -> None:
        with self.cond:
            self.closed = True
            self.cond.notify_all()
