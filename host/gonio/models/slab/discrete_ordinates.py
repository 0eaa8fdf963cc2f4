"""One Fourier mode m of the slab's radiative transfer equation by discrete ordinates.

Convention (as DISORT): optical depth tau runs from 0 at the top (illuminated) face to T
at the bottom; mu > 0 is upward; I = sum_m I^m(tau, mu) cos m(phi - phi_0) with phi_0 the
azimuth of the beam's travel.  On the nodes +-mu_i (double Gauss, n per hemisphere),

    mu dI^m/dtau = I^m - omega/2 sum_j w_j p^m(mu, mu_j) I^m(mu_j) - Q^m(tau, mu),
    p^m(mu, mu') = sum_l (2l + 1) chi_l Lambda_l^m(mu) Lambda_l^m(mu').

Writing I+ / I- for the up / down nodes, dI+/dtau = a I+ + b I- and dI-/dtau = -b I+ - a I-;
the homogeneous solutions e^{-+k tau} follow from the eigenvalues k^2 of (a - b)(a + b),
an n x n problem.  They are kept as e^{-k tau} and e^{-k (T - tau)} (k > 0) so that a thick
slab never overflows.  Collimated beams are sources Q ~ e^{-tau/mu_0} (the refracted
incident beam going down) and ~ e^{-(T - tau)/mu_0} (its reflection at the bottom face going
up; further reflections are summed into both amplitudes); each has a particular solution
Z e^{...} from one 2n x 2n linear system.  The faces reflect specularly with reflectance
r(mu): I-(0) = r I+(0), I+(T) = r I-(T).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .legendre import normalised_assoc_legendre

# Albedo 1 makes k = 0 an eigenvalue of mode 0; a hair below it the solution is regular
# and the absorption it adds (about 1e-9 per scattering) stays far below any tolerance here.
OMEGA_MAX = 1.0 - 1e-9


@dataclasses.dataclass(frozen=True)
class Beam:
    """A collimated source inside the slab: flux F (per unit area normal to it) travelling
    with signed direction cosine mu (mu < 0 down), profile e^{-a tau - c (T - tau)}."""

    flux: float
    mu: float
    a: float
    c: float


@dataclasses.dataclass(frozen=True)
class ModeSolution:
    """The solved mode m: what source_function.py needs to integrate along any direction."""

    m: int
    chi: np.ndarray          # (L,) moments used
    omega: float
    tau: float
    mu: np.ndarray           # (n,) nodes
    w: np.ndarray            # (n,) weights
    k: np.ndarray            # (n,) eigenvalues > 0
    g_up: np.ndarray         # (n, n) eigenvectors on the up nodes, column j for k_j
    g_down: np.ndarray       # (n, n) on the down nodes
    amp_decay: np.ndarray    # (n,) amplitudes of e^{-k tau}
    amp_grow: np.ndarray     # (n,) amplitudes of e^{-k (T - tau)} (up and down swapped)
    beams: tuple[Beam, ...]
    z_up: np.ndarray         # (n, beams) particular solutions on the up nodes
    z_down: np.ndarray       # (n, beams)

    def node_intensity(self, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """(I+, I-) on the nodes at depth tau."""
        e_dec = np.exp(-self.k * tau)
        e_gro = np.exp(-self.k * (self.tau - tau))
        prof = np.array([np.exp(-b.a * tau - b.c * (self.tau - tau)) for b in self.beams])
        up = self.g_up @ (self.amp_decay * e_dec) + self.g_down @ (self.amp_grow * e_gro)
        down = self.g_down @ (self.amp_decay * e_dec) + self.g_up @ (self.amp_grow * e_gro)
        if self.beams:
            up, down = up + self.z_up @ prof, down + self.z_down @ prof
        return up, down


def phase_mode_matrix(m: int, chi: np.ndarray, lam_a: np.ndarray, lam_b: np.ndarray,
                      flip_b: bool = False) -> np.ndarray:
    """p^m(mu_a, +-mu_b) from the Lambda tables (L, na) and (L, nb); flip_b takes -mu_b
    (Lambda_l^m(-mu) = (-1)^(l+m) Lambda_l^m(mu))."""
    l = np.arange(chi.size)
    coef = (2 * l + 1) * chi
    if flip_b:
        coef = coef * (-1.0) ** (l + m)
    return (lam_a * coef[:, None]).T @ lam_b


def renormalised(m: int, p_same: np.ndarray, p_opp: np.ndarray, w: np.ndarray):
    """Mode 0 scaled row by row so that the nodes integrate p to exactly 1: a rule split at
    the critical angle is exact only to a lower degree than the moments, and without this
    an albedo-1 slab would create or destroy light (cf. the normalised redistribution
    function of adding-doubling).  Other modes carry no flux and stay as they are."""
    if m != 0:
        return p_same, p_opp
    total = 0.5 * ((p_same + p_opp) @ w)
    return p_same / total[:, None], p_opp / total[:, None]


def beam_source(m: int, omega: float, chi: np.ndarray, lam_at: np.ndarray, flip: bool,
                beam: Beam) -> np.ndarray:
    """Q^m of a beam at directions given by their Lambda table (flip: the downward ones)."""
    lam_beam = normalised_assoc_legendre(m, chi.size - 1, np.array([abs(beam.mu)]))
    # p^m(s mu_e, mu_b) = p^m(mu_e, s mu_b) with s = -1 for flip
    flip_beam = (beam.mu < 0) != flip
    p = phase_mode_matrix(m, chi, lam_at, lam_beam, flip_b=flip_beam)[:, 0]
    return omega * beam.flux * (2.0 - (m == 0)) / (4.0 * np.pi) * p


def _homogeneous(a_mat, b_mat):
    """k (n,) > 0 and eigenvectors on up and down nodes for the e^{-k tau} solutions."""
    evals, s = np.linalg.eig((a_mat - b_mat) @ (a_mat + b_mat))
    k2 = np.clip(evals.real, 1e-300, None)
    s = s.real
    k = np.sqrt(k2)
    d = -((a_mat + b_mat) @ s) / k
    return k, 0.5 * (s + d), 0.5 * (s - d)


def _particular(a_mat, b_mat, inv_mu, q_up, q_down, mu_s, k):
    """Z+, Z- with I = Z e^{-tau/mu_s} for the source Q e^{-tau/mu_s}."""
    n = inv_mu.size
    if np.min(np.abs(k - 1.0 / abs(mu_s))) < 1e-8 * k.max():
        mu_s *= 1.0 + 1e-6       # resonance k = 1/mu_0: move off it, as DISORT does
    eye = np.eye(n) / mu_s
    lhs = np.block([[a_mat + eye, b_mat], [-b_mat, -a_mat + eye]])
    z = np.linalg.solve(lhs, np.concatenate([inv_mu * q_up, -inv_mu * q_down]))
    return z[:n], z[n:]


def solve_mode(m: int, chi: np.ndarray, omega: float, tau: float, mu: np.ndarray, w: np.ndarray,
               r_nodes: np.ndarray, beams: tuple[Beam, ...]) -> ModeSolution:
    """Solve mode m for moments chi, albedo omega, thickness tau, face reflectance r_nodes."""
    omega = min(float(omega), OMEGA_MAX)
    n = mu.size
    lam = normalised_assoc_legendre(m, chi.size - 1, mu)
    c = 0.5 * omega * w
    p_same = phase_mode_matrix(m, chi, lam, lam)
    p_opp = phase_mode_matrix(m, chi, lam, lam, flip_b=True)
    p_same, p_opp = renormalised(m, p_same, p_opp, w)
    inv_mu = 1.0 / mu
    a_mat = inv_mu[:, None] * (np.eye(n) - p_same * c[None, :])
    b_mat = -inv_mu[:, None] * (p_opp * c[None, :])
    k, g_up, g_down = _homogeneous(a_mat, b_mat)

    z_up = np.zeros((n, len(beams)))
    z_down = np.zeros((n, len(beams)))
    for i, beam in enumerate(beams):
        q_up = beam_source(m, omega, chi, lam, False, beam)
        q_down = beam_source(m, omega, chi, lam, True, beam)
        mu_s = 1.0 / beam.a if beam.a > 0 else -1.0 / beam.c
        z_up[:, i], z_down[:, i] = _particular(a_mat, b_mat, inv_mu, q_up, q_down, mu_s, k)

    # profiles of the beams at the faces (the particular solutions carry e^{-a tau - c(T - tau)})
    prof0 = np.array([np.exp(-b.c * tau) for b in beams]) if beams else np.zeros(0)
    prof_t = np.array([np.exp(-b.a * tau) for b in beams]) if beams else np.zeros(0)
    e = np.exp(-k * tau)
    rr = r_nodes[:, None]
    top_dec, top_gro = g_down - rr * g_up, (g_up - rr * g_down) * e[None, :]
    bot_dec, bot_gro = (g_up - rr * g_down) * e[None, :], g_down - rr * g_up
    lhs = np.block([[top_dec, top_gro], [bot_dec, bot_gro]])
    rhs = -np.concatenate([(z_down - rr * z_up) @ prof0, (z_up - rr * z_down) @ prof_t])
    amps = np.linalg.solve(lhs, rhs)
    return ModeSolution(m, chi, omega, tau, mu, w, k, g_up, g_down, amps[:n], amps[n:],
                        tuple(beams), z_up, z_down)
