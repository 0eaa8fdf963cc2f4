"""Counts to amperes through the amplifier stage each sample was converted at."""
from __future__ import annotations

import dataclasses

import numpy as np

ADC_COUNTS = 2**23


@dataclasses.dataclass(frozen=True)
class Electronics:
    transimpedance_v_a: np.ndarray   # (8,) per stage, from the device (GAIN_TRANSIMPEDANCE)
    time_constant_s: np.ndarray      # (8,) first-order lag per stage (GAIN_TIME_CONSTANT)
    adc_full_scale_v: float          # (ADC_FULL_SCALE)
    # (8,) true / nominal transimpedance relative to stage 0, calibrated on the run (gain.py)
    gain_correction: np.ndarray = dataclasses.field(default_factory=lambda: np.ones(8))

    @classmethod
    def from_metadata(cls, meta: dict) -> "Electronics":
        return cls(np.asarray(meta["transimpedance_v_a"], float), np.asarray(meta["time_constant_us"], float) * 1e-6,
                   float(meta["adc_full_scale_v"]))

    def with_gain_correction(self, correction) -> "Electronics":
        c = np.asarray(correction, float)
        if c.shape != (8,) or not np.all(np.isfinite(c)) or np.any(c <= 0):
            raise ValueError(f"gain correction {c.tolist()}: expected 8 positive finite factors")
        return dataclasses.replace(self, gain_correction=c)

    def with_lag_correction(self, correction_s) -> "Electronics":
        """The time constants the run's switches measured: these plus correction_s (s) per
        stage (gain.stage_lag_errors)."""
        c = np.asarray(correction_s, float)
        tau = self.time_constant_s + c
        if c.shape != (8,) or not np.all(np.isfinite(tau)) or np.any(tau <= 0):
            raise ValueError(f"time-constant correction {c.tolist()}: expected 8 finite values that keep every "
                             f"time constant positive")
        return dataclasses.replace(self, time_constant_s=tau)

    def amperes(self, counts, stage) -> np.ndarray:
        stage = np.asarray(stage, dtype=np.intp)
        gain = self.transimpedance_v_a * self.gain_correction
        return np.asarray(counts, float) * (self.adc_full_scale_v / ADC_COUNTS) / gain[stage]
