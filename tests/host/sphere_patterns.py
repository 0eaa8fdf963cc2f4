"""Direction patterns and analytic integrands shared by the tests of gonio.sphere.

Patterns return (theta_out_deg, phi_out_deg) in the sample frame.  The
transmission hemisphere is used unless stated; alpha is the angle from the
hemisphere's pole (alpha = 180 - theta on the transmission side).
"""
from __future__ import annotations

import numpy as np


def ring_grid(step_deg: float, alpha_max_deg: float = 90.0, phi_step_deg: float | None = None,
              side: str = "transmission"):
    """Rings at alpha = step, 2 step, ... <= alpha_max, uniform in phi, plus the pole."""
    phi_step_deg = step_deg if phi_step_deg is None else phi_step_deg
    alpha = np.arange(step_deg, alpha_max_deg + 1e-9, step_deg)
    phi = np.arange(0.0, 360.0 - 1e-9, phi_step_deg)
    a, p = np.meshgrid(alpha, phi, indexing="ij")
    a = np.concatenate([[0.0], a.ravel()])
    p = np.concatenate([[0.0], p.ravel()])
    return (180.0 - a if side == "transmission" else a), p


def rig_sweeps(elev_step_deg: float, azim_step_deg: float, azim_range_deg=(90.0, 270.0),
               elev_range_deg=(-90.0, 90.0)):
    """Detector sweeps along elevation at fixed lab azimuth, theta_in = 0 (DESIGN.md 3).

    Lab d = (cos e cos a, cos e sin a, sin e); sample (x, y, z) = (Y_lab, Z_lab, X_lab).
    Every sweep is a great circle through the sample's +-y axis; sweeps at a = 90 and
    270 deg lie on the equator.  Points where sweeps meet (e = +-90) repeat.
    """
    e = np.radians(np.arange(elev_range_deg[0], elev_range_deg[1] + 1e-9, elev_step_deg))
    a = np.radians(np.arange(azim_range_deg[0], azim_range_deg[1] + 1e-9, azim_step_deg))
    E, A = np.meshgrid(e, a, indexing="ij")
    v = np.stack([np.cos(E) * np.sin(A), np.sin(E), np.cos(E) * np.cos(A)], axis=-1).reshape(-1, 3)
    return vectors_to_angles(v)


def vectors_to_angles(v):
    v = np.asarray(v, dtype=float)
    v = v / np.linalg.norm(v, axis=1)[:, None]
    theta = np.degrees(np.arctan2(np.hypot(v[:, 0], v[:, 1]), v[:, 2]))
    phi = np.degrees(np.arctan2(v[:, 1], v[:, 0])) % 360.0
    return theta, phi


def fibonacci_hemisphere(n: int, side: str = "transmission"):
    """n quasi-uniform directions on the hemisphere (golden-angle spiral, equal areas)."""
    k = np.arange(n) + 0.5
    z = 1.0 - k / n
    phi = np.degrees(k * np.pi * (3.0 - np.sqrt(5.0))) % 360.0
    alpha = np.degrees(np.arccos(z))
    return (180.0 - alpha if side == "transmission" else alpha), phi


def cap_around(center_theta_deg, center_phi_deg, radius_deg, step_deg):
    """Rings of `step_deg` around a direction out to `radius_deg` (a fine scan of a peak)."""
    ct, cp = np.radians(center_theta_deg), np.radians(center_phi_deg)
    c = np.array([np.sin(ct) * np.cos(cp), np.sin(ct) * np.sin(cp), np.cos(ct)])
    e1 = np.cross(c, [0.0, 0.0, 1.0] if abs(c[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(c, e1)
    pts = [c]
    for r in np.arange(step_deg, radius_deg + 1e-9, step_deg):
        nphi = max(6, int(round(2 * np.pi * np.sin(np.radians(r)) / np.radians(step_deg))))
        ang = np.arange(nphi) * 2 * np.pi / nphi
        rr = np.radians(r)
        pts.append(np.cos(rr) * c + np.sin(rr) * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2))
    return vectors_to_angles(np.vstack(pts))


def alpha_rad(theta_deg, side="transmission"):
    t = np.radians(theta_deg)
    return np.pi - t if side == "transmission" else t


def directions(theta_deg, phi_deg):
    t, p = np.radians(theta_deg), np.radians(phi_deg)
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)


def cos_lobe(theta_deg, n: float, side="transmission"):
    """(n + 2) / (2 pi) cos^n(alpha): its tau_dh is exactly 1."""
    return (n + 2) / (2 * np.pi) * np.cos(alpha_rad(theta_deg, side)) ** n


def vmf_peak(theta_deg, phi_deg, center_theta_deg, center_phi_deg, width_deg):
    """von Mises-Fisher peak, unit integral over the sphere, kappa = 1 / width^2.

    Its tau_dh over the hemisphere it sits in is (coth kappa - 1/kappa) |cos theta_c|
    up to the mass beyond the equator (exp(-kappa (1 - sin alpha_c)), negligible for
    a narrow peak away from grazing)."""
    kappa = 1.0 / np.radians(width_deg) ** 2
    c = directions(center_theta_deg, center_phi_deg)
    x = directions(theta_deg, phi_deg)
    return kappa / (2 * np.pi * (1 - np.exp(-2 * kappa))) * np.exp(kappa * (x @ c - 1.0))


def vmf_tau(center_theta_deg, width_deg):
    kappa = 1.0 / np.radians(width_deg) ** 2
    return (1.0 / np.tanh(kappa) - 1.0 / kappa) * abs(np.cos(np.radians(center_theta_deg)))


def reference_tau(f_of_theta_phi, side="transmission", alpha_max_deg=90.0, n_alpha=600, n_phi=1440):
    """High-accuracy integral of f cos(alpha) dOmega over alpha in [0, alpha_max]
    (Gauss-Legendre panels in alpha, periodic trapezoid in phi: spectral for smooth f)."""
    x, w = np.polynomial.legendre.leggauss(20)
    edges = np.linspace(0.0, np.radians(alpha_max_deg), n_alpha // 20 + 1)
    a = ((edges[:-1, None] + edges[1:, None]) / 2 + (edges[1:, None] - edges[:-1, None]) / 2 * x).ravel()
    wa = ((edges[1:, None] - edges[:-1, None]) / 2 * w).ravel()
    phi = np.arange(n_phi) * 360.0 / n_phi
    A, P = np.meshgrid(a, phi, indexing="ij")
    theta = np.degrees(np.pi - A) if side == "transmission" else np.degrees(A)
    f = f_of_theta_phi(theta, P)
    return float(np.sum(f * np.cos(A) * np.sin(A) * wa[:, None]) * 2 * np.pi / n_phi)
