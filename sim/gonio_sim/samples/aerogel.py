"""Aerogel granulate (1.8 cm, 4-5 mm beads) between float glass: the "cosgauss" model
[5.2] as its Radiance function file (dissertation appendix B.2) implements it, with the
1995 fits at theta_in = 0 and 30 deg (REFERENCE.md 3).

Transmission, as in the function file (c = Rdot = |cos theta_out|):
    BRTF = max(0, a1 + a2 c^a3)  +  [t < 1] a4 exp(-10 a5 t^2),   t = beta / (pi/2),
beta the angle between x_out and the forward direction tilted by 10*a6 degrees in the
plane of incidence (lsx/lsy/lsz: the source direction's polar angle grows by a6*pi/18,
its azimuth atan2(y, x) kept; atan2(0, 0) = 0 at normal incidence, as in the file).
One deliberate difference: the file's diffuse part a1 + a2 c^a3 turns negative within a
few degrees of grazing (a1 < 0); it is clipped at zero here, which keeps the BRTF
physical and makes its integral closed-form.  The forward term is non-negative as is.

Incidence dependence (the fits exist at 0 and 30 deg only).  With v = sin^2(theta_in)
and the weight w = v_eff / sin^2(30 deg), where v_eff = v up to 30 deg and beyond
saturates smoothly (v_eff = 1/4 + 1/8 tanh(8 (v - 1/4)), C2 at 30 deg, w < 1.5):
  a1 linear in w; a2..a5 geometric in w (they stay positive); so both fits are
  reproduced exactly and beyond 30 deg every parameter moves at most half as far again
  as it did from 0 to 30 deg;
  a6 quadratic in v through a6(0), a6(30) and a6(60) = -0.3: the dissertation reports
  negative a6 at large theta_in (the peak moving toward the normal, fig. 6.15) without
  giving the values in its text; -0.3 (3 deg) at 60 deg is this model's assumption;
  beyond 30 deg the glass panes reflect much more: the whole transmission is scaled by
  G = T_glass(theta) / T_lin(theta), T_glass the Fresnel transmittance of the two
  float-glass panes (n = 1.52) and T_lin its interpolation through 0 and 30 deg in the
  same weight w, so G = 1 exactly at 0 and 30 deg and G -> 0 at grazing incidence.
The resulting tau_dh falls from 0.439 (0 deg) through 0.251 (30 deg) and 0.133 (60 deg)
to 0.022 (85 deg); it stays non-negative and below 1.

Reflection (not part of the cosgauss fit, which covers theta_out 90..180 only): the
front pane's Fresnel reflection as a mirror delta, and diffuse back-scattering of the
granulate, Lambertian, 0.30 at normal incidence, scaled with the light that passes the
front pane: rho_d(theta) = 0.30 (1 - R_pane(theta)) / (1 - R_pane(0)).  tau + rho <= 1
holds for every incidence (tests/sim_physics/test_samples_truth.py).
"""
from __future__ import annotations

import math

import numpy as np

from .. import fresnel
from .base import Delta, Sample
from .lobes import lobe_flux

FIT_0 = (-0.0281151, 0.21526, 0.688977, 0.0626942, 1.83586, 0.0120551)
FIT_30 = (-0.0565344, 0.141663, 0.339184, 0.0539735, 0.559945, 0.210011)
A6_60_ASSUMED = -0.3
DIFFUSE_REFLECTANCE_0 = 0.30
_V30 = 0.25
_SAT = 0.125
_FLIP = np.array([1.0, 1.0, -1.0])


def _weight(v):
    """w(v): v / v30 up to 30 deg, smoothly saturating beyond (C2 at 30 deg, w < 1.5)."""
    v = np.asarray(v, dtype=float)
    v_eff = np.where(v <= _V30, v, _V30 + _SAT * np.tanh((v - _V30) / _SAT))
    return v_eff / _V30


def _a6_coefficients():
    v30, v60 = 0.25, 0.75
    # a6(v) = a6_0 + c1 v + c2 v^2 through (v30, a6_30) and (v60, A6_60_ASSUMED)
    m = np.array([[v30, v30**2], [v60, v60**2]])
    rhs = np.array([FIT_30[5] - FIT_0[5], A6_60_ASSUMED - FIT_0[5]])
    return np.linalg.solve(m, rhs)


_C1, _C2 = _a6_coefficients()
_T_GLASS_0 = fresnel.panes(1.0, 2)[1]
_T_GLASS_30 = fresnel.panes(math.cos(math.radians(30.0)), 2)[1]
_R_PANE_0 = float(fresnel.pane(1.0)[0])


def parameters(cos_in):
    """(a1..a6, G) at incidence cosines cos_in (array): the cosgauss parameters and the
    extra glass attenuation beyond 30 deg."""
    cos_in = np.clip(np.asarray(cos_in, dtype=float), 0.0, 1.0)
    v = 1.0 - cos_in**2
    w = _weight(v)
    a1 = FIT_0[0] + (FIT_30[0] - FIT_0[0]) * w
    a2, a3, a4, a5 = (FIT_0[k] * (FIT_30[k] / FIT_0[k]) ** w for k in (1, 2, 3, 4))
    a6 = FIT_0[5] + _C1 * v + _C2 * v**2
    t_lin = _T_GLASS_0 + (_T_GLASS_30 - _T_GLASS_0) * w
    g = fresnel.panes(cos_in, 2)[1] / t_lin
    return a1, a2, a3, a4, a5, a6, g


class Aerogel(Sample):
    name = "aerogel"

    def _smooth_front(self, x_in, x_out):
        x_in, x_out = np.asarray(x_in, dtype=float), np.asarray(x_out, dtype=float)
        cos_in = x_in[..., 2]
        a1, a2, a3, a4, a5, a6, g = parameters(cos_in)      # on x_in's shape; broadcast below
        back = x_out[..., 2] < 0
        c = np.abs(x_out[..., 2])
        diffuse = np.maximum(0.0, a1 + a2 * np.power(c, a3))
        # the tilted forward direction: -(sin(th + a) cos(ph), sin(th + a) sin(ph), cos(th + a))
        th = np.arccos(np.clip(cos_in, -1.0, 1.0)) + a6 * (math.pi / 18.0)
        ph = np.arctan2(x_in[..., 1], x_in[..., 0])
        st = np.sin(th)
        cos_beta = -(st * np.cos(ph) * x_out[..., 0] + st * np.sin(ph) * x_out[..., 1] + np.cos(th) * x_out[..., 2])
        t = np.arccos(np.clip(cos_beta, -1.0, 1.0)) / (0.5 * math.pi)
        forward = np.where(t < 1.0, a4 * np.exp(-10.0 * a5 * t * t), 0.0)
        trans = g * (diffuse + forward)
        r_pane = fresnel.pane(cos_in)[0]
        refl = DIFFUSE_REFLECTANCE_0 * (1.0 - r_pane) / (1.0 - _R_PANE_0) / math.pi
        return np.where(back, trans, refl)

    def _deltas_front(self, x_in):
        x_in = np.asarray(x_in, dtype=float)
        return [Delta(-x_in * _FLIP, float(fresnel.pane(x_in[2])[0]))]

    def _flux_front(self, x_in):
        cos_in = float(np.asarray(x_in)[2])
        a1, a2, a3, a4, a5, a6, g = (float(p) for p in parameters(cos_in))
        # diffuse part: 2 pi integral_c0^1 (a1 + a2 c^a3) c dc, c0 where it crosses zero
        if a1 + a2 <= 0:
            diffuse = 0.0
        else:
            c0 = (-a1 / a2) ** (1.0 / a3) if a1 < 0 else 0.0
            diffuse = 2 * math.pi * (0.5 * a1 * (1 - c0**2) + a2 * (1 - c0 ** (a3 + 2)) / (a3 + 2))
        theta_axis = math.acos(min(1.0, cos_in)) + a6 * math.pi / 18.0
        forward = lobe_flux(lambda b: a4 * math.exp(-10.0 * a5 * (b / (0.5 * math.pi)) ** 2),
                            abs(theta_axis), beta_max=0.5 * math.pi)
        tau = g * (diffuse + forward)
        r_pane = float(fresnel.pane(cos_in)[0])
        rho = r_pane + DIFFUSE_REFLECTANCE_0 * (1.0 - r_pane) / (1.0 - float(fresnel.pane(1.0)[0]))
        return tau, rho
