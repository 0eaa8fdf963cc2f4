"""Adaptive octahedron discretisation: the stated error holds on independent directions
(interpolated over the directions' own Delaunay triangulation), with far fewer
directions than a uniform subdivision of the same accuracy."""
import numpy as np
import pytest

from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models import make_model
from gonio.models.adaptive import (achieved_error, adapt, error_curve, interpolate, tensor_tree_depth,
                                   tensor_tree_depth_needed, uniform)

X_IN = unit_vectors_from_angles_deg(30.0, 0.0)
COSGAUSS_30 = [0.01, 0.16, 0.567, 0.0567, 1.333, 0.054]


def cosgauss(d):
    return make_model("cosgauss").brtf(COSGAUSS_30, X_IN, d)


def narrow_lobe(d):
    return make_model("gauss").brtf([1.0, 2.0, 0.0], X_IN, d) + 0.01


@pytest.mark.parametrize("tolerance", [0.05, 0.02, 0.01])
def test_cosgauss_within_the_stated_error_and_cheaper_than_uniform(tolerance):
    disc = adapt(cosgauss, "transmission", tolerance)
    err = achieved_error(disc, cosgauss)
    print(f"cosgauss tol {tolerance}: {disc.n_directions} directions, max {err['max_rel']:.4f}, rms {err['rms_rel']:.5f}")
    assert err["max_rel"] <= 1.05 * tolerance
    # the uniform subdivision that reaches the same error needs more directions
    for level in range(2, 8):
        u = uniform(cosgauss, "transmission", level)
        if achieved_error(u, cosgauss)["max_rel"] <= err["max_rel"]:
            break
    assert u.n_directions > 2 * disc.n_directions


def test_a_two_degree_lobe_is_found_through_its_axis_and_resolved():
    axis = -X_IN
    disc = adapt(narrow_lobe, "transmission", 0.02, peak_directions=axis)
    err = achieved_error(disc, narrow_lobe, extra_test=axis)
    print(f"2-deg lobe: {disc.n_directions} directions, max {err['max_rel']:.4f}")
    assert err["max_rel"] <= 0.021
    u = uniform(narrow_lobe, "transmission", 7, peak_directions=axis)
    assert achieved_error(u, narrow_lobe, extra_test=axis)["max_rel"] > err["max_rel"]
    assert u.n_directions > 50 * disc.n_directions
    # the fine directions gather around the lobe, not along the octahedron's edges
    theta, _ = disc.angles_deg()
    near = np.degrees(np.arccos(np.clip(disc.directions @ axis, -1, 1))) < 10.0
    assert near.sum() > 0.5 * disc.n_directions
    assert tensor_tree_depth(disc) == 7


def test_refinement_front_has_no_octahedral_corners():
    # a lobe at the normal is rotationally symmetric: the radius of the refined region may
    # not depend on the azimuth the way an octahedron's square outline would
    x_in = unit_vectors_from_angles_deg(0.0, 0.0)
    f = lambda d: make_model("gauss").brtf([1.0, 8.0, 0.0], x_in, d)
    disc = adapt(f, "transmission", 0.01)
    fine = disc.levels == disc.levels.max()
    centres = disc.directions[disc.triangles[fine]].mean(axis=1)
    theta = np.degrees(np.arccos(np.clip(-centres[:, 2] / np.linalg.norm(centres, axis=1), -1, 1)))
    phi = np.degrees(np.arctan2(centres[:, 1], centres[:, 0])) % 360
    reach = [theta[(phi >= a) & (phi < a + 22.5)].max() for a in np.arange(0, 360, 22.5)]
    assert max(reach) / min(reach) < 1.25, reach    # without the neighbour rules: 1.38


def test_equator_vertices_carry_the_limit_from_inside_the_hemisphere():
    disc = adapt(cosgauss, "transmission", 0.05)
    on_equator = np.abs(disc.directions[:, 2]) < 1e-6
    assert on_equator.sum() >= 4
    assert np.all(disc.values[on_equator] > 0.0)     # the model is 0 outside, a1 > 0 at the limit


def test_interpolation_returns_the_values_at_the_directions_themselves():
    disc = adapt(cosgauss, "transmission", 0.05)
    got = interpolate(disc.directions, disc.values, "transmission", disc.directions)
    assert np.allclose(got, disc.values, rtol=1e-9, atol=1e-12)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="tolerance"):
        adapt(cosgauss, "transmission", 0.0)
    with pytest.raises(ValueError, match="side"):
        adapt(cosgauss, "sideways", 0.01)


def test_error_curve_falls_as_directions_grow_and_keeps_each_stated_tolerance():
    tolerances = (0.1, 0.05, 0.02, 0.01)
    curve = error_curve(cosgauss, "transmission", tolerances=tolerances, uniform_levels=(2, 3, 4, 5, 6))
    rows = curve["adaptive"]
    print("tolerance  directions  max_rel  rms_rel  depth(needed)")
    for r in rows:
        print(f"{r['tolerance']:8g}  {r['n_directions']:9d}  {r['max_rel']:.4f}  {r['rms_rel']:.5f}  "
              f"{r['tensor_tree_depth']}({r['tensor_tree_depth_needed']})")
    assert [r["tolerance"] for r in rows] == list(tolerances)
    n = [r["n_directions"] for r in rows]
    assert all(a < b for a, b in zip(n, n[1:])), n
    err = [r["max_rel"] for r in rows]
    assert all(a > b for a, b in zip(err, err[1:])), err
    assert all(r["rms_rel"] < r["max_rel"] for r in rows)
    # the stated error holds on independent directions, interpolated over their own
    # Delaunay triangulation rather than the subdivision's triangles: 5 % leeway for that
    assert all(r["max_rel"] <= 1.05 * r["tolerance"] for r in rows), err
    depth = [r["tensor_tree_depth"] for r in rows]
    assert depth == sorted(depth)
    assert all(r["tensor_tree_depth"] == min(7, max(3, r["tensor_tree_depth_needed"])) for r in rows)
    u = curve["uniform"]
    assert all(a["n_directions"] < b["n_directions"] and a["max_rel"] > b["max_rel"] for a, b in zip(u, u[1:]))


def test_depth_beyond_the_cap_is_visible():
    axis = -X_IN
    disc = adapt(narrow_lobe, "transmission", 0.02, peak_directions=axis)
    assert tensor_tree_depth_needed(disc) > 7 and tensor_tree_depth(disc) == 7
