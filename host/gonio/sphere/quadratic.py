"""The quadratic (P2) rule over the spherical Delaunay triangles, as the partner of the
trapezoid rule in its error estimate.

The trapezoid rule integrates the linear interpolant; its error on a smooth integrand
is the curvature it ignores, O(h^2).  The quadratic interpolant through the same
vertex values has, on each edge a-b, the midpoint value

    (f_a + f_b) / 2 + (g_a - g_b) . (b - a) / 8,

g the gradient at the vertices (the area-weighted mean of the gradients of the linear
interpolant on the triangles around each vertex, in the vertex's tangent plane).  The
quadratic adds to the linear interpolant the edge bubbles 4 lambda_a lambda_b with
those corrections as amplitudes; each bubble integrates to a third of its triangle.
So the difference of the two rules,

    Q - T = sum over triangles  (Omega_T / 3) cos(alpha_T) sum over edges (g_a - g_b) . (b - a) / 8,

estimates the trapezoid's error from the data's own curvature (Omega_T the triangle's
solid angle, alpha_T its centroid's polar angle).  On the rig's sweep patterns it
follows the actual error of smooth integrands to ~10 % (cos^n lobes on 2..10 deg
sweep spacings), is zero for a Lambertian (where the trapezoid rule is exact), and
-- like any estimate from the data -- cannot see a feature narrower than the gaps
between sweeps.  (The Voronoi midpoint rule, the other rule of eq. 3.6, is O(h) on
such patterns: |Voronoi - trapezoid| overstates the trapezoid's error of a
Lambertian on 10-deg sweeps 200-fold and understates that of a cos^8 lobe 8-fold.)
"""
from __future__ import annotations

import numpy as np

from .polygons import cross3, triangle_solid_angle_sr
from .triangulation import HemisphereTriangulation


def _gradient_geometry(tri: HemisphereTriangulation):
    """Per triangle: edges e1 = b - a, e2 = c - a, twice the planar area a2, the unit
    normal (0 for a degenerate triangle), and per vertex the summed planar area W_v of
    its triangles: what the linear interpolant's gradients are built from."""
    v, t = tri.vertices, tri.triangles
    e1, e2 = v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]
    n = cross3(e1, e2)
    a2 = np.linalg.norm(n, axis=1)
    ok = a2 > 0
    nh = np.where(ok[:, None], n / np.where(ok, a2, 1.0)[:, None], 0.0)
    w = np.bincount(t.ravel(), weights=np.repeat(0.5 * a2, 3), minlength=len(v))
    return e1, e2, np.where(ok, a2, 1.0), nh, 0.5 * a2, w


def vertex_gradients(tri: HemisphereTriangulation, values: np.ndarray) -> np.ndarray:
    """(N, 3) gradients of the linear interpolant averaged around each vertex (tangent plane)."""
    v, t = tri.vertices, tri.triangles
    f = np.asarray(values, dtype=float)
    e1, e2, a2, nh, area, w = _gradient_geometry(tri)
    df1, df2 = f[t[:, 1]] - f[t[:, 0]], f[t[:, 2]] - f[t[:, 0]]
    grad = (cross3(e2, nh) * df1[:, None] - cross3(e1, nh) * df2[:, None]) / a2[:, None]
    g = np.stack([np.bincount(t.ravel(), weights=np.repeat(grad[:, k] * area, 3), minlength=len(v))
                  for k in range(3)], axis=1)
    g /= np.where(w > 0, w, 1.0)[:, None]
    return g - np.einsum("ij,ij->i", g, v)[:, None] * v


def _kept_triangles(tri: HemisphereTriangulation, exclude) -> np.ndarray:
    """Indices of the triangles not all of whose vertices are excluded."""
    t = tri.triangles
    if exclude is None:
        return np.arange(len(t))
    ex = np.asarray(exclude, dtype=bool)
    if ex.shape != (len(tri.vertices),):
        raise ValueError(f"exclude has shape {ex.shape}, expected ({len(tri.vertices)},): one flag per vertex")
    return np.flatnonzero(~ex[t].all(axis=1))


def quadratic_correction_weights(tri: HemisphereTriangulation, exclude=None) -> np.ndarray:
    """(N,) weights c with c @ values == quadratic_correction(tri, values, exclude): Q - T
    is linear in the vertex values (the gradients are), so its statistical sigma is
    sqrt(sum (c_i sigma_i)^2) and, added to the trapezoid's weights, c gives the
    estimator T + (Q - T).

    The adjoint of quadratic_correction: with k_t = Omega_t cos(alpha_t) / 24 per kept
    triangle, Q - T = sum_v g_v . h_v, h_v = sum over the kept edges (v, b) of
    k_t (b - v) minus those (a, v) of k_t (v - a); g_v = P_v sum_t A_t grad_t / W_v (P_v the
    tangent projection, A_t the planar areas, W_v their sum around v), so
    Q - T = sum_t A_t grad_t . m_t with m_t = sum over t's vertices of P_v h_v / W_v, and
    grad_t is linear in the differences f_1 - f_0, f_2 - f_0 of its vertex values."""
    v, t = tri.vertices, tri.triangles
    n_v = len(v)
    c = np.zeros(n_v)
    keep = _kept_triangles(tri, exclude)
    if len(t) == 0 or len(keep) == 0:
        return c
    tk = t[keep]
    a, b, cc = v[tk[:, 0]], v[tk[:, 1]], v[tk[:, 2]]
    centroid = a + b + cc
    cz = centroid[:, 2] / np.linalg.norm(centroid, axis=1)
    k = np.abs(triangle_solid_angle_sr(a, b, cc)) * cz / 24.0
    # Vertex a of a triangle gets k (b - a) from its edge a -> b and -k (a - c) from
    # c -> a: k (a + b + c - 3 a), so h_v = sum_t k_t (a + b + c)_t - 3 v sum_t k_t.
    kc = centroid * k[:, None]
    idx = tk.ravel()
    h = np.stack([np.bincount(idx, weights=np.repeat(kc[:, ax], 3), minlength=n_v) for ax in range(3)], axis=1)
    h -= 3.0 * v * np.bincount(idx, weights=np.repeat(k, 3), minlength=n_v)[:, None]
    # the gradients, as in vertex_gradients, from every triangle
    e1, e2, a2, nh, area, w = _gradient_geometry(tri)
    ph = h - np.einsum("ij,ij->i", h, v)[:, None] * v
    ph /= np.where(w > 0, w, 1.0)[:, None]
    m = ph[t[:, 0]] + ph[t[:, 1]] + ph[t[:, 2]]
    scale = area / a2
    alpha = scale * np.einsum("ij,ij->i", cross3(e2, nh), m)
    beta = -scale * np.einsum("ij,ij->i", cross3(e1, nh), m)
    c += np.bincount(t[:, 1], weights=alpha, minlength=n_v)
    c += np.bincount(t[:, 2], weights=beta, minlength=n_v)
    c -= np.bincount(t[:, 0], weights=alpha + beta, minlength=n_v)
    return c


def quadratic_correction(tri: HemisphereTriangulation, values: np.ndarray, exclude=None) -> float:
    """Q - T: the quadratic rule minus the trapezoid rule for the cosine-weighted integral of `values`.

    exclude: (N,) bool per vertex; triangles with all three vertices excluded are left
    out of the sum (a region whose discretisation error is estimated otherwise: the peak
    block's even raster, where the trapezoid rule across lines is far better than O(h^2)
    and the gradients of a 40:1 anisotropic sampling make Q - T meaningless)."""
    v = tri.vertices
    t = tri.triangles[_kept_triangles(tri, exclude)]
    if len(t) == 0:
        return 0.0
    g = vertex_gradients(tri, values)   # from every triangle, excluded ones too
    corr = np.zeros(len(t))
    for i, j in ((0, 1), (1, 2), (2, 0)):
        corr += np.einsum("ij,ij->i", g[t[:, i]] - g[t[:, j]], v[t[:, j]] - v[t[:, i]]) / 8.0
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    centroid = a + b + c
    cz = centroid[:, 2] / np.linalg.norm(centroid, axis=1)
    omega = np.abs(triangle_solid_angle_sr(a, b, c))
    return float(np.sum(corr * omega / 3.0 * cz))
