"""Transparent-insulation honeycomb (TWD): a bundle of parallel capillaries normal to
the sample, whose walls reflect specularly (table 5.1: multiple reflection, delta ring).

A ray at theta_in to the capillary axis keeps its angle to the axis at every wall
reflection (the walls are parallel to it), so it leaves at theta_out = 180 - theta_in;
only its azimuth changes.  In the cross-section, the ray's projection crosses the tube
(radius R) along chords of length c = 2 R cos(alpha), alpha its angle of incidence on
the wall, and each reflection turns the azimuth by pi - 2 alpha.  Over the tube length
h the projection travels L = h tan(theta_in); with q = L / 2R = aspect * tan(theta_in)
and x(alpha) = q / cos(alpha), a ray entering uniformly over the cross-section reflects
N times with probability Lambda(x - N) (Lambda the unit hat function: N = floor(x) or
floor(x) + 1), and the entry angle alpha has density (2/pi) cos^2(alpha).  Hence:

  unobstructed (N = 0):  a delta straight on, weight f_open * integral (2/pi) cos^2 Lambda(x) d alpha
                         (the two-circle lens area, as it must be);
  reflected (N >= 1):    a ring at theta_out = 180 - theta_in with azimuthal density
      g(psi) = f_open sum_N rho_w^N / (2N) sum_j (2/pi) cos^2(alpha_j) Lambda(x(alpha_j) - N),
      alpha_j = (N pi - psi - 2 pi j) / (2N),   psi = phi_out - phi_in - pi,
    evaluated on a grid of psi fine enough (<= 0.009 deg on the sky) for the kernel, at
    incidences on a 0.05 deg grid, blended linearly in between and scaled to the exact
    ring flux tau_dh - straight;
  tau_dh = f_open integral (2/pi) cos^2(alpha) [(1 - f) rho_w^n + f rho_w^(n+1)] d alpha,
    n = floor(x), f = x - n: a 1-D quadrature between the breakpoints cos(alpha) = q / n.

The tops of the walls (1 - f_open of the face) reflect diffusely: Lambertian rho.
Defaults: aspect h/2R = 10 (e.g. 3.5 mm capillaries, 70 mm long), wall reflectance
0.96 per reflection, f_open = 0.95, wall-top reflectance 0.5 (rho_dh = 0.025).
Thin-sample approximation: the lateral offset of the exit points (up to h tan theta_in)
is not seen by the detector.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .base import Delta, Ring, Sample

RING_SPACING_RAD = 1.5e-4
DENSITY_GRID_DEG = 0.05


def _hat(u):
    return np.maximum(0.0, 1.0 - np.abs(u))


class Honeycomb(Sample):
    name = "honeycomb"

    def __init__(self, aspect: float = 10.0, wall_reflectance: float = 0.96, open_fraction: float = 0.95,
                 top_reflectance: float = 0.5):
        if not (0.5 <= aspect <= 100):
            raise ValueError(f"honeycomb aspect={aspect}: expected 0.5..100 (tube length / diameter)")
        if not (0 <= wall_reflectance < 1) or not (0 < open_fraction <= 1) or not (0 <= top_reflectance <= 1):
            raise ValueError("honeycomb: expected 0 <= wall_reflectance < 1, 0 < open_fraction <= 1, "
                             "0 <= top_reflectance <= 1")
        self.aspect, self.rho_w = float(aspect), float(wall_reflectance)
        self.f_open, self.rho_top = float(open_fraction), float(top_reflectance)
        # beyond this many reflections the remaining flux is < 1e-13
        self.n_max = max(2, int(math.ceil(math.log(1e-13) / math.log(max(self.rho_w, 1e-6)))))
        self._ring_cache = lru_cache(maxsize=64)(self._ring_uncached)
        self._density_cache = lru_cache(maxsize=16)(self._grid_density)

    # -- finite part: the wall tops ---------------------------------------------------------
    def _smooth_front(self, x_in, x_out):
        z = np.asarray(x_out)[..., 2]
        shape = np.broadcast_shapes(np.shape(x_in)[:-1], z.shape)
        rho = (1.0 - self.f_open) * self.rho_top
        return np.broadcast_to(np.where(z < 0, 0.0, rho / math.pi), shape)

    # -- the capillary's geometry ----------------------------------------------------------
    def _q(self, cos_in: float) -> float:
        cos_in = min(1.0, max(cos_in, 1e-9))
        return self.aspect * math.sqrt(max(0.0, 1.0 - cos_in**2)) / cos_in

    def unobstructed_fraction(self, cos_in: float) -> float:
        """Fraction of the open area a ray crosses without touching a wall: the overlap of
        two circles of unit diameter q apart, over the circle's area."""
        q = self._q(cos_in)
        if q >= 1.0:
            return 0.0
        return (2.0 / math.pi) * (math.acos(q) - q * math.sqrt(1.0 - q * q))

    def _flux_front(self, x_in):
        q = self._q(float(np.asarray(x_in)[2]))
        rho = (1.0 - self.f_open) * self.rho_top
        if q == 0.0:
            return self.f_open, rho
        # breakpoints alpha_n = acos(q / n) where floor(x) changes
        n_first = max(1, math.ceil(q))
        breaks = [0.0] + [math.acos(q / n) for n in range(n_first, n_first + self.n_max + 1) if q / n < 1.0]
        xg, wg = np.polynomial.legendre.leggauss(24)
        lo, hi = np.array(breaks[:-1]), np.array(breaks[1:])
        alpha = (0.5 * (hi - lo)[:, None] * (xg + 1.0) + lo[:, None]).ravel()
        w = (0.5 * (hi - lo)[:, None] * wg).ravel()
        x = q / np.cos(alpha)
        n = np.floor(x)
        f = x - n
        val = (1.0 - f) * self.rho_w**n + f * self.rho_w ** (n + 1.0)
        tau = 2.0 * np.sum(w * (2.0 / math.pi) * np.cos(alpha) ** 2 * val)   # alpha symmetric about 0
        return self.f_open * float(tau), rho

    # -- singular parts ---------------------------------------------------------------------
    def _deltas_front(self, x_in):
        x_in = np.asarray(x_in, dtype=float)
        return [Delta(-x_in, self.f_open * self.unobstructed_fraction(float(x_in[2])))]

    def _rings_front(self, x_in):
        x_in = np.asarray(x_in, dtype=float)
        ring = self._ring_cache(tuple(float(c) for c in x_in))
        return [ring] if ring is not None else []

    def ring_density(self, cos_in: float, m: int) -> np.ndarray:
        """g on the grid psi_k = 2 pi k / m, k = 0..m-1: flux per radian of azimuth
        carried by rays with at least one wall reflection."""
        q = self._q(cos_in)
        scale = m / (2.0 * math.pi)
        n = np.arange(1, self.n_max + 1, dtype=float)
        c_lo = q / (n + 1.0)
        c_hi = np.where(n == 1, 1.0, np.minimum(1.0, q / np.maximum(n - 1.0, 1.0)))
        ok = (c_lo < 1.0) & (c_hi > c_lo)
        n, c_lo, c_hi = n[ok], c_lo[ok], c_hi[ok]
        if n.size == 0:
            return np.zeros(m)
        a1, a2 = np.arccos(c_hi), np.arccos(c_lo)
        # lambda = n (pi - 2 alpha) over both branches alpha in +-(a1, a2); the branches
        # meet at lambda = n pi when a1 = 0, which must be counted once
        lo = np.concatenate([np.ceil(n * (math.pi - 2 * a2) * scale), np.ceil(n * (math.pi + 2 * a1) * scale)])
        hi = np.concatenate([np.ceil(n * math.pi * scale - 2 * n * a1 * scale) - 1,
                             np.floor(n * (math.pi + 2 * a2) * scale)])
        nn = np.concatenate([n, n])
        count = np.maximum(hi - lo + 1, 0).astype(np.int64)
        if count.sum() == 0:
            return np.zeros(m)
        start = np.repeat(lo.astype(np.int64), count)
        offset = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        k = start + offset
        nk = np.repeat(nn, count)
        alpha = 0.5 * (math.pi - (2.0 * math.pi * k / m) / nk)
        ca = np.cos(alpha)
        val = (2.0 / math.pi) * ca**2 / (2.0 * nk) * _hat(q / np.maximum(ca, 1e-300) - nk) * self.rho_w**nk
        g = np.bincount(k % m, weights=val, minlength=m)
        return self.f_open * g

    def _grid_density(self, k: int, m: int) -> np.ndarray:
        return self.ring_density(math.cos(math.radians(k * DENSITY_GRID_DEG)), m)

    def _ring_uncached(self, x_in: tuple) -> Ring | None:
        x_in = np.asarray(x_in)
        cos_in = float(x_in[2])
        sin_in = math.sqrt(max(0.0, 1.0 - cos_in**2))
        if self._q(cos_in) == 0.0:
            return None
        # the ring's azimuthal shape changes slowly with theta_in: blend the densities of
        # the neighbouring 0.05 deg grid incidences (cached, so sweeping a sample axis does
        # not recompute them per position) and scale to the exact ring flux
        theta = math.degrees(math.acos(min(1.0, cos_in)))
        k = int(theta // DENSITY_GRID_DEG)
        u = theta / DENSITY_GRID_DEG - k
        sin_hi = math.sin(math.radians((k + 1) * DENSITY_GRID_DEG))
        need = 2.0 * math.pi * max(sin_hi, sin_in) / RING_SPACING_RAD
        m = 4096 if need <= 4096 else 1 << math.ceil(math.log2(need))     # powers of 2: the cache hits
        g = self._density_cache(k, m) if u < 1e-12 else \
            (1.0 - u) * self._density_cache(k, m) + u * self._density_cache(k + 1, m)
        total = float(g.sum()) * 2.0 * math.pi / m
        flux = self.flux(x_in)[0] - self.f_open * self.unobstructed_fraction(cos_in)
        if total <= 0.0 or flux <= 0.0:
            return None
        weights = g * (flux / total) * (2.0 * math.pi / m)
        phi_in = math.atan2(x_in[1], x_in[0])
        phi = phi_in + math.pi + 2.0 * math.pi * np.arange(m) / m
        dirs = np.stack([sin_in * np.cos(phi), sin_in * np.sin(phi), np.full(m, -cos_in)], axis=-1)
        return Ring(dirs, weights, math.pi - math.acos(min(1.0, cos_in)), phi_in + math.pi)

    def ring_polar_angles(self, x_in) -> list[float]:
        """Polar angles of the rings, without building them: the cheap reach test."""
        x_in = np.asarray(x_in, dtype=float)
        return [] if self._q(float(x_in[2])) == 0.0 else [math.pi - math.acos(min(1.0, float(x_in[2])))]
