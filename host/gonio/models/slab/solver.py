"""The slab's BRTF for a collimated beam from air: refraction and Fresnel reflection at
the faces (interfaces.py), delta-M scaling (delta_m.py), every Fourier mode by discrete
ordinates (discrete_ordinates.py) and the exit intensities by source-function integration
(source_function.py).

Units: the incident beam has unit flux per unit area normal to it, so the irradiance on
the sample is mu_0 (outside); BRTF = L_out / (E mu_0), L_out = (1 - r) L_inside / n^2.
Exit directions are given in air: mu_out > 0 leaves the illuminated face (reflection),
mu_out < 0 the other one (transmission); dphi is the azimuth from the beam's direction of
travel (dphi = 0: the plane of incidence, on the forward side).  Solutions are cached per
(spec, theta_in), so a fit that returns to a parameter vector costs nothing.
"""
from __future__ import annotations

import dataclasses
import functools

import numpy as np

from .delta_m import delta_m_scale, unscaled
from .discrete_ordinates import Beam, ModeSolution, solve_mode
from .interfaces import PANE_RULES, critical_mu, face_reflectance, mu_inside
from .phase import PhaseFunction
from .quadrature import gauss_on_interval, split_gauss
from .source_function import face_intensities

GLASS_INDEX = 1.5


@dataclasses.dataclass(frozen=True)
class SlabSpec:
    """A homogeneous slab: index n relative to air, albedo omega, optical thickness tau,
    phase function, optional glass panes of index n_pane on both faces; n_streams nodes in
    all (n_streams/2 per hemisphere) and as many Legendre moments."""

    n: float
    omega: float
    tau: float
    phase: PhaseFunction
    n_pane: float | None = None
    n_streams: int = 16
    delta_m: bool = True
    pane_rule: str = "per_polarisation"

    def __post_init__(self):
        if not (np.isfinite(self.n) and self.n >= 1.0):
            raise ValueError(f"slab index n must be a finite number >= 1 (relative to air), got {self.n}")
        if not 0.0 <= self.omega <= 1.0:
            raise ValueError(f"single-scattering albedo omega must lie in [0, 1], got {self.omega}")
        if not (np.isfinite(self.tau) and self.tau > 0.0):
            raise ValueError(f"optical thickness tau must be a finite number > 0, got {self.tau}")
        if self.n_pane is not None and not self.n_pane >= 1.0:
            raise ValueError(f"pane index must be >= 1 or None, got {self.n_pane}")
        if self.n_streams < 2 or self.n_streams % 2:
            raise ValueError(f"n_streams must be an even number >= 2, got {self.n_streams}")
        if self.pane_rule not in PANE_RULES:
            raise ValueError(f"pane_rule must be one of {PANE_RULES}, got {self.pane_rule!r}")
        if not isinstance(self.phase, PhaseFunction):
            raise TypeError(f"phase must be a PhaseFunction, got {type(self.phase).__name__}")

    def face_r(self, mu_slab) -> np.ndarray:
        return face_reflectance(mu_slab, self.n, self.n_pane, self.pane_rule)


class SlabSolution:
    """All Fourier modes of one slab at one incidence theta_in."""

    def __init__(self, spec: SlabSpec, theta_in_deg: float):
        if not 0.0 <= theta_in_deg < 90.0:
            raise ValueError(f"theta_in must lie in [0, 90) deg, got {theta_in_deg}")
        self.spec = spec
        self.theta_in_deg = float(theta_in_deg)
        n_moments = spec.n_streams
        chi_full = spec.phase.moments(n_moments)
        scale = delta_m_scale if spec.delta_m else unscaled
        self.scaled = scale(chi_full, spec.omega, spec.tau, n_moments)
        self.mu0_air = float(np.cos(np.radians(theta_in_deg)))
        self.mu0 = float(mu_inside(self.mu0_air, spec.n))
        self.r0 = float(spec.face_r(self.mu0))
        tau = self.scaled.tau
        att = np.exp(-tau / self.mu0)
        inside_flux = (1.0 - self.r0) * self.mu0_air / self.mu0
        self.flux_down = inside_flux / (1.0 - (self.r0 * att) ** 2)
        self.flux_up = self.flux_down * self.r0 * att          # at the bottom face
        beams = (Beam(self.flux_down, -self.mu0, 1.0 / self.mu0, 0.0),)
        if self.flux_up > 0.0:
            beams += (Beam(self.flux_up, self.mu0, 0.0, 1.0 / self.mu0),)
        self.nodes, self.weights = split_gauss(spec.n_streams // 2, critical_mu(spec.n))
        r_nodes = spec.face_r(self.nodes)
        # at normal incidence only mode 0 has a source (Lambda_l^m(1) = 0 for m > 0)
        n_modes = 1 if self.mu0 >= 1.0 - 1e-14 else n_moments
        self.modes: list[ModeSolution] = [
            solve_mode(m, self.scaled.chi, self.scaled.omega, tau, self.nodes, self.weights, r_nodes, beams)
            for m in range(n_modes)]

    # --- exit intensities -----------------------------------------------------------
    def _inside_exit(self, mu_out_air: np.ndarray):
        mu_slab = mu_inside(mu_out_air, self.spec.n)
        return mu_slab, self.spec.face_r(mu_slab)

    def brtf(self, mu_out_air, dphi_rad) -> np.ndarray:
        """BRTF (1/sr) for signed exit cosines in air and azimuths from the beam's travel."""
        mu_out_air, dphi = np.broadcast_arrays(np.asarray(mu_out_air, dtype=float),
                                               np.asarray(dphi_rad, dtype=float))
        if np.any(np.abs(mu_out_air) > 1.0) or np.any(mu_out_air == 0.0):
            raise ValueError("exit cosines must lie in [-1, 0) or (0, 1]")
        flat_mu, flat_phi = mu_out_air.ravel(), dphi.ravel()
        # the modes depend on the exit cosine only: evaluate them once per distinct cosine
        # (a Klems patch grid has 72 of them among ~10^6 directions)
        mu_u, inv = np.unique(flat_mu, return_inverse=True)
        modes = self.mode_brtf(mu_u)[:, inv]
        total = np.zeros(flat_mu.size)
        for k, sol in enumerate(self.modes):
            total += modes[k] * np.cos(sol.m * flat_phi)
        return total.reshape(mu_out_air.shape)

    def mode_brtf(self, mu_out_air) -> np.ndarray:
        """(n_modes, M) the BRTF's Fourier terms at signed exit cosines in air (M,): the
        BRTF is sum_m terms[m] cos(m dphi)."""
        mu = np.asarray(mu_out_air, dtype=float).ravel()
        mu_slab, r = self._inside_exit(np.abs(mu))
        up = mu > 0
        out = np.empty((len(self.modes), mu.size))
        for k, sol in enumerate(self.modes):
            top, bottom = face_intensities(sol, mu_slab, r)
            out[k] = (1.0 - r) * np.where(up, top, bottom) / (self.spec.n ** 2 * self.mu0_air)
        return out

    # --- hemispherical fractions ----------------------------------------------------
    @functools.cached_property
    def _diffuse_fractions(self) -> tuple[float, float]:
        # integrate over the cosine in air: mu dmu (inside) = mu_a dmu_a / n^2, smooth in mu_a
        mu_a, w = gauss_on_interval(96, 0.0, 1.0)
        mu_slab, r = self._inside_exit(mu_a)
        top, bottom = face_intensities(self.modes[0], mu_slab, r)
        factor = 2.0 * np.pi * w * mu_a * (1.0 - r) / (self.spec.n ** 2 * self.mu0_air)
        return float(np.sum(factor * top)), float(np.sum(factor * bottom))

    @property
    def diffuse_reflectance(self) -> float:
        """Fraction of the incident flux leaving the illuminated face diffusely."""
        return self._diffuse_fractions[0]

    @property
    def diffuse_transmittance(self) -> float:
        """Fraction leaving the back face diffusely (tau_dh of the BRTF)."""
        return self._diffuse_fractions[1]

    @property
    def specular_reflectance(self) -> float:
        """The mirror reflection at the front face plus the beam reflected at the back face."""
        att = np.exp(-self.scaled.tau / self.mu0)
        return self.r0 + (1.0 - self.r0) * self.flux_up * att * self.mu0 / self.mu0_air

    @property
    def direct_transmittance(self) -> float:
        """The collimated beam leaving the back face; with delta-M it includes the forward
        peak that the scaling moved out of the phase function."""
        att = np.exp(-self.scaled.tau / self.mu0)
        return (1.0 - self.r0) * self.flux_down * att * self.mu0 / self.mu0_air

    @property
    def total_reflectance(self) -> float:
        return self.diffuse_reflectance + self.specular_reflectance

    @property
    def total_transmittance(self) -> float:
        return self.diffuse_transmittance + self.direct_transmittance


@functools.lru_cache(maxsize=256)
def solve_slab(spec: SlabSpec, theta_in_deg: float) -> SlabSolution:
    """The cached solution of one slab at one incidence."""
    return SlabSolution(spec, float(theta_in_deg))


__all__ = ["GLASS_INDEX", "SlabSolution", "SlabSpec", "solve_slab", "critical_mu"]
