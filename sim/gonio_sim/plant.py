"""What the firmware's ADC sees: a plant turns the physical state of the rig at a
conversion (motor positions, gain stage, shutter) into the two ADC channels.

This module holds the interface and a plain test-signal plant (a Gaussian beam on a
flat background, ideal amplifier); the physical optics, electronics and lamp models
are separate plants built on the same interface.
"""
from __future__ import annotations

import abc
import math

from .mechanics import REFERENCE_BUILD, configure_switches

ADC_FULL_SCALE_V = 2.5
ADC_COUNTS = 2**23 - 1


def volts_to_counts(v: float) -> int:
    c = round(v / ADC_FULL_SCALE_V * 2**23)
    return max(-ADC_COUNTS - 1, min(ADC_COUNTS, c))


class Plant(abc.ABC):
    """Interface of a plant; subclasses implement convert()."""

    axes = REFERENCE_BUILD

    def attach(self, rig) -> None:
        """Configures the virtual board (switches, power-on positions)."""
        configure_switches(rig.sil, self.axes)

    @abc.abstractmethod
    def convert(self, t_us: int, steps: tuple[int, int, int, int], gain_stage: int,
                shutter_open: bool) -> tuple[int, int]:
        """ADC counts (detector, reference) of the conversion ending at t_us."""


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
