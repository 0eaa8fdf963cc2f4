"""Synthetic measurements from a model with known parameters: what the fits, exports and
plots are tested and benchmarked on.

Directions come the way the rig takes them (DESIGN.md 3, 4): the sample swivelled by
theta_in about Z_lab, the detector sweeping along its elevation epsilon at fixed azimuth
alpha, d = (cos e cos a, cos e sin a, sin e) in the lab.  Sweeps are `azimuth_step_deg`
apart, samples along a sweep `elevation_step_deg` apart with a random jitter, so the
points are not on a theta/phi grid.  Directions within `beam_exclusion_deg` of the lamp
(the detector would block the beam) are left out.  Noise follows the dissertation's
finding [3.3]: a constant part for small values and a relative part for large ones,
sigma = sqrt(sigma_abs^2 + (sigma_rel f)^2).
"""
from __future__ import annotations

import numpy as np

from gonio.brtf import IncidenceBRTF, ReducedRun

from ..geometry.directions import angles_deg_from_unit_vectors, unit_vectors_from_angles_deg


def sweep_directions(theta_in_deg: float, phi_in_deg: float = 0.0, *, azimuth_step_deg: float = 5.0,
                     elevation_step_deg: float = 1.0, jitter_deg: float = 0.3,
                     beam_exclusion_deg: float = 3.0, rng=None) -> tuple[np.ndarray, np.ndarray]:
    """(theta_out_deg, phi_out_deg) of detector sweeps for one incidence, sample frame."""
    rng = np.random.default_rng(rng)
    s = np.radians(theta_in_deg)
    # sample axes in the lab after the swivel by s about Z_lab (axes zero: z = +X, y = +Z)
    z_s = np.array([np.cos(s), np.sin(s), 0.0])
    y_s = np.array([0.0, 0.0, 1.0])
    x_s = np.cross(y_s, z_s)
    alphas = np.arange(0.0, 360.0, azimuth_step_deg)
    elev = np.arange(-90.0 + 0.5 * elevation_step_deg, 90.0, elevation_step_deg)
    a = np.repeat(alphas, elev.size)
    e = np.tile(elev, alphas.size) + rng.uniform(-jitter_deg, jitter_deg, a.size)
    e = np.clip(e, -89.9, 89.9)
    ar, er = np.radians(a), np.radians(e)
    d = np.stack([np.cos(er) * np.cos(ar), np.cos(er) * np.sin(ar), np.sin(er)], axis=-1)
    keep = np.degrees(np.arccos(np.clip(d[:, 0], -1, 1))) > beam_exclusion_deg
    d = d[keep]
    v = np.stack([d @ x_s, d @ y_s, d @ z_s], axis=-1)
    # the lamp (+X_lab) is at phi = 180 in this frame (for theta_in > 0); turn the sample
    # about its normal so that the source sits at phi_in
    rot = np.radians(phi_in_deg - 180.0)
    c, sn = np.cos(rot), np.sin(rot)
    v = np.stack([c * v[:, 0] - sn * v[:, 1], sn * v[:, 0] + c * v[:, 1], v[:, 2]], axis=-1)
    theta, phi = angles_deg_from_unit_vectors(v)
    return theta, phi


def synthetic_incidence(brtf_of, theta_in_deg: float, phi_in_deg: float = 0.0, *, sigma_abs: float = 1e-3,
                        sigma_rel: float = 0.005, rng=None, **sweep) -> IncidenceBRTF:
    """An IncidenceBRTF from brtf_of(x_in (3,), x_out (N, 3)) plus Gaussian noise."""
    rng = np.random.default_rng(rng)
    theta, phi = sweep_directions(theta_in_deg, phi_in_deg, rng=rng, **sweep)
    x_in = unit_vectors_from_angles_deg(theta_in_deg, phi_in_deg)
    truth = np.asarray(brtf_of(x_in, unit_vectors_from_angles_deg(theta, phi)), dtype=float)
    sigma = np.sqrt(sigma_abs ** 2 + (sigma_rel * truth) ** 2)
    data = truth + sigma * rng.standard_normal(truth.size)
    return IncidenceBRTF(theta_in_deg=float(theta_in_deg), phi_in_deg=float(phi_in_deg), theta_out_deg=theta,
                         phi_out_deg=phi, brtf=data, sigma=sigma)


def synthetic_run(brtf_of, theta_in_list_deg, phi_in_deg: float = 0.0, *, sample_name: str = "synthetic",
                  rng=None, **kw) -> ReducedRun:
    """A ReducedRun with one synthetic incidence per theta_in."""
    rng = np.random.default_rng(rng)
    incs = [synthetic_incidence(brtf_of, t, phi_in_deg, rng=rng, **kw) for t in theta_in_list_deg]
    return ReducedRun(sample_name=sample_name, incidences=incs, metadata={"synthetic": True})
