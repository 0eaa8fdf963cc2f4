"""The per-triangle cosine-weighted quadrature of the trapezoid rule and the
missing-band estimate's geometry, against exact spherical formulas."""
import numpy as np
import pytest

from . import sphere_patterns as pat
from gonio import sphere
from gonio.sphere import trapezoid as tz
from gonio.sphere.polygons import triangle_cos_moment_sr, triangle_solid_angle_sr


def _triangle(alpha_deg, size_deg):
    a = pat.directions(180 - alpha_deg, 10.0) * [1, 1, -1]
    b = pat.directions(180 - alpha_deg, 10.0 + size_deg) * [1, 1, -1]
    c = pat.directions(180 - alpha_deg - size_deg, 10.0) * [1, 1, -1]
    return a[None], b[None], c[None]


def test_octant_triangle_has_exact_solid_angle_and_projected_solid_angle():
    a, b, c = np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]), np.array([[0, 0, 1.0]])
    assert abs(triangle_solid_angle_sr(a, b, c)[0] - np.pi / 2) < 1e-15
    assert abs(triangle_cos_moment_sr(a, b, c)[0] - np.pi / 4) < 1e-15
    m = tz.triangle_cos_moments_sr(a, b, c)[0]
    assert abs(m.sum() - np.pi / 4) < 1e-15
    assert abs(m[0] - m[1]) < 1e-10 and m[2] > m[0]  # symmetric to the rule's accuracy; the pole vertex weighs most


@pytest.mark.parametrize("size_deg, tol", [(1.0, 1e-9), (5.0, 5e-7), (20.0, 5e-7)])
def test_moments_agree_with_a_4096_fold_subdivision(size_deg, tol):
    a, b, c = _triangle(60.0, size_deg)
    got = tz.triangle_cos_moments_sr(a, b, c)[0]
    st, w = tz._RULES[6]
    ref = tz._moments(a, b, c, tz.det3(a, b, c), st, w)[0]
    assert np.max(np.abs(got - ref)) / ref.sum() < tol


def test_trapezoid_weights_add_up_to_the_projected_solid_angle_of_the_region():
    for alpha_max, expect in ((90.0, np.pi), (60.0, None)):
        t, p = pat.ring_grid(3.0, alpha_max)
        hemi = sphere.prepare_hemisphere(t, p, np.zeros(len(t)), np.zeros(len(t)), "transmission")
        w = sphere.trapezoid_cos_weights_sr(hemi.triangulation)
        v, tr = hemi.triangulation.vertices, hemi.triangulation.triangles
        exact = triangle_cos_moment_sr(v[tr[:, 0]], v[tr[:, 1]], v[tr[:, 2]]).sum()
        assert abs(w.sum() - exact) < 1e-13
        if expect is not None:
            assert abs(w.sum() - expect) < 1e-13
        else:  # chords inside the 60-deg ring: a little under pi sin^2(60)
            assert 0 < np.pi * np.sin(np.radians(60)) ** 2 - w.sum() < 1e-3


@pytest.mark.parametrize("pattern", ["ring to 80", "irregular edge"])
def test_band_estimate_of_a_constant_is_the_unmeasured_projected_solid_angle(pattern):
    if pattern == "ring to 80":
        t, p = pat.ring_grid(2.0, 80.0)
    else:  # random directions with an edge wandering between 70 and 86 deg
        rng = np.random.default_rng(3)
        v = rng.normal(size=(4000, 3))
        v /= np.linalg.norm(v, axis=1)[:, None]
        v[:, 2] = -np.abs(v[:, 2])
        t, p = pat.vectors_to_angles(v)
        keep = 180 - t < 78 + 8 * np.sin(np.radians(3 * p))
        t, p = t[keep], p[keep]
    hemi = sphere.prepare_hemisphere(t, p, np.ones(len(t)), np.zeros(len(t)), "transmission")
    w = sphere.trapezoid_cos_weights_sr(hemi.triangulation)
    band = sphere.estimate_missing_band(hemi.triangulation, hemi.merged.values, w.sum())
    assert band.surrounds_pole and band.detected
    assert abs(band.estimate - (np.pi - w.sum())) < 1e-10
    assert abs(band.weights_sr.sum() - band.estimate) < 1e-12
    assert band.sigma < 1e-12                      # a constant has no trend at the edge


def test_patch_that_does_not_surround_the_pole_gets_a_full_size_uncertainty():
    t, p = pat.cap_around(135.0, 30.0, 10.0, 1.0)   # a patch around alpha = 45 deg
    f = np.full(len(t), 0.2)
    res = sphere.hemisphere_integral(t, p, f, np.zeros(len(t)), "transmission")
    band = res.missing
    assert not band.surrounds_pole and band.model.startswith("patch")
    assert res.budget.coverage < 0.1
    assert abs(band.estimate - 0.2 * band.projected_solid_angle_sr) < 1e-12
    assert band.sigma >= abs(band.estimate)
    # Lambertian 0.2 -> tau = 0.2 pi: the estimate is right and honest about itself
    assert abs(res.budget.value - 0.2 * np.pi) <= res.budget.sigma
