"""The test-signal plant: a Gaussian beam on a flat background behind an ideal
amplifier, noise-free and without a sample.  It is the rig's plant when no sample is
asked for (`sample=test`, or no options), where the firmware and the bus need a known
signal rather than physics."""
from __future__ import annotations

import math

from .plant import Plant, volts_to_counts


class TestSignalPlant(Plant):
    """A straight-through beam of Gaussian profile (sigma in degrees) in front of the
    detector at azimuth 180, elevation 0, on a flat background current; an ideal
    8-stage amplifier (1e3 .. 1e10 V/A) and a fixed reference channel."""

    def __init__(self, peak_a: float = 1e-4, sigma_deg: float = 0.25, background_a: float = 1e-9):
        self.peak_a = peak_a
        self.sigma_deg = sigma_deg
        self.background_a = background_a

    def remove_sample(self) -> None:
        """The test signal is a beam in an empty holder already."""

    def current(self, az_deg: float, el_deg: float, shutter_open: bool) -> float:
        if not shutter_open:
            return 0.0
        d2 = (az_deg - 180.0) ** 2 + el_deg**2
        return self.background_a + self.peak_a * math.exp(-0.5 * d2 / self.sigma_deg**2)

    def convert(self, t_us, steps, gain_stage, shutter_open):
        az = self.axes[2].degrees(steps[2])
        el = self.axes[3].degrees(steps[3])
        i = self.current(az, el, shutter_open)
        det = volts_to_counts(i * 10.0 ** (3 + gain_stage))
        ref = volts_to_counts(1.0 if shutter_open else 0.0)
        return det, ref
