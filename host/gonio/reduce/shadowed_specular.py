"""A specular reflection the detector cannot see: its estimate and sigma in rho_dh.

At theta_in = 0 the mirror direction of x_in is x_in itself, and up to theta_in ~ 1.75
deg its peak reaches into the detector's shadow about the lamp (scan/retro_shadow.py):
the reduction leaves that cap out as a hole, and the hole's interpolation from its rim
(sphere/missing_hole.py) holds the diffuse light there, not the peak.  The peak's flux is
then estimated from what the same run measured, never taken as zero:

* from the incidences of the run (same face, same phi_in) whose specular peak was clear
  and measured: its flux F there is rho_dh with the peak less rho_dh with the peak's
  box left out (the triangles across the box then hold the diffuse light alone).  A
  specular reflectance is even in theta_in about the normal (a Fresnel reflectance is
  flat there: 0.0817 at 0, 0.0840 at 30, 0.157 at 60 deg for a pane of n = 1.52), so
  with two such incidences F = A + B theta^2 through the two nearest gives the
  estimate, and its distance from the nearest one's F the sigma (from 30 and 60 deg:
  0.060 +- 0.024 against 0.0817); with one, F itself with a sigma of F sin^2(theta_j),
  the change a theta^2 term the size of F makes that far out (from 30 deg: 0.084 +- 0.021);
* with none, what energy allows: the flux is between 0 and 1 - tau_dh - rho_dh (tau_dh
  where the run measured transmission, else 0), the estimate its middle and the sigma
  half its width.

Each estimate is added to rho_dh's value and missing_estimate, its sigma to
sigma_missing, and a warning says so.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..brtf import IncidenceBRTF


@dataclasses.dataclass(frozen=True)
class SpecularSeen:
    """What an incidence measured of its specular peak: flux None where the peak fell
    in the shadow (or reflection was not measured)."""

    theta_in_deg: float
    phi_in_deg: float
    face: str
    flux: float | None


def estimate(target: SpecularSeen, seen: list[SpecularSeen], inc: IncidenceBRTF) -> tuple[float, float, str]:
    """(estimate, sigma, where it came from) of the target's shadowed specular flux."""
    near = sorted((s for s in seen if s.flux is not None and s.face == target.face and
                   abs(s.phi_in_deg - target.phi_in_deg) < 1e-6 and s.theta_in_deg != target.theta_in_deg),
                  key=lambda s: abs(s.theta_in_deg - target.theta_in_deg))
    t2 = math.radians(target.theta_in_deg) ** 2
    if len(near) >= 2 and abs(near[0].theta_in_deg) != abs(near[1].theta_in_deg):
        (a, fa), (b, fb) = [(math.radians(s.theta_in_deg) ** 2, s.flux) for s in near[:2]]
        slope = (fb - fa) / (b - a)
        value = fa + slope * (t2 - a)
        return value, abs(value - fa), (f"the specular flux measured at theta_in {near[0].theta_in_deg:g} and "
                                        f"{near[1].theta_in_deg:g} deg, even in theta_in")
    if near:
        s = near[0]
        return s.flux, abs(s.flux) * math.sin(math.radians(s.theta_in_deg)) ** 2, (
            f"the specular flux measured at theta_in {s.theta_in_deg:g} deg")
    rho = inc.rho.value if inc.rho is not None else 0.0
    tau = inc.tau.value if inc.tau is not None else 0.0
    room = max(1.0 - rho - tau, 0.0)
    return 0.5 * room, 0.5 * room, (f"energy alone (no incidence of the run measured it): between 0 and "
                                    f"1 - tau_dh - rho_dh = {room:.4f}")


def with_shadowed_specular(incidences: list[IncidenceBRTF], seen: list[SpecularSeen],
                           hole_deg: list[float]) -> tuple[list[IncidenceBRTF], list[str]]:
    """The incidences with each shadowed specular peak's estimate in rho_dh, and the
    warnings that say so.  seen[k], hole_deg[k]: incidence k's specular flux (None where
    in the shadow) and the radius of its hole about x_in."""
    out, warnings = [], []
    for inc, s, r in zip(incidences, seen, hole_deg):
        if s.flux is not None or inc.rho is None:
            out.append(inc)
            continue
        value, sigma, source = estimate(s, seen, inc)
        b = inc.rho
        rho = dataclasses.replace(b, value=b.value + value, missing_estimate=b.missing_estimate + value,
                                  sigma_missing=float(np.hypot(b.sigma_missing, sigma)))
        out.append(dataclasses.replace(inc, rho=rho))
        warnings.append(f"theta_in {inc.theta_in_deg:g} deg ({inc.face} face): the specular reflection falls in "
                        f"the detector's shadow about the lamp (within {r:.2f} deg of x_in) and was not measured; "
                        f"rho_dh holds an estimate of it, {value:.4f} +- {sigma:.4f}, from {source}")
    return out, warnings
