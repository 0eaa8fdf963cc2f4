"""Small two-dimensional quadrature rules for the instrument average.

The detector signal averages the BRTF over three small, independent spreads: the
source's angular disk, the beam's Gaussian footprint and the detector's aperture disk.
Each gets a 7-point rule of polynomial degree 5 (a hexagon plus its centre), and the
product of the three integrates the smooth part of a BRTF to a relative error of the
order (spread/feature)^6 -- far below noise for every feature wider than ~2 deg.

Moment conditions (checked in tests/sim_physics/test_quadrature.py):
  disk of radius R (uniform):   centre 1/4, hexagon at R*sqrt(2/3) with 1/8 each
                                (Radon's rule: E x^2 = R^2/4, E x^4 = R^4/8, E x^2 y^2 = R^4/24)
  2-D standard normal:          centre 1/2, hexagon at 2 sigma with 1/12 each
                                (E x^2 = 1, E x^4 = 3, E x^2 y^2 = 1)
"""
from __future__ import annotations

import numpy as np

_HEX = np.stack([np.cos(np.arange(6) * np.pi / 3.0), np.sin(np.arange(6) * np.pi / 3.0)], axis=1)


def disk_rule(radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (7, 2) and weights (7,) for the mean over a uniform disk of `radius`."""
    nodes = np.vstack([[0.0, 0.0], _HEX * radius * np.sqrt(2.0 / 3.0)])
    weights = np.array([0.25] + [0.125] * 6)
    return nodes, weights


def gauss_rule(sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (7, 2) and weights (7,) for the mean over an isotropic 2-D normal
    distribution of standard deviation `sigma` per axis."""
    nodes = np.vstack([[0.0, 0.0], _HEX * 2.0 * sigma])
    weights = np.array([0.5] + [1.0 / 12.0] * 6)
    return nodes, weights


def polar_disk_rule(radius: float, n_radial: int, n_angular: int) -> tuple[np.ndarray, np.ndarray]:
    """A finer rule for the mean over a uniform disk: Gauss-Legendre in r^2 (so the
    area element is uniform) times the trapezoid rule in angle (exact for
    trigonometric polynomials of degree < n_angular)."""
    x, w = np.polynomial.legendre.leggauss(n_radial)
    r = radius * np.sqrt(0.5 * (x + 1.0))
    phi = 2.0 * np.pi * (np.arange(n_angular) + 0.5) / n_angular
    rr, pp = np.meshgrid(r, phi, indexing="ij")
    nodes = np.stack([rr * np.cos(pp), rr * np.sin(pp)], axis=-1).reshape(-1, 2)
    weights = np.repeat(0.5 * w, n_angular) / n_angular
    return nodes, weights


def hemisphere_rule(n_mu: int = 160, n_phi: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Directions (n, 3) with z < 0 and weights (n,) in steradians for integrals over the
    back hemisphere: Gauss-Legendre in mu = -cos(theta) on (0, 1), trapezoid in phi.
    Mirror z for the front hemisphere.  Weights sum to 2 pi."""
    x, w = np.polynomial.legendre.leggauss(n_mu)
    mu = 0.5 * (x + 1.0)
    phi = 2.0 * np.pi * np.arange(n_phi) / n_phi
    mm, pp = np.meshgrid(mu, phi, indexing="ij")
    s = np.sqrt(1.0 - mm**2)
    dirs = np.stack([s * np.cos(pp), s * np.sin(pp), -mm], axis=-1).reshape(-1, 3)
    weights = np.repeat(0.5 * w, n_phi) * (2.0 * np.pi / n_phi)
    return dirs, weights
