"""Lambertian part: a constant BRTF r_hh / pi over the hemisphere [2.67]."""
from __future__ import annotations

import numpy as np

from .base import Model, Parameter, weighted_linear_solve
from .calsyntax import cal_args

_PARAMETERS = (
    Parameter("r_hh", "1", 0.0, 1.0, "hemispherical fraction scattered into this side (rho_hh or tau_hh); "
              "BRTF = r_hh / pi"),
)


class Lambert(Model):
    """Lambertian diffuser: BRTF = r_hh / pi."""

    kind = "lambert"
    has_lobe = False

    @property
    def parameters(self):
        return _PARAMETERS

    def evaluate(self, p, frame):
        (r_hh,) = p
        return r_hh / np.pi + 0.0 * frame.oc

    def initial_guesses(self, frame, values, sigma):
        coef, _ = weighted_linear_solve(np.full((values.size, 1), 1.0 / np.pi), values, sigma)
        return [self.clip_to_bounds(coef)]

    def cal_definitions(self, fname):
        return (f"{{ Lambert: p1 = r_hh }}\n"
                f"{fname}(th, o1, o2, oc, {cal_args(1)}) = p1/PI;\n")
