"""The hemisphere triangulation is the spherical Delaunay triangulation (every triangle's
circumscribed cap is empty of data), whatever Qhull options and short cuts make it fast,
and the quantities derived from it once are the ones computed afresh."""
import numpy as np
import pytest

from . import sphere_patterns as pat
from gonio import sphere
from gonio.sphere.merge import DEFAULT_MERGE_TOL_RAD
from gonio.sphere.polygons import cross3, det3
from gonio.sphere.triangulation import triangulate_hemisphere

PATTERNS = {
    "ring grid 5 deg (co-circular quads)": pat.ring_grid(5.0),
    "rig sweeps 1 deg x 10 deg": pat.rig_sweeps(1.0, 10.0),
    "fibonacci 5000": pat.fibonacci_hemisphere(5000),
    "cap of 0.05-deg rings in a 5-deg grid": tuple(np.concatenate(x) for x in zip(
        pat.ring_grid(5.0), pat.cap_around(150.0, 40.0, 1.0, 0.05))),
}


def _hemi(t, p):
    v = np.ones(len(t))
    return sphere.prepare_hemisphere(t, p, v, 0.01 * v, "transmission")


@pytest.mark.parametrize("name", list(PATTERNS))
def test_every_triangle_has_an_empty_circumscribed_cap(name):
    hemi = _hemi(*PATTERNS[name])
    tri = hemi.triangulation
    v = tri.vertices
    a, b, c = (v[tri.triangles[:, k]] for k in range(3))
    centre = cross3(b - a, c - a)
    centre /= np.linalg.norm(centre, axis=1)[:, None]
    cap = np.einsum("ij,ij->i", centre, a)           # cos of the cap's angular radius
    # the vertex nearest each cap's centre (by the tree, independent of Qhull) is no nearer than its corners
    _, nearest = tri.tree.query(centre)
    inside = np.einsum("ij,ij->i", centre, v[nearest]) - cap
    assert inside.max() <= 1e-9, f"{int(np.sum(inside > 1e-9))} caps hold a data point"
    # counter-clockwise seen from outside, and each triangle's corners are its own
    assert np.all(det3(a, b, c) > 0)
    assert np.allclose(np.einsum("ij,ij->i", centre, b), cap) and np.allclose(np.einsum("ij,ij->i", centre, c), cap)


def test_cross3_and_det3_agree_with_numpy():
    rng = np.random.default_rng(7)
    a, b, c = rng.normal(size=(3, 1000, 3))
    assert np.allclose(cross3(a, b), np.cross(a, b), rtol=0, atol=1e-14)
    assert np.allclose(det3(a, b, c), np.einsum("ij,ij->i", a, np.cross(b, c)), rtol=0, atol=1e-13)
    assert cross3([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]).tolist() == [0.0, 0.0, 1.0]


def test_the_merges_tree_gives_the_same_triangulation_as_a_fresh_one():
    t, p = PATTERNS["rig sweeps 1 deg x 10 deg"]
    hemi = _hemi(t, p)
    assert hemi.merged.tree is not None and hemi.merged.tree.n == len(hemi.merged.vectors)
    assert hemi.merged.separation_rad == DEFAULT_MERGE_TOL_RAD
    # no merge, no proof of separation: the triangulation checks for itself
    unmerged = sphere.merge_directions(hemi.merged.vectors, np.zeros(len(hemi.merged.vectors)),
                                       np.zeros(len(hemi.merged.vectors)), tol_rad=0.0)
    assert unmerged.tree is None and unmerged.separation_rad == 0.0
    fresh = triangulate_hemisphere(hemi.merged.vectors)
    assert np.array_equal(fresh.triangles, hemi.triangulation.triangles)
    assert np.array_equal(fresh.neighbors, hemi.triangulation.neighbors)
    with pytest.raises(ValueError, match="separated_tree holds 3 points"):
        triangulate_hemisphere(hemi.merged.vectors, separated_tree=sphere.merge_directions(
            hemi.merged.vectors[:3], np.zeros(3), np.zeros(3)).tree)


def test_a_fresh_triangulation_still_refuses_points_closer_than_qhull_resolves():
    v = sphere.to_hemisphere_frame(sphere.unit_vectors_from_angles_deg(*pat.ring_grid(10.0)), "transmission")
    close = np.vstack([v, v[5] + np.array([1e-9, 0.0, 0.0])])
    close[-1] /= np.linalg.norm(close[-1])
    with pytest.raises(ValueError, match="merge repeated directions first"):
        triangulate_hemisphere(close)


def test_voronoi_cells_are_computed_once_and_handed_out_as_copies():
    tri = _hemi(*PATTERNS["ring grid 5 deg (co-circular quads)"]).triangulation
    first = sphere.voronoi_solid_angles_sr(tri, "hemisphere")
    first[:] = -1.0                                   # a caller's change must not reach the cache
    again = sphere.voronoi_solid_angles_sr(tri, "hemisphere")
    assert again.min() > 0 and abs(again.sum() - 2 * np.pi) < 1e-9
    # the data reach the equator all round: the measured region is the hemisphere, the same cells
    assert np.array_equal(sphere.voronoi_solid_angles_sr(tri, "measured"), again)
    # and the cached cells are what a triangulation of the same points computes afresh
    fresh = triangulate_hemisphere(tri.vertices)
    assert np.allclose(sphere.voronoi_solid_angles_sr(fresh, "hemisphere"), again, rtol=0, atol=1e-15)


def test_measured_and_hemisphere_cells_are_kept_apart_when_the_data_stop_short_of_the_equator():
    tri = _hemi(*PATTERNS["fibonacci 5000"]).triangulation      # the outermost points lie above the equator
    hemi_cells = sphere.voronoi_solid_angles_sr(tri, "hemisphere")
    measured = sphere.voronoi_solid_angles_sr(tri, "measured")
    region = float(np.sum(sphere.polygons.triangle_solid_angle_sr(*(tri.vertices[tri.triangles[:, k]]
                                                                      for k in range(3)))))
    assert abs(hemi_cells.sum() - 2 * np.pi) < 1e-9
    assert abs(measured.sum() - region) < 1e-9 and region < 2 * np.pi - 1e-3
    assert np.array_equal(sphere.voronoi_solid_angles_sr(tri, "hemisphere"), hemi_cells)
