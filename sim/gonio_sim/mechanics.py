"""Mechanics of the simulated rig: increments per degree of each axis, where its
switches sit, and where the axes stand at power-on.

These are the simulator's own description of the reference build (the firmware's
dictionary describes the same build in protocol/gonio.eds; tests compare the two
rather than one reading the other).  Axis numbers here are 0..3 for CiA 402 axes
1..4: sample rotation, sample swivel, detector azimuth, detector elevation.
"""
from __future__ import annotations

import dataclasses
from fractions import Fraction


@dataclasses.dataclass(frozen=True)
class AxisMechanics:
    name: str
    increments_per_degree: Fraction
    home_edge_deg: float           # home switch active for angles >= this ("positive side")
    limits_deg: tuple[float, float] | None  # limit switches active beyond these angles
    power_on_deg: float            # where the axis stands when the rig is switched on

    def steps(self, deg: float) -> int:
        return round(Fraction(deg).limit_denominator(10**9) * self.increments_per_degree)

    def degrees(self, steps: int) -> float:
        return float(steps / self.increments_per_degree)


# 1.8 deg motors, 1/16 microstepping (3200 increments per motor turn) behind worm gears
# of 1:50 (sample rotation) and 1:90 (the others).
REFERENCE_BUILD = (
    AxisMechanics("sample rotation", Fraction(3200 * 50, 360), 0.0, None, 12.5),
    AxisMechanics("sample swivel", Fraction(3200 * 90, 360), 0.0, (-92.0, 92.0), -7.0),
    AxisMechanics("detector azimuth", Fraction(3200 * 90, 360), 90.0, None, 40.0),
    AxisMechanics("detector elevation", Fraction(3200 * 90, 360), 0.0, (-92.0, 92.0), -20.0),
)

_FAR = 2**30  # "the rest of the range" for a cam switch


def configure_switches(sil, axes=REFERENCE_BUILD) -> None:
    """Places the home and limit switches of every axis on the virtual board."""
    from .sil import SWITCH_HOME, SWITCH_NEG, SWITCH_POS
    for n, ax in enumerate(axes):
        sil.set_switch(n, SWITCH_HOME, ax.steps(ax.home_edge_deg), _FAR)
        if ax.limits_deg:
            lo, hi = ax.limits_deg
            sil.set_switch(n, SWITCH_NEG, -_FAR, ax.steps(lo))
            sil.set_switch(n, SWITCH_POS, ax.steps(hi), _FAR)
        else:
            sil.set_switch(n, SWITCH_NEG, 1, 0)
            sil.set_switch(n, SWITCH_POS, 1, 0)
        sil.set_phys_steps(n, ax.steps(ax.power_on_deg))
