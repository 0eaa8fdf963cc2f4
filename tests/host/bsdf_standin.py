"""An analytic stand-in with MeasuredBSDF's methods (gonio.bsdf.measured), for testing
what is written from measured data against closed forms: a Lambertian part, a Gaussian
lobe about a direction that may be tilted away from straight through, a narrow ring
about the normal and an optional delta, in transmission; a Lambertian reflection.

Directions in the lit face's sample frame; the same shape for both faces (the back face
in its own frame).  flux_points lays the hemisphere out on a theta/phi grid of
`spacing_deg` (each point's cell solid angle exact) and scales the fluxes so that they
sum to the hemispherical value, as MeasuredBSDF promises.  Isotropic in the azimuth
relative to the incidence (the lobe's tilt is in the plane of incidence), so it stands
for rank-3 data.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass
class FluxPoints:
    x_out: np.ndarray
    flux: np.ndarray
    cell_sr: np.ndarray
    deltas: list


def _unit(theta_deg, phi_deg):
    t, p = np.radians(theta_deg), np.radians(phi_deg)
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)


@dataclasses.dataclass
class AnalyticBSDF:
    lambert_t: float = 0.1          # transmission: Lambertian tau
    lobe_amp: float = 0.0           # 1/sr at the lobe's centre
    lobe_width_deg: float = 4.0
    lobe_tilt_deg: float = 0.0      # lobe axis tilted from straight through toward +x_out (in the plane of incidence)
    ring_amp: float = 0.0           # 1/sr on the ring
    ring_theta_deg: float = 20.0    # ring's polar angle from the transmission normal
    ring_width_deg: float = 1.0
    delta_t: float = 0.0            # flux of a straight-through delta
    lambert_r: float = 0.08         # reflection: Lambertian rho
    spacing_deg: float = 1.0
    faces: tuple = ("front",)

    @property
    def components(self) -> dict:
        out = {}
        if "front" in self.faces:
            out["Transmission Front"] = "analytic"
            out["Reflection Front"] = "analytic"
        if "back" in self.faces:
            out["Transmission Back"] = "analytic"
            out["Reflection Back"] = "analytic"
        return out

    # -- the closed forms -----------------------------------------------------------------------------
    def lobe_axis(self, theta_in_deg, phi_in_deg):
        """Straight through (-x_in) tilted by lobe_tilt_deg in the plane of incidence,
        away from the source's azimuth (toward larger |x|)."""
        t = math.radians(theta_in_deg) + math.radians(self.lobe_tilt_deg)
        p = math.radians(phi_in_deg)
        return -np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])

    def _transmission(self, theta_in_deg, phi_in_deg, x):
        f = np.full(x.shape[:-1], self.lambert_t / math.pi)
        if self.lobe_amp:
            c = np.clip(x @ self.lobe_axis(theta_in_deg, phi_in_deg), -1.0, 1.0)
            beta = np.degrees(np.arccos(c))
            f = f + self.lobe_amp * np.exp(-0.5 * (beta / self.lobe_width_deg) ** 2)
        if self.ring_amp:
            th = np.degrees(np.arccos(np.clip(-x[..., 2], -1.0, 1.0)))
            f = f + self.ring_amp * np.exp(-0.5 * ((th - self.ring_theta_deg) / self.ring_width_deg) ** 2)
        return np.where(x[..., 2] < 0, f, 0.0)

    def brtf(self, component, theta_in_deg, phi_in_deg, x_out, *, lookup=False):  # exact: lookup changes nothing
        x = np.asarray(x_out, dtype=float)
        if component.startswith("Transmission"):
            return self._transmission(theta_in_deg, phi_in_deg, x)
        return np.where(x[..., 2] > 0, self.lambert_r / math.pi, 0.0)

    def _grid(self, component):
        h = self.spacing_deg
        edges = np.arange(0.0, 90.0 + 1e-9, h)
        tc = 0.5 * (edges[:-1] + edges[1:])
        rows = []
        for lo, hi, t in zip(edges[:-1], edges[1:], tc):
            n_phi = max(4, int(round(360.0 * math.sin(math.radians(t)) / h)))
            p = (np.arange(n_phi) + 0.5) * 360.0 / n_phi
            sr = np.full(n_phi, (math.cos(math.radians(lo)) - math.cos(math.radians(hi))) * 2 * math.pi / n_phi)
            rows.append((np.full(n_phi, t), p, sr))
        t = np.concatenate([r[0] for r in rows])
        p = np.concatenate([r[1] for r in rows])
        sr = np.concatenate([r[2] for r in rows])
        x = _unit(t, p)
        if component.startswith("Transmission"):
            x = x * np.array([1.0, 1.0, -1.0])
        return x, sr

    def hemispherical(self, component, theta_in_deg, phi_in_deg):
        """The stand-in's truth: the ring by a fine rule in cos(theta) (it is symmetric
        about the normal), the lobe by a fine polar rule about its own axis."""
        if component.startswith("Reflection"):
            return self.lambert_r, 0.0
        value = self.lambert_t + self.delta_t
        mu_edges = np.linspace(0.0, 1.0, 4001)            # cos(theta) of the transmission side
        mu = 0.5 * (mu_edges[:-1] + mu_edges[1:])
        dmu = np.diff(mu_edges)
        th = np.degrees(np.arccos(mu))
        if self.ring_amp:
            g = self.ring_amp * np.exp(-0.5 * ((th - self.ring_theta_deg) / self.ring_width_deg) ** 2)
            value += float(np.sum(g * mu * dmu) * 2 * math.pi)
        if self.lobe_amp:
            # polar grid about the lobe's axis out to 8 widths; the part beyond the plane is cut off
            axis = self.lobe_axis(theta_in_deg, phi_in_deg)
            e1 = np.cross(axis, [0.0, 1.0, 0.0] if abs(axis[1]) < 0.9 else [1.0, 0.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(axis, e1)
            b_edges = np.radians(np.linspace(0.0, 8.0 * self.lobe_width_deg, 401))
            b = 0.5 * (b_edges[:-1] + b_edges[1:])
            db = np.diff(b_edges)
            psi = (np.arange(360) + 0.5) * 2 * math.pi / 360
            B, S = np.meshgrid(b, psi, indexing="ij")
            x = (np.cos(B)[..., None] * axis + (np.sin(B) * np.cos(S))[..., None] * e1
                 + (np.sin(B) * np.sin(S))[..., None] * e2)
            w = (np.sin(B) * db[:, None]) * (2 * math.pi / 360)
            lobe = self.lobe_amp * np.exp(-0.5 * (np.degrees(B) / self.lobe_width_deg) ** 2)
            value += float(np.sum(lobe * np.clip(-x[..., 2], 0.0, None) * w))
        return value, 0.0

    def flux_points(self, component, theta_in_deg, phi_in_deg):
        x, sr = self._grid(component)
        f = self.brtf(component, theta_in_deg, phi_in_deg, x)
        flux = f * np.abs(x[:, 2]) * sr
        deltas = []
        if component.startswith("Transmission") and self.delta_t:
            deltas = [(-_unit(theta_in_deg, phi_in_deg), self.delta_t)]
        smooth = self.hemispherical(component, theta_in_deg, phi_in_deg)[0] - sum(w for _, w in deltas)
        flux = flux * (smooth / flux.sum())
        return FluxPoints(x_out=x, flux=flux, cell_sr=sr, deltas=deltas)
