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

from .polygons import triangle_solid_angle_sr
from .triangulation import HemisphereTriangulation


def vertex_gradients(tri: HemisphereTriangulation, values: np.ndarray) -> np.ndarray:
    """(N, 3) gradients of the linear interpolant averaged around each vertex (tangent plane)."""
    v, t = tri.vertices, tri.triangles
    f = np.asarray(values, dtype=float)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    e1, e2 = b - a, c - a
    n = np.cross(e1, e2)
    a2 = np.linalg.norm(n, axis=1)
    ok = a2 > 0
    nh = np.where(ok[:, None], n / np.where(ok, a2, 1.0)[:, None], 0.0)
    df1, df2 = f[t[:, 1]] - f[t[:, 0]], f[t[:, 2]] - f[t[:, 0]]
    grad = (np.cross(e2, nh) * df1[:, None] - np.cross(e1, nh) * df2[:, None]) / np.where(ok, a2, 1.0)[:, None]
    area = 0.5 * a2
    n_v = len(v)
    w = np.bincount(t.ravel(), weights=np.repeat(area, 3), minlength=n_v)
    g = np.stack([np.bincount(t.ravel(), weights=np.repeat(grad[:, k] * area, 3), minlength=n_v)
                  for k in range(3)], axis=1)
    g /= np.where(w > 0, w, 1.0)[:, None]
    return g - np.einsum("ij,ij->i", g, v)[:, None] * v


def quadratic_correction(tri: HemisphereTriangulation, values: np.ndarray, exclude=None) -> float:
    """Q - T: the quadratic rule minus the trapezoid rule for the cosine-weighted integral of `values`.

    exclude: (N,) bool per vertex; triangles with all three vertices excluded are left
    out of the sum (a region whose discretisation error is estimated otherwise: the peak
    block's even raster, where the trapezoid rule across lines is far better than O(h^2)
    and the gradients of a 40:1 anisotropic sampling make Q - T meaningless)."""
    v, t = tri.vertices, tri.triangles
    if len(t) == 0:
        return 0.0
    if exclude is not None:
        ex = np.asarray(exclude, dtype=bool)
        if ex.shape != (len(v),):
            raise ValueError(f"exclude has shape {ex.shape}, expected ({len(v)},): one flag per vertex")
        t = t[~ex[t].all(axis=1)]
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
