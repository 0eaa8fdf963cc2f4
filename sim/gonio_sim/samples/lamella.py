"""Light-guiding lamellas: horizontal mirror slats, translation-symmetric along the
sample x axis, modelled as the dissertation's piecewise-constant band model [5.2.3]
with its bands generated from the profile, not written by hand.

Translation coordinates of a direction v: eta = asin(v_x) (out of the profile plane)
and the profile angle beta = atan2(v_y, |v_z|).  A specular profile keeps the
component along the slats, so light leaves at eta = asin(-x_in_x) whatever happens in
the profile.  In the profile plane the slats (spacing p, depth w, tilted by gamma, inner
edge down) form parallel channels of perpendicular width p cos(gamma); unfolding the
mirror reflections makes a ray's path straight, so a ray entering uniformly across a
channel at the profile angle beta' = beta_in - gamma (relative to the slats) reflects N
times with probability Lambda(u - N), u = (w / (p cos gamma)) tan|beta'| (Lambda the unit
hat function).  Reflections alternate between the lower slat's top (mirror, rho_top)
and the upper slat's underside (rho_bottom), starting on the top for beta' > 0.  Even N
leave in the incident profile direction (beta_out = -beta_in), odd N mirrored about the
slat (beta_out = beta_in - 2 gamma).

Bands: N = 0 is a delta straight on.  The light reflected by the slats is spread by the
slats' slight curvature over beta_out +- 3 deg and by their surface over eta +- 0.75 deg:
a box of constant BRTF per reflected part (odd N and even N >= 2), its value the flux
fraction over the box's projected solid angle (closed form, base.Band.flux).
The slats' front edges (slat thickness / spacing = 5 % of the face) reflect diffusely
(0.5, Lambertian).  Defaults: p = 12 mm, w = 15 mm, gamma = 5 deg, rho_top = 0.85,
rho_bottom = 0.10.  tau_dh is the sum of the parts in closed form; rho_dh = 0.025.
Thin-sample approximation as for the honeycomb.
"""
from __future__ import annotations

import math

import numpy as np

from .base import Band, Delta, Sample


class Lamella(Sample):
    name = "lamella"

    def __init__(self, spacing_mm: float = 12.0, depth_mm: float = 15.0, tilt_deg: float = 5.0,
                 top_reflectance: float = 0.85, bottom_reflectance: float = 0.10,
                 spread_deg: float = 3.0, cross_spread_deg: float = 0.75,
                 edge_fraction: float = 0.05, edge_reflectance: float = 0.5):
        if spacing_mm <= 0 or depth_mm <= 0 or not (-45 < tilt_deg < 45):
            raise ValueError("lamella: expected spacing_mm > 0, depth_mm > 0, -45 < tilt_deg < 45")
        if not (0 < spread_deg <= 30 and 0 < cross_spread_deg <= 10):
            raise ValueError("lamella: expected 0 < spread_deg <= 30 and 0 < cross_spread_deg <= 10")
        for name, v in (("top_reflectance", top_reflectance), ("bottom_reflectance", bottom_reflectance),
                        ("edge_fraction", edge_fraction), ("edge_reflectance", edge_reflectance)):
            if not 0 <= v <= 1:
                raise ValueError(f"lamella {name}={v}: expected 0..1")
        self.gamma = math.radians(tilt_deg)
        self.ratio = depth_mm / (spacing_mm * math.cos(self.gamma))
        self.rho_top, self.rho_bot = float(top_reflectance), float(bottom_reflectance)
        self.spread, self.cross = math.radians(spread_deg), math.radians(cross_spread_deg)
        self.f_open = 1.0 - edge_fraction
        self.rho_edge = edge_fraction * edge_reflectance

    # -- the profile's flux fractions (vectorised) -----------------------------------------
    def fractions(self, x_in):
        """(straight, even, odd, beta_in, eta_out) for incident directions (..., 3): the
        flux fractions leaving unreflected, after an even number (>= 2) and after an odd
        number of reflections, with the profile angle in and eta out."""
        x_in = np.asarray(x_in, dtype=float)
        beta_in = np.arctan2(x_in[..., 1], np.abs(x_in[..., 2]))
        eta = np.arcsin(np.clip(-x_in[..., 0], -1.0, 1.0))
        rel = beta_in - self.gamma
        u = self.ratio * np.tan(np.minimum(np.abs(rel), 0.5 * math.pi - 1e-9))
        r1 = np.where(rel >= 0, self.rho_top, self.rho_bot)
        r2 = np.where(rel >= 0, self.rho_bot, self.rho_top)
        n0 = np.floor(u)
        f = u - n0
        straight = np.zeros_like(u)
        even = np.zeros_like(u)
        odd = np.zeros_like(u)
        for n, lam in ((n0, 1.0 - f), (n0 + 1.0, f)):
            refl = r1 ** np.ceil(n / 2) * r2 ** np.floor(n / 2)
            is_odd = np.mod(n, 2.0) == 1.0
            straight += np.where(n == 0, lam, 0.0)
            even += np.where((n >= 2) & ~is_odd, lam * refl, 0.0)
            odd += np.where(is_odd, lam * refl, 0.0)
        return self.f_open * straight, self.f_open * even, self.f_open * odd, beta_in, eta

    def _boxes(self, beta_c, eta_c):
        """Band boxes around centres: beta clipped to the open hemisphere."""
        lim = 0.5 * math.pi - 1e-6
        b1 = np.clip(beta_c - self.spread, -lim, lim)
        b2 = np.clip(beta_c + self.spread, -lim, lim)
        e1 = np.clip(eta_c - self.cross, -lim, lim)
        e2 = np.clip(eta_c + self.cross, -lim, lim)
        s_eta = 0.5 * (e2 - e1) + 0.25 * (np.sin(2 * e2) - np.sin(2 * e1))
        return b1, b2, e1, e2, s_eta * (np.sin(b2) - np.sin(b1))

    def _band_list(self, x_in):
        straight, even, odd, beta_in, eta = (float(v) for v in self.fractions(x_in))
        out = []
        for flux, centre in ((even, -beta_in), (odd, beta_in - 2.0 * self.gamma)):
            b1, b2, e1, e2, area = (float(v) for v in self._boxes(centre, eta))
            if flux > 0 and area > 0:
                out.append(Band(flux / area, (e1, e2), (b1, b2), -1))
        return straight, out

    # -- Sample interface ---------------------------------------------------------------------
    def _smooth_front(self, x_in, x_out):
        z = np.asarray(x_out)[..., 2]
        shape = np.broadcast_shapes(np.shape(x_in)[:-1], z.shape)
        return np.broadcast_to(np.where(z < 0, 0.0, self.rho_edge / math.pi), shape)

    def _brtf_front(self, x_in, x_out):
        x_in, x_out = np.broadcast_arrays(np.asarray(x_in, dtype=float), np.asarray(x_out, dtype=float))
        _, even, odd, beta_in, eta_c = self.fractions(x_in)
        eta = np.arcsin(np.clip(x_out[..., 0], -1.0, 1.0))
        beta = np.arctan2(x_out[..., 1], -x_out[..., 2])
        back = x_out[..., 2] < 0
        val = self._smooth_front(x_in, x_out).copy()
        for flux, centre in ((even, -beta_in), (odd, beta_in - 2.0 * self.gamma)):
            b1, b2, e1, e2, area = self._boxes(centre, eta_c)
            inside = back & (beta >= b1) & (beta < b2) & (eta >= e1) & (eta < e2) & (area > 0)
            val += np.where(inside, flux / np.where(area > 0, area, 1.0), 0.0)
        return val

    def _deltas_front(self, x_in):
        straight, _ = self._band_list(x_in)
        return [Delta(-np.asarray(x_in, dtype=float), straight)]

    def _bands_front(self, x_in):
        return self._band_list(x_in)[1]

    def _flux_front(self, x_in):
        straight, bands = self._band_list(x_in)
        return straight + sum(b.flux for b in bands), self.rho_edge
