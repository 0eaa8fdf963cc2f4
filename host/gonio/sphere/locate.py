"""Point location in a hemisphere triangulation: which measured triangle holds a direction.

A stochastic visibility walk (Devillers, Pion and Teillaud 2002): start in a triangle
at the nearest vertex (k-d tree), step across one of the edges the query lies beyond
-- the most negative one at first, a random one of them after a few steps -- and stop
inside or at the boundary of the measured region.  The deterministic walk can cycle
where the exact-point predicates disagree with the (jittered) triangulation, on the
sliver triangles between sweeps far apart compared with their sample spacing; the
stochastic choice ends with probability 1 on any triangulation.  The random stream
is seeded, so results are reproducible.  All queries walk together.

Because the measured region is spherically convex, a query beyond a boundary edge
is outside it.  A query beyond the boundary by at most `boundary_tol_rad` (e.g. a
grid node on the small circle through the last data ring, which the great-circle
chords between the ring points cut off by ~1e-4 rad) is assigned to the boundary
edge: its barycentric weight across the edge is set to zero, i.e. it gets the
value at its projection onto the edge -- no extrapolation.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .checks import as_nonnegative_scalar, as_unit_vectors
from .polygons import det3
from .triangulation import HemisphereTriangulation

DEFAULT_BOUNDARY_TOL_RAD = 1e-3
_INSIDE_REL_TOL = 1e-12


def locate_directions(tri: HemisphereTriangulation, local_queries,
                      boundary_tol_rad: float = DEFAULT_BOUNDARY_TOL_RAD) -> tuple[np.ndarray, np.ndarray]:
    """Measured triangle (Q,) holding each hemisphere-frame query (-1 if outside) and its
    gnomonic barycentric coordinates (Q, 3), which are >= 0 and sum to 1 for found queries.

    The barycentrics are those of the ray's intersection with the flat triangle, so
    interpolation with them is linear along great circles through the vertices.
    """
    q = as_unit_vectors(local_queries, "local_queries")
    tol = as_nonnegative_scalar(boundary_tol_rad, "boundary_tol_rad")
    # A spherical triangle's points lie no lower than its lowest vertex, and a query
    # within tol of an edge no more than ~tol below it: a query well below every vertex
    # is outside without a walk (and far from every vertex, the slowest k-d queries).
    z_lo = tri.derived.get("lowest_z")
    if z_lo is None:
        z_lo = tri.derived["lowest_z"] = float(tri.vertices[:, 2].min()) if len(tri.vertices) else 0.0
    if z_lo >= 0.0 and len(q):
        below = q[:, 2] < z_lo - (2.0 * tol + 1e-9)
        if np.any(below):
            found = np.full(len(q), -1)
            bary = np.zeros((len(q), 3))
            rest = np.flatnonzero(~below)
            found[rest], bary[rest] = _locate(tri, q[rest], tol)
            return found, bary
    return _locate(tri, q, tol)


def _locate(tri: HemisphereTriangulation, q: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    nq = len(q)
    found = np.full(nq, -1)
    bary = np.zeros((nq, 3))
    if nq == 0:
        return found, bary
    _, nearest = tri.tree.query(q)
    cur = tri.vertex_triangle[nearest]
    # A vertex outside every measured triangle cannot start a walk: start from triangle 0.
    cur = np.where(cur < 0, 0, cur)
    active = np.arange(nq)
    verts = tri.vertices
    max_steps = 64 + 16 * int(np.sqrt(len(tri.triangles)))
    rng = np.random.default_rng(0x5EED)
    # each triangle's corners and |det| once, not per step of the walk (the same values)
    corners = tri.derived.get("corners")
    if corners is None:
        corners = tri.derived["corners"] = verts[tri.triangles]
        tri.derived["corner_det"] = np.abs(det3(corners[:, 0], corners[:, 1], corners[:, 2]))
    corner_det = tri.derived["corner_det"]
    for step in range(max_steps):
        if len(active) == 0:
            break
        t = cur[active]
        qa = q[active]
        abc = corners[t]
        a, b, c = abc[:, 0], abc[:, 1], abc[:, 2]
        s = np.stack([det3(qa, b, c), det3(a, qa, c), det3(a, b, qa)], axis=1)
        scale = corner_det[t]
        smin = np.min(s, axis=1)
        beyond = s < -_INSIDE_REL_TOL * scale[:, None]
        # an edge into another measured triangle before a boundary edge: beyond a boundary
        # edge is outside only if no interior edge the query is beyond leads on (a hole's
        # edge -- the retro shadow's -- is not the region's outer boundary)
        onward = beyond & (tri.neighbors[t] >= 0)
        choice = np.where(onward.any(axis=1, keepdims=True), onward, beyond)
        k = np.argmin(np.where(choice, s, np.inf), axis=1)
        if step >= 8:  # random among those edges: no cycles
            pick = rng.random(s.shape) * choice
            k = np.where(choice.any(axis=1), np.argmax(pick, axis=1), k)
        inside = smin >= -_INSIDE_REL_TOL * scale
        if np.any(inside):
            ii = active[inside]
            si = np.clip(s[inside], 0.0, None)
            found[ii] = t[inside]
            bary[ii] = si / si.sum(axis=1, keepdims=True)
        out = ~inside
        nxt = tri.neighbors[t[out], k[out]]
        at_edge = nxt < 0
        if np.any(at_edge):
            # Beyond a boundary edge: outside the region, unless within tol of the edge
            # and between its end points (the other two coordinates non-negative).
            ii = active[out][at_edge]
            so = s[out][at_edge]
            ko = k[out][at_edge]
            tt = t[out][at_edge]
            e1 = verts[tri.triangles[tt, (ko + 1) % 3]]
            e2 = verts[tri.triangles[tt, (ko + 2) % 3]]
            edge_normal = np.linalg.norm(np.cross(e1, e2), axis=1)
            dist = -so[np.arange(len(ko)), ko] / edge_normal  # sin of the angle beyond the edge
            so_clip = so.copy()
            so_clip[np.arange(len(ko)), ko] = 0.0
            others_ok = np.all(so_clip >= -_INSIDE_REL_TOL * np.abs(det3(*(verts[tri.triangles[tt, j]]
                                                                            for j in range(3))))[:, None], axis=1)
            near = (dist <= np.sin(tol)) & others_ok & (so_clip.sum(axis=1) > 0)
            found[ii[near]] = tt[near]
            sc = np.clip(so_clip[near], 0.0, None)
            bary[ii[near]] = sc / sc.sum(axis=1, keepdims=True)
        moving = np.flatnonzero(out)[~at_edge]
        cur[active[moving]] = nxt[~at_edge]
        active = active[moving]
    else:
        if len(active):
            raise RuntimeError(f"point location did not converge for {len(active)} of {nq} queries "
                               f"within {max_steps} steps; the triangulation is not Delaunay")
    lost = np.flatnonzero(found < 0)
    for k0 in range(0, len(lost), 20000):              # (chunk, k, 3, 3) corners at a time
        _search_near(tri, q, lost[k0:k0 + 20000], found, bary)
    return found, bary


_NEAR_TRIANGLES = 24


def _search_near(tri, q, lost, found, bary) -> None:
    """Queries a walk left outside, tested against the triangles whose centroids are
    nearest: the region is not convex where it has a hole (the retro shadow, a peak
    block's gap), and a walk that meets a hole's edge with the query beyond it and no
    interior edge onward stops although the query lies past the hole."""
    tree = tri.derived.get("centroid_tree")
    corners = tri.derived["corners"]
    if tree is None:
        c = corners.sum(axis=1)
        tree = tri.derived["centroid_tree"] = cKDTree(c / np.linalg.norm(c, axis=1)[:, None])
    k = min(_NEAR_TRIANGLES, len(corners))
    _, cand = tree.query(q[lost], k=k)
    cand = cand.reshape(len(lost), k)
    abc = corners[cand]                                       # (L, k, 3, 3)
    qa = np.broadcast_to(q[lost][:, None, :], (len(lost), k, 3))
    a, b, c = abc[..., 0, :], abc[..., 1, :], abc[..., 2, :]
    s = np.stack([det3(qa, b, c), det3(a, qa, c), det3(a, b, qa)], axis=-1)
    ok = np.min(s, axis=-1) >= -_INSIDE_REL_TOL * tri.derived["corner_det"][cand]
    hit = ok.any(axis=1)
    if not np.any(hit):
        return
    j = np.argmax(ok, axis=1)[hit]
    rows = np.flatnonzero(hit)
    si = np.clip(s[rows, j], 0.0, None)
    good = si.sum(axis=1) > 0
    found[lost[rows[good]]] = cand[rows[good], j[good]]
    bary[lost[rows[good]]] = si[good] / si[good].sum(axis=1, keepdims=True)
