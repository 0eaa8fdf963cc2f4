"""Fresnel reflection of uncoated glass, for the samples that contain float glass.

Unpolarised light (the xenon beam): s and p are averaged after each combination, never
before, because multiple reflections treat the two polarisations separately.  A pane is
two surfaces with incoherent multiple reflections and no absorption (Radiance's
"glass" [A.9] with unit transmissivity): R_pane = 2R/(1+R), T_pane = (1-R)/(1+R).
"""
from __future__ import annotations

import numpy as np

FLOAT_GLASS_N = 1.52


def surface_reflectance(cos_i, n: float = FLOAT_GLASS_N):
    """(R_s, R_p) of one air-glass surface for the cosine of the incidence angle."""
    ci = np.clip(np.abs(np.asarray(cos_i, dtype=float)), 0.0, 1.0)
    si2 = 1.0 - ci**2
    ct = np.sqrt(np.maximum(1.0 - si2 / n**2, 0.0))
    rs = ((ci - n * ct) / (ci + n * ct)) ** 2
    rp = ((n * ci - ct) / (n * ci + ct)) ** 2
    return rs, rp


def pane_rt_sp(cos_i, n: float = FLOAT_GLASS_N):
    """Per polarisation (R_s, R_p, T_s, T_p) of one pane."""
    rs, rp = surface_reflectance(cos_i, n)
    return 2 * rs / (1 + rs), 2 * rp / (1 + rp), (1 - rs) / (1 + rs), (1 - rp) / (1 + rp)


def pane(cos_i, n: float = FLOAT_GLASS_N):
    """(reflectance, transmittance) of one clear pane, unpolarised."""
    r_s, r_p, t_s, t_p = pane_rt_sp(cos_i, n)
    return 0.5 * (r_s + r_p), 0.5 * (t_s + t_p)


def panes(cos_i, count: int, n: float = FLOAT_GLASS_N):
    """(reflectance, transmittance) of `count` parallel panes with incoherent multiple
    reflections between them, unpolarised."""
    r_s, r_p, t_s, t_p = pane_rt_sp(cos_i, n)
    out = []
    for r1, t1 in ((r_s, t_s), (r_p, t_p)):
        r, t = r1, t1
        for _ in range(count - 1):
            r, t = r + t**2 * r1 / (1 - r * r1), t * t1 / (1 - r * r1)
        out.append((r, t))
    return 0.5 * (out[0][0] + out[1][0]), 0.5 * (out[0][1] + out[1][1])
