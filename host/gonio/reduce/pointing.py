"""The lamp's pointing: the incidence is a few 0.01 deg off where the axes put it, and
what that does to tau_dh.

An arc jump tilts the beam (the simulated lamp: 0.01 deg rms per axis per jump), so the
sample is lit from a direction off the nominal incidence.  The host cannot see the
tilt: the reference raster's beam centre moves with it and with the parallax of the
beam's lateral shift alike (0.3 mm at 1 m is 0.017 deg), and the calibration takes the
centre for the detector's zero, which keeps the exit directions right relative to the
beam but not the incidence.  Where tau_dh changes fast with theta_in (a honeycomb has a
cusp at normal incidence, -0.0084 per deg) that is an error no other term carries: on
the simulated rig, of honeycomb's 100 runs at normal incidence, 37 of the 50 measured in
one lamp state were within 2 sigma of the nominal truth and all 50 of the truth at the
tilt the lamp gave (bench/results/coverage.json, at_true_incidence).

The budget's term:

    sigma_pointing = |d tau / d theta_in| x pointing_rms      (x sqrt 2 at theta_in = 0,
                                                               where a tilt in any direction
                                                               moves theta_in)

pointing_rms from the rig's history (LampStability.pointing_rms_deg: the spread of the
beam centres, parallax included), the slope from the run's own neighbouring incidences at the same
phi_in (normal incidence belongs to every phi_in): the larger of the two one-sided
differences, so that a kink is not averaged away.  Incidences 15 deg apart see only the
secant: a lamella's tau at normal incidence rises 0.0189 per deg over its first 5 deg
and 0.0042 per deg on average over 15.  An incidence without a neighbour keeps None:
the term is not estimated, and the budget says so rather than writing a zero.
"""
from __future__ import annotations

import dataclasses
import math

from ..brtf import IncidenceBRTF, TauBudget

NORMAL_DEG = 1e-6      # theta_in below this is normal incidence (a member of every phi_in)
SAME_PHI_DEG = 1e-3


def slope_per_deg(incidences: list[IncidenceBRTF], k: int, side: str) -> float | None:
    """max |one-sided difference| of tau (side "tau") or rho per degree of theta_in between
    incidence k and its neighbours in theta_in at the same phi_in; None without one."""
    def value(inc):
        b = getattr(inc, side)
        return None if b is None else b.value

    me = incidences[k]
    if value(me) is None:
        return None
    normal = me.theta_in_deg < NORMAL_DEG

    def same_plane(other):
        if other.theta_in_deg < NORMAL_DEG or normal:
            return True
        return abs((other.phi_in_deg - me.phi_in_deg + 180.0) % 360.0 - 180.0) < SAME_PHI_DEG

    # a neighbour lies on the same face: the other face is another transmittance function
    others = [o for j, o in enumerate(incidences) if j != k and value(o) is not None and same_plane(o)
              and o.face == me.face and abs(o.theta_in_deg - me.theta_in_deg) > NORMAL_DEG]
    below = [o for o in others if o.theta_in_deg < me.theta_in_deg]
    above = [o for o in others if o.theta_in_deg > me.theta_in_deg]
    slopes = []
    if below:
        o = max(below, key=lambda i: i.theta_in_deg)
        slopes.append(abs(value(me) - value(o)) / (me.theta_in_deg - o.theta_in_deg))
    if normal:
        # every plane's nearest incidence above normal is a neighbour
        by_phi = {}
        for o in above:
            key = round(o.phi_in_deg / SAME_PHI_DEG)
            if key not in by_phi or o.theta_in_deg < by_phi[key].theta_in_deg:
                by_phi[key] = o
        slopes += [abs(value(o) - value(me)) / o.theta_in_deg for o in by_phi.values()]
    elif above:
        o = min(above, key=lambda i: i.theta_in_deg)
        slopes.append(abs(value(o) - value(me)) / (o.theta_in_deg - me.theta_in_deg))
    return max(slopes) if slopes else None


def with_pointing_terms(incidences: list[IncidenceBRTF], pointing_rms_deg: float) -> list[IncidenceBRTF]:
    """Copies of the incidences with sigma_pointing in their tau and rho budgets."""
    if not (math.isfinite(pointing_rms_deg) and pointing_rms_deg >= 0.0):
        raise ValueError(f"pointing_rms_deg = {pointing_rms_deg!r}, expected a finite number >= 0")
    out = []
    for k, inc in enumerate(incidences):
        spread = pointing_rms_deg * (math.sqrt(2.0) if inc.theta_in_deg < NORMAL_DEG else 1.0)
        budgets = {}
        for side in ("tau", "rho"):
            b: TauBudget | None = getattr(inc, side)
            if b is None:
                continue
            slope = slope_per_deg(incidences, k, side)
            budgets[side] = dataclasses.replace(b, sigma_pointing=None if slope is None else slope * spread)
        out.append(dataclasses.replace(inc, **budgets))
    return out
