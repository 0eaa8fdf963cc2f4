"""A turbid slab in index-matched surroundings (no Fresnel faces): optical thickness tau,
single-scattering albedo omega, Henyey-Greenstein phase function of asymmetry g -- the
truth for fitting the host's multiple-scattering slab model.

The truth is computed here independently of the host (gonio.models.slab): pythonicdisort
(DISORT in Python, 32 streams, no delta-M, moments g^l to l = 31) gives the intensity at
its quadrature angles at any depth; its Fourier modes (an FFT over 64 azimuths at the
nodes) give the source function J_m(t, mu) = omega/2 sum_j w_j p^m(mu, mu_j) I_m(t, mu_j)
+ the beam's single scattering at any exit direction (p^m from scipy's associated Legendre
functions), integrated numerically along the exit path (Gauss panels graded toward the
faces, where the steep boundary layers of the grazing streams live).  pythonicdisort's own
interpolation in mu is not used: it ignores the sin^m(theta) factor of mode m and misses
the BRTF near the normal by percent.

Per incidence the modes are tabulated on a 0.25-deg grid of exit angles and kept for
theta_in on a 1-deg grid, linearly interpolated between (the BRTF is smooth in theta_in:
the interpolation is good to ~1e-4).  The unscattered beam, e^{-tau/mu_0} of the flux, is
a delta along -x_in.  tau_dh and rho_dh are pythonicdisort's own hemispherical fluxes at
the exact incidence.  Reflection and transmission both; the faces are symmetric.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from scipy.special import gammaln, lpmv

from .base import Delta, Sample

N_STREAMS = 32
N_AZIMUTHS = 2 * N_STREAMS
THETA_IN_STEP_DEG = 1.0
EXIT_STEP_DEG = 0.25
_EXIT_THETA_DEG = np.concatenate([np.arange(0.0, 89.0, EXIT_STEP_DEG), np.linspace(89.0, 89.95, 20)])


def _graded_depths(tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Gauss nodes and weights on [0, tau], panels shrinking geometrically toward both faces."""
    edges = tau * 0.5 * np.geomspace(1e-5, 1.0, 16)
    edges = np.unique(np.concatenate([[0.0], edges, tau - edges[::-1], [tau]]))
    x, w = np.polynomial.legendre.leggauss(8)
    a, b = edges[:-1, None], edges[1:, None]
    return (0.5 * (b - a) * (x + 1) + a).ravel(), (0.5 * (b - a) * w).ravel()


def _normalised_legendre(m: int, mu: np.ndarray) -> np.ndarray:
    """sqrt((l-m)!/(l+m)!) P_l^m(mu) for l = 0..N-1 (rows l < m zero), from scipy's lpmv."""
    out = np.zeros((N_STREAMS, mu.size))
    for l in range(m, N_STREAMS):
        out[l] = math.exp(0.5 * (gammaln(l - m + 1) - gammaln(l + m + 1))) * lpmv(m, l, mu)
    return out


@functools.lru_cache(maxsize=8)
def _exit_and_node_tables(n_half: int):
    """The Legendre tables at +-exit cosines and +-node cosines, per mode (they do not
    depend on the incidence)."""
    x, _ = np.polynomial.legendre.leggauss(n_half)
    mu_q = 0.5 * (x + 1)
    mu_e = np.cos(np.radians(_EXIT_THETA_DEG))
    return [{key: _normalised_legendre(m, v) for key, v in
             (("e+", mu_e), ("e-", -mu_e), ("q+", mu_q), ("q-", -mu_q))} for m in range(N_STREAMS)]


class Slab(Sample):
    name = "slab"

    def __init__(self, omega: float = 0.9, tau: float = 2.0, g: float = 0.6):
        if not (0.0 < omega <= 1.0 and 0.01 <= tau <= 100.0 and -0.8 <= g <= 0.8):
            raise ValueError(f"slab omega={omega}, tau={tau}, g={g}: expected 0 < omega <= 1, 0.01 <= tau <= 100, "
                             f"|g| <= 0.8 (the truth's 32 moments resolve no stronger forward peak)")
        self.omega, self.tau, self.g = float(omega), float(tau), float(g)
        self._table = functools.lru_cache(maxsize=128)(self._modes_at)

    # -- the truth, one incidence ---------------------------------------------------------
    def _modes_at(self, theta_in_key: int) -> tuple[np.ndarray, np.ndarray]:
        """I_m / mu_0 on the exit grid: (modes, exits) for the top (up) and bottom (down)."""
        from PythonicDISORT import pydisort
        mu0 = math.cos(math.radians(theta_in_key * THETA_IN_STEP_DEG))
        chi = self.g ** np.arange(N_STREAMS)
        mu, _, _, _, u = pydisort(self.tau, min(self.omega, 1 - 1e-9), N_STREAMS, chi[None, :], mu0, 1.0, 0.0)
        x, w = np.polynomial.legendre.leggauss(N_STREAMS // 2)
        w_half = 0.5 * w
        if not np.allclose(np.sort(mu[:N_STREAMS // 2]), 0.5 * (x + 1)):
            raise RuntimeError("pythonicdisort's quadrature is not the double Gauss this truth assumes")
        order = np.argsort(mu[:N_STREAMS // 2])
        t, wt = _graded_depths(self.tau)
        phis = 2 * np.pi * np.arange(N_AZIMUTHS) / N_AZIMUTHS
        intens = u(t, phis)                                   # (mu, t, phi)
        cos_m = np.cos(np.outer(np.arange(N_STREAMS), phis))  # (m, phi)
        modes = np.einsum("itk,mk->mit", intens, cos_m) * (2.0 / N_AZIMUTHS)
        modes[0] *= 0.5
        up_nodes, down_nodes = modes[:, :N_STREAMS // 2][:, order], modes[:, N_STREAMS // 2:][:, order]
        mu_q = mu[:N_STREAMS // 2][order]
        mu_e = np.cos(np.radians(_EXIT_THETA_DEG))
        beam = np.exp(-t / mu0)
        top = np.zeros((N_STREAMS, mu_e.size))
        bottom = np.zeros((N_STREAMS, mu_e.size))
        tables = _exit_and_node_tables(N_STREAMS // 2)
        coef = (2 * np.arange(N_STREAMS) + 1) * chi
        c = 0.5 * self.omega * w_half
        # attenuation to the exit face, per exit and depth (the same for every mode)
        att = {key: np.exp(-depth[None, :] / mu_e[:, None]) * wt[None, :] / mu_e[:, None]
               for key, depth in (("e+", t), ("e-", self.tau - t))}
        for m in range(N_STREAMS):
            lam = tables[m]
            lam_beam = _normalised_legendre(m, np.array([-mu0]))
            beam_c = self.omega / (4 * np.pi) * (2.0 - (m == 0))
            for key, out in (("e+", top), ("e-", bottom)):
                # J(t, s mu_e): from the up nodes p^m(s mu_e, mu_j), from the down ones p^m(s mu_e, -mu_j)
                weighted = lam[key].T * coef                                   # (exits, l)
                j = ((weighted @ lam["q+"]) * c) @ up_nodes[m] + ((weighted @ lam["q-"]) * c) @ down_nodes[m]
                j += beam_c * (weighted @ lam_beam) * beam[None, :]
                out[m] = np.sum(j * att[key], axis=1)
        return top / mu0, bottom / mu0

    def _interp(self, theta_in_deg, theta_out_deg, dphi, up) -> np.ndarray:
        pos = theta_in_deg / THETA_IN_STEP_DEG
        lo = np.floor(pos).astype(int)
        frac = pos - lo
        out = np.zeros(theta_out_deg.shape)
        cos_m = np.cos(np.arange(N_STREAMS)[:, None] * dphi[None, :])
        for key in np.unique(np.concatenate([lo, lo + 1])):
            weight = np.where(lo == key, 1.0 - frac, 0.0) + np.where(lo + 1 == key, frac, 0.0)
            sel = weight > 0
            if not np.any(sel):
                continue
            top, bottom = self._table(int(key))
            vals = np.zeros((N_STREAMS, int(sel.sum())))
            for m in range(N_STREAMS):
                vals[m] = np.where(up[sel], np.interp(theta_out_deg[sel], _EXIT_THETA_DEG, top[m]),
                                   np.interp(theta_out_deg[sel], _EXIT_THETA_DEG, bottom[m]))
            out[sel] += weight[sel] * np.sum(vals * cos_m[:, sel], axis=0)
        return out

    def _smooth_front(self, x_in, x_out):
        x_in, x_out = np.broadcast_arrays(np.asarray(x_in, dtype=float), np.asarray(x_out, dtype=float))
        shape = x_out.shape[:-1]
        xi, xo = x_in.reshape(-1, 3), x_out.reshape(-1, 3)
        theta_in = np.degrees(np.arccos(np.clip(xi[:, 2], -1.0, 1.0)))
        theta_out = np.degrees(np.arccos(np.clip(np.abs(xo[:, 2]), 0.0, 1.0)))
        # azimuth from the beam's travel (-x_in): dphi = phi_out - phi_in - pi
        dphi = np.arctan2(xo[:, 1], xo[:, 0]) - np.arctan2(xi[:, 1], xi[:, 0]) - np.pi
        value = self._interp(np.minimum(theta_in, 89.0), theta_out, dphi, xo[:, 2] > 0)
        return value.reshape(shape)

    def _flux_front(self, x_in):
        """(tau_dh, rho_dh) from pythonicdisort's hemispherical fluxes, beam included."""
        from PythonicDISORT import pydisort
        mu0 = max(float(np.asarray(x_in, dtype=float)[2]), 1e-6)
        chi = self.g ** np.arange(N_STREAMS)
        _, f_up, f_down, _ = pydisort(self.tau, min(self.omega, 1 - 1e-9), N_STREAMS, chi[None, :], mu0, 1.0,
                                         0.0, only_flux=True)
        diffuse_down, direct_down = f_down(self.tau)
        return float((diffuse_down + direct_down) / mu0), float(f_up(0.0) / mu0)

    def _deltas_front(self, x_in):
        x_in = np.asarray(x_in, dtype=float)
        return [Delta(-x_in, math.exp(-self.tau / max(float(x_in[2]), 1e-6)))]
