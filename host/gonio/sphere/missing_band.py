"""The unmeasured part of a hemisphere: detection and an estimate of its contribution.

The trapezoid and Voronoi sums cover the measured region (the spherical convex
hull of the data).  What lies between its boundary and the equator -- typically a
grazing band when the data stop at, say, 85 deg from the normal -- is estimated
here from the data at the boundary and reported with its own uncertainty; it is
never folded silently into the sums.  (Stretching the outer Voronoi cells to the
equator instead, as a hemisphere Voronoi sum does, biases a Lambertian by
+0.68 % (5 deg grid) to +0.76 % (1 deg grid) for data to 85 deg; leaving the band
out biases it by -0.76 %.)

When the region surrounds the pole its boundary is a closed chain of great-circle
arcs seen once from every azimuth, alpha_b(phi).  Along each meridian the BRTF
beyond the edge is modelled from the linear interpolant of the boundary triangle:

* M0 (the estimate): constant, f(alpha) = f_b(phi).  Linear in the data, exact for
  a Lambertian; its contribution is integral f_b cos^2(alpha_b) / 2 dphi.
* M1 (the check): linear in alpha with the secant slope of the data over the
  last stretch of the same width inside the edge, s = (f(alpha_b) -
  f(alpha_b - delta)) / delta with delta = 90 deg - alpha_b, cut off where the line
  reaches zero (the BRTF is >= 0): "the BRTF may go on changing as it did".

sigma_missing = |M1 - M0|.  It is zero for a BRTF that is flat at the edge (a
Lambertian: M0 is then exact), about the error of M0 for cos^n lobes, and still
of the right size for a lobe peaking right at the edge.  Near grazing a measured
BRTF is I / (|cos| Sigma), so dark noise and the aperture average (the detector sees
across the equator) are amplified by 1 / cos(alpha); but both models weigh the edge
values by cos^2(alpha_b) and the trend by the band's width, so M0 and M1 stay within
a few times the integrand f cos at the edge times the band's projected solid angle.  A lobe that peaks inside
the unmeasured band is beyond any extrapolation; `coverage` and the edge angles
say how much was not measured.

When the region does not surround the pole (a partial patch), the estimate is the
boundary's mean value times the unmeasured projected solid angle, with an
uncertainty of that solid angle times the largest |value| on the boundary.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .interpolate import interpolate
from .triangulation import HemisphereTriangulation

_NODE_STEP_RAD = np.radians(2.0)  # Gauss-Legendre sub-interval in azimuth along an edge
_MIN_SECANT_RAD = np.radians(0.05)  # shortest secant for the slope of M1
_SECANT_TOL_RAD = 1e-6  # the secant's inner point lies inside the region; tolerance for round-off
_GL_X, _GL_W = np.polynomial.legendre.leggauss(6)


@dataclasses.dataclass(frozen=True)
class MissingBand:
    """Estimated contribution of the hemisphere outside the measured region."""

    estimate: float                   # M0, added to the trapezoid value
    sigma: float                      # model uncertainty of the estimate (one sigma)
    weights_sr: np.ndarray            # (N,) estimate = weights_sr @ values (for the statistical sigma)
    projected_solid_angle_sr: float   # of the unmeasured part (pi minus the measured one)
    surrounds_pole: bool              # boundary seen once from every azimuth (band model applies)
    edge_alpha_min_deg: float         # smallest / largest angle of the boundary from the pole
    edge_alpha_max_deg: float
    model: str

    @property
    def detected(self) -> bool:
        return self.projected_solid_angle_sr > 1e-12


def _edge_frame(tri: HemisphereTriangulation):
    e = tri.boundary_edges
    p1, p2 = tri.vertices[e[:, 0]], tri.vertices[e[:, 1]]
    phi1 = np.arctan2(p1[:, 1], p1[:, 0])
    phi2 = np.arctan2(p2[:, 1], p2[:, 0])
    dphi = np.angle(np.exp(1j * (phi2 - phi1)))   # signed, in (-pi, pi]
    return p1, p2, phi1, dphi


def _band(tri, p1, p2, phi1, dphi):
    n = len(tri.vertices)
    nsub = np.maximum(1, np.ceil(np.abs(dphi) / _NODE_STEP_RAD).astype(int))
    edge = np.repeat(np.arange(len(dphi)), nsub)
    j = np.concatenate([np.arange(k) for k in nsub])
    width = dphi[edge] / nsub[edge]
    lo = phi1[edge] + j * width
    phi = (lo[:, None] + 0.5 * width[:, None] * (_GL_X[None, :] + 1.0)).ravel()
    wphi = (0.5 * width[:, None] * _GL_W[None, :]).ravel()
    edge = np.repeat(edge, len(_GL_X))
    nrm = np.cross(p1[edge], p2[edge])
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    # An edge running backward in azimuth (the boundary folds, dphi < 0; its negative
    # weights cancel the overlap) has n_z < 0: the intersection with the half-meridian
    # is still the root with sin(alpha) > 0.  Taking the other root put the boundary
    # point at alpha ~ -91 deg, the secant's inner point on the pole -- on the
    # straight-through peak of a clear sample -- and M1 at 1e4..1e5.
    nrm *= np.where(nrm[:, 2] < 0.0, -1.0, 1.0)[:, None]
    amp = nrm[:, 0] * np.cos(phi) + nrm[:, 1] * np.sin(phi)
    # The edge's great circle n.x = 0 meets the meridian phi where tan(alpha) = -n_z / A.
    alpha_b = np.arctan2(nrm[:, 2], -amp)
    sa, ca = np.sin(alpha_b), np.cos(alpha_b)
    bpt = np.stack([sa * np.cos(phi), sa * np.sin(phi), ca], axis=1)
    e_alpha = np.stack([ca * np.cos(phi), ca * np.sin(phi), -sa], axis=1)
    # The boundary point lies on its edge, where the linear interpolant depends on the
    # edge's two vertices only: x = mu1 p1 + mu2 p2 (gnomonic weights, lambda = mu / sum mu).
    # (Through the boundary triangle's cofactors, m_k.x / sum m_j.x, the weights blew up on
    # slivers -- three points of one sweep's end, collinear on its great circle -- to
    # |lambda| ~ 500 with sums off by 30: the band of a Lambertian at theta_in 85 came out
    # 6 % high or 1 % low depending on one sample.)
    c12 = np.cross(p1[edge], p2[edge])
    mu1 = np.einsum("rk,rk->r", np.cross(bpt, p2[edge]), c12)
    mu2 = np.einsum("rk,rk->r", np.cross(p1[edge], bpt), c12)
    lam_b = np.stack([mu1, mu2, np.zeros_like(mu1)], axis=1) / (mu1 + mu2)[:, None]  # value weights at the boundary point
    w0 = lam_b * (0.5 * ca * ca * wphi)[:, None]
    e = tri.boundary_edges[edge]
    verts = np.stack([e[:, 0], e[:, 1], e[:, 0]], axis=1)   # the third weight is 0
    weights = np.bincount(verts.ravel(), weights=w0.ravel(), minlength=n)
    # inner point of the secant: delta = band width inward along the meridian (not past the pole)
    delta = np.clip(0.5 * np.pi - alpha_b, _MIN_SECANT_RAD, None)
    alpha_q = np.clip(alpha_b - delta, 0.0, None)
    qpt = np.stack([np.sin(alpha_q) * np.cos(phi), np.sin(alpha_q) * np.sin(phi), np.cos(alpha_q)], axis=1)
    return weights, phi, wphi, alpha_b, lam_b, verts, qpt, alpha_b - alpha_q


def estimate_missing_band(tri: HemisphereTriangulation, values: np.ndarray,
                          measured_projected_sr: float) -> MissingBand:
    """Estimate of the integral of f cos(alpha) dOmega over the hemisphere outside the measured region.

    values: (N,) at the triangulation's vertices; measured_projected_sr: the exact
    projected solid angle of the measured region (sum of the trapezoid weights).
    """
    values = np.asarray(values, dtype=float)
    n = len(tri.vertices)
    missing_sr = max(np.pi - float(measured_projected_sr), 0.0)
    p1, p2, phi1, dphi = _edge_frame(tri)
    alpha_v = np.degrees(np.arctan2(np.hypot(tri.vertices[:, 0], tri.vertices[:, 1]), tri.vertices[:, 2]))
    bverts = np.unique(tri.boundary_edges)
    winding = dphi.sum() / (2 * np.pi)
    pole_on_boundary = np.any(alpha_v[bverts] < 1e-9)
    if missing_sr <= 1e-15:
        return MissingBand(0.0, 0.0, np.zeros(n), 0.0, True, 90.0, 90.0, "none: the data reach the equator")
    if abs(winding - 1.0) < 1e-6 and not pole_on_boundary:
        w0, phi, wphi, alpha_b, lam_b, verts, qpt, dq = _band(tri, p1, p2, phi1, dphi)
        fb = np.einsum("rj,rj->r", lam_b, values[verts])
        fq = interpolate(tri, values, qpt, "linear", boundary_tol_rad=_SECANT_TOL_RAD)
        slope = (fb - fq.filled(0.0)) / dq * ~np.ma.getmaskarray(fq)
        est = float(w0 @ values)
        # M1: linear in alpha from the edge, cut off at its zero (if it has one before 90 deg).
        alpha_e = np.full_like(alpha_b, 0.5 * np.pi)
        cut = (slope < 0) & (fb > 0)
        alpha_e[cut] = np.minimum(0.5 * np.pi, alpha_b[cut] - fb[cut] / slope[cut])

        def prim(a):  # antiderivative of (a - alpha_b) sin a cos a
            return -(a - alpha_b) * np.cos(2 * a) / 4 + np.sin(2 * a) / 8

        m1 = fb * 0.5 * (np.cos(alpha_b) ** 2 - np.cos(alpha_e) ** 2) + slope * (prim(alpha_e) - prim(alpha_b))
        m1_total = float(np.sum(m1 * wphi))
        alpha_deg = np.degrees(np.concatenate([alpha_b, np.radians(alpha_v[bverts])]))
        return MissingBand(est, abs(m1_total - est), w0, missing_sr, True,
                           float(alpha_deg.min()), float(alpha_deg.max()),
                           "band: constant BRTF beyond the edge (M0), checked against a linear trend (M1)")
    # Region not around the pole: no band model.
    length = np.linalg.norm(p2 - p1, axis=1)
    wv = np.bincount(tri.boundary_edges.ravel(), weights=np.repeat(0.5 * length, 2), minlength=n)
    wv /= wv.sum()
    est = float(missing_sr * (wv @ values))
    sig = float(missing_sr * np.abs(values[bverts]).max())
    return MissingBand(est, sig, missing_sr * wv, missing_sr, False,
                       float(alpha_v[bverts].min()), float(alpha_v[bverts].max()),
                       "patch: mean boundary BRTF over the unmeasured projected solid angle (region "
                       "does not surround the pole); sigma = that solid angle x largest boundary |BRTF|")
