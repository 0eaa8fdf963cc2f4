"""Spherical triangles and convex spherical polygons on the unit sphere.

Polygons are padded arrays (R, L, 3) of vertices in counter-clockwise order seen
from outside the sphere, with a count (R,) of the valid vertices of each; edges
are minor great-circle arcs.  All functions are vectorised over R.
"""
from __future__ import annotations

import numpy as np


def plane_fit(points: np.ndarray, through_origin: bool = False) -> tuple[np.ndarray, float]:
    """Unit normal and rms distance of the best plane through (N, 3) points (or the origin).

    From the 3 x 3 scatter matrix (einsum, no BLAS call that scales with N: small
    threaded BLAS calls are slow on a loaded 2-core machine)."""
    x = points if through_origin else points - points.mean(axis=0)
    _, vec = np.linalg.eigh(np.einsum("ni,nj->ij", x, x))
    normal = vec[:, 0]
    # distances from the fitted plane directly: the smallest eigenvalue itself is only
    # good to ~1e-16 absolute, i.e. ~1e-8 in distance, but its eigenvector to ~1e-15
    return normal, float(np.sqrt(np.mean(np.einsum("ni,i->n", x, normal) ** 2)))


def cross3(a, b) -> np.ndarray:
    """a x b over the last axis (size 3), as np.cross but without its generic set-up,
    which costs more than the arithmetic for the (M, 3) arrays of a triangulation."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def det3(a, b, c) -> np.ndarray:
    """a . (b x c) over the last axis."""
    a, b, c = (np.asarray(x, dtype=float) for x in (a, b, c))
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    c0, c1, c2 = c[..., 0], c[..., 1], c[..., 2]
    return a[..., 0] * (b1 * c2 - b2 * c1) + a[..., 1] * (b2 * c0 - b0 * c2) + a[..., 2] * (b0 * c1 - b1 * c0)


def triangle_solid_angle_sr(a, b, c) -> np.ndarray:
    """Signed solid angle (sr) of spherical triangles a, b, c (..., 3); > 0 if counter-clockwise.

    Van Oosterom & Strackee (1983): tan(Omega/2) = det / (1 + a.b + b.c + c.a);
    atan2 keeps it right for triangles larger than a hemisphere's quarter.
    """
    num = det3(a, b, c)
    den = 1.0 + np.einsum("...k,...k->...", a, b) + np.einsum("...k,...k->...", b, c) \
        + np.einsum("...k,...k->...", c, a)
    return 2.0 * np.arctan2(num, den)


def _arc_z_moment(u, w) -> np.ndarray:
    """Half of arc length times the z component of the unit normal of the arc u -> w."""
    cr = cross3(u, w)
    sn = np.linalg.norm(cr, axis=-1)
    cs = np.einsum("...k,...k->...", u, w)
    ang = np.arctan2(sn, cs)
    return 0.5 * ang * np.divide(cr[..., 2], sn, out=np.zeros_like(sn), where=sn > 0)


def triangle_cos_moment_sr(a, b, c) -> np.ndarray:
    """Exact integral of z over spherical triangles a, b, c (counter-clockwise), in sr.

    The vector area of a spherical polygon, integral of x dOmega, is half the sum over
    its edges of arc length times the unit normal of the edge's great circle (Stokes).
    With z = cos(alpha) in the hemisphere frame this is the projected solid angle.
    """
    return _arc_z_moment(a, b) + _arc_z_moment(b, c) + _arc_z_moment(c, a)


def arc_plane_intersection(p, q, dp, dq) -> np.ndarray:
    """Point where the minor arc p -> q crosses the plane n.x = 0, given dp = n.p, dq = n.q of
    opposite signs: the positive combination |dq| p + |dp| q, normalised."""
    x = np.abs(dq)[..., None] * p + np.abs(dp)[..., None] * q
    nrm = np.linalg.norm(x, axis=-1, keepdims=True)
    # Callers evaluate this for every edge and keep only crossing ones; a
    # non-crossing edge with both ends on the plane gives 0, left as 0.
    return np.divide(x, nrm, out=np.zeros_like(x), where=nrm > 0)


def clip_polygons(poly: np.ndarray, count: np.ndarray, normal) -> tuple[np.ndarray, np.ndarray]:
    """Clip convex spherical polygons to the hemisphere normal . x >= 0 (Sutherland-Hodgman).

    poly (R, L, 3), count (R,), normal (3,) or (R, 3).  Returns (poly', count') with
    L' = L + 1 (clipping a convex polygon by a half-space adds at most one vertex).
    A polygon wholly outside comes back with count 0.
    """
    r, ell = poly.shape[:2]
    normal = np.broadcast_to(np.asarray(normal, dtype=float), (r, 3))
    idx = np.arange(ell)
    valid = idx[None, :] < count[:, None]
    nxt = np.where(idx[None, :] + 1 < count[:, None], idx[None, :] + 1, 0)
    cur = poly
    nx = np.take_along_axis(poly, nxt[:, :, None], axis=1)
    dc = np.einsum("rlk,rk->rl", cur, normal)
    dn = np.take_along_axis(dc, nxt, axis=1)
    inside_c = dc >= 0
    inside_n = dn >= 0
    cross = valid & (inside_c != inside_n)
    xpt = arc_plane_intersection(cur, nx, dc, dn)
    # Each input edge (cur -> nx) emits: cur if inside, then the crossing point if the
    # edge crosses; slots 2l and 2l+1 keep the order, compaction drops unused slots.
    out = np.zeros((r, 2 * ell, 3))
    keep = np.zeros((r, 2 * ell), dtype=bool)
    out[:, 0::2] = cur
    keep[:, 0::2] = valid & inside_c
    out[:, 1::2] = xpt
    keep[:, 1::2] = cross
    order = np.argsort(~keep, axis=1, kind="stable")
    out = np.take_along_axis(out, order[:, :, None], axis=1)[:, :ell + 1]
    newcount = keep.sum(axis=1)
    return out, newcount


def polygon_solid_angle_sr(poly: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Solid angle (sr) of convex spherical polygons (R, L, 3) with `count` vertices (fan from vertex 0)."""
    r, ell = poly.shape[:2]
    if ell < 3:
        return np.zeros(r)
    a = poly[:, :1, :]
    b = poly[:, 1:-1, :]
    c = poly[:, 2:, :]
    k = np.arange(1, ell - 1)
    use = (k[None, :] + 1) < count[:, None]
    om = triangle_solid_angle_sr(np.broadcast_to(a, b.shape), b, c)
    return np.where(use, om, 0.0).sum(axis=1)
