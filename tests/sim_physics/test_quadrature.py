"""Quadrature rules and the beam kernel against closed forms and independent methods."""
import math

import numpy as np
import pytest
from scipy import integrate, special, stats

from gonio_sim.beam import Beam, lens_area
from gonio_sim.quadrature import disk_rule, gauss_rule, hemisphere_rule, polar_disk_rule


def moments(nodes, weights, px, py):
    return float(np.sum(weights * nodes[:, 0] ** px * nodes[:, 1] ** py))


@pytest.mark.parametrize("px,py", [(0, 0), (1, 0), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (4, 0), (2, 2), (0, 4),
                                   (3, 1), (5, 0), (3, 2), (1, 4)])
def test_disk_rule_has_the_moments_of_the_uniform_disk_to_degree_5(px, py):
    r = 0.7
    n, w = disk_rule(r)
    # exact moments of the uniform disk: polar integral of r^(px+py) cos^px sin^py
    ang = integrate.quad(lambda t: math.cos(t) ** px * math.sin(t) ** py, 0, 2 * math.pi)[0]
    exact = ang * r ** (px + py) / (px + py + 2) / math.pi
    assert moments(n, w, px, py) == pytest.approx(exact, abs=1e-15)


@pytest.mark.parametrize("px,py", [(0, 0), (2, 0), (1, 1), (4, 0), (2, 2), (3, 1), (5, 0), (3, 2)])
def test_gauss_rule_has_the_moments_of_the_normal_distribution_to_degree_5(px, py):
    s = 1.3
    n, w = gauss_rule(s)
    def m1(p):
        return 0.0 if p % 2 else s**p * float(special.factorial2(p - 1)) if p else 1.0
    assert moments(n, w, px, py) == pytest.approx(m1(px) * m1(py), abs=1e-12)


def test_polar_disk_rule_integrates_a_smooth_function_exactly_enough():
    n, w = polar_disk_rule(1.0, 12, 32)
    f = np.exp(n[:, 0]) * np.cos(n[:, 1])
    exact = integrate.dblquad(lambda r, t: math.exp(r * math.cos(t)) * math.cos(r * math.sin(t)) * r,
                              0, 2 * math.pi, 0, 1)[0] / math.pi
    assert float(np.sum(w * f)) == pytest.approx(exact, rel=1e-12)


def test_hemisphere_rule_sums_to_2pi_and_integrates_cosine_to_pi():
    d, w = hemisphere_rule(64, 128)
    assert w.sum() == pytest.approx(2 * math.pi, rel=1e-13)
    assert np.sum(w * np.abs(d[:, 2])) == pytest.approx(math.pi, rel=1e-13)
    assert np.all(d[:, 2] < 0)


def test_lens_area_limits_and_a_known_value():
    assert lens_area(np.array([0.0]), 1.0, 0.5)[0] == pytest.approx(math.pi * 0.25)
    assert lens_area(np.array([1.6]), 1.0, 0.5)[0] == 0.0
    # two unit circles one radius apart: 2 pi/3 - sqrt(3)/2
    assert lens_area(np.array([1.0]), 1.0, 1.0)[0] == pytest.approx(2 * math.pi / 3 - math.sqrt(3) / 2, rel=1e-13)


def hankel_kernel(beam: Beam, rho: np.ndarray) -> np.ndarray:
    """The module docstring's form, computed independently: Hankel transform of the
    product of the two disks' and the Gaussian's transforms."""
    rs, rd, sg = beam.source_radius_rad, beam.aperture_rad, beam.sigma_g_rad
    k = np.linspace(1e-9, math.sqrt(90.0) / sg, 20001)
    f = (2 * special.j1(k * rs) / (k * rs)) * (2 * special.j1(k * rd) / (k * rd)) * np.exp(-0.5 * (sg * k) ** 2) * k
    return np.array([integrate.trapezoid(f * special.j0(k * r), k) for r in rho]) / (2 * math.pi)


def rice_kernel(beam: Beam, rho: float) -> float:
    """Average over the source disk of the Gaussian's mass in the aperture (Rice CDF)."""
    n, w = polar_disk_rule(beam.source_radius_rad, 60, 128)
    mu = np.hypot(rho + n[:, 0], n[:, 1])
    sg, r = beam.sigma_g_rad, beam.aperture_rad
    p = stats.ncx2.cdf((r / sg) ** 2, 2, (mu / sg) ** 2)
    return float(np.sum(w * p)) / beam.detector_solid_angle_sr


@pytest.mark.parametrize("diameter_mm", [5.0, 10.0, 25.0])
def test_beam_kernel_agrees_with_its_hankel_transform_and_with_the_rice_average(diameter_mm):
    beam = Beam(diameter_m=diameter_mm * 1e-3)
    rho = np.array([0.0, 1e-3, 3e-3, 5e-3, 7e-3, 9e-3, 12e-3])
    b = beam.kernel(rho)
    peak = b[0]
    assert np.max(np.abs(b - hankel_kernel(beam, rho))) < 5e-6 * peak
    assert np.max(np.abs(b - [rice_kernel(beam, r) for r in rho])) < 5e-6 * peak


@pytest.mark.parametrize("diameter_mm", [5.0, 25.0])
def test_beam_kernel_has_unit_integral(diameter_mm):
    beam = Beam(diameter_m=diameter_mm * 1e-3)
    rho = np.linspace(0, beam.reach_rad * 1.2, 20001)
    assert integrate.trapezoid(beam.kernel(rho) * 2 * math.pi * rho, rho) == pytest.approx(1.0, abs=1e-5)


def test_beam_source_solid_angle_is_within_the_dissertations_bound():
    beam = Beam()
    assert beam.source_solid_angle_sr <= 7e-5
    assert math.degrees(2 * beam.source_radius_rad) == pytest.approx(0.458, abs=0.01)
    assert math.degrees(2 * beam.aperture_rad) == pytest.approx(0.5157, abs=1e-3)


def test_edge_spread_is_the_kernel_mass_on_one_side_of_a_straight_edge():
    beam = Beam(diameter_m=0.01)
    reach = beam.reach_rad
    v = np.linspace(-reach, reach, 1601)
    for x in (-6e-3, -2e-3, 0.0, 1.5e-3, 4e-3):
        u = np.linspace(-reach, x, 1601)
        b = beam.kernel(np.hypot(u[:, None], v[None, :]))
        mass = integrate.trapezoid(integrate.trapezoid(b, v, axis=1), u)
        assert float(beam.edge_spread(x)) == pytest.approx(mass, abs=2e-5)
    assert float(beam.edge_spread(0.0)) == pytest.approx(0.5, abs=1e-9)
    assert float(beam.edge_spread(-reach)) == 0.0 and float(beam.edge_spread(reach)) == 1.0
