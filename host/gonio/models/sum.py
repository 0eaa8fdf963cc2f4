"""A model that is the sum of other models on the same side, e.g. "lambert+gauss".

Its parameters are the parts' parameters, each name prefixed with the part's spec (and
'#k' when a spec repeats): "lambert.r_hh", "gauss#2.width_deg".
"""
from __future__ import annotations

import numpy as np

from .base import Model, Parameter
from .calsyntax import cal_args


class SumModel(Model):
    """Sum of model terms, each with its own parameters."""

    kind = "sum"

    def __init__(self, parts: list[Model]):
        if len(parts) < 2:
            raise ValueError("a sum needs at least two terms")
        sides = {p.side for p in parts}
        if len(sides) != 1:
            raise ValueError(f"all terms of a sum must describe the same side, got {sorted(sides)}")
        super().__init__(parts[0].side)
        self.parts = list(parts)
        specs = [p.spec for p in parts]
        self.prefixes = []
        for k, s in enumerate(specs):
            n_same = specs.count(s)
            idx = specs[:k + 1].count(s)
            self.prefixes.append(f"{s}#{idx}" if n_same > 1 else s)
        self._params = tuple(Parameter(f"{pre}.{q.name}", q.unit, q.lower, q.upper, q.meaning)
                             for pre, part in zip(self.prefixes, parts) for q in part.parameters)
        self._slices = []
        start = 0
        for part in parts:
            self._slices.append(slice(start, start + part.n_params))
            start += part.n_params

    @property
    def spec(self):
        return "+".join(p.spec for p in self.parts)

    @property
    def parameters(self):
        return self._params

    @property
    def amplitude_of(self):
        out = {}
        for pre, part in zip(self.prefixes, self.parts):
            for k, v in part.amplitude_of.items():
                out[f"{pre}.{k}"] = f"{pre}.{v}"
        return out

    def evaluate(self, p, frame):
        return sum(part.evaluate(p[s], frame) for part, s in zip(self.parts, self._slices))

    @property
    def has_lobe(self):
        return any(p.has_lobe for p in self.parts)

    def lobe_axis(self, params, x_in):
        # the axis of the last term with a lobe (the normal if none has one)
        params = np.asarray(params, dtype=float)
        axis = super().lobe_axis(params, x_in)
        for part, s in zip(self.parts, self._slices):
            if part.has_lobe:
                axis = part.lobe_axis(params[s], x_in)
        return axis

    def initial_guesses(self, frame, values, sigma):
        # each term starts from what the terms before it leave unexplained
        residual = np.asarray(values, dtype=float)
        pieces = []
        for part in self.parts:
            guesses = part.initial_guesses(frame, residual, sigma)
            pieces.append(guesses)
            residual = residual - part.brtf_frame(guesses[0], frame)
        combos = [np.concatenate([g[0] for g in pieces])]
        for alt in pieces[-1][1:3]:
            combos.append(np.concatenate([g[0] for g in pieces[:-1]] + [alt]))
        return [self.clip_to_bounds(c) for c in combos]

    def cal_definitions(self, fname):
        text = []
        calls = []
        for k, (part, s) in enumerate(zip(self.parts, self._slices)):
            sub = f"{fname}_{k + 1}"
            text.append(part.cal_definitions(sub))
            args = ", ".join(f"p{j + 1}" for j in range(s.start, s.stop))
            calls.append(f"{sub}(th, o1, o2, oc, {args})")
        text.append(f"{fname}(th, o1, o2, oc, {cal_args(self.n_params)}) = {' + '.join(calls)};\n")
        return "".join(text)
