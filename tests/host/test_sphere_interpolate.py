"""Interpolation on the sphere (linear on spherical Delaunay triangles, smooth Clough-Tocher
in the stereographic plane) and resampling onto theta/phi grids with a support mask."""
import numpy as np
import pytest

from . import sphere_patterns as pat
from gonio import sphere


def _smooth_lobe(theta, phi):
    """A smooth, anisotropic lobe in the transmission hemisphere (crosses the phi seam)."""
    x = pat.directions(theta, phi)
    d = np.array([0.35, -0.05, -np.sqrt(1 - 0.35 ** 2 - 0.05 ** 2)])
    return np.exp(2.5 * (x @ d - 1)) * (1 + 0.3 * x[..., 0])


def _prepared(step, alpha_max=90.0, f=_smooth_lobe):
    t, p = pat.ring_grid(step, alpha_max)
    rot = (p + 0.37 * np.arange(len(p))) % 360  # break the grid's alignment with the query grid
    return sphere.prepare_hemisphere(t, rot, f(t, rot), np.zeros(len(t)), "transmission")


def _queries(alpha_max=80.0, step=1.3):
    a = np.arange(0.0, alpha_max + 1e-9, step)
    p = np.arange(0.0, 360.0, step)
    A, P = np.meshgrid(a, p, indexing="ij")
    return 180.0 - A.ravel(), P.ravel()


def _err(hemi, method):
    tq, pq = _queries()
    loc = sphere.to_hemisphere_frame(sphere.unit_vectors_from_angles_deg(tq, pq), "transmission")
    val = sphere.interpolate(hemi.triangulation, hemi.merged.values, loc, method)
    assert not np.any(np.ma.getmaskarray(val))
    return np.max(np.abs(val - _smooth_lobe(tq, pq)))


@pytest.mark.parametrize("method", ["linear", "smooth"])
def test_interpolation_reproduces_the_data_at_the_nodes(method):
    hemi = _prepared(5.0)
    val = sphere.interpolate(hemi.triangulation, hemi.merged.values, hemi.vectors, method)
    np.testing.assert_allclose(val, hemi.merged.values, rtol=1e-12, atol=1e-14)


def test_linear_interpolation_reproduces_constants_and_stays_within_vertex_values():
    hemi = _prepared(5.0, f=lambda t, p: np.full(np.shape(t), 0.25))
    tq, pq = _queries()
    loc = sphere.to_hemisphere_frame(sphere.unit_vectors_from_angles_deg(tq, pq), "transmission")
    np.testing.assert_allclose(sphere.interpolate(hemi.triangulation, hemi.merged.values, loc), 0.25, rtol=1e-13)
    hemi = _prepared(5.0)
    val = sphere.interpolate(hemi.triangulation, hemi.merged.values, loc)
    assert val.min() >= hemi.merged.values.min() - 1e-15 and val.max() <= hemi.merged.values.max() + 1e-15


def test_linear_error_falls_as_h_squared_and_smooth_faster():
    hs = np.array([4.0, 2.0, 1.0])
    lin = np.array([_err(_prepared(h), "linear") for h in hs])
    smo = np.array([_err(_prepared(h), "smooth") for h in hs])
    order_lin = np.polyfit(np.log(hs), np.log(lin), 1)[0]
    order_smo = np.polyfit(np.log(hs), np.log(smo), 1)[0]
    print("max error linear", lin, "order", order_lin, "smooth", smo, "order", order_smo)
    assert 1.7 < order_lin < 2.3
    assert order_smo > 1.7
    assert np.all(smo < lin / 5)


@pytest.mark.parametrize("method", ["linear", "smooth"])
def test_no_seam_at_phi_0_360_and_one_value_at_the_pole(method):
    hemi = _prepared(3.0)
    grid = sphere.resample_hemispheres([hemi], np.array([180.0, 150.0, 120.0]), np.array([0.0, 360.0, 120.0, 240.0]),
                                       method=method)
    v = grid.values
    assert np.all(grid.supported)
    assert abs(v[1, 0] - v[1, 1]) < 1e-14 and abs(v[2, 0] - v[2, 1]) < 1e-14  # phi = 0 and 360: one direction
    assert np.ptp(v[0]) < 1e-13                          # the pole: one value for every phi
    pole = hemi.merged.values[np.argmax(hemi.vectors[:, 2])]
    assert abs(v[0, 0] - pole) < 1e-12
    # accurate right at the seam, not only away from it
    tq, pq = np.full(4, 130.0), np.array([359.6, 0.4, 180.4, 179.6])
    g = sphere.resample_hemispheres([hemi], np.array([130.0]), pq, method=method)
    err = np.abs(g.values[0] - _smooth_lobe(tq, pq))
    assert err[:2].max() < 3 * err[2:].max() + 1e-4


def test_mask_marks_directions_without_data_and_accepts_the_last_ring():
    hemi = _prepared(2.0, alpha_max=84.0)
    grid = sphere.resample_hemispheres([hemi], 180.0 - np.array([80.0, 84.0, 86.0, 89.0]), np.arange(0, 360, 5.0))
    sup = grid.supported
    assert sup[0].all() and sup[1].all()          # 84 deg: on the chords' small circle, within tolerance
    assert not sup[2].any() and not sup[3].any()  # beyond the data: masked, never extrapolated
    assert np.all(grid.values.data[~sup] == 0.0)


def test_max_edge_masks_a_gap_in_the_data():
    t, p = pat.ring_grid(2.0)
    keep = ~((np.abs(180 - t - 40) < 10) & (np.abs(p - 100) < 15))  # a hole at alpha 40, phi 100
    hemi = sphere.prepare_hemisphere(t[keep], p[keep], _smooth_lobe(t, p)[keep], np.zeros(keep.sum()),
                                     "transmission")
    th, ph = np.array([140.0, 140.0, 150.0]), np.array([100.0, 200.0, 100.0])
    loose = sphere.resample_hemispheres([hemi], th, ph)
    strict = sphere.resample_hemispheres([hemi], th, ph, max_edge_deg=5.0)
    assert loose.supported.all()
    assert not strict.supported[0, 0] and strict.supported[0, 1] and strict.supported[2, 2]


def test_grid_uses_each_hemisphere_for_its_side_and_averages_on_the_equator():
    tt, pt = pat.ring_grid(5.0)
    tr, pr = pat.ring_grid(5.0, side="reflection")
    t, p = np.concatenate([tt, tr]), np.concatenate([pt, pr])
    f = np.where(t > 90, 2.0, np.where(t < 90, 1.0, 1.5))
    grid = sphere.resample_to_grid(t, p, f, np.array([0.0, 45.0, 84.0, 90.0, 96.0, 135.0, 180.0]),
                                   np.arange(0, 360, 10.0))
    rows = grid.values
    np.testing.assert_allclose(rows[:3], 1.0, rtol=1e-12)    # reflection side, no leak across
    np.testing.assert_allclose(rows[4:], 2.0, rtol=1e-12)    # transmission side
    np.testing.assert_allclose(rows[3], 1.5, rtol=1e-12)     # equator: the (shared) equator data
    only_t = sphere.resample_to_grid(tt[tt > 90], pt[tt > 90], np.ones(np.sum(tt > 90)), np.array([45.0, 135.0]),
                                     np.array([0.0]))
    assert only_t.supported.tolist() == [[False], [True]]


def test_sigma_can_be_resampled_like_the_values():
    hemi = sphere.prepare_hemisphere(*pat.ring_grid(5.0), np.ones(1297), np.full(1297, 0.03), "transmission")
    g = sphere.resample_hemispheres([hemi], np.array([150.0]), np.array([10.0]), quantity="sigma")
    assert abs(g.values[0, 0] - 0.03) < 1e-15


def test_interpolation_refuses_bad_input():
    hemi = _prepared(10.0)
    tri = hemi.triangulation
    with pytest.raises(ValueError, match="expected one of"):
        sphere.interpolate(tri, hemi.merged.values, hemi.vectors, "cubic")
    with pytest.raises(ValueError, match="values has shape"):
        sphere.interpolate(tri, hemi.merged.values[:-1], hemi.vectors)
    with pytest.raises(ValueError, match="norm"):
        sphere.interpolate(tri, hemi.merged.values, 2 * hemi.vectors)
    with pytest.raises(ValueError, match="quantity"):
        sphere.resample_hemispheres([hemi], [90.0], [0.0], quantity="brtf")
    with pytest.raises(ValueError, match="Hemisphere objects"):
        sphere.resample_hemispheres([tri], [90.0], [0.0])
    with pytest.raises(ValueError, match="not finite"):
        sphere.resample_hemispheres([hemi], [np.nan], [0.0])


def test_point_location_agrees_with_a_brute_force_search():
    rng = np.random.default_rng(8)
    v = rng.normal(size=(3000, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    v[:, 2] = np.abs(v[:, 2])
    tri = sphere.triangulate_hemisphere(v)
    q = rng.normal(size=(500, 3))
    q /= np.linalg.norm(q, axis=1)[:, None]
    q[:, 2] = np.abs(q[:, 2])
    found, bary = sphere.locate_directions(tri, q, boundary_tol_rad=0.0)
    a, b, c = (tri.vertices[tri.triangles[:, k]] for k in range(3))
    for i in range(len(q)):
        s = np.stack([np.einsum("k,mk->m", q[i], np.cross(b, c)), np.einsum("k,mk->m", q[i], np.cross(c, a)),
                      np.einsum("k,mk->m", q[i], np.cross(a, b))], axis=1)
        inside = np.flatnonzero(np.all(s >= -1e-14, axis=1))
        if found[i] < 0:
            assert len(inside) == 0
        else:
            assert found[i] in inside
            np.testing.assert_allclose(bary[i].sum(), 1.0, rtol=1e-14)
            x = bary[i] @ tri.vertices[tri.triangles[found[i]]]
            assert np.linalg.norm(np.cross(x, q[i])) < 1e-12 * np.linalg.norm(x)  # on the query's ray
    assert np.sum(found < 0) > 0  # random directions near the equator fall outside the data's hull
