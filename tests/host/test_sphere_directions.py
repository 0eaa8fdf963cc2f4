"""Directions, hemispheres and input checks of gonio.sphere (DESIGN.md 3 conventions)."""
import numpy as np
import pytest

from gonio import sphere
from gonio.sphere import checks


def test_theta_phi_conventions_map_to_the_sample_frame_axes():
    v = sphere.unit_vectors_from_angles_deg([0, 180, 90, 90, 90], [0, 0, 0, 90, 180])
    np.testing.assert_allclose(v, [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, 1, 0], [-1, 0, 0]], atol=1e-15)


def test_angles_round_trip_through_unit_vectors_including_poles_and_seam():
    rng = np.random.default_rng(1)
    t = np.concatenate([rng.uniform(0, 180, 500), [0.0, 180.0, 90.0, 1e-7, 180 - 1e-7]])
    p = np.concatenate([rng.uniform(0, 360, 500), [0.0, 0.0, 359.9999999, 12.0, 300.0]])
    t2, p2 = sphere.angles_deg_from_unit_vectors(sphere.unit_vectors_from_angles_deg(t, p))
    np.testing.assert_allclose(t2, t, atol=1e-10)
    interior = (t > 1e-9) & (t < 180 - 1e-9)
    dphi = (p2 - p + 180) % 360 - 180
    assert np.abs(dphi[interior]).max() < 1e-8
    assert np.all((p2 >= 0) & (p2 < 360))


def test_hemisphere_frame_has_z_equal_abs_cos_theta_and_keeps_phi():
    t = np.array([95.0, 120.0, 179.0, 180.0])
    p = np.array([10.0, 200.0, 300.0, 0.0])
    v = sphere.unit_vectors_from_angles_deg(t, p)
    loc = sphere.to_hemisphere_frame(v, "transmission")
    np.testing.assert_allclose(loc[:, 2], np.abs(np.cos(np.radians(t))), atol=1e-15)
    np.testing.assert_allclose(np.degrees(np.arctan2(loc[:3, 1], loc[:3, 0])) % 360, p[:3], atol=1e-12)
    np.testing.assert_allclose(sphere.from_hemisphere_frame(loc, "transmission"), v, atol=1e-15)


def test_equator_belongs_to_both_hemispheres_and_is_snapped_onto_it():
    v = sphere.unit_vectors_from_angles_deg([90.0, 90.0 + 3e-5, 90.0 - 3e-5, 90 + 1e-3], [0, 45, 90, 0])
    assert sphere.hemisphere_mask(v, "reflection").tolist() == [True, True, True, False]
    assert sphere.hemisphere_mask(v, "transmission").tolist() == [True, True, True, True]
    loc = sphere.to_hemisphere_frame(v[:3], "reflection")
    assert np.all(loc[:, 2] == 0.0)
    np.testing.assert_allclose(np.linalg.norm(loc, axis=1), 1.0, atol=1e-15)
    assert sphere.on_equator_mask(v).tolist() == [True, True, True, False]


def test_vector_from_the_other_hemisphere_is_refused_naming_the_hemisphere():
    v = sphere.unit_vectors_from_angles_deg([10.0], [0.0])
    with pytest.raises(ValueError, match="outside the transmission hemisphere"):
        sphere.to_hemisphere_frame(v, "transmission")


@pytest.mark.parametrize("bad, message", [
    (np.array([[1.0, 0.0, np.nan]]), "not finite"),
    (np.array([[1.0, 0.1, 0.0]]), "norm"),
    (np.array([1.0, 0.0, 0.0]), r"expected \(N, 3\)"),
    (np.zeros((2, 2)), r"expected \(N, 3\)"),
])
def test_bad_vectors_are_refused_with_what_was_expected(bad, message):
    with pytest.raises(ValueError, match=message):
        checks.as_unit_vectors(bad)


def test_theta_outside_0_180_and_unknown_side_are_refused():
    with pytest.raises(ValueError, match=r"outside \[0, 180\]"):
        sphere.unit_vectors_from_angles_deg([181.0], [0.0])
    with pytest.raises(ValueError, match="expected one of"):
        sphere.hemisphere_mask(np.array([[0.0, 0.0, 1.0]]), "front")


def test_negative_or_nan_sigma_is_refused():
    with pytest.raises(ValueError, match="negative"):
        checks.as_sigmas([0.1, -0.01], "sigma", (2,))
    with pytest.raises(ValueError, match="not finite"):
        checks.as_sigmas([0.1, np.nan], "sigma", (2,))
