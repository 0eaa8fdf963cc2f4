"""A hole inside the measured region: a cap of directions that were not measured (the
detector's shadow about the lamp, gonio.scan.retro_shadow), with its own estimate.

The spherical Delaunay triangles of the data around the hole span it, so the
trapezoid rule over the measured region already holds an interpolation across it; this
takes that part out as the hole's estimate, so that the budget names it as the grazing
band's is named (missing_band.py):

* estimate: the integral over the cap of the linear interpolant of the data, f cos(alpha)
  dOmega, by a polar product rule about the cap's centre (Gauss-Legendre in the radius,
  even in the angle about it).  Linear in the data (`weights_sr`), exact for a BRTF that
  is linear across the hole, a Lambertian included;
* sigma: what the data around the hole allow beyond that: the rim's values (the
  vertices of the triangles that reach into the cap) spread from their smallest to
  their largest, times the cap's projected solid angle, over sqrt(12) -- a value
  anywhere between them, uniformly.  Zero for a flat rim; a feature inside the hole that
  the rim does not show (a specular peak in the shadow) is beyond it, and the reduction
  adds its own estimate for that (gonio.reduce.shadowed_specular).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .locate import locate_directions
from .triangulation import HemisphereTriangulation

_N_RADIUS, _N_ANGLE = 8, 32
_GL_X, _GL_W = np.polynomial.legendre.leggauss(_N_RADIUS)


@dataclasses.dataclass(frozen=True)
class MissingHole:
    """The unmeasured cap's contribution: taken out of the measured part, reported apart."""

    estimate: float
    sigma: float
    weights_sr: np.ndarray            # (N,) estimate = weights_sr @ values
    projected_solid_angle_sr: float   # of the cap (within the hemisphere)
    radius_deg: float
    covered: float                    # fraction of the cap's nodes inside the measured region


def cap_nodes(center, radius_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Directions (Q, 3) and solid-angle weights (Q,) of a product rule over the cap of
    radius_rad about the unit vector `center`."""
    c = np.asarray(center, dtype=float)
    c = c / np.linalg.norm(c)
    a = np.array([1.0, 0.0, 0.0]) if abs(c[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(c, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(c, e1)
    # d Omega = d(cos r) d psi: Gauss-Legendre in cos r over [cos R, 1]
    mu = 0.5 * (1.0 + np.cos(radius_rad)) + 0.5 * (1.0 - np.cos(radius_rad)) * _GL_X
    w_mu = 0.5 * (1.0 - np.cos(radius_rad)) * _GL_W
    psi = 2.0 * np.pi * (np.arange(_N_ANGLE) + 0.5) / _N_ANGLE
    s = np.sqrt(np.clip(1.0 - mu**2, 0.0, None))
    dirs = (mu[:, None, None] * c + s[:, None, None] * (np.cos(psi)[None, :, None] * e1 +
                                                        np.sin(psi)[None, :, None] * e2))
    w = np.repeat(w_mu, _N_ANGLE) * (2.0 * np.pi / _N_ANGLE)
    return dirs.reshape(-1, 3), w


def estimate_missing_hole(tri: HemisphereTriangulation, values: np.ndarray, center, radius_deg: float) -> MissingHole:
    """The hole's estimate from the triangulation's linear interpolant (module docstring).
    center: hemisphere-frame unit vector of the cap's centre."""
    values = np.asarray(values, dtype=float)
    n = len(tri.vertices)
    dirs, w = cap_nodes(center, np.radians(radius_deg))
    up = dirs[:, 2] > 0.0                           # the part of the cap in the hemisphere
    dirs, w = dirs[up], w[up] * dirs[up, 2]
    projected = float(w.sum())
    if len(dirs) == 0:
        return MissingHole(0.0, 0.0, np.zeros(n), 0.0, float(radius_deg), 1.0)
    t, bary = locate_directions(tri, dirs)
    ok = t >= 0
    weights = np.zeros(n)
    if ok.any():
        verts = tri.triangles[t[ok]]
        np.add.at(weights, verts.ravel(), (bary[ok] * w[ok, None]).ravel())
    est = float(weights @ values)
    rim = np.unique(tri.triangles[t[ok]]) if ok.any() else np.zeros(0, dtype=int)
    spread = float(np.ptp(values[rim])) if len(rim) else 0.0
    sigma = projected * spread / np.sqrt(12.0)
    # nodes outside the measured region (the cap reaching past the data): no value to
    # interpolate; their share is the band's (missing_band.py), not the hole's
    return MissingHole(est, sigma, weights, projected, float(radius_deg), float(ok.mean()))
