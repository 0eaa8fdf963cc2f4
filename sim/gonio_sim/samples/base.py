"""What a sample is to the simulator: a BRTF with its exact hemispherical integrals.

A sample's light redirection has up to four kinds of parts, each averaged over the
instrument's kernel in its own way (instrument.py):

  smooth    a finite BRTF that varies slowly on the kernel's scale (<= 1 deg):
            averaged node by node over source, footprint and aperture;
  bands     a finite BRTF that is constant on boxes of the translation coordinates of a
            profile (lamellas) with sharp edges: averaged through the kernel's edge
            spread function;
  deltas    flux into single directions (clear glass, the unobstructed part of a
            honeycomb, mirror reflection): the BRTF is a distribution, its instrument
            average is the weight times the beam kernel;
  rings     flux spread along a curve of directions (honeycomb): a line of deltas.

brtf(x_in, x_out) returns the finite parts (smooth + bands), vectorised over arrays of
unit vectors (..., 3) in the sample frame, 1/sr, both hemispheres.  deltas/rings/bands
describe one incidence.  tau_dh and rho_dh are exact (closed form or a quadrature
accurate to 1e-9) and include the singular parts.

Samples are front/back symmetric unless they say otherwise (symmetric_faces): lit from
the back (x_in_z < 0), such a sample behaves as its mirror image lit from the front.  A
sample whose faces differ (laminate.py) overrides the public methods and takes back-lit
directions as they come, in the front frame.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..geometry import direction
from ..quadrature import hemisphere_rule

_FLIP = np.array([1.0, 1.0, -1.0])


@dataclasses.dataclass(frozen=True)
class Delta:
    """A fraction `weight` of the incident flux leaving in one `direction` (3,)."""
    direction: np.ndarray
    weight: float


@dataclasses.dataclass(frozen=True)
class Ring:
    """Flux spread along a circle about the normal at polar angle `theta_rad` from +z,
    given as points (M, 3) carrying weights (M,) that sum to the ring's flux fraction;
    the points are spaced well below the kernel's width.  With `phi0_rad` set, point k
    lies at azimuth phi0_rad + 2 pi k / M (uniform), which lets the instrument find the
    points near a direction by index rather than by search."""
    directions: np.ndarray
    weights: np.ndarray
    theta_rad: float
    phi0_rad: float | None = None


@dataclasses.dataclass(frozen=True)
class Band:
    """A constant BRTF `value` (1/sr) on a box of translation coordinates about the
    sample x axis: eta = asin(v_x) in [eta_rad[0], eta_rad[1]] (out of the profile
    plane), beta = atan2(v_y, side * v_z) in [beta_rad[0], beta_rad[1]] (in it), on the
    hemisphere side*z > 0 (side -1: transmission)."""
    value: float
    eta_rad: tuple[float, float]
    beta_rad: tuple[float, float]
    side: int

    @property
    def flux(self) -> float:
        """Fraction of the incident flux in the band: value * integral |cos theta| d omega,
        with d omega = cos(eta) d eta d beta and |cos theta| = cos(eta) cos(beta)."""
        (e1, e2), (b1, b2) = self.eta_rad, self.beta_rad
        s_eta = 0.5 * (e2 - e1) + 0.25 * (math.sin(2 * e2) - math.sin(2 * e1))
        return self.value * s_eta * (math.sin(b2) - math.sin(b1))


def front_lit(x_in, *vectors):
    """Mirrors every vector through the sample plane where x_in comes from the back, so
    that a sample model only ever sees front illumination."""
    x_in = np.asarray(x_in, dtype=float)
    back = x_in[..., 2] < 0
    if not np.any(back):          # the usual case: keep the shapes (and the broadcasting)
        return [x_in, *vectors]
    back = back[..., None]
    return [np.where(back, np.asarray(v, dtype=float) * _FLIP, v) for v in (x_in, *vectors)]


class Sample:
    """Base class; subclasses implement _brtf_front and _flux_front (and the singular
    parts they have)."""

    name = "sample"
    has_smooth = True      # False: the product-rule average can be skipped
    symmetric_faces = True  # lit from the back it is its mirror image lit from the front

    # -- the finite BRTF -----------------------------------------------------------------
    def brtf(self, x_in, x_out) -> np.ndarray:
        """Finite part of the BRTF (smooth + bands), 1/sr, for unit vectors (..., 3)."""
        x_in, x_out = front_lit(x_in, x_out)
        return self._brtf_front(x_in, x_out)

    def smooth_brtf(self, x_in, x_out) -> np.ndarray:
        """The part averaged node by node (everything but the bands)."""
        x_in, x_out = front_lit(x_in, x_out)
        return self._smooth_front(x_in, x_out)

    def _brtf_front(self, x_in, x_out):
        return self._smooth_front(x_in, x_out)

    def _smooth_front(self, x_in, x_out):
        return np.zeros(np.broadcast_shapes(np.shape(x_in), np.shape(x_out))[:-1])

    # -- singular parts for one incidence --------------------------------------------------
    def _mirrored(self, x_in):
        x_in = np.asarray(x_in, dtype=float)
        return x_in[2] < 0, (x_in * _FLIP if x_in[2] < 0 else x_in)

    def deltas(self, x_in) -> list[Delta]:
        back, xf = self._mirrored(x_in)
        out = self._deltas_front(xf)
        return [Delta(d.direction * _FLIP, d.weight) for d in out] if back else out

    def rings(self, x_in) -> list[Ring]:
        back, xf = self._mirrored(x_in)
        out = self._rings_front(xf)
        return [Ring(r.directions * _FLIP, r.weights, math.pi - r.theta_rad, r.phi0_rad) for r in out] if back else out

    def bands(self, x_in) -> list[Band]:
        back, xf = self._mirrored(x_in)
        out = self._bands_front(xf)
        return [dataclasses.replace(b, side=-b.side) for b in out] if back else out

    def ring_polar_angles(self, x_in) -> list[float]:
        """Polar angles (from +z) of the rings of this incidence; samples whose rings are
        costly to build override it with a formula, so that detector positions far from
        every ring need not build them."""
        return [r.theta_rad for r in self.rings(x_in)]

    def _deltas_front(self, x_in) -> list[Delta]:
        return []

    def _rings_front(self, x_in) -> list[Ring]:
        return []

    def _bands_front(self, x_in) -> list[Band]:
        return []

    # -- exact hemispherical integrals ----------------------------------------------------
    def flux(self, x_in) -> tuple[float, float]:
        """(tau_dh, rho_dh) for the incident direction x_in (3,), all parts included."""
        _, xf = self._mirrored(x_in)
        return self._flux_front(xf)

    def _flux_front(self, x_in) -> tuple[float, float]:
        return numeric_flux(self, x_in)

    def tau_dh(self, theta_in_deg: float, phi_in_deg: float = 0.0) -> float:
        """Direct-hemispherical transmittance [2.59] for the incidence (theta_in, phi_in)."""
        return self.flux(incidence(theta_in_deg, phi_in_deg))[0]

    def rho_dh(self, theta_in_deg: float, phi_in_deg: float = 0.0) -> float:
        """Direct-hemispherical reflectance for the incidence (theta_in, phi_in)."""
        return self.flux(incidence(theta_in_deg, phi_in_deg))[1]

    def singular_flux(self, x_in) -> tuple[float, float]:
        """(transmitted, reflected) flux of the deltas and rings: transmitted is what
        leaves on the side away from the lit face."""
        t = r = 0.0
        lit = 1.0 if np.asarray(x_in, dtype=float)[2] >= 0 else -1.0
        for d in self.deltas(x_in):
            if lit * d.direction[2] < 0:
                t += d.weight
            else:
                r += d.weight
        for ring in self.rings(x_in):
            w = float(np.sum(ring.weights))
            if lit * math.cos(ring.theta_rad) < 0:
                t += w
            else:
                r += w
        return t, r

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}>"


def incidence(theta_in_deg: float, phi_in_deg: float = 0.0) -> np.ndarray:
    """Sample-frame unit vector toward the source for (theta_in, phi_in) in degrees."""
    if not (0.0 <= theta_in_deg <= 180.0):
        raise ValueError(f"theta_in {theta_in_deg!r} deg: expected 0..180")
    return direction(math.radians(theta_in_deg), math.radians(phi_in_deg))


def numeric_flux(sample, x_in, n_mu: int = 160, n_phi: int = 256) -> tuple[float, float]:
    """(tau_dh, rho_dh) of the finite BRTF by Gauss-Legendre x trapezoid quadrature over
    each hemisphere, plus the singular parts; for samples without a closed form.
    Accurate to ~1e-9 for BRTFs smooth on a few-degree scale.  x_in from either face
    (z < 0: lit on the back, transmission toward +z)."""
    dirs, w = hemisphere_rule(n_mu, n_phi)
    x_in = np.asarray(x_in, dtype=float)
    if x_in[2] < 0:
        dirs = dirs * _FLIP          # the hemisphere behind the lit face
    xi = np.broadcast_to(x_in, dirs.shape)
    tau = float(np.sum(sample.brtf(xi, dirs) * np.abs(dirs[:, 2]) * w))
    up = dirs * _FLIP
    rho = float(np.sum(sample.brtf(xi, up) * np.abs(up[:, 2]) * w))
    st, sr = sample.singular_flux(x_in)
    return tau + st, rho + sr
