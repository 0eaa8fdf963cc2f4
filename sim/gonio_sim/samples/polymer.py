"""A diffusing polymer layer (4 mm, PMMA with scattering centres) between two float
glass panes, like the dissertation's "pilk_fg3906": a strong forward lobe on a diffuse
base (table 5.1: multiple scattering, rotationally symmetric about the normal).

Transmission, with T2 the Fresnel transmittance of the two panes (n = 1.52) and beta
the angle between x_out and the forward direction -x_in (a thin layer does not move
its peak, 6.1.3):
    BRTF = T2(theta_in) tau0 [ f_d / pi + (1 - f_d) kappa exp(kappa (cos beta - 1)) / (2 pi (1 - e^-2kappa)) ],
the lobe a von Mises-Fisher distribution of angular width sigma = 3 deg
(kappa = 1 / sigma^2), normalised over the whole sphere; the part of it beyond the
horizon at oblique incidence is lost (absorbed in the layer's edge-on path).
tau0 = 0.82, f_d = 0.45.

Reflection: the front pane's mirror reflection R_pane as a delta, and diffuse
back-scattering 0.10 (1 - R_pane) / (1 - R_pane(0)), Lambertian.  Since T2 <= 1 - R_pane
and tau0 + 0.10 / (1 - R_pane(0)) < 1, tau + rho < 1 for every incidence.
"""
from __future__ import annotations

import math

import numpy as np

from .. import fresnel
from .base import Delta, Sample
from .lobes import lobe_flux

_FLIP = np.array([1.0, 1.0, -1.0])


class Polymer(Sample):
    name = "polymer"

    def __init__(self, tau0: float = 0.82, diffuse_fraction: float = 0.45, lobe_sigma_deg: float = 3.0,
                 diffuse_reflectance: float = 0.10):
        if not (0 < lobe_sigma_deg <= 30):
            raise ValueError(f"polymer lobe_sigma_deg={lobe_sigma_deg}: expected 0 < sigma <= 30 deg")
        if not (0 <= diffuse_fraction <= 1) or tau0 < 0 or diffuse_reflectance < 0:
            raise ValueError("polymer: expected 0 <= diffuse_fraction <= 1, tau0 >= 0, diffuse_reflectance >= 0")
        r0 = float(fresnel.pane(1.0)[0])
        if tau0 + diffuse_reflectance / (1.0 - r0) > 1.0:
            raise ValueError(f"polymer tau0={tau0}, diffuse_reflectance={diffuse_reflectance}: "
                             f"expected tau0 + diffuse_reflectance / {1 - r0:.4f} <= 1 (energy)")
        self.tau0, self.f_d = float(tau0), float(diffuse_fraction)
        self.kappa = 1.0 / math.radians(lobe_sigma_deg) ** 2
        self.lobe_norm = self.kappa / (2.0 * math.pi * (-math.expm1(-2.0 * self.kappa)))
        self.rho_d0 = float(diffuse_reflectance)
        self._r0 = r0

    def _smooth_front(self, x_in, x_out):
        x_in, x_out = np.asarray(x_in, dtype=float), np.asarray(x_out, dtype=float)
        cos_in = x_in[..., 2]
        t2 = fresnel.panes(cos_in, 2)[1]
        cos_beta = -np.sum(x_in * x_out, axis=-1)
        lobe = self.lobe_norm * np.exp(self.kappa * (cos_beta - 1.0))
        trans = t2 * self.tau0 * (self.f_d / math.pi + (1.0 - self.f_d) * lobe)
        refl = self.rho_d0 * (1.0 - fresnel.pane(cos_in)[0]) / (1.0 - self._r0) / math.pi
        return np.where(x_out[..., 2] < 0, trans, refl)

    def _deltas_front(self, x_in):
        x_in = np.asarray(x_in, dtype=float)
        return [Delta(-x_in * _FLIP, float(fresnel.pane(x_in[2])[0]))]

    def _flux_front(self, x_in):
        cos_in = float(np.asarray(x_in)[2])
        t2 = float(fresnel.panes(cos_in, 2)[1])
        k, n = self.kappa, self.lobe_norm
        lobe = lobe_flux(lambda b: n * math.exp(k * (math.cos(b) - 1.0)), math.acos(min(1.0, cos_in)),
                         beta_max=min(math.pi, 40.0 / math.sqrt(k)))
        tau = t2 * self.tau0 * (self.f_d + (1.0 - self.f_d) * lobe)
        r_pane = float(fresnel.pane(cos_in)[0])
        return tau, r_pane + self.rho_d0 * (1.0 - r_pane) / (1.0 - self._r0)
