"""Spherical Delaunay triangulation of the directions of one hemisphere.

The points (hemisphere frame, z >= 0) all lie on the unit sphere, so their 3-D
convex hull is their spherical Delaunay triangulation (each facet's circumscribed
cap is empty), and the outward facet normals are the vertices of their spherical
Voronoi diagram.  One Qhull run therefore serves the trapezoid rule, the Voronoi
cells and point location.

Facets whose plane passes on the far side of the origin (offset d < 0 in Qhull's
n.x + d = 0) are the spherical triangles; together they cover the spherical
convex hull of the data, the *measured region*.  The others close the hull
underneath (the "bottom": for data reaching the equator it lies in the plane
z = 0); they bound the measured region and still supply Voronoi vertices.
Nothing is extrapolated beyond the measured region.

Qhull only chooses *which* triples form facets; it is run on a copy of the points
jittered by 1e-10 rad (a fixed seed, so the result is reproducible).  Rig data are
lat-long grids whose quads are exactly co-circular, and Qhull spends most of its
time merging such coplanar facets: the jitter roughly halves the time for 1e5
points.  It only breaks ties -- either diagonal of a co-circular quad is Delaunay
-- and every geometric quantity (orientation, facet planes, circumcentres) is
recomputed from the exact points; facets that are degenerate in exact
coordinates (three points on one great circle, e.g. the equator) are classified
by their exact plane.  With the points in general position Qhull's corrections for
imprecise input are not needed: "Q5" skips its final pass over the outer planes and
"Q8" its bookkeeping of near-inside points (there are none: every jittered point is
on the sphere, so every one is a vertex, which is checked); together they take a
sixth off Qhull's time for 1e5 points and give the same facets.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from .checks import as_unit_vectors
from .polygons import cross3, plane_fit
from .spatial_order import z_order

# A facet plane this close to the origin has all three vertices on one great
# circle (the equator, after snapping): zero solid angle, not part of the region.
_FACET_OFFSET_TOL = 1e-12
# Hemisphere-frame vectors may dip below z = 0 by round-off only.
_BELOW_EQUATOR_TOL = 1e-12
_JITTER_RAD = 1e-10
_COPLANAR_TOL = 1e-8   # as voronoi.py: rms distance from one plane above which points are 2-D
_JITTER_SEED = 20261213
_QHULL_OPTIONS = "Qt Q5 Q8"   # Qt is scipy's default; Q5 Q8: see the module docstring
# Qhull folds points closer than ~1e-8 into one; they must be merged before
# (merge_directions, default tolerance 1e-6 rad).
MIN_SEPARATION_RAD = 1e-8


class DegenerateDirectionsError(ValueError):
    """The directions span no area: fewer than 4 points, or all on one circle."""


@dataclasses.dataclass(frozen=True, eq=False)
class HemisphereTriangulation:
    """Spherical Delaunay triangulation of hemisphere-frame unit vectors (z >= 0)."""

    vertices: np.ndarray         # (N, 3) unit vectors, hemisphere frame
    triangles: np.ndarray        # (M, 3) vertex indices of the measured triangles, counter-clockwise
    neighbors: np.ndarray        # (M, 3) triangle across the edge opposite vertex k; -1 on the region boundary
    hull_simplices: np.ndarray   # (F, 3) every hull facet (measured first), counter-clockwise
    hull_neighbors: np.ndarray   # (F, 3) facet across the edge opposite vertex k
    circumcenters: np.ndarray    # (F, 3) Voronoi vertex of each facet (its outward unit normal)
    vertex_triangle: np.ndarray  # (N,) one measured triangle at each vertex, -1 if none
    boundary_edges: np.ndarray   # (K, 2) edges of the region boundary, region on the left
    boundary_triangles: np.ndarray  # (K,) the measured triangle each boundary edge belongs to
    tree: cKDTree                # of the vertices, for point location
    # Quantities derived from the (immutable) triangulation, computed once on first use
    # (the Voronoi cells, wanted by tau_dh and again for the points' solid angles).
    derived: dict = dataclasses.field(default_factory=dict, init=False, repr=False)

    @property
    def n_measured(self) -> int:
        return len(self.triangles)


def _plane_through_origin(v: np.ndarray) -> bool:
    """True if all of v lie (to 1e-9) in one plane through the origin (a great circle)."""
    return plane_fit(v, through_origin=True)[1] <= 1e-9


def triangulate_hemisphere(local_vectors, *, separated_tree: cKDTree | None = None) -> HemisphereTriangulation:
    """Spherical Delaunay triangulation of hemisphere-frame unit vectors (z >= 0, no duplicates).

    separated_tree: a cKDTree of exactly these vectors in which no pair is closer than
    MIN_SEPARATION_RAD has already been found (merge_directions leaves one, see
    MergedDirections.tree); it is kept for point location and the separation check is
    not repeated.
    """
    v = as_unit_vectors(local_vectors, "local_vectors")
    n = len(v)
    if n and v[:, 2].min() < -_BELOW_EQUATOR_TOL:
        raise ValueError(f"local_vectors reach z = {v[:, 2].min():.3g}, expected the hemisphere "
                         "frame (z >= 0); convert with to_hemisphere_frame")
    if n < 4:
        raise DegenerateDirectionsError(f"{n} directions span no area; a triangulation needs at least 4 "
                                        "directions not all on one circle")
    if separated_tree is not None:
        if separated_tree.n != n:
            raise ValueError(f"separated_tree holds {separated_tree.n} points, expected the {n} directions")
        tree, close = separated_tree, ()
    else:
        tree = cKDTree(v)
        close = tree.query_pairs(2.0 * np.sin(0.5 * MIN_SEPARATION_RAD), output_type="ndarray")
    if len(close):
        i, j = close[0]
        raise ValueError(f"directions {i} and {j} are closer than {MIN_SEPARATION_RAD:g} rad "
                         f"({len(close)} such pairs); merge repeated directions first (merge_directions)")
    # On one circle = in one plane: no area, and the jitter below must not invent one.
    if plane_fit(v)[1] <= _COPLANAR_TOL:
        kind = "one great circle" if _plane_through_origin(v) else "one circle"
        raise DegenerateDirectionsError(f"the {n} directions all lie on {kind} (e.g. a single sweep) and "
                                        "span no area; a triangulation needs a 2-D coverage")
    rng = np.random.default_rng(_JITTER_SEED)
    jittered = v + _JITTER_RAD * rng.standard_normal(v.shape)
    jittered /= np.linalg.norm(jittered, axis=1)[:, None]
    # Qhull is fed the points in Z-order of their stereographic image (faster, same hull).
    order = z_order(jittered[:, :2] / (1.0 + jittered[:, 2:3]))
    try:
        hull = ConvexHull(jittered[order], qhull_options=_QHULL_OPTIONS)
    except QhullError as exc:
        kind = "one great circle" if _plane_through_origin(v) else "one circle"
        raise DegenerateDirectionsError(f"the {n} directions all lie on {kind} (e.g. a single sweep) and "
                                        "span no area; a triangulation needs a 2-D coverage") from exc
    hull_simplices = order[hull.simplices]
    used = np.bincount(hull_simplices.ravel(), minlength=n) > 0
    if not np.all(used):
        raise ValueError(f"Qhull left {int(n - used.sum())} of {n} directions out of the triangulation "
                         "(numerically coincident); merge them with a larger tolerance (merge_directions)")
    simp = hull_simplices
    nbr = hull.neighbors.copy()
    # Qhull's vertex order is arbitrary: make every facet counter-clockwise seen from
    # outside (Qhull's outward normal decides), then take its plane from the exact points.
    a, b, c = v[simp[:, 0]], v[simp[:, 1]], v[simp[:, 2]]
    normal = cross3(b - a, c - a)
    flip = np.einsum("ij,ij->i", normal, hull.equations[:, :3]) < 0
    simp[flip, 1], simp[flip, 2] = simp[flip, 2].copy(), simp[flip, 1].copy()
    nbr[flip, 1], nbr[flip, 2] = nbr[flip, 2].copy(), nbr[flip, 1].copy()
    normal[flip] *= -1.0
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    offset = -np.einsum("ij,ij->i", normal, a)

    measured = offset < -_FACET_OFFSET_TOL
    order = np.concatenate([np.flatnonzero(measured), np.flatnonzero(~measured)])
    rank = np.empty(len(order), dtype=int)
    rank[order] = np.arange(len(order))
    simp, nbr, normal = simp[order], rank[nbr[order]], normal[order]
    m = int(measured.sum())
    if m == 0:
        raise DegenerateDirectionsError(f"the {n} directions enclose no area of the hemisphere")
    tri = simp[:m]
    tnbr = np.where(nbr[:m] < m, nbr[:m], -1)
    vt = np.full(n, -1)
    vt[tri.ravel()] = np.repeat(np.arange(m), 3)
    bt, bk = np.nonzero(tnbr < 0)
    bedges = np.stack([tri[bt, (bk + 1) % 3], tri[bt, (bk + 2) % 3]], axis=1)
    return HemisphereTriangulation(
        vertices=v, triangles=tri, neighbors=tnbr, hull_simplices=simp, hull_neighbors=nbr,
        circumcenters=normal, vertex_triangle=vt,
        boundary_edges=bedges, boundary_triangles=bt, tree=tree)
