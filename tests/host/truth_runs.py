"""ReducedRuns made from the simulator's truth directly, without a rig run: the finite
BRTF (sample.brtf) on scan-like point sets, the deltas and rings as the instrument sees
them (their flux spread by a narrow beam kernel, as a fine peak scan records them),
integrated with gonio.sphere like a reduced measurement.  Fast (seconds per incidence),
so the data-driven exports can be checked on every built-in sample."""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gonio import sphere
from gonio.brtf import IncidenceBRTF, ReducedRun
from gonio_sim.samples import get_sample
from gonio_sim.samples.base import incidence

from .sphere_patterns import cap_around, vectors_to_angles

KERNEL_SIGMA_DEG = 0.25     # the beam kernel's width (divergence and aperture, ~0.5 deg across)
BASE_STEP_DEG = 1.5         # the coarse scan
ALPHA_MAX_DEG = 86.0        # the scan stops short of grazing: a missing band with its estimate
FINE_STEP_DEG = 0.125       # fine scans of deltas and rings (half the kernel width)
_CUT = 4.0                  # the kernel is cut at this many sigmas (it holds all but 3e-4 of its flux)


def _rings_of_directions(step_deg, alpha_max_deg):
    pts = [np.array([[0.0, 0.0, 1.0]])]
    for a in np.arange(step_deg, alpha_max_deg + 1e-9, step_deg):
        n = max(6, int(round(360.0 * np.sin(np.radians(a)) / step_deg)))
        ph = (np.arange(n) + 0.5 * (round(a / step_deg) % 2)) * 2 * np.pi / n
        ar = np.radians(a)
        pts.append(np.stack([np.sin(ar) * np.cos(ph), np.sin(ar) * np.sin(ph), np.full(n, np.cos(ar))], axis=1))
    up = np.vstack(pts)
    return np.vstack([up, up * [1.0, 1.0, -1.0]])


def _ring_band(theta_rad, half_width_deg, step_deg):
    th = np.radians(np.degrees(theta_rad) + np.arange(-half_width_deg, half_width_deg + 1e-9, step_deg))
    out = []
    for t in th:
        n = max(12, int(round(360.0 * abs(np.sin(t)) / step_deg)))
        ph = np.arange(n) * 2 * np.pi / n
        out.append(np.stack([np.sin(t) * np.cos(ph), np.sin(t) * np.sin(ph), np.full(n, np.cos(t))], axis=1))
    return np.vstack(out)


def _kernel_brtf(x, dirs, weights):
    """sum_j w_j K(angle(x, d_j)) / |cos theta_x|, K a unit-integral kernel on the sphere."""
    kappa = 1.0 / np.radians(KERNEL_SIGMA_DEG) ** 2
    tree = cKDTree(dirs)
    chord = 2 * np.sin(np.radians(_CUT * KERNEL_SIGMA_DEG) / 2)
    out = np.zeros(len(x))
    for i, js in enumerate(cKDTree(x).query_ball_tree(tree, chord)):
        if js:
            c = dirs[js] @ x[i]
            out[i] = np.sum(weights[js] * np.exp(kappa * (c - 1.0)))
    norm = kappa / (2 * np.pi * (1 - np.exp(-2 * kappa)))
    return out * norm / np.maximum(np.abs(x[:, 2]), 1e-9)


def truth_incidence(sample, theta_in_deg, phi_in_deg=0.0, face="front") -> IncidenceBRTF:
    s = get_sample(sample) if isinstance(sample, str) else sample
    x_in = incidence(theta_in_deg, phi_in_deg)
    deltas, rings = s.deltas(x_in), s.rings(x_in)
    pts = [_rings_of_directions(BASE_STEP_DEG, ALPHA_MAX_DEG)]
    for d in deltas:
        t, p = vectors_to_angles(d.direction[None])
        ct, cp = cap_around(t[0], p[0], 6 * KERNEL_SIGMA_DEG, FINE_STEP_DEG)
        pts.append(np.stack([np.sin(np.radians(ct)) * np.cos(np.radians(cp)),
                             np.sin(np.radians(ct)) * np.sin(np.radians(cp)), np.cos(np.radians(ct))], axis=1))
    for r in rings:
        pts.append(_ring_band(r.theta_rad, _CUT * KERNEL_SIGMA_DEG, FINE_STEP_DEG))
    x = np.vstack(pts)
    x = x[np.abs(x[:, 2]) >= np.cos(np.radians(ALPHA_MAX_DEG)) - 1e-12]
    f = np.asarray(s.brtf(np.broadcast_to(x_in, x.shape), x), dtype=float).copy()
    if deltas:
        f += _kernel_brtf(x, np.array([d.direction for d in deltas]), np.array([d.weight for d in deltas]))
    for r in rings:
        f += _kernel_brtf(x, r.directions, r.weights)
    theta, phi = vectors_to_angles(x)
    inc = IncidenceBRTF(theta_in_deg=float(theta_in_deg), phi_in_deg=float(phi_in_deg), theta_out_deg=theta,
                        phi_out_deg=phi, brtf=f, sigma=np.zeros_like(f), face=face)
    return sphere.integrate_incidence(inc)


def truth_run(sample, thetas=(0.0, 30.0, 60.0), phi_in_deg=0.0, faces=("front",)) -> ReducedRun:
    s = get_sample(sample) if isinstance(sample, str) else sample
    incs = [truth_incidence(s, t, phi_in_deg, face) for face in faces for t in thetas]
    return ReducedRun(sample_name=getattr(s, "name", str(sample)), incidences=incs,
                      metadata={"source": "simulator truth on scan-like points (tests/host/truth_runs.py)"})
