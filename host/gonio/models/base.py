"""What every BRTF model provides: named, bounded parameters, vectorised evaluation on
arrays of directions, start values for a fit, and its own Radiance function-file text.

A model describes one outgoing hemisphere (its *side*, 'transmission' or 'reflection')
for front incidence and is written in the side's incidence frame (directions.py).  It
returns 0 outside its hemisphere.  Parameters are passed as an array whose last axis
runs over the parameters, so one parameter vector (P,) or one per direction (..., P)
-- as the two-stage model needs -- use the same code.
"""
from __future__ import annotations

import abc
import dataclasses

import numpy as np

from ..geometry.directions import check_side, unit_vectors_from_angles_deg
from .directions import SideFrame, forward_direction, side_frame


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One model parameter: name, unit, fit bounds and what it means."""

    name: str
    unit: str
    lower: float
    upper: float
    meaning: str

    def __post_init__(self):
        if not self.lower < self.upper:
            raise ValueError(f"parameter {self.name}: lower bound {self.lower} must be below upper {self.upper}")


class Model(abc.ABC):
    """Base class of the BRTF models (see the module docstring)."""

    kind: str = ""                       # registry name of the term, e.g. "cosgauss"

    def __init__(self, side: str = "transmission"):
        self.side = check_side(side)

    # --- description -------------------------------------------------------------------
    @property
    @abc.abstractmethod
    def parameters(self) -> tuple[Parameter, ...]:
        """The parameters in the order of the parameter vector."""

    @property
    def spec(self) -> str:
        """Canonical specification string (make_model(spec, side) rebuilds the model)."""
        return self.kind

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def n_params(self) -> int:
        return len(self.parameters)

    @property
    def lower(self) -> np.ndarray:
        return np.array([p.lower for p in self.parameters], dtype=float)

    @property
    def upper(self) -> np.ndarray:
        return np.array([p.upper for p in self.parameters], dtype=float)

    @property
    def amplitude_of(self) -> dict[str, str]:
        """{parameter: amplitude}: the parameter has no effect when that amplitude is 0
        (a vanishing lobe leaves its width and position undetermined)."""
        return {}

    def describe(self) -> str:
        """Human-readable table of the parameters."""
        rows = [f"{self.spec} ({self.side}): " + (self.__doc__ or "").strip().splitlines()[0]]
        for p in self.parameters:
            rows.append(f"  {p.name:<14} [{p.unit}]  bounds [{p.lower:g}, {p.upper:g}]  {p.meaning}")
        return "\n".join(rows)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.spec!r} side={self.side!r}>"

    # --- evaluation -------------------------------------------------------------------
    @abc.abstractmethod
    def evaluate(self, p: list[np.ndarray], frame: SideFrame) -> np.ndarray:
        """BRTF in 1/sr from the parameter arrays p[k] and the side frame; only called
        with directions inside the hemisphere (frame.oc > 0)."""

    def check_params(self, params) -> np.ndarray:
        """params as a float array (..., P); raises on a wrong length or non-finite value."""
        params = np.asarray(params, dtype=float)
        if params.ndim == 0 or params.shape[-1] != self.n_params:
            raise ValueError(f"{self.spec} takes {self.n_params} parameters {self.param_names}, "
                             f"got an array of shape {params.shape}")
        if not np.all(np.isfinite(params)):
            raise ValueError(f"{self.spec}: parameters must be finite, got {params}")
        return params

    def brtf_frame(self, params, frame: SideFrame) -> np.ndarray:
        """BRTF (1/sr) for directions already expressed in the side frame."""
        params = self.check_params(params)
        p = [params[..., k] for k in range(self.n_params)]
        inside = frame.oc > 0.0
        with np.errstate(all="ignore"):
            value = self.evaluate(p, frame)
        value = np.where(inside, value, 0.0)
        value = np.broadcast_to(value, np.broadcast_shapes(np.shape(value), np.shape(inside)))
        if not np.all(np.isfinite(value)):
            bad = np.flatnonzero(~np.isfinite(value))[:3]
            raise FloatingPointError(f"{self.spec}: non-finite BRTF at flat indices {bad.tolist()} "
                                     f"for parameters {params.tolist() if params.ndim == 1 else '(array)'}")
        return np.array(value, dtype=float)

    def brtf(self, params, x_in, x_out) -> np.ndarray:
        """BRTF (1/sr) for front incidence x_in (3,) or (..., 3) and x_out (..., 3)."""
        return self.brtf_frame(params, side_frame(x_in, x_out, self.side))

    def brtf_deg(self, params, theta_in_deg, phi_in_deg, theta_out_deg, phi_out_deg) -> np.ndarray:
        """BRTF (1/sr) for directions given as angles in degrees (sample frame)."""
        return self.brtf(params, unit_vectors_from_angles_deg(theta_in_deg, phi_in_deg),
                         unit_vectors_from_angles_deg(theta_out_deg, phi_out_deg))

    has_lobe: bool = True                # concentrated about a direction other than the normal

    def lobe_axis(self, params, x_in) -> np.ndarray:
        """Direction (3,) about which the model is most concentrated, for quadrature:
        the forward (or mirror) direction for a model with a lobe, else the normal of
        its hemisphere (then the quadrature is exact for smooth functions of the angle)."""
        if not self.has_lobe:
            return np.array([0.0, 0.0, -1.0 if self.side == "transmission" else 1.0])
        return forward_direction(x_in, self.side)

    # --- fitting support --------------------------------------------------------------
    def smooth_variant(self) -> "Model | None":
        """A model with the same parameters and no kink, fitted first to give this one a
        start (None: not needed)."""
        return None

    @abc.abstractmethod
    def initial_guesses(self, frame: SideFrame, values: np.ndarray, sigma: np.ndarray) -> list[np.ndarray]:
        """Start vectors for a fit to `values` (1/sr) at the frame's directions, best first."""

    def clip_to_bounds(self, params) -> np.ndarray:
        """params moved strictly inside the bounds (as least_squares requires of x0)."""
        lo, hi = self.lower, self.upper
        span = hi - lo
        return np.clip(np.asarray(params, dtype=float), lo + 1e-9 * span, hi - 1e-9 * span)

    # --- Radiance function file -------------------------------------------------------
    @abc.abstractmethod
    def cal_definitions(self, fname: str) -> str:
        """Radiance function-file text defining fname(th, o1, o2, oc, p1, ..., pP): the
        BRTF for theta_in th (radians) and x_out in the side frame, for oc > 0.  It may
        use the helpers of calsyntax.CAL_HELPERS."""


def weighted_linear_solve(columns: np.ndarray, values: np.ndarray, sigma: np.ndarray) -> tuple[np.ndarray, float]:
    """Weighted linear least squares: coefficients c minimising |(columns c - values)/sigma|^2
    and that chi^2.  columns: (N, L)."""
    a = columns / sigma[:, None]
    b = values / sigma
    coef, *_ = np.linalg.lstsq(a, b, rcond=None)
    chi2 = float(np.sum((a @ coef - b) ** 2))
    return coef, chi2
