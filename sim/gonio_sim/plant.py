"""What the firmware's ADC sees: a plant turns the physical state of the rig at a
conversion (motor positions, gain stage, shutter) into the two ADC channels.

This module holds the interface and the ADC's scale; the plants are built on it
elsewhere: the test signal (signal_plant.py) and the physical optics, electronics and
lamp models (physical_plant.py).
"""
from __future__ import annotations

import abc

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

