"""Intensity of a solved mode at arbitrary exit directions, not only at the nodes: the
source function J(tau, mu) = omega/2 sum_j w_j p^m(mu, mu_j) I(tau, mu_j) + Q(tau, mu) is a
sum of exponentials in tau, so the formal solution along mu integrates in closed form
[2.23].  The up-going intensity at the top face and the down-going one at the bottom face
are coupled through the faces' reflectance r(mu):

    U = r e D + S_up,   D = r e U + S_down,   e = e^{-T/mu},

with S the integrals of J.  At a node this reproduces the discrete-ordinate solution.
"""
from __future__ import annotations

import numpy as np

from .discrete_ordinates import ModeSolution, beam_source, phase_mode_matrix, renormalised
from .legendre import normalised_assoc_legendre


def _source_terms(sol: ModeSolution, lam_e: np.ndarray):
    """Coefficients (ne, terms) of J along +mu_e and along -mu_e, and each term's (a, c)
    exponents.  Going down instead of up swaps the roles of the up and down nodes, so the
    two directions share their phase matrices (p^m(-mu, mu') = p^m(mu, -mu'))."""
    lam_q = normalised_assoc_legendre(sol.m, sol.chi.size - 1, sol.mu)
    p_same = phase_mode_matrix(sol.m, sol.chi, lam_e, lam_q)
    p_flip = phase_mode_matrix(sol.m, sol.chi, lam_e, lam_q, flip_b=True)
    p_same, p_flip = renormalised(sol.m, p_same, p_flip, sol.w)
    cw = (0.5 * sol.omega * sol.w)[:, None]
    h_up, h_down = cw * sol.g_up, cw * sol.g_down
    dec_up = p_same @ h_up + p_flip @ h_down      # along +mu_e from the e^{-k tau} terms
    gro_up = p_same @ h_down + p_flip @ h_up      # ... from the e^{-k (T - tau)} terms
    up = [dec_up * sol.amp_decay, gro_up * sol.amp_grow]
    down = [gro_up * sol.amp_decay, dec_up * sol.amp_grow]
    a_exp, c_exp = [sol.k, np.zeros_like(sol.k)], [np.zeros_like(sol.k), sol.k]
    if sol.beams:
        zu, zd = cw * sol.z_up, cw * sol.z_down
        q_up = np.stack([beam_source(sol.m, sol.omega, sol.chi, lam_e, False, b) for b in sol.beams], axis=1)
        q_down = np.stack([beam_source(sol.m, sol.omega, sol.chi, lam_e, True, b) for b in sol.beams], axis=1)
        up.append(p_same @ zu + p_flip @ zd + q_up)
        down.append(p_flip @ zu + p_same @ zd + q_down)
        a_exp.append(np.array([b.a for b in sol.beams]))
        c_exp.append(np.array([b.c for b in sol.beams]))
    return np.concatenate(up, axis=1), np.concatenate(down, axis=1), np.concatenate(a_exp), np.concatenate(c_exp)


def _path_integrals(a, c, inv_mu, e_exit, thickness: float, exit_up: bool) -> np.ndarray:
    """int_0^T J-term e^{-a t - c (T - t)} times the attenuation to the exit face, for all
    exits (rows) and terms (columns): exit_up adds 1/mu to a, else to c.  Built from the
    per-term and per-exit exponentials, with the a = c limit where they meet (the specular
    and straight-through directions, x = 1/mu_0, and x = k)."""
    ea, ec = np.exp(-a * thickness), np.exp(-c * thickness)
    if exit_up:
        diff = a[None, :] + inv_mu[:, None] - c[None, :]
        num = ec[None, :] - ea[None, :] * e_exit[:, None]
    else:
        diff = a[None, :] - c[None, :] - inv_mu[:, None]
        num = ec[None, :] * e_exit[:, None] - ea[None, :]
    close = np.abs(diff) * thickness < 2e-4
    out = num / np.where(close, 1.0, diff)
    if np.any(close):
        i, j = np.nonzero(close)
        total = a[j] + c[j] + inv_mu[i]
        x = 0.5 * diff[i, j] * thickness
        out[i, j] = thickness * np.exp(-0.5 * total * thickness) * (1.0 + x * x / 6.0)
    return out


def face_intensities(sol: ModeSolution, mu_exit: np.ndarray, r_exit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(up-going intensity at the top face, down-going at the bottom face) of this mode for
    direction cosines mu_exit in (0, 1] inside the slab, r_exit their face reflectance."""
    mu_e = np.asarray(mu_exit, dtype=float)
    lam_e = normalised_assoc_legendre(sol.m, sol.chi.size - 1, mu_e)
    inv = 1.0 / mu_e
    e_exit = np.exp(-sol.tau * inv)
    coef_u, coef_d, a_exp, c_exp = _source_terms(sol, lam_e)
    s_up = (coef_u * _path_integrals(a_exp, c_exp, inv, e_exit, sol.tau, True)).sum(axis=1) * inv
    s_down = (coef_d * _path_integrals(a_exp, c_exp, inv, e_exit, sol.tau, False)).sum(axis=1) * inv
    re = r_exit * e_exit
    den = 1.0 - re * re
    return (s_up + re * s_down) / den, (s_down + re * s_up) / den
