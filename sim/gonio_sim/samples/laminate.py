"""A diffusing film laminated on a clear pane: a sample whose two faces differ.

The front face is the pane's bare glass surface (n = 1.52), the back face the film's
matte surface; the glass-film interface is index-matched and reflects nothing.  Light
that enters the film is diffused completely: whatever leaves it through the glass
side is weighted by the surface's Fresnel transmittance T(mu) = 1 - R(mu) at the
direction it leaves (or arrives) by, whatever leaves through the matte side leaves as
from a Lambertian surface.  In the front frame (z toward the glass), with a a direction
on the glass side (z > 0) and b one on the film side (z < 0), both pointing away from
the sample:

    transmission, either way      f_t(a, b) = tau_f T(mu_a) / pi
    reflection on the front       f_r(a, a') = rho_f T(mu_a) T(mu_a') / pi
                                  + the glass surface's mirror reflection R(mu_a) (a delta)
    reflection on the back        f_r(b, b') = rho_b / pi

Each finite part is symmetric in its two directions, so the BRTF obeys reciprocity
(f(x_in, x_out) = f(x_out, x_in) in one frame), while the faces differ: lit on the
glass, tau_dh = tau_f T(mu_in) and rho_dh = R(mu_in) + rho_f T(mu_in) T_hh; lit on the
film, tau_dh = tau_f T_hh and rho_dh = rho_b, with T_hh = 2 int_0^1 T(mu) mu dmu the
surface's hemispherical transmittance (Gauss-Legendre, exact to 1e-14).  Energy:
tau_f + rho_f T_hh <= 1 and tau_f T_hh + rho_b <= 1.  Defaults tau_f 0.55, rho_f 0.30,
rho_b 0.40 (T_hh = 0.9053): at normal incidence tau_dh 0.5266 (front) and 0.4979 (back),
rho_dh 0.3026 and 0.4000.

Directions on the back face come in the front frame (x_in with z < 0), as the
simulated rig gives them once the operator has turned the sample over
(geometry.RigGeometry.turned); there is no mirroring into a front-lit model.
"""
from __future__ import annotations

import math

import numpy as np

from ..fresnel import FLOAT_GLASS_N, surface_reflectance
from .base import Delta, Sample

_MIRROR = np.array([-1.0, -1.0, 1.0])   # x_in -> its mirror direction about the normal
_HEMISPHERICAL_NODES = 200


def surface_transmittance(mu, n: float = FLOAT_GLASS_N):
    """Unpolarised Fresnel transmittance of one air-glass surface at |cos| = mu."""
    rs, rp = surface_reflectance(mu, n)
    return 1.0 - 0.5 * (rs + rp)


def hemispherical_transmittance(n: float = FLOAT_GLASS_N) -> float:
    """2 int_0^1 T(mu) mu dmu, the surface's transmittance for Lambertian light."""
    x, w = np.polynomial.legendre.leggauss(_HEMISPHERICAL_NODES)
    mu = 0.5 * (x + 1.0)
    return float(np.sum(0.5 * w * 2.0 * surface_transmittance(mu, n) * mu))


class Laminate(Sample):
    name = "laminate"
    symmetric_faces = False

    def __init__(self, tau_film: float = 0.55, rho_front: float = 0.30, rho_back: float = 0.40,
                 n: float = FLOAT_GLASS_N):
        if not 1.0 < n < 3.0:
            raise ValueError(f"laminate n={n}: expected a refractive index between 1 and 3")
        t_hh = hemispherical_transmittance(n)
        if min(tau_film, rho_front, rho_back) < 0:
            raise ValueError(f"laminate tau_film={tau_film}, rho_front={rho_front}, rho_back={rho_back}: "
                             f"expected values >= 0")
        if tau_film + rho_front * t_hh > 1.0 or tau_film * t_hh + rho_back > 1.0:
            raise ValueError(f"laminate tau_film={tau_film}, rho_front={rho_front}, rho_back={rho_back}: expected "
                             f"tau_film + rho_front * {t_hh:.4f} <= 1 and tau_film * {t_hh:.4f} + rho_back <= 1 "
                             f"(energy, lit on either face)")
        self.tau_f, self.rho_f, self.rho_b, self.n = float(tau_film), float(rho_front), float(rho_back), float(n)
        self.t_hh = t_hh

    def brtf(self, x_in, x_out) -> np.ndarray:
        zi, zo = np.asarray(x_in, dtype=float)[..., 2], np.asarray(x_out, dtype=float)[..., 2]
        zi, zo = np.broadcast_arrays(zi, zo)
        t_in, t_out = surface_transmittance(zi, self.n), surface_transmittance(zo, self.n)
        front_in, front_out = zi >= 0, zo >= 0
        trans = self.tau_f * np.where(front_in, t_in, t_out) / math.pi
        refl_front = self.rho_f * t_in * t_out / math.pi
        return np.where(front_in != front_out, trans,
                        np.where(front_in, refl_front, self.rho_b / math.pi))

    def smooth_brtf(self, x_in, x_out) -> np.ndarray:
        return self.brtf(x_in, x_out)

    def deltas(self, x_in) -> list[Delta]:
        x_in = np.asarray(x_in, dtype=float)
        if x_in[2] < 0:
            return []                        # the matte film has no mirror reflection
        r = 1.0 - float(surface_transmittance(x_in[2], self.n))
        return [Delta(x_in * _MIRROR, r)]

    def flux(self, x_in) -> tuple[float, float]:
        mu = float(np.asarray(x_in, dtype=float)[2])
        if mu < 0:
            return self.tau_f * self.t_hh, self.rho_b
        t = float(surface_transmittance(mu, self.n))
        return self.tau_f * t, (1.0 - t) + self.rho_f * t * self.t_hh
