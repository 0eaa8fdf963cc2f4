"""Polynomial sums [5.2.1] in the angle theta (radians) to the normal of the outgoing
hemisphere or to the forward direction (angle_variable.py):

    polyN        BRTF = sum_{k=0..N} a_k theta^k
    polyflatN    the same without the linear term, so f'(0) = 0 (a smooth top)
"""
from __future__ import annotations

import numpy as np

from .angle_variable import cal_cosine, check_variable, cosine, suffix
from .base import Model, Parameter, weighted_linear_solve
from .calsyntax import cal_args


class PolynomialSum(Model):
    """Polynomial in the angle, optionally with a horizontal tangent at 0."""

    kind = "poly"

    def __init__(self, order: int = 2, variable: str = "normal", flat: bool = False,
                 side: str = "transmission"):
        super().__init__(side)
        if not (isinstance(order, int) and 1 <= order <= 12):
            raise ValueError(f"polynomial order must be an integer in 1..12, got {order!r}")
        if flat and order < 2:
            raise ValueError("a flat polynomial (no linear term) needs order >= 2")
        self.order = order
        self.variable = check_variable(variable)
        self.flat = bool(flat)
        self.powers = tuple(k for k in range(order + 1) if not (flat and k == 1))
        self._params = tuple(Parameter(f"a{k}", f"1/(sr rad^{k})", -1e8, 1e8, f"coefficient of theta^{k}")
                             for k in self.powers)

    @property
    def has_lobe(self):
        return self.variable == "scatter"

    @property
    def spec(self):
        return f"{'polyflat' if self.flat else 'poly'}{self.order}{suffix(self.variable)}"

    @property
    def parameters(self):
        return self._params

    def _columns(self, frame):
        theta = np.arccos(cosine(frame, self.variable))
        return [theta ** k for k in self.powers]

    def evaluate(self, p, frame):
        return sum(pk * col for pk, col in zip(p, self._columns(frame)))

    def initial_guesses(self, frame, values, sigma):
        coef, _ = weighted_linear_solve(np.stack(self._columns(frame), axis=-1), values, sigma)
        return [self.clip_to_bounds(coef)]

    def cal_definitions(self, fname):
        n = len(self.powers)
        terms = " + ".join(f"p{j + 1}" + "".join("*t" for _ in range(k)) for j, k in enumerate(self.powers))
        return (f"{{ {self.spec}: sum of coefficients times theta^k, powers {list(self.powers)} }}\n"
                f"{fname}(th, o1, o2, oc, {cal_args(n)}) = {fname}_t(acos({cal_cosine(self.variable)}), {cal_args(n)});\n"
                f"{fname}_t(t, {cal_args(n)}) = {terms};\n")
