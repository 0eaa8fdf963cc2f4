"""Whether the lamp has warmed up: the reference detector's drift, watched through the
controller, until it stays below a rate (e.g. 0.1 %/min) over a window (e.g. 2 min).

The drift rate is the least-squares slope of the reference over the last window, relative
to its mean there: flicker averages out of a slope over hundreds of samples, and a
lamp that still creeps up or down shows its mean rate.  An arc jump inside the window
shows as a steep slope and keeps the lamp "unsettled" for one window, as it should.
The lamp's own slow drift (minutes) also counts: a rig whose lamp wanders by more than
the rate never settles, and `gonio lamp on` says so when its timeout is reached.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..driver.acquisition import set_sample_rate, set_shutter
from ..od_names import ACQUISITION_CONTROL, SHUTTER_STATE
from ..stream import decode
from .config import WarmupCriterion

REFERENCE_RATE_HZ = 10      # enough samples for a slope, little load on the bus
POLL_S = 0.2                # how often the host looks at what has come (wall clock)
JUDGE_STEP_S = 1.0          # the verdict is taken every second of samples


class LampNotSettled(RuntimeError):
    """The lamp's drift did not fall below the rate before the timeout."""


@dataclasses.dataclass(frozen=True)
class WarmupProgress:
    elapsed_s: float                      # since the watch began (device time)
    drift_pct_per_min: float | None       # over the last window, None until a window is full
    settled: bool
    t_s: float = 0.0                      # device time of the last sample judged

    def describe(self, criterion: WarmupCriterion) -> str:
        d = "window not yet full" if self.drift_pct_per_min is None else f"drift {self.drift_pct_per_min:+.3f} %/min"
        return (f"lamp warm-up {self.elapsed_s / 60:5.1f} min: {d} (settled below "
                f"{criterion.drift_pct_per_min:g} %/min over {criterion.window_s / 60:g} min)"
                + (": settled" if self.settled else ""))


def drift_pct_per_min(t_s: np.ndarray, r: np.ndarray) -> float:
    """Least-squares slope of r over t, relative to the mean of r, in % per minute."""
    t = np.asarray(t_s, float) - np.mean(t_s)
    r = np.asarray(r, float)
    mean = float(np.mean(r))
    if mean <= 0:
        raise LampNotSettled("the reference detector sees no light: is the lamp on and the shutter open?")
    slope = float(np.dot(t, r - mean) / np.dot(t, t))
    return 100.0 * 60.0 * slope / mean


class WarmupMonitor:
    """Fed with reference samples in time order; says when the lamp has settled."""

    def __init__(self, criterion: WarmupCriterion):
        self.criterion = criterion
        self.t = np.empty(0)
        self.r = np.empty(0)
        self.t0: float | None = None
        self.settled_at_s: float | None = None

    def add(self, t_s, r) -> WarmupProgress:
        """Judges the samples in steps of JUDGE_STEP_S of their own time, so that the
        verdict does not depend on how they were batched; stops at the first settled step."""
        t_s, r = np.asarray(t_s, float), np.asarray(r, float)
        if not len(t_s):
            return self._add(t_s, r)
        edges = np.searchsorted(t_s, np.arange(t_s[0] + JUDGE_STEP_S, t_s[-1], JUDGE_STEP_S), side="right")
        for a, b in zip(np.concatenate([[0], edges]), np.concatenate([edges, [len(t_s)]])):
            if b > a:
                v = self._add(t_s[a:b], r[a:b])
                if v.settled:
                    return v
        return v

    def _add(self, t_s, r) -> WarmupProgress:
        if self.t0 is None and len(t_s):
            self.t0 = float(t_s[0])
        self.t, self.r = np.concatenate([self.t, t_s]), np.concatenate([self.r, r])
        if not len(self.t):
            return WarmupProgress(0.0, None, False)
        w = self.criterion.window_s
        keep = self.t >= self.t[-1] - w
        self.t, self.r = self.t[keep], self.r[keep]
        elapsed = float(self.t[-1] - self.t0)
        if elapsed < w or len(self.t) < 3:
            return WarmupProgress(elapsed, None, False, float(self.t[-1]))
        d = drift_pct_per_min(self.t, self.r)
        settled = abs(d) < self.criterion.drift_pct_per_min
        if settled and self.settled_at_s is None:
            self.settled_at_s = float(self.t[-1])
        return WarmupProgress(elapsed, d, settled, float(self.t[-1]))


def watch_warmup(device, criterion: WarmupCriterion, progress=None, rate_hz: int = REFERENCE_RATE_HZ) -> WarmupProgress:
    """Opens the shutter (the reference cell sits behind it), streams the reference at
    rate_hz and returns once the lamp has settled; LampNotSettled at the timeout (device
    time).  The shutter is left as it was."""
    was_open = bool(device.read(*SHUTTER_STATE))
    period_us = set_sample_rate(device, rate_hz)
    L = device.listener
    monitor = WarmupMonitor(criterion)
    last = WarmupProgress(0.0, None, False)
    with L.cond:
        L.collecting = {c: [] for c in device.layout.cob_ids}
    try:
        set_shutter(device, True)
        device.write(*ACQUISITION_CONTROL, 1)
        wraps, previous = 0, None     # the device's 32-bit microsecond clock, unwrapped across batches
        while True:
            time.sleep(POLL_S)
            with L.cond:
                frames, L.collecting = L.collecting, {c: [] for c in device.layout.cob_ids}
            s = decode(device.layout, frames, period_us=period_us)
            if len(s.time_us):
                t_us = s.time_us + wraps
                if previous is not None and t_us[0] < previous:
                    wraps += 1 << 32
                    t_us = t_us + (1 << 32)
                previous = int(t_us[-1])
                last = monitor.add(t_us * 1e-6, s.fields["reference_raw"])
                if progress is not None:
                    progress(last)
            device.check_faults()
            if last.settled:
                return last
            if last.elapsed_s >= criterion.timeout_s:
                raise LampNotSettled(f"the lamp has not settled after {criterion.timeout_s / 60:g} min: "
                                     + last.describe(criterion))
    finally:
        device.write(*ACQUISITION_CONTROL, 0)
        with L.cond:
            L.collecting = None
        if not was_open:
            set_shutter(device, False)
