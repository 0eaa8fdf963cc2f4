"""Plug-in samples for the simulator (`sample=bench.dim_spot:Stage7`): a single smooth,
narrow forward spot, bright enough to fill one gain stage and no more.

The registration study needs a sharp feature that the amplifier sees at each of its
high-gain stages, whose time constants (300 us .. 4 ms) make the lag large: the
reference beam (1 mA) saturates everything above stage 0.  A Gaussian spot of
0.5 deg (sigma, on the sky) around the straight-through direction -x_in, with its peak
current near 60 % of the stage's down threshold, is such a feature.  It is a plain
finite BRTF (no delta), averaged by the simulator like any smooth sample; its
instrument average need not be exact for registration, only the same for sweeps up
and down, which it is (the simulator's optics are functions of position only).
"""
from __future__ import annotations

import numpy as np

SIGMA_DEG = 0.5
SIGMA_A_SR = 9.99e-8         # Sigma of the simulator's default 10 mm beam: I_beam * Omega_det
PEAK_VOLTS = 1.3             # 60 % of the 2.19 V down threshold (0x2120:04)


class _Spot:
    stage = 7

    def __init__(self):
        self.name = f"dim spot for stage {self.stage}"
        peak_current = PEAK_VOLTS / 10.0 ** (3 + self.stage)
        self.peak_brtf = peak_current / SIGMA_A_SR          # at theta_in = 0, cos = 1
        self.kappa = 1.0 / np.radians(SIGMA_DEG) ** 2

    def brtf(self, x_in, x_out):
        c = -np.einsum("...k,...k->...", x_in, x_out)       # cosine to the straight-through direction
        return self.peak_brtf * np.exp(self.kappa * (np.minimum(c, 1.0) - 1.0))


def _for_stage(k: int):
    return type(f"Stage{k}", (_Spot,), {"stage": k, "__doc__": f"the spot filling gain stage {k}"})


Stage4, Stage5, Stage6, Stage7 = (_for_stage(k) for k in (4, 5, 6, 7))
