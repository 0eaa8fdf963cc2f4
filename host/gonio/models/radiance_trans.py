"""Radiance's "trans" material written as a BRTF (dissertation appendix A, eq. A.6), for
transmission with reflection specularity a4 = 0, colour 1 and a point source:

    BRTF = a6 (1 - a7) / pi
         + a6 a7 exp((2 cos(theta_s) - 2) / a5^2) / (pi a5^2 sqrt(cos(theta_in) cos(theta_out)))

a5 roughness, a6 transmissivity, a7 transmitted specularity, theta_s the angle between
x_out and the forward direction.  The lobe always sits on the forward direction, which is
why it fits aerogel at 60 deg badly (dissertation fig. 6.12).  The cosines under the
square root are held at >= 1e-6 so the grazing limit stays finite (the formula itself
diverges there); the .cal export uses the same floor.
"""
from __future__ import annotations

import numpy as np

from .base import Model, Parameter, weighted_linear_solve
from .calsyntax import cal_args, cal_number
from .directions import SideFrame

COS_FLOOR = 1e-6

_PARAMETERS = (
    Parameter("a5", "1", 1e-3, 2.0, "roughness (width of the forward lobe, about its angle in radians)"),
    Parameter("a6", "1", 0.0, 1.0, "transmissivity: the fraction transmitted"),
    Parameter("a7", "1", 0.0, 1.0, "transmitted specularity: the fraction of a6 in the forward lobe"),
)


class RadianceTrans(Model):
    """Radiance 'trans' as a BRTF: a diffuse part plus a lobe on the forward direction."""

    kind = "trans"

    @property
    def parameters(self):
        return _PARAMETERS

    @property
    def amplitude_of(self):
        return {"a5": "a7"}

    def evaluate(self, p, frame: SideFrame):
        a5, a6, a7 = p
        cos_in = np.maximum(np.cos(frame.theta_in_rad), COS_FLOOR)
        cos_out = np.maximum(frame.oc, COS_FLOOR)
        lobe = np.exp((2.0 * frame.cos_scatter - 2.0) / (a5 * a5)) / (np.pi * a5 * a5 * np.sqrt(cos_in * cos_out))
        return a6 * (1.0 - a7) / np.pi + a6 * a7 * lobe

    def initial_guesses(self, frame, values, sigma):
        # for each roughness the model is linear in u = a6 (1 - a7) and v = a6 a7
        candidates = []
        for a5 in (0.02, 0.05, 0.1, 0.2, 0.4, 0.8):
            cols = np.stack([self.brtf_frame([a5, 1.0, 0.0], frame),
                             self.brtf_frame([a5, 1.0, 1.0], frame)], axis=-1)
            (u, v), chi2 = weighted_linear_solve(cols, values, sigma)
            u, v = max(u, 1e-6), max(v, 1e-6)
            a6 = min(u + v, 0.999)
            candidates.append((chi2, self.clip_to_bounds([a5, a6, v / (u + v)])))
        candidates.sort(key=lambda c: c[0])
        return [c[1] for c in candidates]

    def cal_definitions(self, fname):
        f = cal_number(COS_FLOOR)
        return (
            f"{{ Radiance trans as a BRTF [A.6]: p1 roughness, p2 transmissivity, p3 specularity }}\n"
            f"{fname}(th, o1, o2, oc, {cal_args(3)}) = p2*(1 - p3)/PI\n"
            f"    + p2*p3*exp((2*(-sin(th)*o1 + cos(th)*oc) - 2)/(p1*p1))\n"
            f"      / (PI*p1*p1*sqrt(gonio_maxc(cos(th), {f})*gonio_maxc(oc, {f})));\n"
        )
