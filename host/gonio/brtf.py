"""The measured BRTF of a sample, in memory: what reduction produces and what fitting,
export, plotting and integration consume.  docs/formats.md describes how it is
stored (the reduced HDF5 file); pab-opto files from other goniophotometers import
into the same classes.

Conventions (DESIGN.md 3): directions in the sample frame, theta from the front
normal +z in [0, 180] degrees (theta_out > 90 is transmission), phi counter-clockwise
from +x seen from the front, in [0, 360).  BRTF in 1/sr.

Faces: the sample frame belongs to the sample, so turning the sample over turns its
frame with it.  An incidence on the back face (face = "back") is described in the
frame of the back face -- z its outward normal, the front frame turned 180 deg about
y: (x, y, z)_back = (-x, y, -z)_front -- so the same code reduces, integrates and
plots either face, and BRTF(theta_out > 90) is always transmission *through* the
sample from the lit face.
"""
from __future__ import annotations

import dataclasses

import numpy as np

FACES = ("front", "back")


@dataclasses.dataclass
class TauBudget:
    """Direct-hemispherical transmittance (or reflectance) of one incidence with its
    error budget.  All sigmas are one standard deviation, absolute."""

    value: float                 # best estimate (trapezoid + its P2 correction + missing band, sphere.integrate)
    sigma_statistical: float     # from the per-point sigmas (eq. 3.7), uncorrelated part
    sigma_reference: float       # from the reference-beam integral Sigma and R0 (fully correlated)
    sigma_discretisation: float  # |quadratic - trapezoid|, the correction's size (gonio.sphere.quadratic)
    sigma_missing: float = 0.0   # estimated contribution of directions not measured
    value_voronoi: float = float("nan")
    value_trapezoid: float = float("nan")
    missing_estimate: float = 0.0  # included in value: the estimated contribution of the unmeasured band
    value_quadratic: float = float("nan")  # the quadratic (P2) rule over the measured region
    coverage: float = 1.0        # fraction of the hemisphere's projected solid angle measured
    value_half_a: float | None = None  # the same rule on every other line (one half, then the other):
    value_half_b: float | None = None  # their spread gives sigma_discretisation (None: not halved)
    halving_reach: float | None = None  # how much of the trapezoid's error the halves saw (sphere.halving_reach)
    sigma_pointing: float | None = None  # |d tau / d theta_in| x the lamp's pointing (None: no neighbouring incidence)

    @property
    def sigma(self) -> float:
        """Total one-sigma uncertainty (components added in quadrature)."""
        return float(np.sqrt(self.sigma_statistical**2 + self.sigma_reference**2 +
                             self.sigma_discretisation**2 + self.sigma_missing**2 + (self.sigma_pointing or 0.0)**2))


@dataclasses.dataclass
class IncidenceBRTF:
    """The reduced BRTF of one incidence direction."""

    theta_in_deg: float
    phi_in_deg: float
    theta_out_deg: np.ndarray    # (N,)
    phi_out_deg: np.ndarray      # (N,)
    brtf: np.ndarray             # (N,) 1/sr
    sigma: np.ndarray            # (N,) 1/sr, statistical one-sigma per point
    solid_angle_sr: np.ndarray | None = None  # (N,) Voronoi cell of each point in its hemisphere
    tau: TauBudget | None = None  # transmission hemisphere (theta_out >= 90)
    rho: TauBudget | None = None  # reflection hemisphere (theta_out <= 90)
    face: str = "front"           # the lit face: "front" or "back" (directions in that face's frame)

    def __post_init__(self):
        if self.face not in FACES:
            raise ValueError(f"face {self.face!r}: expected one of {', '.join(FACES)}")
        for name in ("theta_out_deg", "phi_out_deg", "brtf", "sigma"):
            setattr(self, name, np.asarray(getattr(self, name), dtype=float))
        n = self.brtf.shape
        for name in ("theta_out_deg", "phi_out_deg", "sigma"):
            if getattr(self, name).shape != n:
                raise ValueError(f"{name} has shape {getattr(self, name).shape}, expected {n} like brtf")
        if self.solid_angle_sr is not None:
            self.solid_angle_sr = np.asarray(self.solid_angle_sr, dtype=float)
            if self.solid_angle_sr.shape != n:
                raise ValueError(f"solid_angle_sr has shape {self.solid_angle_sr.shape}, expected {n}")

    @property
    def transmission(self) -> np.ndarray:
        """Mask of the points in the transmission hemisphere (the equator, theta_out = 90,
        belongs to both hemispheres, as in gonio.sphere)."""
        return self.theta_out_deg >= 90.0

    def directions(self) -> np.ndarray:
        """(N, 3) unit vectors x_out in the sample frame."""
        t, p = np.radians(self.theta_out_deg), np.radians(self.phi_out_deg)
        return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)


@dataclasses.dataclass
class ReducedRun:
    """A sample's reduced measurement: one IncidenceBRTF per incidence direction."""

    sample_name: str
    incidences: list[IncidenceBRTF]
    metadata: dict = dataclasses.field(default_factory=dict)
