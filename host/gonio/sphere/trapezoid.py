"""Trapezoid rule over the spherical Delaunay triangulation, cosine-weighted.

Inside each triangle the integrand is interpolated linearly in the gnomonic
barycentric coordinates (those of the ray's hit on the flat triangle a, b, c),
the interpolation of locate.py.  The rule is sum_i w_i f_i with

    w_i = sum over triangles T at i of  integral_T lambda_i(x) cos(alpha) dOmega.

With the flat triangle r(s, t) = a + s (b - a) + t (c - a) and x = r / |r|:
dOmega = det(a, b, c) / |r|^3 ds dt and cos(alpha) = r_z / |r|, so each weight
is a smooth integral over the unit simplex, done with a collapsed Gauss-Legendre
product rule (9 points, exact for polynomials of degree 4) on sub-triangles no
larger than 5 deg; the moments' relative error is then below 2e-7 (3e-10 for
1 deg triangles, tested), far below the O(h^2) error of linear interpolation.  The three moments of a triangle are then scaled to add up
to its exact projected solid angle (triangle_cos_moment_sr), so the rule is
exact for a constant integrand (a Lambertian) to round-off.
"""
from __future__ import annotations

import numpy as np

from .polygons import det3, triangle_cos_moment_sr
from .triangulation import HemisphereTriangulation

_GAUSS_N = 3
_SUB_EDGE_RAD = np.radians(5.0)   # sub-divide triangles until their edges are below this
_MAX_LEVEL = 6                    # 4**6 sub-triangles at most (edges up to 160 deg)


def _simplex_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Collapsed Gauss-Legendre rule on the unit simplex s, t >= 0, s + t <= 1 (weights sum 1/2)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x = 0.5 * (x + 1.0)
    w = 0.5 * w
    u, v = np.meshgrid(x, x, indexing="ij")
    wu, wv = np.meshgrid(w, w, indexing="ij")
    s = u.ravel()
    t = (v * (1.0 - u)).ravel()
    return np.stack([s, t], axis=1), (wu * wv * (1.0 - u)).ravel()


def _composite_rule(level: int) -> tuple[np.ndarray, np.ndarray]:
    """The simplex rule on the 4**level congruent sub-triangles of the unit simplex."""
    pts, wts = _simplex_rule(_GAUSS_N)
    tris = [np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])]
    for _ in range(level):
        nxt = []
        for p0, p1, p2 in tris:
            m01, m12, m20 = 0.5 * (p0 + p1), 0.5 * (p1 + p2), 0.5 * (p2 + p0)
            nxt += [np.array(t) for t in ([p0, m01, m20], [m01, p1, m12], [m20, m12, p2], [m12, m20, m01])]
        tris = nxt
    all_p, all_w = [], []
    for p0, p1, p2 in tris:
        d1, d2 = p1 - p0, p2 - p0
        jac = abs(d1[0] * d2[1] - d1[1] * d2[0])
        all_p.append(p0 + pts[:, :1] * (p1 - p0) + pts[:, 1:] * (p2 - p0))
        all_w.append(wts * jac)
    return np.concatenate(all_p), np.concatenate(all_w)


_RULES = tuple(_composite_rule(level) for level in range(_MAX_LEVEL + 1))  # constants
_CHUNK = 32768  # triangles per vectorised block (bounds the temporary arrays to ~25 MB)


def triangle_cos_moments_sr(a, b, c) -> np.ndarray:
    """(M, 3) integrals of lambda_k cos(alpha) dOmega over spherical triangles (M, 3) a, b, c."""
    a, b, c = (np.asarray(x, dtype=float) for x in (a, b, c))
    m = len(a)
    out = np.zeros((m, 3))
    if m == 0:
        return out
    edge = np.max(np.stack([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                            np.linalg.norm(a - c, axis=1)]), axis=0)
    level = np.clip(np.ceil(np.log2(np.maximum(edge / _SUB_EDGE_RAD, 1.0))), 0, _MAX_LEVEL).astype(int)
    dt = det3(a, b, c)
    for lev in np.unique(level):
        for sel in np.array_split(np.flatnonzero(level == lev), max(1, int(np.sum(level == lev)) // _CHUNK + 1)):
            out[sel] = _moments(a[sel], b[sel], c[sel], dt[sel], *_RULES[int(lev)])
    exact = triangle_cos_moment_sr(a, b, c)
    total = out.sum(axis=1)
    scale = np.divide(exact, total, out=np.ones_like(total), where=total != 0)
    return out * scale[:, None]


def _moments(a, b, c, dt, st, w):
    """Quadrature of lambda_k r_z det / |r|^4 over the unit simplex for one block of triangles."""
    s, t = st[:, 0], st[:, 1]
    lam = np.stack([1.0 - s - t, s, t], axis=1)                          # (P, 3)
    ab, ac = b - a, c - a
    # components separately: (m, P) arrays, no (m, P, 3) temporaries
    rx = a[:, :1] + ab[:, :1] * s + ac[:, :1] * t
    ry = a[:, 1:2] + ab[:, 1:2] * s + ac[:, 1:2] * t
    rz = a[:, 2:] + ab[:, 2:] * s + ac[:, 2:] * t
    r2 = rx * rx + ry * ry + rz * rz
    f = rz / (r2 * r2) * (w[None, :] * dt[:, None])                     # (m, P)
    # three weighted sums instead of f @ lam: a (m, 9) x (9, 3) BLAS call is threaded
    return np.stack([(f * lam[:, k]).sum(axis=1) for k in range(3)], axis=1)


def trapezoid_cos_weights_sr(tri: HemisphereTriangulation) -> np.ndarray:
    """(N,) weights w_i (sr) with integral of f cos(alpha) dOmega over the measured region = sum w_i f_i."""
    t = tri.triangles
    v = tri.vertices
    mom = triangle_cos_moments_sr(v[t[:, 0]], v[t[:, 1]], v[t[:, 2]])
    return np.bincount(t.ravel(), weights=mom.ravel(), minlength=len(v))
