"""The two-stage model: every parameter of a per-incidence model as a polynomial (linear
or cubic, dissertation fig. 6.15) in theta_in, or a piecewise cubic through its fitted
values (fit/two_stage.py), so one model holds for every incidence.

    a_k(theta_in) = sum_j c_kj x^j,    x = 1 - cos(theta_in)

x is even in theta_in: an incidence at +t and at -t through the normal are neighbours,
and the parameters (so the BRTF and tau_dh) of a sample must be smooth across normal
incidence, where they are flat.  A polynomial in theta_in itself has a kink there (its
linear term), which drew the demo's aerogel from 0, 30, 60 deg 12-13 % low at 10 and 20
deg; in x a line is already flat at 0.  x also makes the curves polynomials in the
incidence cosine, the variable Fresnel terms and projected areas are smooth in.  Files of
version 1 used x = theta_in_deg / 90 (variable "theta/90"); they are read as such.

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
JSON form: to_dict()/from_dict(), format "gonio-two-stage-model" version 2 (each side names its
theta_in_variable; a piecewise curve has "breaks"); version 1 files are read too.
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
VERSION = 2
READABLE_VERSIONS = (1, 2)
X_SCALE_DEG = 90.0
EVEN_VARIABLE = "1-cos"
LEGACY_VARIABLE = "theta/90"
# the curve variable x of theta_in (deg), its meaning and its Radiance .cal expression of
# an angle expression in degrees
VARIABLES = {
    EVEN_VARIABLE: (lambda t: 1.0 - np.cos(np.radians(t)), "x = 1 - cos(theta_in)", "1-cos(({t})*PI/180)"),
    LEGACY_VARIABLE: (lambda t: t / X_SCALE_DEG, "x = theta_in_deg / 90", "({t})/90"),
}


def curve_variable(name: str):
    """x(theta_in_deg) of a named curve variable."""
    try:
        return VARIABLES[name][0]
    except KeyError:
        raise ValueError(f"unknown theta_in variable {name!r}; expected one of {sorted(VARIABLES)}") from None


@dataclasses.dataclass
class ParameterCurve:
    """One parameter as a polynomial in x(theta_in) (the module docstring's variable), or,
    with breaks, a piecewise polynomial: piece i on [breaks[i], breaks[i+1]] is
    sum_j coefficients[i][j] (x - breaks[i])^j (the first and last pieces continue
    beyond their ends)."""

    name: str
    coefficients: np.ndarray                 # c_0 .. c_d; with breaks (n_pieces, d + 1)
    chi2_per_dof: float | None = None        # of the stage-2 fit (None: no degrees of freedom)
    n_incidences: int = 0                    # incidences the curve was fitted to
    note: str = ""
    variable: str = EVEN_VARIABLE
    breaks: np.ndarray | None = None         # x at the pieces' ends, ascending (n_pieces + 1)

    def __post_init__(self):
        curve_variable(self.variable)
        self.coefficients = np.atleast_1d(np.asarray(self.coefficients, dtype=float))
        if self.breaks is None:
            if self.coefficients.ndim != 1 or self.coefficients.size == 0:
                raise ValueError(f"curve {self.name}: coefficients must be a non-empty list")
        else:
            self.breaks = np.asarray(self.breaks, dtype=float)
            if (self.breaks.ndim != 1 or self.breaks.size < 2 or np.any(np.diff(self.breaks) <= 0)
                    or not np.all(np.isfinite(self.breaks))):
                raise ValueError(f"curve {self.name}: breaks must be at least 2 finite ascending values")
            if self.coefficients.ndim != 2 or self.coefficients.shape[0] != self.breaks.size - 1:
                raise ValueError(f"curve {self.name}: a piecewise curve needs one row of coefficients per piece "
                                 f"({self.breaks.size - 1}), got shape {self.coefficients.shape}")
        if not np.all(np.isfinite(self.coefficients)):
            raise ValueError(f"curve {self.name}: coefficients must be finite")

    @property
    def degree(self) -> int:
        return self.coefficients.shape[-1] - 1

    @property
    def piecewise(self) -> bool:
        return self.breaks is not None

    def __call__(self, theta_in_deg) -> np.ndarray:
        x = curve_variable(self.variable)(np.asarray(theta_in_deg, dtype=float))
        if self.breaks is None:
            coef, local = self.coefficients[None, :], x
            piece = np.zeros(x.shape, dtype=int)
        else:
            piece = np.clip(np.searchsorted(self.breaks, x, side="right") - 1, 0, self.breaks.size - 2)
            coef, local = self.coefficients, x - self.breaks[piece]
        value = np.zeros_like(x)
        for j in range(coef.shape[1] - 1, -1, -1):
            value = value * local + coef[piece, j]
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
        if len({c.variable for c in self.curves}) > 1:
            raise ValueError(f"the curves of {self.model.spec} use different theta_in variables "
                             f"{sorted({c.variable for c in self.curves})}; expected one")

    @property
    def variable(self) -> str:
        return self.curves[0].variable if self.curves else EVEN_VARIABLE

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
                "theta_in_variable": VARIABLES[part.variable][1],
                "parameters": [
                    {"name": c.name, "unit": p.unit, "meaning": p.meaning,
                     "bounds": [p.lower, p.upper], "degree": c.degree,
                     "coefficients": c.coefficients.tolist(),
                     **({"breaks": c.breaks.tolist()} if c.piecewise else {}),
                     "chi2_per_dof": _finite_or_none(c.chi2_per_dof),
                     "n_incidences": int(c.n_incidences), "note": c.note}
                    for c, p in zip(part.curves, part.model.parameters)],
            }
        return {
            "format": FORMAT, "version": VERSION,
            "sample_name": self.sample_name,
            "frame": "sample frame (DESIGN.md 3): theta from the front normal +z in [0, 180] deg, "
                     "theta_out > 90 is transmission, phi counter-clockwise from +x seen from the front",
            "theta_in_variable": "a_k = sum_j coefficients[j] x^j, x as each side's theta_in_variable "
                                 "(x = 1 - cos(theta_in): even at normal incidence); a curve with breaks is "
                                 "piecewise: on [breaks[i], breaks[i+1]] sum_j coefficients[i][j] (x - breaks[i])^j",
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
        if d.get("version") not in READABLE_VERSIONS:
            raise ValueError(f"{FORMAT} version {d.get('version')} is not supported (expected one of {READABLE_VERSIONS})")
        meanings = {meaning: name for name, (_, meaning, _) in VARIABLES.items()}

        def side_model(sd, side):
            if sd is None:
                return None
            model = make_model(sd["model"], side)
            if d["version"] == 1:
                variable = LEGACY_VARIABLE
            elif sd.get("theta_in_variable") in meanings:
                variable = meanings[sd["theta_in_variable"]]
            else:
                raise ValueError(f"{side}: theta_in_variable {sd.get('theta_in_variable')!r} is not one of "
                                 f"{sorted(meanings)}")
            curves = [ParameterCurve(name=q["name"], coefficients=q["coefficients"],
                                     chi2_per_dof=q.get("chi2_per_dof"), n_incidences=q.get("n_incidences", 0),
                                     note=q.get("note", ""), variable=variable, breaks=q.get("breaks"))
                      for q in sd["parameters"]]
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
