"""Cosine-power building blocks [5.2.1] in the cosine c of the angle to the normal of
the outgoing hemisphere or to the forward direction (angle_variable.py):

    cospowN      BRTF = sum_{k=0..N} a_k c^k          (linear in a_k; c < 0 counts as 0)
    cospowreal   BRTF = b1 c^b2 + b3 c^b4              (two powers with real exponents)
"""
from __future__ import annotations

import numpy as np

from .angle_variable import cal_cosine, check_variable, cosine, suffix
from .base import Model, Parameter, weighted_linear_solve
from .calsyntax import cal_args


class CosinePowerSum(Model):
    """Sum of integer cosine powers, sum_k a_k c^k."""

    kind = "cospow"

    def __init__(self, order: int = 2, variable: str = "normal", side: str = "transmission"):
        super().__init__(side)
        if not (isinstance(order, int) and 0 <= order <= 12):
            raise ValueError(f"cospow order must be an integer in 0..12, got {order!r}")
        self.order = order
        self.variable = check_variable(variable)
        self._params = tuple(Parameter(f"a{k}", "1/sr", -1e6, 1e6, f"coefficient of c^{k}")
                             for k in range(order + 1))

    @property
    def has_lobe(self):
        return self.variable == "scatter"

    @property
    def spec(self):
        return f"cospow{self.order}{suffix(self.variable)}"

    @property
    def parameters(self):
        return self._params

    def evaluate(self, p, frame):
        c = np.maximum(cosine(frame, self.variable), 0.0)
        total = 0.0 * c
        for k in range(self.order, -1, -1):      # Horner
            total = total * c + p[k]
        return total

    def initial_guesses(self, frame, values, sigma):
        c = np.maximum(cosine(frame, self.variable), 0.0)
        cols = np.stack([c ** k for k in range(self.order + 1)], axis=-1)
        coef, _ = weighted_linear_solve(cols, values, sigma)
        return [self.clip_to_bounds(coef)]

    def cal_definitions(self, fname):
        n = self.order + 1
        horner = f"p{n}"
        for k in range(n - 1, 0, -1):
            horner = f"p{k} + c*({horner})"
        return (f"{{ {self.spec}: sum of p(k+1) c^k }}\n"
                f"{fname}(th, o1, o2, oc, {cal_args(n)}) = {fname}_h(gonio_pos({cal_cosine(self.variable)}), {cal_args(n)});\n"
                f"{fname}_h(c, {cal_args(n)}) = {horner};\n")


class CosinePowerPair(Model):
    """Two cosine powers with real exponents, b1 c^b2 + b3 c^b4."""

    kind = "cospowreal"

    def __init__(self, variable: str = "normal", side: str = "transmission"):
        super().__init__(side)
        self.variable = check_variable(variable)

    @property
    def has_lobe(self):
        return self.variable == "scatter"

    @property
    def spec(self):
        return f"cospowreal{suffix(self.variable)}"

    @property
    def parameters(self):
        return (Parameter("b1", "1/sr", 0.0, 1e6, "amplitude of the first power"),
                Parameter("b2", "1", 0.0, 1e4, "exponent of the first power"),
                Parameter("b3", "1/sr", 0.0, 1e6, "amplitude of the second power"),
                Parameter("b4", "1", 0.0, 1e4, "exponent of the second power"))

    @property
    def amplitude_of(self):
        return {"b2": "b1", "b4": "b3"}

    @staticmethod
    def _pow(c, e):
        return np.where(c > 0.0, np.exp(e * np.log(np.where(c > 0.0, c, 1.0))), 0.0)

    def evaluate(self, p, frame):
        b1, b2, b3, b4 = p
        c = cosine(frame, self.variable)
        return b1 * self._pow(c, b2) + b3 * self._pow(c, b4)

    def initial_guesses(self, frame, values, sigma):
        c = cosine(frame, self.variable)
        candidates = []
        for e1, e2 in ((0.5, 5.0), (1.0, 20.0), (1.0, 100.0), (0.3, 2.0)):
            cols = np.stack([self._pow(c, e1), self._pow(c, e2)], axis=-1)
            coef, chi2 = weighted_linear_solve(cols, values, sigma)
            candidates.append((chi2, self.clip_to_bounds([max(coef[0], 1e-9), e1, max(coef[1], 1e-9), e2])))
        candidates.sort(key=lambda c: c[0])
        return [c[1] for c in candidates]

    def cal_definitions(self, fname):
        return (f"{{ {self.spec}: p1 c^p2 + p3 c^p4 }}\n"
                f"{fname}(th, o1, o2, oc, {cal_args(4)}) = {fname}_c({cal_cosine(self.variable)}, {cal_args(4)});\n"
                f"{fname}_c(c, {cal_args(4)}) = p1*gonio_pow(c, p2) + p3*gonio_pow(c, p4);\n")
