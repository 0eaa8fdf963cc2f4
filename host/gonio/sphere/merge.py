"""Merging of repeated and nearly repeated directions.

Repeated sweeps, the pole (where every meridian sweep starts) and the crossing
points of sweeps give directions closer than the Voronoi construction tolerates
(scipy raises on generators within 1e-6; a triangulation gets zero-area
triangles).  Such directions are merged into one point carrying the
inverse-variance weighted mean and its sigma; the count and the map from every
input point to its merged point are kept, so nothing is dropped unseen.

Groups are the connected components of the graph "closer than tol_rad": a chain
of points each within the tolerance of the next is one group.  The merged
direction is the normalised plain mean (precision of a value says nothing about
its direction); the merge repeats until no two merged points are closer than the
tolerance.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .checks import as_finite_array, as_nonnegative_scalar, as_sigmas, as_unit_vectors

DEFAULT_MERGE_TOL_RAD = 1e-6


@dataclasses.dataclass(frozen=True)
class MergedDirections:
    """Directions with no two closer than the merge tolerance."""

    vectors: np.ndarray   # (M, 3) unit vectors
    values: np.ndarray    # (M,) inverse-variance weighted mean of the group
    sigmas: np.ndarray    # (M,) one sigma of that mean
    counts: np.ndarray    # (M,) number of input points in the group
    chi2: np.ndarray      # (M,) sum w (v - mean)^2 inside the group (0 for single points)
    inverse: np.ndarray   # (N,) index into the merged arrays of every input point
    # A cKDTree of `vectors` in which the last pass found no pair closer than
    # separation_rad (None, 0 if no such pass ran): the triangulation reuses it
    # instead of building its own and checking the separation again.
    tree: cKDTree | None = dataclasses.field(default=None, repr=False, compare=False)
    separation_rad: float = 0.0

    @property
    def n_merged_away(self) -> int:
        """How many input points were folded into another one."""
        return int(len(self.inverse) - len(self.vectors))


def _chord(tol_rad: float) -> float:
    return 2.0 * np.sin(0.5 * tol_rad)


def _merge_once(v, x, s, cnt, tol_rad):
    """One pass: the merged arrays, or (None, tree) if no two points are within tol_rad."""
    tree = cKDTree(v)
    pairs = tree.query_pairs(_chord(tol_rad), output_type="ndarray")
    n = len(v)
    if len(pairs) == 0:
        return None, tree
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    m, label = connected_components(g, directed=False)
    # Inverse-variance weights; a point with sigma = 0 is exact, so within its group
    # only the exact points count (their plain mean, sigma 0).
    exact = s == 0.0
    has_exact = np.bincount(label, weights=exact.astype(float), minlength=m) > 0
    w = np.where(exact, 1.0, 1.0 / np.where(exact, 1.0, s) ** 2)
    w = np.where(has_exact[label], exact.astype(float), w)
    sw = np.bincount(label, weights=w, minlength=m)
    mean = np.bincount(label, weights=w * x, minlength=m) / sw
    sig = np.where(has_exact, 0.0, 1.0 / np.sqrt(np.where(has_exact, 1.0, sw)))
    chi2 = np.bincount(label, weights=np.where(exact, 0.0, w) * (x - mean[label]) ** 2, minlength=m)
    vec = np.stack([np.bincount(label, weights=v[:, k] * cnt, minlength=m) for k in range(3)], axis=1)
    vec /= np.linalg.norm(vec, axis=1)[:, None]
    return (vec, mean, sig, np.bincount(label, weights=cnt, minlength=m), chi2, label), None


def merge_directions(vectors, values, sigmas, tol_rad: float = DEFAULT_MERGE_TOL_RAD) -> MergedDirections:
    """Merge directions closer than `tol_rad` (rad) into inverse-variance weighted points.

    vectors: (N, 3) unit vectors; values, sigmas: (N,), sigmas >= 0 (one sigma).
    """
    v = as_unit_vectors(vectors)
    n = len(v)
    x = as_finite_array(values, "values", (n,))
    s = as_sigmas(sigmas, "sigmas", (n,))
    tol_rad = as_nonnegative_scalar(tol_rad, "tol_rad")
    if tol_rad > np.pi:
        raise ValueError(f"tol_rad = {tol_rad:g} rad: expected 0..pi (directions farther apart than pi do not exist)")
    inverse = np.arange(n)
    cnt = np.ones(n)
    chi2 = np.zeros(n)
    tree = None
    while tol_rad > 0 and n > 1:
        step, tree = _merge_once(v, x, s, cnt, tol_rad)
        if step is None:
            break
        v, x, s, cnt, chi2_step, label = step
        # chi2 of a group adds up the chi2 its members already had
        chi2 = chi2_step + np.bincount(label, weights=chi2, minlength=len(v))
        inverse = label[inverse]
        n = len(v)
    return MergedDirections(vectors=v, values=x, sigmas=s, counts=cnt.astype(int),
                            chi2=chi2, inverse=inverse, tree=tree,
                            separation_rad=tol_rad if tree is not None else 0.0)
