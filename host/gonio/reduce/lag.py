"""Registration: where a sharp peak is seen when swept up and when swept down.  With
the positions latched at each conversion the only offset left is the amplifier lag
and the conversion's averaging; compensated, the two passes must agree (REFERENCE.md 2,
fig. 3.5: the 1995 rig needed the empirical factor a for this)."""
from __future__ import annotations

import dataclasses

import numpy as np


def peak_position_deg(angle_deg: np.ndarray, current_a: np.ndarray) -> float:
    """Peak of a beam profile: centroid of the part above half its maximum, refined by a
    parabola through the three highest samples' neighbourhood when it is well sampled."""
    i = np.asarray(current_a, float)
    a = np.asarray(angle_deg, float)
    order = np.argsort(a)
    a, i = a[order], i[order]
    m = i >= 0.5 * i.max()
    w = i[m] - 0.5 * i.max()
    return float(np.sum(a[m] * w) / np.sum(w)) if w.sum() > 0 else float(a[np.argmax(i)])


@dataclasses.dataclass(frozen=True)
class LagCheck:
    velocity_deg_s: float
    up_deg: float            # peak seen sweeping upward (compensated)
    down_deg: float
    up_raw_deg: float        # without compensation
    down_raw_deg: float
    stages: tuple            # gain stages at the peak

    @property
    def offset_deg(self) -> float:
        """Up minus down, compensated: twice the residual registration error."""
        return self.up_deg - self.down_deg

    @property
    def offset_raw_deg(self) -> float:
        return self.up_raw_deg - self.down_raw_deg

    @property
    def measured_delay_s(self) -> float:
        """The lag the uncompensated offset implies: offset = 2 v delay."""
        return self.offset_raw_deg / (2 * self.velocity_deg_s)


def lag_check(up, down, up_raw, down_raw) -> LagCheck:
    """From SweepSamples of one up and one down pass, compensated and not."""
    def peak(s):
        m = s.usable
        return peak_position_deg(s.angles_deg[s.sweep_axis][m], s.current_a[m])
    m = up.usable
    top = up.current_a[m] >= 0.5 * up.current_a[m].max()
    return LagCheck(up.velocity_deg_s, peak(up), peak(down), peak(up_raw), peak(down_raw),
                    tuple(sorted(set(up.stage[m][top].tolist()))))
