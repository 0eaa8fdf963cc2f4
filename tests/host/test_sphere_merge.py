"""Merging of repeated and nearly repeated directions (inverse-variance weighted)."""
import numpy as np
import pytest

from gonio import sphere


def _dirs(n, seed=0):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1)[:, None]


def _rotate_by(v, angle_rad, seed=1):
    """v turned by angle_rad about a random axis perpendicular to it."""
    rng = np.random.default_rng(seed)
    axis = np.cross(v, rng.normal(size=v.shape))
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    return np.cos(angle_rad) * v + np.sin(angle_rad) * np.cross(axis, v)


def test_directions_1e7_rad_apart_merge_into_the_inverse_variance_mean():
    v = _dirs(50)
    w = _rotate_by(v, 1e-7)
    vals = np.concatenate([np.full(50, 1.0), np.full(50, 2.0)])
    sig = np.concatenate([np.full(50, 0.1), np.full(50, 0.2)])
    m = sphere.merge_directions(np.vstack([v, w]), vals, sig)
    assert len(m.vectors) == 50 and m.n_merged_away == 50
    # weights 1/0.01 and 1/0.04: mean (100 * 1 + 25 * 2) / 125 = 1.2, sigma 1/sqrt(125)
    np.testing.assert_allclose(m.values, 1.2, rtol=1e-14)
    np.testing.assert_allclose(m.sigmas, 1 / np.sqrt(125.0), rtol=1e-14)
    assert np.all(m.counts == 2)
    np.testing.assert_allclose(m.chi2, 100 * 0.2 ** 2 + 25 * 0.8 ** 2, rtol=1e-12)
    np.testing.assert_array_equal(m.inverse[:50], m.inverse[50:])


def test_directions_farther_apart_than_the_tolerance_stay_separate():
    v = _dirs(40)
    w = _rotate_by(v, 1e-5)
    m = sphere.merge_directions(np.vstack([v, w]), np.ones(80), np.ones(80))
    assert len(m.vectors) == 80 and m.n_merged_away == 0


def test_exact_repeats_and_chains_merge_and_nothing_is_dropped():
    base = _dirs(5)
    chain = np.vstack([_rotate_by(base[:1], k * 0.8e-6, seed=3) for k in range(4)])  # each 0.8e-6 from the next
    v = np.vstack([base, base, chain])
    vals = np.arange(len(v), dtype=float)
    m = sphere.merge_directions(v, vals, np.ones(len(v)))
    assert m.counts.sum() == len(v)
    assert len(m.vectors) == 5
    # every input maps to a merged point at (nearly) its own direction
    assert np.max(np.linalg.norm(m.vectors[m.inverse] - v, axis=1)) < 3e-6
    # equal sigmas: plain means of the groups
    for g in range(len(m.vectors)):
        np.testing.assert_allclose(m.values[g], vals[m.inverse == g].mean(), rtol=1e-13)


def test_a_point_with_zero_sigma_is_exact_and_dominates_its_group():
    v = _dirs(1)
    m = sphere.merge_directions(np.vstack([v, _rotate_by(v, 1e-7)]), [3.0, 5.0], [0.0, 0.1])
    assert m.values.tolist() == [3.0] and m.sigmas.tolist() == [0.0]


def test_merge_refuses_negative_sigma_nan_values_and_wrong_shapes():
    v = _dirs(3)
    with pytest.raises(ValueError, match="negative"):
        sphere.merge_directions(v, [1, 2, 3], [0.1, -0.1, 0.1])
    with pytest.raises(ValueError, match="not finite"):
        sphere.merge_directions(v, [1, np.nan, 3], [0.1, 0.1, 0.1])
    with pytest.raises(ValueError, match=r"expected \(3,\)"):
        sphere.merge_directions(v, [1, 2], [0.1, 0.1])


def test_merge_refuses_a_tolerance_beyond_pi():
    v = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"tol_rad = 7 rad: expected 0..pi"):
        sphere.merge_directions(v, np.zeros(2), np.zeros(2), tol_rad=7.0)
