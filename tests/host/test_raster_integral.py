"""The raster rule shared by the reference beam and the peak block
(reduce/reference.raster_integral) and the quadratic rule's exclusion of such a raster
(sphere/quadratic.quadratic_correction): facts of the trapezoid rule on a smooth beam."""
import types

import numpy as np
import pytest

from gonio.reduce.reference import raster_integral
from gonio.sphere import prepare_hemisphere
from gonio.sphere.quadratic import quadratic_correction

S = 0.15   # deg, the beam's Gaussian sigma


def beam(az, el):
    du = np.mod(np.asarray(az) - 180.0 + 180.0, 360.0) - 180.0
    return np.exp(-0.5 * (du**2 + np.asarray(el) ** 2) / S**2)


def line(az, half=1.5, step=0.0025):
    e = np.arange(-half, half + 1e-9, step)
    a = np.full(e.shape, float(az))
    return types.SimpleNamespace(angles_deg={3: a, 4: e}, usable=np.ones(e.size, bool),
                                 current_a=beam(a, e), sigma_dark_a=np.zeros(e.size))


def raster(spacing, half=1.5, wrap=False):
    u = np.arange(-half, half + 1e-9, spacing)
    az = 180.0 + u
    if wrap:    # the lines beyond 180 as the axis reaches them from the other side
        az = np.where(az > 180.0, az - 360.0, az)
    return [line(a, half) for a in az]


def test_an_even_raster_integrates_a_smooth_beam_far_better_than_h_squared():
    exact = 2 * np.pi * np.radians(S) ** 2       # the Gaussian over the plane, cos(e) ~ 1 - 3e-6
    value, noise, halves = raster_integral(raster(0.1))
    assert value == pytest.approx(exact, rel=1e-5)
    assert noise == 0.0
    # the halves (0.2 deg = 1.3 sigma apart) still agree to 1e-4; an h^2 rule would be 5e-2 off
    assert halves / value < 1e-4
    coarse, _, coarse_halves = raster_integral(raster(0.3))
    assert abs(coarse / exact - 1) > 1e-4 and coarse_halves / coarse > 1e-3   # too coarse: it says so


def test_a_raster_across_the_azimuth_seam_is_one_raster():
    assert raster_integral(raster(0.1, wrap=True))[0] == pytest.approx(raster_integral(raster(0.1))[0], rel=1e-12)


def test_the_quadratic_rule_leaves_out_the_triangles_of_an_excluded_region():
    rng = np.random.default_rng(3)
    th = 180.0 - np.degrees(np.arccos(rng.uniform(0.05, 1.0, 3000)))
    ph = rng.uniform(0.0, 360.0, 3000)
    f = np.cos(np.radians(180.0 - th)) ** 8
    hemi = prepare_hemisphere(th, ph, f, np.zeros_like(f), "transmission")
    tri = hemi.require_triangulation()
    v = hemi.merged.values
    whole = quadratic_correction(tri, v)
    assert quadratic_correction(tri, v, exclude=np.zeros(len(v), bool)) == whole
    assert quadratic_correction(tri, v, exclude=np.ones(len(v), bool)) == 0.0
    cap = tri.vertices[:, 2] > np.cos(np.radians(20.0))           # within 20 deg of the hemisphere's pole
    part = quadratic_correction(tri, v, exclude=cap)
    assert part != whole
    # a constant has no curvature anywhere: nothing to leave out
    ones = np.ones_like(v)
    assert abs(quadratic_correction(tri, ones, exclude=cap)) < 1e-12
    with pytest.raises(ValueError, match="one flag per vertex"):
        quadratic_correction(tri, v, exclude=np.zeros(3, bool))
