"""Adaptive discretisation of a BRTF ("model only what a scene needs", dissertation 7.5.4):
the smallest set of exit directions whose linear interpolation stays within a stated
error, by recursive subdivision of an octahedron on the sphere.

Start: the four octahedron faces of one hemisphere (its pole and four points on the
equator, so no triangle ever crosses the equator, where a BRTF jumps between reflection
and transmission).  A triangle is split into four (edge midpoints pushed onto the sphere)
when linear interpolation from its corners -- barycentric in the plane of the triangle,
i.e. along great circles -- misses the model by more than the tolerance at any of seven
test points (the three future vertices, the centroid, three inner points), up to a depth
limit.  The 1995 version, which split on corner differences alone, left the octahedron's
pattern visible; here two rules look at the neighbours:

* balance: before a triangle is split, every neighbour across its edges must be at its
  level or finer (a coarser neighbour is split first, recursively), so neighbouring
  depths differ by at most one and no coarse triangle borders a much finer region;
* grading: a triangle whose error exceeds a quarter of the tolerance is split too when a
  neighbour is split in the same pass, so refinement spreads along a feature instead of
  stopping at the octahedron's edges.

The directions returned are all vertices.  achieved_error() measures the interpolation
error independently: on random directions, with the Delaunay triangulation of the
returned directions (scipy's convex hull), as a user of the direction list would
interpolate, not with the subdivision's own triangles.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import ConvexHull, cKDTree

from ..geometry.directions import angles_deg_from_unit_vectors, check_side
from .directions import normalise


@dataclasses.dataclass
class Discretisation:
    """Result of adapt(): directions, model values there and the subdivision's bookkeeping."""

    side: str
    directions: np.ndarray          # (N, 3) unit vectors, sample frame
    values: np.ndarray              # (N,) model values, 1/sr
    triangles: np.ndarray           # (T, 3) leaf triangles of the subdivision (vertex indices)
    levels: np.ndarray              # (T,) their depth (0 = octahedron face)
    tolerance_abs: float            # the stated error in 1/sr
    value_max: float                # the model maximum the tolerance was scaled by
    max_level: int

    @property
    def n_directions(self) -> int:
        return int(self.directions.shape[0])

    def angles_deg(self) -> tuple[np.ndarray, np.ndarray]:
        return angles_deg_from_unit_vectors(self.directions)

    def finest_edge_deg(self) -> float:
        """Shortest great-circle edge among the leaf triangles, in degrees."""
        d = self.directions
        t = self.triangles
        edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        c = np.clip(np.einsum("ij,ij->i", d[edges[:, 0]], d[edges[:, 1]]), -1, 1)
        return float(np.degrees(np.arccos(c)).min())


TENSOR_TREE_MAX_DEPTH = 7


def tensor_tree_depth_needed(disc: Discretisation) -> int:
    """bsdf2ttree -g depth whose finest cell is no larger than the finest triangle edge,
    without any cap: a tensor-tree cell at depth N spans about 2 / 2^N radians near the
    normal (the unit square maps onto the unit disc of sin(theta))."""
    edge_rad = np.radians(disc.finest_edge_deg())
    return int(np.ceil(np.log2(2.0 / max(edge_rad, 1e-9))))


def tensor_tree_depth(disc: Discretisation, lowest: int = 3, highest: int = TENSOR_TREE_MAX_DEPTH) -> int:
    """tensor_tree_depth_needed clipped to [lowest, highest]: a rank-3 tree of depth 8
    has 4^8 x 4^8 / 2 leaves at most, beyond what bsdf2ttree builds in reasonable time and
    memory.  Callers that clip should say so (tensor_tree.depth_for warns)."""
    return int(np.clip(tensor_tree_depth_needed(disc), lowest, highest))


class _Mesh:
    def __init__(self, func, side: str):
        self.func = func
        z = -1.0 if side == "transmission" else 1.0
        self.verts = [np.array([0.0, 0.0, z]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]),
                      np.array([-1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])]
        self.mid: dict[tuple[int, int], int] = {}
        self.parent_edge: dict[int, tuple[int, int]] = {}
        self.tris: list[list[int]] = []
        self.level: list[int] = []
        self.alive: list[bool] = []
        self.edge_leaves: dict[tuple[int, int], set[int]] = {}
        for a, b in ((1, 2), (2, 3), (3, 4), (4, 1)):
            self._add(0, a, b, 0)
        self.values = list(func(np.array(self.verts)))

    @staticmethod
    def key(a, b):
        return (a, b) if a < b else (b, a)

    def _add(self, a, b, c, level):
        t = len(self.tris)
        self.tris.append([a, b, c])
        self.level.append(level)
        self.alive.append(True)
        for e in ((a, b), (b, c), (c, a)):
            self.edge_leaves.setdefault(self.key(*e), set()).add(t)
        return t

    def _kill(self, t):
        self.alive[t] = False
        a, b, c = self.tris[t]
        for e in ((a, b), (b, c), (c, a)):
            self.edge_leaves[self.key(*e)].discard(t)

    def midpoint(self, a, b, new_points):
        k = self.key(a, b)
        if k not in self.mid:
            m = normalise(self.verts[a] + self.verts[b])
            self.mid[k] = len(self.verts)
            self.parent_edge[len(self.verts)] = k
            self.verts.append(m)
            new_points.append(len(self.verts) - 1)
        return self.mid[k]

    def coarser_neighbours(self, t) -> list[int]:
        """Leaves across t's edges that are coarser than t (they border a half of their edge)."""
        out = []
        a, b, c = self.tris[t]
        for p, q in ((a, b), (b, c), (c, a)):
            if len(self.edge_leaves.get(self.key(p, q), ())) > 1:
                continue                                    # a neighbour at the same level
            # is (p, q) half of a coarser edge?
            for m, other in ((p, q), (q, p)):
                pe = self.parent_edge.get(m)
                if pe is not None and other in pe:
                    for n in self.edge_leaves.get(pe, ()):
                        if n != t and self.alive[n]:
                            out.append(n)
        return out

    def neighbours(self, t) -> list[int]:
        a, b, c = self.tris[t]
        out = set()
        for p, q in ((a, b), (b, c), (c, a)):
            out |= self.edge_leaves.get(self.key(p, q), set())
        out.discard(t)
        return list(out) + self.coarser_neighbours(t)

    def split(self, t, new_points):
        if not self.alive[t]:
            return
        for n in self.coarser_neighbours(t):               # balance first
            self.split(n, new_points)
        if not self.alive[t]:
            return
        a, b, c = self.tris[t]
        ab, bc, ca = self.midpoint(a, b, new_points), self.midpoint(b, c, new_points), self.midpoint(c, a, new_points)
        lv = self.level[t] + 1
        self._kill(t)
        self._add(a, ab, ca, lv)
        self._add(ab, b, bc, lv)
        self._add(ca, bc, c, lv)
        self._add(ab, bc, ca, lv)


# barycentric test points in a triangle: edge midpoints, centroid, three inner points
_TEST_BARY = np.array([[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5], [1 / 3, 1 / 3, 1 / 3],
                       [2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])


def _barycentric(corners: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (.., 3) of directions pts (.., 3) in the planes of
    triangles corners (.., 3, 3) -- the gnomonic (great-circle) interpolation weights."""
    lam = np.linalg.solve(np.swapaxes(corners, -1, -2), pts[..., None])[..., 0]
    return lam / lam.sum(axis=-1, keepdims=True)


def _triangle_errors(mesh: _Mesh, tris: list[int]) -> np.ndarray:
    if not tris:
        return np.zeros(0)
    V = np.array(mesh.verts)
    F = np.array(mesh.values)
    idx = np.array([mesh.tris[t] for t in tris])               # (T, 3)
    corners = V[idx]                                           # (T, 3, 3)
    pts = normalise(np.einsum("kj,tjd->tkd", _TEST_BARY, corners))   # (T, 7, 3)
    vals = np.asarray(mesh.func(pts.reshape(-1, 3)), dtype=float).reshape(pts.shape[:2])
    lam = _barycentric(corners[:, None, :, :].repeat(pts.shape[1], axis=1), pts)
    interp = np.einsum("tkj,tj->tk", lam, F[idx])
    return np.max(np.abs(vals - interp), axis=1)


def _peak_errors(mesh: _Mesh, tris: list[int], peaks: np.ndarray) -> dict[int, float]:
    """Interpolation error at each peak direction in the leaf that contains it."""
    if peaks is None or not tris:
        return {}
    V = np.array(mesh.verts)
    F = np.array(mesh.values)
    idx = np.array([mesh.tris[t] for t in tris])
    corners = V[idx]
    vals = np.asarray(mesh.func(peaks), dtype=float)
    out: dict[int, float] = {}
    for p, v in zip(peaks, vals):
        lam = _barycentric(corners, np.broadcast_to(p, (len(tris), 3)))
        k = int(np.argmax(np.min(lam, axis=1)))
        if np.min(lam[k]) < -1e-9:
            continue
        out[tris[k]] = max(out.get(tris[k], 0.0), float(abs(v - lam[k] @ F[idx[k]])))
    return out


def fibonacci_hemisphere(n: int, side: str) -> np.ndarray:
    """n quasi-uniform directions over one hemisphere (by solid angle)."""
    k = np.arange(n) + 0.5
    z = 1.0 - k / n
    phi = np.pi * (1.0 + 5 ** 0.5) * k
    r = np.sqrt(1.0 - z * z)
    d = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)
    if side == "transmission":
        d[:, 2] = -d[:, 2]
    return d


def adapt(func, side: str, tolerance: float = 0.01, *, absolute: float = 0.0, max_level: int = 9,
          min_level: int = 2, grading: bool = True, peak_directions=None,
          value_max: float | None = None) -> Discretisation:
    """Directions on one hemisphere whose linear interpolation represents func within
    tolerance * max(func) + absolute (1/sr).

    func maps (N, 3) sample-frame directions on the side to values (1/sr); it is called
    with directions moved 1e-9 rad into the hemisphere, so vertices on the equator carry
    the limit from the inside.  The subdivision is uniform down to min_level (a feature
    smaller than that spacing is found only through peak_directions, e.g. the lobe axis:
    the leaf containing a peak direction is also tested there).  The maximum is estimated
    on 40000 quasi-uniform directions and the peak directions unless value_max is given.
    """
    check_side(side)
    user_func = func
    inward = np.array([0.0, 0.0, -1e-9 if side == "transmission" else 1e-9])

    def func(d):
        return np.asarray(user_func(normalise(np.asarray(d, dtype=float) + inward)), dtype=float)

    peaks = None if peak_directions is None else normalise(np.atleast_2d(np.asarray(peak_directions, dtype=float)))
    if not (0 <= min_level <= max_level):
        raise ValueError(f"need 0 <= min_level <= max_level, got {min_level}, {max_level}")
    if not (tolerance >= 0 and absolute >= 0 and tolerance + absolute > 0):
        raise ValueError(f"need tolerance >= 0, absolute >= 0, not both 0; got {tolerance}, {absolute}")
    if not (0 <= max_level <= 14):
        raise ValueError(f"max_level must be in 0..14, got {max_level}")
    if value_max is None:
        probe = fibonacci_hemisphere(40000, side)
        if peaks is not None:
            probe = np.concatenate([probe, peaks])
        value_max = float(np.max(np.abs(func(probe))))
    tol = tolerance * value_max + absolute
    if not np.isfinite(tol) or tol <= 0:
        raise ValueError(f"the tolerance works out to {tol} 1/sr (model maximum {value_max}); give `absolute`")
    mesh = _Mesh(func, side)
    for _ in range(max_level):
        leaves = [t for t, a in enumerate(mesh.alive) if a and mesh.level[t] < max_level]
        errors = dict(zip(leaves, _triangle_errors(mesh, leaves)))
        for t, e in _peak_errors(mesh, leaves, peaks).items():
            errors[t] = max(errors[t], e)
        split = {t for t, e in errors.items() if e > tol or mesh.level[t] < min_level}
        if grading and split:
            for t, e in errors.items():
                if t not in split and e > 0.25 * tol and any(n in split for n in mesh.neighbours(t)):
                    split.add(t)
        if not split:
            break
        new_points: list[int] = []
        for t in sorted(split, key=lambda t: mesh.level[t]):
            if mesh.alive[t] and mesh.level[t] < max_level:
                mesh.split(t, new_points)
        if new_points:
            mesh.values.extend(np.asarray(func(np.array([mesh.verts[i] for i in new_points])), dtype=float))
    alive = [t for t, a in enumerate(mesh.alive) if a]
    return Discretisation(side=side, directions=normalise(np.array(mesh.verts) + inward), values=np.array(mesh.values, dtype=float),
                          triangles=np.array([mesh.tris[t] for t in alive]),
                          levels=np.array([mesh.level[t] for t in alive]), tolerance_abs=float(tol),
                          value_max=float(value_max), max_level=max_level)


def interpolate(directions: np.ndarray, values: np.ndarray, side: str, query: np.ndarray) -> np.ndarray:
    """Linear interpolation on the sphere from scattered directions of one hemisphere:
    Delaunay triangles (the convex hull, with the opposite pole added so the equator
    closes) and barycentric weights in each triangle's plane."""
    d = normalise(np.asarray(directions, dtype=float))
    q = normalise(np.atleast_2d(np.asarray(query, dtype=float)))
    values = np.asarray(values, dtype=float)
    pole = np.array([[0.0, 0.0, 1.0 if side == "transmission" else -1.0]])
    hull = ConvexHull(np.concatenate([d, pole]))
    tris = hull.simplices[~np.any(hull.simplices == d.shape[0], axis=1)]
    V = d[tris]                                                  # (T, 3, 3)
    centres = normalise(V.sum(axis=1))
    tree = cKDTree(centres)
    out = np.empty(q.shape[0])
    todo = np.arange(q.shape[0])
    for k in (8, 32, 128, tris.shape[0]):
        if todo.size == 0:
            break
        k = min(k, tris.shape[0])
        _, cand = tree.query(q[todo], k=k)
        cand = cand.reshape(todo.size, -1)
        lam = _barycentric(V[cand], np.broadcast_to(q[todo, None, :], cand.shape + (3,)))
        best = np.argmax(lam.min(axis=-1), axis=1)
        rows = np.arange(todo.size)
        lam_best = lam[rows, best]
        found = lam_best.min(axis=-1) >= -1e-9
        tri = cand[rows, best]
        out[todo[found]] = np.einsum("ij,ij->i", lam_best[found], values[tris[tri[found]]])
        if k == tris.shape[0] and not np.all(found):
            raise ValueError("a query direction lies outside the hemisphere covered by the directions")
        todo = todo[~found]
    return out


def achieved_error(disc: Discretisation, func, n_test: int = 20000, seed: int = 0,
                   extra_test=None) -> dict:
    """Interpolation error of the directions against func on random test directions:
    n_test uniform in solid angle, n_test / 4 uniform in the grazing band 80..90 deg from
    the normal (where cosine powers with exponents below 1 are steepest and solid-angle
    sampling rarely looks) and extra_test.  Max and rms in 1/sr and relative to the maximum."""
    rng = np.random.default_rng(seed)
    sign = -1.0 if disc.side == "transmission" else 1.0
    z = np.concatenate([rng.uniform(0.0, 1.0, n_test),
                        np.cos(np.radians(rng.uniform(80.0, 90.0 - 1e-6, n_test // 4)))]) * sign
    phi = rng.uniform(0.0, 2 * np.pi, z.size)
    r = np.sqrt(1 - z * z)
    q = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)
    if extra_test is not None:
        q = np.concatenate([q, normalise(np.atleast_2d(extra_test))])
    err = np.abs(interpolate(disc.directions, disc.values, disc.side, q) - func(q))
    return {"n_directions": disc.n_directions, "max_abs": float(err.max()), "rms_abs": float(np.sqrt(np.mean(err ** 2))),
            "max_rel": float(err.max() / disc.value_max), "rms_rel": float(np.sqrt(np.mean(err ** 2)) / disc.value_max),
            "tolerance_abs": disc.tolerance_abs, "n_test": int(q.shape[0])}


def uniform(func, side: str, level: int, peak_directions=None) -> Discretisation:
    """The octahedron subdivided uniformly to `level` (for comparison with adapt())."""
    return adapt(func, side, tolerance=0.0, absolute=1e-300, max_level=level, min_level=level, grading=False,
                 peak_directions=peak_directions)


def error_curve(func, side: str, tolerances=(0.1, 0.05, 0.02, 0.01, 0.005), peak_directions=None,
                uniform_levels=(2, 3, 4, 5, 6, 7), **kw) -> dict:
    """Number of directions against achieved error, adaptive and uniform subdivision:
    {'adaptive': [{tolerance, n_directions, max_rel, rms_rel, tensor_tree_depth,
                   tensor_tree_depth_needed}],
     'uniform': [{level, n_directions, max_rel, rms_rel}]}.
    The direction-list export writes the adaptive rows into its header."""
    extra = peak_directions
    out = {"adaptive": [], "uniform": []}
    for tol in tolerances:
        d = adapt(func, side, tol, peak_directions=peak_directions, **kw)
        e = achieved_error(d, func, extra_test=extra)
        out["adaptive"].append({"tolerance": tol, "n_directions": d.n_directions, "max_rel": e["max_rel"],
                                "rms_rel": e["rms_rel"], "tensor_tree_depth": tensor_tree_depth(d),
                                "tensor_tree_depth_needed": tensor_tree_depth_needed(d)})
    for level in uniform_levels:
        d = uniform(func, side, level, peak_directions=peak_directions)
        e = achieved_error(d, func, extra_test=extra)
        out["uniform"].append({"level": level, "n_directions": d.n_directions, "max_rel": e["max_rel"],
                               "rms_rel": e["rms_rel"]})
    return out
