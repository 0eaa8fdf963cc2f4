"""The two-stage model: every parameter of a per-incidence model as a polynomial (linear
or cubic, dissertation fig. 6.15) in theta_in, so one model holds for every incidence.

    a_k(theta_in) = sum_j c_kj x^j,    x = theta_in_deg / 90

Outside the measured range of theta_in the parameters are held at their value at the
nearest end, and every parameter is clipped to its model's bounds, so an extrapolated
cubic cannot turn a width negative.  The full BRTF over both hemispheres:

    front incidence (z_in > 0):  transmission model for z_out < 0, reflection model for
                                 z_out > 0 (0 if none was fitted)
    back incidence  (z_in < 0):  transmission by Helmholtz reciprocity,
                                 BRTF(x_in, x_out) = BRTF(x_out, x_in);  back reflection
                                 was not measured and is 0
    z_in = 0 or z_out = 0:       0

The exported Radiance function file evaluates exactly this (export/radiance_cal.py).
JSON form: to_dict()/from_dict(), format "gonio-two-stage-model" version 1.
"""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from ..geometry.directions import check_side, unit_vectors_from_angles_deg
from .base import Model
from .directions import normalise, side_frame
from .registry import make_model

FORMAT = "gonio-two-stage-model"
VERSION = 1
X_SCALE_DEG = 90.0


@dataclasses.dataclass
class ParameterCurve:
    """One parameter as a polynomial in x = theta_in_deg / 90."""

    name: str
    coefficients: np.ndarray                 # c_0 .. c_d
    chi2_per_dof: float | None = None        # of the stage-2 fit (None: no degrees of freedom)
    n_incidences: int = 0                    # incidences the curve was fitted to
    note: str = ""

    def __post_init__(self):
        self.coefficients = np.atleast_1d(np.asarray(self.coefficients, dtype=float))
        if self.coefficients.ndim != 1 or self.coefficients.size == 0:
            raise ValueError(f"curve {self.name}: coefficients must be a non-empty list")
        if not np.all(np.isfinite(self.coefficients)):
            raise ValueError(f"curve {self.name}: coefficients must be finite")

    @property
    def degree(self) -> int:
        return self.coefficients.size - 1

    def __call__(self, theta_in_deg) -> np.ndarray:
        x = np.asarray(theta_in_deg, dtype=float) / X_SCALE_DEG
        value = np.zeros_like(x)
        for c in self.coefficients[::-1]:
            value = value * x + c
        return value


@dataclasses.dataclass
class SideModel:
    """A per-incidence model on one side with one curve per parameter."""

    model: Model
    curves: list[ParameterCurve]

    def __post_init__(self):
        names = [c.name for c in self.curves]
        if tuple(names) != self.model.param_names:
            raise ValueError(f"curves {names} do not match the parameters {self.model.param_names} "
                             f"of {self.model.spec}")

    @property
    def side(self) -> str:
        return self.model.side

    def params_at(self, theta_in_deg, theta_range_deg) -> np.ndarray:
        """(..., P) parameters at theta_in (held inside the range, clipped to the bounds)."""
        lo, hi = theta_range_deg
        t = np.clip(np.asarray(theta_in_deg, dtype=float), lo, hi)
        p = np.stack([c(t) for c in self.curves], axis=-1)
        return np.clip(p, self.model.lower, self.model.upper)


@dataclasses.dataclass
class TwoStageModel:
    """A BRTF model valid for every incidence (see the module docstring)."""

    theta_in_range_deg: tuple[float, float]
    transmission: SideModel | None = None
    reflection: SideModel | None = None
    sample_name: str = ""
    metadata: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        lo, hi = (float(v) for v in self.theta_in_range_deg)
        if not (0.0 <= lo <= hi < 90.0):
            raise ValueError(f"theta_in range must satisfy 0 <= lo <= hi < 90 deg, got {self.theta_in_range_deg}")
        self.theta_in_range_deg = (lo, hi)
        if self.transmission is None and self.reflection is None:
            raise ValueError("a two-stage model needs a transmission or a reflection part")
        for name, part in (("transmission", self.transmission), ("reflection", self.reflection)):
            if part is not None and part.side != name:
                raise ValueError(f"the {name} part describes the {part.side} side")

    def part(self, side: str) -> SideModel | None:
        return self.transmission if check_side(side) == "transmission" else self.reflection

    def params_at(self, side: str, theta_in_deg) -> np.ndarray:
        part = self.part(side)
        if part is None:
            raise ValueError(f"the model has no {side} part")
        return part.params_at(theta_in_deg, self.theta_in_range_deg)

    # --- evaluation -------------------------------------------------------------------
    def _side_value(self, side: str, x_in: np.ndarray, x_out: np.ndarray) -> np.ndarray:
        """Front-incidence value of one side for matched (N, 3) arrays with z_in > 0."""
        part = self.part(side)
        if part is None or x_in.shape[0] == 0:
            return np.zeros(x_in.shape[0])
        theta_in_deg = np.degrees(np.arccos(np.clip(x_in[:, 2], -1.0, 1.0)))
        params = part.params_at(theta_in_deg, self.theta_in_range_deg)
        return part.model.brtf_frame(params, side_frame(x_in, x_out, side))

    def brtf(self, x_in, x_out) -> np.ndarray:
        """BRTF (1/sr) over both hemispheres; x_in (3,) or (N, 3), x_out (N, 3) or (3,)."""
        x_in = normalise(np.asarray(x_in, dtype=float))
        x_out = normalise(np.asarray(x_out, dtype=float))
        shape = np.broadcast_shapes(x_in.shape, x_out.shape)
        if shape[-1] != 3:
            raise ValueError(f"directions must have 3 components, got shapes {x_in.shape}, {x_out.shape}")
        xi = np.broadcast_to(x_in, shape).reshape(-1, 3)
        xo = np.broadcast_to(x_out, shape).reshape(-1, 3)
        out = np.zeros(xi.shape[0])
        front = xi[:, 2] > 0.0
        back = ~front
        t_front = front & (xo[:, 2] < 0.0)
        r_front = front & (xo[:, 2] > 0.0)
        t_back = back & (xo[:, 2] > 0.0) & (xi[:, 2] < 0.0)      # reciprocity: swap the roles
        out[t_front] = self._side_value("transmission", xi[t_front], xo[t_front])
        out[r_front] = self._side_value("reflection", xi[r_front], xo[r_front])
        out[t_back] = self._side_value("transmission", xo[t_back], xi[t_back])
        return out.reshape(shape[:-1])

    def brtf_deg(self, theta_in_deg, phi_in_deg, theta_out_deg, phi_out_deg) -> np.ndarray:
        """BRTF (1/sr) for angles in degrees (sample frame)."""
        return self.brtf(unit_vectors_from_angles_deg(theta_in_deg, phi_in_deg),
                         unit_vectors_from_angles_deg(theta_out_deg, phi_out_deg))

    # --- JSON ---------------------------------------------------------------------------
    def to_dict(self) -> dict:
        def side_dict(part: SideModel | None):
            if part is None:
                return None
            return {
                "model": part.model.spec,
                "side": part.side,
                "parameters": [
                    {"name": c.name, "unit": p.unit, "meaning": p.meaning,
                     "bounds": [p.lower, p.upper], "degree": c.degree,
                     "coefficients": [float(v) for v in c.coefficients],
                     "chi2_per_dof": _finite_or_none(c.chi2_per_dof),
                     "n_incidences": int(c.n_incidences), "note": c.note}
                    for c, p in zip(part.curves, part.model.parameters)],
            }
        return {
            "format": FORMAT, "version": VERSION,
            "sample_name": self.sample_name,
            "frame": "sample frame (DESIGN.md 3): theta from the front normal +z in [0, 180] deg, "
                     "theta_out > 90 is transmission, phi counter-clockwise from +x seen from the front",
            "theta_in_variable": "x = theta_in_deg / 90; a_k = sum_j coefficients[j] x^j",
            "theta_in_range_deg": list(self.theta_in_range_deg),
            "outside_range": "parameters held at their value at the nearest end of theta_in_range_deg, "
                             "then clipped to the parameter bounds",
            "back_incidence": "transmission by reciprocity BRTF(x_in, x_out) = BRTF(x_out, x_in); "
                              "back reflection not modelled (0)",
            "transmission": side_dict(self.transmission),
            "reflection": side_dict(self.reflection),
            "metadata": self.metadata,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "TwoStageModel":
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise ValueError(f"not a {FORMAT} document (format = {d.get('format') if isinstance(d, dict) else d!r})")
        if d.get("version") != VERSION:
            raise ValueError(f"{FORMAT} version {d.get('version')} is not supported (expected {VERSION})")

        def side_model(sd, side):
            if sd is None:
                return None
            model = make_model(sd["model"], side)
            curves = [ParameterCurve(name=q["name"], coefficients=q["coefficients"],
                                     chi2_per_dof=q.get("chi2_per_dof"), n_incidences=q.get("n_incidences", 0),
                                     note=q.get("note", "")) for q in sd["parameters"]]
            return SideModel(model, curves)

        return cls(theta_in_range_deg=tuple(d["theta_in_range_deg"]),
                   transmission=side_model(d.get("transmission"), "transmission"),
                   reflection=side_model(d.get("reflection"), "reflection"),
                   sample_name=d.get("sample_name", ""), metadata=d.get("metadata", {}))

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1, allow_nan=False)

    @classmethod
    def from_json(cls, text: str) -> "TwoStageModel":
        return cls.from_dict(json.loads(text))


def _finite_or_none(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None
