"""The detector signal: a sample's BRTF averaged over the instrument's kernel.

Far field, first order in (size / r): a ray leaving the sample at footprint point s in
direction x' reaches the detector plane at r (x' - d) + s_perp, so the detector at
direction d accepts it when |x' - d + s_perp / r| < a / r.  With the incident flux
split over the source disk (x_in' around the beam axis) and the Gaussian footprint, the
detector current relative to Sigma, the solid-angle integral of the empty-holder
current (eq. 3.3, with r = 1 m), is

    s(d) = I(d) / Sigma = E_source,footprint,aperture[ BRTF(x_in', x') |cos theta'| ]
           + sum_deltas w_k B(angle(d, c_k))  + (rings, bands likewise)          [1/sr]

where x' = normalize(d + (u - s_perp) / r) for aperture points u, and c_k is a delta's
direction shifted by the footprint centre's parallax.  A host that applies eq. 3.3,
BRTF = I / (cos(theta_out) Sigma), to these signals recovers instrument_brtf =
s / |cos theta_d|: the sample's BRTF with the instrument signature.

Treatment per part (samples/base.py): smooth parts by the 343-node product rule; deltas
with the straight-through kernel B of beam.py (exact for straight and mirror
directions, whose footprint the detector sees undistorted; for ring and band directions
the distortion of the footprint is neglected); rings as lines of deltas; bands through
the kernel's edge-spread function (exact along a single edge, a product of the two edge
functions near a box corner).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from .beam import Beam
from .geometry import (BEAM_BASIS_LAB, SOURCE_DIRECTION_LAB, detector_angles, detector_tangents_lab,
                       normalize, pose_for_incidence, sample_to_lab)

MIN_COS_IN = 0.01   # footprint stretch capped at 100x the beam (theta_in > 89.4 deg)


def _angle(a, b):
    """Angle between unit vectors, accurate for small angles."""
    return 2.0 * np.arcsin(np.clip(0.5 * np.linalg.norm(np.asarray(a) - np.asarray(b), axis=-1), 0.0, 1.0))


def _footprint_on_sample(b, x_in):
    """Points b (..., 3) of the beam cross-section (through the rotation centre) carried
    along the beam onto the sample plane z = 0."""
    xz = np.where(np.abs(x_in[..., 2]) < MIN_COS_IN, np.copysign(MIN_COS_IN, x_in[..., 2]), x_in[..., 2])
    return b - (b[..., 2] / xz)[..., None] * x_in


def smooth_signal(sample, x_in, d, beam: Beam, beam_basis, aperture_basis) -> np.ndarray:
    """Product-rule average of the smooth part: (J,) in 1/sr for x_in, d (J, 3) and the
    beam's and the aperture's tangent axes (J, 2, 3), all in the sample frame.  The
    incident directions (7 per point) and the outgoing ones (49 per point) are built
    separately and broadcast against each other in the BRTF, so a sample computes its
    incidence-dependent parameters 7 times per point, not 343."""
    nodes = beam.product_nodes
    src, foot, ap = nodes["source"], nodes["footprint"], nodes["aperture"]
    e, a = beam_basis, aperture_basis
    xi = normalize(x_in[:, None, :] + src[None, :, 0, None] * e[:, None, 0, :] + src[None, :, 1, None] * e[:, None, 1, :])
    b = foot[None, :, 0, None] * e[:, None, 0, :] + foot[None, :, 1, None] * e[:, None, 1, :]
    s = _footprint_on_sample(b, x_in[:, None, :])
    dd = d[:, None, :]
    s_perp = s - np.sum(s * dd, axis=-1, keepdims=True) * dd
    u = ap[None, :, 0, None] * a[:, None, 0, :] + ap[None, :, 1, None] * a[:, None, 1, :]
    xo = normalize(dd + (u - s_perp) / beam.distance_m)                        # (J, 49, 3)
    f = sample.smooth_brtf(xi[:, :, None, :], xo[:, None, :, :])               # (J, 7, 49)
    f = f * np.abs(xo[:, None, :, 2])
    return np.einsum("jsk,s,k->j", f, nodes["source_weight"], nodes["out_weight"])


def _centre(x_in, beam: Beam, beam_basis):
    """Mean incident direction and the footprint centre on the sample for one incidence."""
    e = beam_basis
    xc = normalize(x_in + beam.source_offset_rad[0] * e[0] + beam.source_offset_rad[1] * e[1])
    b = beam.footprint_offset_m[0] * e[0] + beam.footprint_offset_m[1] * e[1]
    return xc, _footprint_on_sample(b, x_in)


def _parallax(c, s, beam: Beam):
    """Directions c (..., 3) as the detector sees them when they leave from point s."""
    s_perp = s - np.sum(s * c, axis=-1, keepdims=True) * c
    return normalize(c + s_perp / beam.distance_m)


def singular_signal(sample, x_in, d, beam: Beam, beam_basis) -> np.ndarray:
    """Deltas, rings and bands of one incidence x_in (3,) at detector directions d (J, 3)."""
    xc, s = _centre(x_in, beam, beam_basis)
    out = np.zeros(len(d))
    for delta in sample.deltas(xc):
        if delta.weight > 0:
            c = _parallax(delta.direction, s, beam)
            out += delta.weight * beam.kernel(_angle(d, c))
    theta_d = np.arccos(np.clip(d[:, 2], -1.0, 1.0))
    margin = beam.reach_rad + float(np.linalg.norm(s)) / beam.distance_m
    if any(np.min(np.abs(theta_d - t)) <= margin for t in sample.ring_polar_angles(xc)):
        for ring in sample.rings(xc):
            out += ring_signal(ring, d, beam, s)
    for band in sample.bands(xc):
        out += band_signal(band, d, beam)
    return out


def ring_signal(ring, d, beam: Beam, s=np.zeros(3)) -> np.ndarray:
    """A ring as a line of deltas; only (detector, ring point) pairs within the kernel's
    reach are evaluated: found by index on a uniform ring, by a k-d tree otherwise."""
    out = np.zeros(len(d))
    theta_d = np.arccos(np.clip(d[:, 2], -1.0, 1.0))
    margin = beam.reach_rad + float(np.linalg.norm(s)) / beam.distance_m
    near = np.flatnonzero(np.abs(theta_d - ring.theta_rad) <= margin)
    if near.size == 0:
        return out
    dn = d[near]
    m = len(ring.weights)
    sin_r = math.sin(ring.theta_rad)
    if ring.phi0_rad is not None and sin_r > 0:
        step = 2.0 * math.pi / m
        # the azimuth difference at which a ring point is `margin` away from a direction:
        # cos(margin) = cos(th_d) cos(th_r) + sin(th_d) sin(th_r) cos(dphi)
        td = theta_d[near]
        with np.errstate(invalid="ignore", divide="ignore"):
            cdp = (math.cos(margin) - np.cos(td) * math.cos(ring.theta_rad)) / (np.sin(td) * sin_r)
        dphi = float(np.max(np.arccos(np.clip(np.nan_to_num(cdp, nan=-1.0), -1.0, 1.0))))
        half = int(min(m // 2, math.ceil(dphi / step) + 1))
        k0 = np.rint((np.arctan2(dn[:, 1], dn[:, 0]) - ring.phi0_rad) / step).astype(np.int64)
        j = np.mod(k0[:, None] + np.arange(-half, half + 1)[None, :], m)          # (n, 2 half + 1)
        if 2 * half + 1 >= m:
            j = np.broadcast_to(np.arange(m), (len(dn), m))
        c = _parallax(ring.directions[j], s, beam)
        k = beam.kernel(_angle(dn[:, None, :], c)) * ring.weights[j]
        out[near] = k.sum(axis=1)
        return out
    chord = 2.0 * np.sin(0.5 * beam.reach_rad)
    pairs = cKDTree(dn).sparse_distance_matrix(cKDTree(_parallax(ring.directions, s, beam)), chord,
                                               output_type="ndarray")
    if len(pairs):
        k = beam.kernel(2.0 * np.arcsin(0.5 * pairs["v"])) * ring.weights[pairs["j"]]
        out[near] = np.bincount(pairs["i"], weights=k, minlength=len(dn))
    return out


def band_signal(band, d, beam: Beam) -> np.ndarray:
    """Kernel mass inside the band's box times its value, times |cos theta_d| (so that
    the signal's apparent BRTF is value * mass)."""
    eta = np.arcsin(np.clip(d[..., 0], -1.0, 1.0))
    beta = np.arctan2(d[..., 1], band.side * d[..., 2])
    ce = np.cos(eta)
    (e1, e2), (b1, b2) = band.eta_rad, band.beta_rad
    m_beta = beam.edge_spread((b2 - beta) * ce) - beam.edge_spread((b1 - beta) * ce)
    m_eta = beam.edge_spread(e2 - eta) - beam.edge_spread(e1 - eta)
    on_side = band.side * d[..., 2] > 0
    return np.where(on_side, band.value * m_beta * m_eta * np.abs(d[..., 2]), 0.0)


def signal(sample, x_in, d, beam: Beam, beam_basis, aperture_basis) -> np.ndarray:
    """I / Sigma (1/sr) for one incidence x_in (3,) at detector directions d (J, 3),
    with the beam's axes (2, 3) and the aperture's axes (J, 2, 3) in the sample frame."""
    d = np.atleast_2d(d)
    x_in = np.asarray(x_in, dtype=float)
    out = singular_signal(sample, x_in, d, beam, beam_basis)
    if sample.has_smooth:
        j = len(d)
        out += smooth_signal(sample, np.broadcast_to(x_in, (j, 3)), d, beam,
                             np.broadcast_to(beam_basis, (j, 2, 3)), aperture_basis)
    return out


def canonical_frames(theta_in_rad: float, phi_in_rad: float, x_out):
    """Sample-frame axes of the beam and of the aperture when an aligned rig is posed
    for (theta_in, phi_in) and the detector points along x_out (J, 3)."""
    rot, swv = pose_for_incidence(theta_in_rad, phi_in_rad)
    m = sample_to_lab(rot, swv)
    mt = m.T
    d_lab = np.atleast_2d(x_out) @ m.T
    az, el = detector_angles(d_lab)
    tan_lab = detector_tangents_lab(az, el)
    return mt @ SOURCE_DIRECTION_LAB, BEAM_BASIS_LAB @ m, np.einsum("ab,jkb->jka", mt, tan_lab)
