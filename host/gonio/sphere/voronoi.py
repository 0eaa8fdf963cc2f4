"""Voronoi solid angles of directions on one hemisphere (eq. 3.6: Psi_i, great-circle distance).

Two constructions that agree to round-off (tests hold them to each other):

* "hull" (default): the Voronoi diagram of the hemisphere's points alone, from the
  one convex hull that also gives the triangulation.  For a direction x with
  z >= 0 no mirror image (x, y, -z) of a data point is nearer than its original,
  so the mirrored construction of REFERENCE.md 7 and "Voronoi diagram of the
  points, clipped to z >= 0" give the same cells.  Each cell is the fan of
  triangles (generator, ends of one Voronoi edge), one per Delaunay edge; the
  few triangles reaching below the equator are clipped there.  Vectorised, one
  Qhull run of N points (the mirrored construction needs 2N).
* "scipy": scipy.spatial.SphericalVoronoi of the points and their mirror images
  (points on the equator are not mirrored and keep half their cell).

Points on one circle (a single meridian sweep, an equator ring; also every set of
fewer than four points) have no Qhull hull: their cells are lunes between the
bisector planes of neighbours on the circle, all through the circle's axis, and
are computed in closed form.

`region="measured"` clips the cells to the spherical convex hull of the data
instead of the hemisphere, so that a cell never reaches into an unmeasured band.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import SphericalVoronoi, cKDTree

from .checks import as_unit_vectors
from .locate import locate_directions
from .polygons import clip_polygons, det3, plane_fit, polygon_solid_angle_sr, triangle_solid_angle_sr
from .triangulation import DegenerateDirectionsError, HemisphereTriangulation, triangulate_hemisphere

METHODS = ("hull", "scipy")
REGIONS = ("hemisphere", "measured")

_COPLANAR_TOL = 1e-8   # rms distance from one plane below which points are "on one circle"


def _circle_lunes_sr(points: np.ndarray) -> np.ndarray | None:
    """Full-sphere Voronoi areas of points that lie on one circle, or None if they do not."""
    n = len(points)
    if n == 1:
        return np.array([4.0 * np.pi])
    if n >= 3:
        axis, rms = plane_fit(points)
        if rms > _COPLANAR_TOL:
            return None
    else:
        axis = np.cross(points[0], points[1])
    if n == 2 and np.linalg.norm(axis) < 1e-12:  # antipodal pair: any plane through both
        axis = np.cross(points[0], [1.0, 0.0, 0.0] if abs(points[0][0]) < 0.9 else [0.0, 1.0, 0.0])
    axis = axis / np.linalg.norm(axis)
    e1 = points[0] - axis * (points[0] @ axis)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    psi = np.arctan2(points @ e2, points @ e1)
    order = np.argsort(psi)
    gaps = np.diff(np.concatenate([psi[order], psi[order[:1]] + 2.0 * np.pi]))
    # The bisector of two neighbours on the circle contains the axis: the cell of a
    # point is the lune spanning half of each adjacent gap, area 2 x dihedral angle.
    width = 0.5 * (gaps + np.roll(gaps, 1))
    area = np.empty(n)
    area[order] = 2.0 * width
    return area


def _mirrored_solid_angles_sr(v: np.ndarray) -> np.ndarray:
    """Hemisphere cells from the mirrored point set (REFERENCE.md 7), via SphericalVoronoi or lunes."""
    # A point this close to the equator would nearly coincide with its mirror image:
    # it counts as on the equator (half cell), an O(1e-8) approximation.
    eq = v[:, 2] <= _COPLANAR_TOL
    mirrored = np.vstack([v, v[~eq] * np.array([1.0, 1.0, -1.0])])
    full = _circle_lunes_sr(mirrored)
    if full is None:
        sv = SphericalVoronoi(mirrored, threshold=_COPLANAR_TOL)
        full = sv.calculate_areas()
    area = full[:len(v)].copy()
    area[eq] *= 0.5
    return area


def _fan_triangles(tri: HemisphereTriangulation):
    """Generator and Voronoi-edge ends of every fan triangle of every cell, counter-clockwise."""
    simp, nbr, cc = tri.hull_simplices, tri.hull_neighbors, tri.circumcenters
    f = np.repeat(np.arange(len(simp)), 3)
    k = np.tile(np.arange(3), len(simp))
    gen = simp[f, (k + 1) % 3]
    # Around the generator, the facet across the edge comes before this facet (CCW).
    return gen, cc[nbr[f, k]], cc[f], nbr[f, k], f


def _outside_measured(tri: HemisphereTriangulation) -> np.ndarray:
    """(F,) True where a facet's Voronoi vertex lies outside the measured region."""
    nf = len(tri.hull_simplices)
    m = tri.n_measured
    out = np.ones(nf, dtype=bool)
    cc = tri.circumcenters[:m]
    # Cheap first: a circumcentre inside its own triangle (acute triangle) or in one
    # of its measured neighbours (an obtuse one) is inside; only the rest walk.  The
    # circumcentre of a right triangle (every co-circular quad of a grid) lies on its
    # diagonal: a relative tolerance keeps round-off from sending those to the walk.
    def inside(x, t):
        p, q, r = (tri.vertices[tri.triangles[t, k]] for k in range(3))
        tol = -1e-12 * np.abs(det3(p, q, r))
        return (det3(x, q, r) >= tol) & (det3(p, x, r) >= tol) & (det3(p, q, x) >= tol)

    own = inside(cc, np.arange(m))
    for k in range(3):
        nb = tri.neighbors[:, k]
        chk = np.flatnonzero(~own & (nb >= 0))
        own[chk] = inside(cc[chk], nb[chk])
    out[:m] = ~own
    test = np.flatnonzero(~own)
    if len(test):
        found, _ = locate_directions(tri, cc[test], boundary_tol_rad=0.0)
        out[test] = found < 0
    return out


def _clip_rows(poly, count, rows, normals):
    """Clip polygons `rows` of the padded batch by one plane each, in place (widening as needed)."""
    clipped, ccount = clip_polygons(poly[rows], count[rows], normals)
    if clipped.shape[1] > poly.shape[1]:
        poly = np.concatenate([poly, np.zeros((len(poly), clipped.shape[1] - poly.shape[1], 3))], axis=1)
    poly[rows] = 0.0
    poly[rows, :clipped.shape[1]] = clipped
    count[rows] = ccount
    return poly[:, :max(int(count.max()), 3)], count  # keep the padding at the widest polygon


MAX_DIRECT_PLANES = 512
PLANE_DECIMALS = 7            # boundary planes whose normals agree to this are one plane
CLIP_CHUNK = 4096             # polygons per k-d query when the boundary has many planes
MAX_CLIP_PAIRS = 500_000      # (polygon, edge) candidate pairs clipped at a time (~100 MB of vertices)


def _clip_by_planes(poly, count, planes):
    """Clips every polygon by the half-spaces x . n >= 0 of `planes` that any of its vertices violates."""
    for n in planes:
        valid = np.arange(poly.shape[1])[None, :] < count[:, None]
        d = np.where(valid, poly @ n, 0.0).min(axis=1)
        rows = np.flatnonzero(d < -1e-15)
        if len(rows):
            poly, count = _clip_rows(poly, count, rows, np.broadcast_to(n, (len(rows), 3)))
    return poly, count


def _clip_to_region(tri: HemisphereTriangulation, poly, count, owner):
    """Clip polygons of the cells of `owner` (already inside z >= 0) to the measured region.

    The region is the intersection of the half-spaces of its boundary edges.  A point
    of a cell lies within r (the cell's reach) of its generator, so the region's point
    nearest to it -- and the edge holding that point, whose half-space excludes it --
    is within 2 r of the generator: only edges that near are tried (k-d tree of edge
    midpoints), and of those only the ones some vertex actually violates, in rounds,
    until no polygon has a vertex outside any of its candidate edges.
    """
    e1 = tri.vertices[tri.boundary_edges[:, 0]]
    e2 = tri.vertices[tri.boundary_edges[:, 1]]
    off_eq = ~((e1[:, 2] == 0.0) & (e2[:, 2] == 0.0))   # equator edges: z >= 0, done already
    if not np.any(off_eq) or len(poly) == 0:
        return poly, count
    e1, e2 = e1[off_eq], e2[off_eq]
    nrm = np.cross(e1, e2)
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    # Each edge's half-space is the side the region is on.  The edges' own order cannot
    # say so where the boundary runs along a great circle of data (a sweep): Qhull's
    # slivers of collinear points make it zig-zag there, and its edges point both ways.
    # The region is convex, so its area-weighted centre is inside every half-space.
    v, t = tri.vertices, tri.triangles
    centre = (triangle_solid_angle_sr(v[t[:, 0]], v[t[:, 1]], v[t[:, 2]])[:, None] * (v[t[:, 0]] + v[t[:, 1]] + v[t[:, 2]])).sum(axis=0)
    nrm *= np.where(nrm @ centre < 0.0, -1.0, 1.0)[:, None]
    # Edges on one great circle (a sweep is one) bound the same half-space: a rig's
    # boundary of thousands of short edges is a few dozen planes, tested directly.
    # Rounded only to find repeats, and no finer than the directions are known: angles
    # read from text (pab-opto files, 9 decimals of a degree) scatter a short edge's
    # normal by their error over its length (1e-11 rad / 1e-3 rad), and planes 1e-7 apart
    # bound the same half-space to 1e-7 sr per radian of boundary.
    _, first = np.unique(np.round(nrm, PLANE_DECIMALS), axis=0, return_index=True)
    planes = nrm[np.sort(first)]
    if len(planes) <= MAX_DIRECT_PLANES:
        return _clip_by_planes(poly, count, planes)
    mid = e1 + e2
    mid /= np.linalg.norm(mid, axis=1)[:, None]
    half = 0.5 * np.arccos(np.clip(np.einsum("ij,ij->i", e1, e2), -1.0, 1.0)).max()
    g = tri.vertices[owner]
    valid = np.arange(poly.shape[1])[None, :] < count[:, None]
    reach = np.where(valid, np.arccos(np.clip(np.einsum("rlk,rk->rl", poly, g), -1.0, 1.0)), 0.0).max(axis=1)
    radius = np.minimum(2.0 * reach + half, np.pi)
    tree = cKDTree(mid)
    # the (polygon, edge) pairs grow as polygons x edges where cells are large: clip in
    # chunks of polygons so that memory stays bounded whatever the data
    parts, start = [], 0
    while start < len(poly):
        near = tree.query_ball_point(g[start:start + CLIP_CHUNK], 2.0 * np.sin(0.5 * radius[start:start + CLIP_CHUNK]))
        lengths = np.fromiter((len(x) for x in near), dtype=int, count=len(near))
        stop = start + max(1, int(np.searchsorted(np.cumsum(lengths), MAX_CLIP_PAIRS, side="right")))
        lengths = lengths[:stop - start]
        pe = np.fromiter((e for x in near[:stop - start] for e in x), dtype=int, count=int(lengths.sum()))
        pr = np.repeat(np.arange(stop - start), lengths)
        parts.append(_clip_by_edges(poly[start:stop], count[start:stop], pr, pe, nrm))
        start = stop
    width = max(p.shape[1] for p, _ in parts)
    poly = np.concatenate([np.pad(p, ((0, 0), (0, width - p.shape[1]), (0, 0))) for p, _ in parts])
    return poly, np.concatenate([c for _, c in parts])


def _clip_by_edges(poly, count, pr, pe, nrm):
    """Clips polygons by the candidate edges of the pairs (polygon pr, edge pe)."""
    for _ in range(len(nrm) + 1):
        valid = np.arange(poly.shape[1])[None, :] < count[:, None]
        d = np.einsum("plk,pk->pl", poly[pr], nrm[pe])
        viol = np.where(valid[pr], d, 0.0).min(axis=1)
        bad = viol < -1e-15
        if not np.any(bad):
            break
        # one violated edge per polygon per round (the most violated)
        order = np.lexsort((viol[bad], pr[bad]))
        rows_all, edges_all = pr[bad][order], pe[bad][order]
        first = np.concatenate([[True], rows_all[1:] != rows_all[:-1]])
        poly, count = _clip_rows(poly, count, rows_all[first], nrm[edges_all[first]])
    else:  # each round removes a violated edge for good; more rounds than edges cannot happen
        raise RuntimeError("clipping Voronoi cells to the measured region did not converge")
    return poly, count


def voronoi_solid_angles_sr(tri: HemisphereTriangulation, region: str = "hemisphere") -> np.ndarray:
    """Voronoi cell solid angles (sr, (N,)) of the triangulation's vertices.

    region="hemisphere": cells clipped at the equator, summing to 2 pi.
    region="measured": cells clipped to the measured region (the spherical convex hull
    of the data), summing to its solid angle.
    """
    if region not in REGIONS:
        raise ValueError(f"region = {region!r}, expected one of {REGIONS}")
    b = tri.vertices[tri.boundary_edges]
    if region == "measured" and np.all(b[:, :, 2] == 0.0):
        region = "hemisphere"  # the data reach the equator all round: the region is the hemisphere
    key = ("voronoi_solid_angles_sr", region)
    if key not in tri.derived:
        tri.derived[key] = _voronoi_cells(tri, region)
    return tri.derived[key].copy()   # a copy: the caller may change it, the cache stays right


def _voronoi_cells(tri: HemisphereTriangulation, region: str) -> np.ndarray:
    gen, c_prev, c_this, f_prev, f_this = _fan_triangles(tri)
    p = tri.vertices[gen]
    cut = (c_prev[:, 2] < 0) | (c_this[:, 2] < 0)
    if region == "measured":
        outside = _outside_measured(tri)
        cut |= outside[f_prev] | outside[f_this]
    area = triangle_solid_angle_sr(p[~cut], c_prev[~cut], c_this[~cut])
    cells = np.bincount(gen[~cut], weights=area, minlength=len(tri.vertices))
    if np.any(cut):
        # Fan triangles partition a cell, so clipping them one by one clips the cell.
        poly = np.stack([p[cut], c_prev[cut], c_this[cut]], axis=1)
        count = np.full(len(poly), 3)
        owner = gen[cut]
        poly, count = clip_polygons(poly, count, np.array([0.0, 0.0, 1.0]))
        if region == "measured":
            poly, count = _clip_to_region(tri, poly, count, owner)
        cells += np.bincount(owner, weights=polygon_solid_angle_sr(poly, count), minlength=len(cells))
    return cells


def hemisphere_solid_angles_sr(local_vectors, method: str = "hull") -> np.ndarray:
    """Voronoi solid angles (sr, (N,)) of hemisphere-frame unit vectors (z >= 0, merged).

    The cells tile the hemisphere (sum 2 pi to round-off); a point on the equator
    owns only the upper half of its cell.  Degenerate sets (on one circle, fewer than
    four points) are handled in closed form with either method.
    """
    if method not in METHODS:
        raise ValueError(f"method = {method!r}, expected one of {METHODS}")
    v = as_unit_vectors(local_vectors, "local_vectors")
    if len(v) == 0:
        raise ValueError("local_vectors is empty, expected at least one direction in the hemisphere")
    if method == "hull":
        try:
            tri = triangulate_hemisphere(v)
        except DegenerateDirectionsError:
            return _mirrored_solid_angles_sr(v)
        return voronoi_solid_angles_sr(tri, "hemisphere")
    if v[:, 2].min() < -1e-12:
        raise ValueError("local_vectors reach below z = 0, expected the hemisphere frame (z >= 0)")
    return _mirrored_solid_angles_sr(v)
