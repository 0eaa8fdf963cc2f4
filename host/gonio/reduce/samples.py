"""One sweep's samples as physical quantities: detector current normalised to the
lamp reference, its dark-noise sigma, the detector and sample angles of each sample
with the amplifier lag compensated, and which samples are usable."""
from __future__ import annotations

import dataclasses
import json

import numpy as np

from ..stream import FLAG_BITS
from .dark import Dark
from .electronics import Electronics

BAD = FLAG_BITS["saturated"] | FLAG_BITS["settling"] | FLAG_BITS["reference_saturated"]


@dataclasses.dataclass
class SweepSamples:
    t_s: np.ndarray               # device time of each conversion
    angles_deg: dict              # axis -> (N,) angle of every axis at the effective instant of the sample
    current_a: np.ndarray         # dark-subtracted detector current divided by R(t)/R0 (A)
    sigma_dark_a: np.ndarray      # the dark noise of the stage, same normalisation (A)
    lamp: np.ndarray              # R(t)/R0
    stage: np.ndarray
    usable: np.ndarray            # not saturated, not settling, reference fine
    sweep_axis: int
    velocity_deg_s: float


def effective_delay_s(electronics: Electronics, stage, period_s: float) -> np.ndarray:
    """Time by which a sample's value lags its latched position: the stage's first-order
    time constant plus half the conversion period (the ADC averages over the period)."""
    return electronics.time_constant_s[np.asarray(stage, dtype=np.intp)] + 0.5 * period_s


def sweep_samples(g, electronics: Electronics, dark: Dark, scales: dict, r0_counts: float | None,
                  lag: bool = True) -> SweepSamples:
    """g: a raw-file sweep group, in the file (h5py) or as the writer stored it
    (storage.raw.SweepRecord).  r0_counts None: no lamp normalisation (R/R0 = 1)."""
    t = g["time_us"][()].astype(np.float64) * 1e-6
    pos = g["position"][()].astype(np.float64)
    stage = g["gain_stage"][()].astype(np.intp)
    flags = g["flags"][()]
    det = g["detector_raw"][()].astype(np.float64)
    ref = g["reference_raw"][()].astype(np.float64)
    axis = int(g.attrs["axis"])
    before = {int(k): v for k, v in json.loads(g.attrs["positions_before"]).items()}
    period_s = float(g.attrs["period_us"]) * 1e-6
    if lag and len(t) > 1:
        # the value belongs to where the detector was `delay` earlier: interpolate the latched track
        pos_eff = np.interp(t - effective_delay_s(electronics, stage, period_s), t, pos)
    else:
        pos_eff = pos
    angles = {n: np.full(len(t), before[n] / scales[n]) for n in (1, 2, 3, 4)}
    angles[axis] = pos_eff / scales[axis]
    r = ref - dark.reference_offset_counts
    lamp = r / r0_counts if r0_counts else np.ones_like(r)
    usable = ((flags & BAD) == 0) & (lamp > 0.05)
    safe_lamp = np.where(lamp > 0.05, lamp, 1.0)
    current = electronics.amperes(det - dark.offset_counts[stage], stage) / safe_lamp
    sigma = electronics.amperes(dark.noise_counts[stage], stage) / safe_lamp
    v = float(g.attrs["velocity"]) / scales[axis]
    return SweepSamples(t, angles, current, sigma, lamp, stage, usable, axis, v)
