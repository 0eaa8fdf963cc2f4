"""Exact hemispherical flux of a lobe that is rotationally symmetric about an axis.

For a BRTF f(beta) that depends only on the angle beta between x_out and an axis whose
polar angle from the back normal (-z) is theta_axis, the transmitted flux is

    integral_back f(beta) |cos theta_out| d omega
      = integral_0^pi f(beta) sin(beta) C(beta) d beta,
    C(beta) = integral_0^2pi max(0, cos(beta) cos(theta_axis) + sin(beta) sin(theta_axis) cos(psi)) d psi

and C has the closed form below (the cosine weight clipped at the horizon), so the flux
is a 1-D quadrature, split where the clipping starts and stops.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import integrate


def clipped_cosine_ring(beta, theta_axis: float) -> np.ndarray:
    """C(beta): the azimuthal integral of max(0, A + B cos psi) with A = cos(beta)
    cos(theta_axis) and B = sin(beta) sin(theta_axis)."""
    beta = np.asarray(beta, dtype=float)
    a = np.cos(beta) * math.cos(theta_axis)
    b = np.abs(np.sin(beta) * math.sin(theta_axis))
    with np.errstate(invalid="ignore", divide="ignore"):
        part = 2.0 * (a * np.arccos(np.clip(-a / b, -1.0, 1.0)) + np.sqrt(np.maximum(b**2 - a**2, 0.0)))
    return np.where(a >= b, 2.0 * math.pi * a, np.where(a <= -b, 0.0, part))


def lobe_flux(profile, theta_axis: float, beta_max: float = math.pi) -> float:
    """integral of profile(beta) |cos theta_out| over the back hemisphere for an axis at
    theta_axis from -z; profile vanishes beyond beta_max."""
    kinks = sorted({abs(math.pi / 2 - theta_axis), min(math.pi, math.pi / 2 + theta_axis)})
    pts = [p for p in kinks if 0.0 < p < beta_max]

    def integrand(beta):
        return float(profile(beta) * math.sin(beta) * clipped_cosine_ring(beta, theta_axis))

    val, _ = integrate.quad(integrand, 0.0, beta_max, points=pts or None, limit=400,
                            epsabs=1e-14, epsrel=1e-12)
    return val
