"""The illuminating beam and the detector aperture: the instrument's angular kernel.

Source (dissertation 3.2.3.1): the xenon arc is imaged onto a 1 mm pinhole in the focus
of an f = 125 mm objective, so every point of the sample sees the source as a uniform
disk of half-angle 0.5 mm / 125 mm = 4.0 mrad (0.23 deg; solid angle 5.0e-5 sr, within
the dissertation's bound of 7e-5 sr), softened by the objective's aberrations
(Gaussian, 0.5 mrad).  The beam's cross-section is Gaussian-like ("Gauss-aehnliches
Profil", 6.1.6); here a Gaussian whose 1/e^2 diameter is the beam diameter (5..25 mm,
sigma = D/4).  Detector: a 9 mm aperture at r = 1 m (0.51 deg).

Seen by the detector, a beam that goes straight on (or is mirrored by a flat surface)
is the convolution of the source disk, the footprint Gaussian scaled by 1/r and the
aperture disk.  Its normalised profile B (1/sr, integral 1 over the tangent plane) is
radial; as a Hankel transform:

    B(rho) = 1/(2 pi) integral_0^inf D_s(k) D_d(k) G(k) J0(k rho) k dk,
    D(k) = 2 J1(k R) / (k R),   G(k) = exp(-sigma_g^2 k^2 / 2),

with sigma_g^2 = blur^2 + (sigma_footprint / r)^2.  It is computed by the equivalent
radial integral of the two disks' lens area against the Gaussian (see _radial_table); a
test checks one form against the other.  Angles are small (< 1 deg), so the tangent
plane stands for the sphere to a relative error of ~1e-5.

For a scattering sample the footprint on the tilted sample is an ellipse, which the
detector sees foreshortened from each direction; the regular (smooth) part of a BRTF is
therefore averaged node by node over source, footprint and aperture (see instrument.py)
rather than with B.
"""
from __future__ import annotations

import dataclasses
import math
from functools import cached_property

import numpy as np
from scipy import special

from .quadrature import disk_rule, gauss_rule

PINHOLE_DIAMETER_M = 1.0e-3
OBJECTIVE_FOCAL_M = 0.125
SOURCE_RADIUS_RAD = 0.5 * PINHOLE_DIAMETER_M / OBJECTIVE_FOCAL_M   # 4.0 mrad
SOURCE_BLUR_RAD = 0.5e-3
APERTURE_DIAMETER_M = 9.0e-3
DETECTOR_DISTANCE_M = 1.0
BEAM_DIAMETER_RANGE_MM = (5.0, 25.0)


def lens_area(r, r1: float, r2: float) -> np.ndarray:
    """Area of the intersection of two disks of radii r1, r2 whose centres are r apart."""
    r = np.asarray(r, dtype=float)
    out = np.where(r <= abs(r1 - r2), math.pi * min(r1, r2) ** 2, 0.0)
    m = (r > abs(r1 - r2)) & (r < r1 + r2)
    rm = r[m]
    a1 = np.arccos(np.clip((rm**2 + r1**2 - r2**2) / (2 * rm * r1), -1.0, 1.0))
    a2 = np.arccos(np.clip((rm**2 + r2**2 - r1**2) / (2 * rm * r2), -1.0, 1.0))
    k = (-rm + r1 + r2) * (rm + r1 - r2) * (rm - r1 + r2) * (rm + r1 + r2)
    out[m] = r1**2 * a1 + r2**2 * a2 - 0.5 * np.sqrt(np.maximum(k, 0.0))
    return out


@dataclasses.dataclass(frozen=True)
class Beam:
    """The beam and detector of one lamp state.  Offsets are in the beam's cross-section
    axes (lab Y, lab Z): source_offset_rad tilts the mean direction toward the source,
    footprint_offset_m moves the beam's centre across the sample."""

    diameter_m: float = 0.010
    source_radius_rad: float = SOURCE_RADIUS_RAD
    source_blur_rad: float = SOURCE_BLUR_RAD
    aperture_radius_m: float = 0.5 * APERTURE_DIAMETER_M
    distance_m: float = DETECTOR_DISTANCE_M
    width_scale: float = 1.0
    source_offset_rad: tuple[float, float] = (0.0, 0.0)
    footprint_offset_m: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        lo, hi = BEAM_DIAMETER_RANGE_MM
        if not (lo - 1e-9 <= self.diameter_m * 1e3 <= hi + 1e-9):
            raise ValueError(f"beam diameter {self.diameter_m * 1e3:g} mm: expected {lo:g}..{hi:g} mm")

    # -- derived sizes ----------------------------------------------------------------
    @property
    def footprint_sigma_m(self) -> float:
        return 0.25 * self.diameter_m * self.width_scale

    @property
    def aperture_rad(self) -> float:
        return self.aperture_radius_m / self.distance_m

    @property
    def detector_solid_angle_sr(self) -> float:
        return math.pi * self.aperture_rad**2

    @property
    def source_solid_angle_sr(self) -> float:
        return math.pi * self.source_radius_rad**2

    @property
    def sigma_g_rad(self) -> float:
        """The Gaussian part of the straight-through kernel: blur and footprint."""
        return math.hypot(self.source_blur_rad, self.footprint_sigma_m / self.distance_m)

    @property
    def reach_rad(self) -> float:
        """Beyond this angle from its centre the straight-through kernel is < 1e-9 of its peak."""
        return self.source_radius_rad + self.aperture_rad + 6.5 * self.sigma_g_rad

    def with_state(self, **changes) -> "Beam":
        return dataclasses.replace(self, **changes)

    # -- the straight-through kernel B ---------------------------------------------------
    @cached_property
    def _radial_table(self) -> tuple[np.ndarray, np.ndarray]:
        """B on a grid of rho: the source disk convolved with the aperture disk is the
        normalised lens (circle-intersection) area L(r); its radial convolution with the
        Gaussian is a 1-D integral with the modified Bessel function I0,
            B(rho) = integral L(r) exp(-(r^2 + rho^2) / 2 s^2) I0(r rho / s^2) r dr / s^2,
        done by Gauss-Legendre on panels no wider than s, split at L's kinks.  (The
        Hankel-transform form in the module docstring is the independent check.)"""
        rs, rd, sg = self.source_radius_rad, self.aperture_rad, self.sigma_g_rad
        x, w = np.polynomial.legendre.leggauss(48)
        kinks = np.unique([0.0, abs(rs - rd), rs + rd])
        cuts = [np.linspace(lo, hi, max(1, math.ceil((hi - lo) / sg)) + 1)[:-1]
                for lo, hi in zip(kinks[:-1], kinks[1:])]
        pts = np.append(np.concatenate(cuts), kinks[-1])
        half = 0.5 * np.diff(pts)[:, None]
        r = (half * (x + 1.0) + pts[:-1, None]).ravel()
        wr = (half * w).ravel()
        lens = lens_area(r, rs, rd) / (math.pi * rs**2 * math.pi * rd**2)
        rho = np.linspace(0.0, self.reach_rad, 1601)
        kern = np.exp(-0.5 * ((rho[:, None] - r[None, :]) / sg) ** 2) * special.i0e(np.outer(rho, r) / sg**2)
        b = kern @ (lens * r * wr) / sg**2
        return rho, b

    def kernel(self, rho_rad) -> np.ndarray:
        """B(rho) in 1/sr: the straight-through beam seen through the aperture, normalised
        to unit integral, at angular distances rho_rad from its centre."""
        rho, b = self._radial_table
        return np.interp(rho_rad, rho, b, right=0.0)

    @cached_property
    def _edge_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Edge-spread function of B: the kernel's mass on the far side of a straight
        edge at signed distance x (x < 0: the centre is inside)."""
        rho, b = self._radial_table
        x = np.linspace(-rho[-1], rho[-1], 1201)
        y = np.linspace(0.0, rho[-1], 601)
        r = np.hypot(x[:, None], y[None, :])
        line = 2.0 * np.trapezoid(np.interp(r, rho, b, right=0.0), y, axis=1)   # line-spread function
        esf = np.concatenate([[0.0], np.cumsum(0.5 * (line[1:] + line[:-1]) * np.diff(x))])
        esf /= esf[-1]
        return x, esf

    def edge_spread(self, x_rad) -> np.ndarray:
        """Fraction of the kernel's mass at signed distance < x_rad across a straight edge."""
        x, esf = self._edge_table
        return np.interp(x_rad, x, esf, left=0.0, right=1.0)

    # -- nodes for the regular part --------------------------------------------------------
    @cached_property
    def product_nodes(self) -> dict:
        """Nodes of the product rule (7 x 49 = 343 nodes): source offsets (7, 2) in rad
        with weights (7,); for the outgoing side footprint positions (49, 2) in m and
        aperture offsets (49, 2) in m with weights (49,); each in its tangent axes and
        each set of weights summing to 1."""
        sn, sw = disk_rule(self.source_radius_rad)
        fn, fw = gauss_rule(self.footprint_sigma_m)
        an, aw = disk_rule(self.aperture_radius_m)
        j, k = np.meshgrid(np.arange(7), np.arange(7), indexing="ij")
        j, k = j.ravel(), k.ravel()
        return {
            "source": sn + np.asarray(self.source_offset_rad),
            "source_weight": sw,
            "footprint": fn[j] + np.asarray(self.footprint_offset_m),
            "aperture": an[k],
            "out_weight": fw[j] * aw[k],
        }
