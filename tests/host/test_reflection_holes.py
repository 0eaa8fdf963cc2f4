"""The detector's shadow about the lamp as a hole in the reflection hemisphere
(sphere/missing_hole.py) and a specular peak that falls into it
(reduce/shadowed_specular.py), against closed forms, an independent quadrature and the
simulator's Fresnel truth."""
import math

import numpy as np
import pytest
from scipy import integrate

from gonio import sphere
from gonio.brtf import IncidenceBRTF, TauBudget
from gonio.geometry import angles_deg_from_unit_vectors
from gonio.reduce.shadowed_specular import SpecularSeen, with_shadowed_specular
from gonio.scan.retro_shadow import hole_radius_deg, specular_clear, within_deg
from gonio_sim.samples import get_sample
from gonio_sim.samples.base import incidence as sim_incidence


def fibonacci_front(n):
    """n nearly even directions over the front hemisphere, the equator included."""
    k = np.arange(n)
    z = 1.0 - k / (n - 1)
    r = np.sqrt(1.0 - z * z)
    a = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([r * np.cos(a), r * np.sin(a), z], axis=1)


def with_hole(center, radius_deg, f, n=40000):
    x = fibonacci_front(n)
    keep = ~within_deg(x, center, radius_deg)
    theta, phi = angles_deg_from_unit_vectors(x[keep])
    values = f(x[keep])
    inc = IncidenceBRTF(30.0, 0.0, theta, phi, values, np.full(len(values), 1e-4))
    return sphere.integrate_incidence(inc, sides=(sphere.REFLECTION,),
                                      holes={sphere.REFLECTION: (center, radius_deg)})


CENTER = np.array([math.sin(math.radians(30.0)), 0.0, math.cos(math.radians(30.0))])


def test_a_lambertian_hole_is_estimated_exactly_and_named_missing():
    r = 2.5
    rho = with_hole(CENTER, r, lambda x: np.full(len(x), 0.3 / math.pi)).rho
    hole = 0.3 * math.sin(math.radians(r)) ** 2 * math.cos(math.radians(30.0))   # pi sin^2 R cos(theta_c) f
    assert abs(rho.value - 0.3) < 2e-4, rho
    assert abs(rho.missing_estimate - hole) < 0.03 * hole + 1e-5, (rho.missing_estimate, hole)
    assert rho.sigma_missing < 1e-3 * hole + 1e-7         # a flat rim: nothing beyond the interpolation
    assert abs(rho.coverage - (1.0 - hole / 0.3)) < 2e-3


def test_a_sloping_brtf_across_the_hole_against_an_independent_quadrature():
    r = 5.0
    f = lambda x: 0.1 + 0.4 * x[..., 0] + 0.2 * x[..., 1]    # noqa: E731
    rho = with_hole(CENTER, r, f).rho
    # the cap's integral of f cos(alpha) by scipy over polar coordinates about its centre
    e1 = np.array([CENTER[2], 0.0, -CENTER[0]])
    e2 = np.cross(CENTER, e1)

    def integrand(psi, g):
        d = math.cos(g) * CENTER + math.sin(g) * (math.cos(psi) * e1 + math.sin(psi) * e2)
        return f(d) * d[2] * math.sin(g)
    expected, _ = integrate.dblquad(integrand, 0.0, math.radians(r), 0.0, 2 * math.pi)
    assert abs(rho.missing_estimate - expected) < 0.02 * expected, (rho.missing_estimate, expected)
    # the rim spreads: the hole's sigma says so, and covers what a linear BRTF differs from its mean
    assert rho.sigma_missing > 0.0
    assert abs(rho.value - 0.1 * math.pi) < 1e-3            # the x and y terms integrate to zero


def test_the_hole_grows_to_hold_a_specular_peak_that_reaches_into_the_shadow():
    assert not specular_clear(0.0) and not specular_clear(1.0) and specular_clear(2.0)
    assert hole_radius_deg(0.0) == 2.5
    assert hole_radius_deg(1.0) == pytest.approx(3.0)      # 2 theta_in + the kernel's reach
    assert hole_radius_deg(30.0) == 2.5


def budget(value):
    return TauBudget(value, 1e-5, 1e-5, 1e-5)


def specular_weight(sample, theta_in):
    return sum(d.weight for d in sample.deltas(sim_incidence(theta_in)) if d.direction[2] > 0)


@pytest.mark.parametrize("neighbours", [(30.0,), (30.0, 60.0), (10.0, 40.0)])
def test_a_shadowed_specular_peak_is_estimated_from_the_run_within_its_sigma(neighbours):
    glass = get_sample("clear")
    thetas = (0.0,) + neighbours
    seen = [SpecularSeen(t, 0.0, "front", None if t == 0.0 else specular_weight(glass, t)) for t in thetas]
    # rho without the shadowed peak: clear glass has no diffuse reflection
    incs = [IncidenceBRTF(t, 0.0, [30.0], [0.0], [0.0], [0.0], rho=budget(0.0 if t == 0.0 else s.flux),
                          tau=budget(glass.tau_dh(t))) for t, s in zip(thetas, seen)]
    out, warnings = with_shadowed_specular(incs, seen, [hole_radius_deg(t) for t in thetas])
    true = glass.rho_dh(0.0)
    b = out[0].rho
    assert abs(b.value - true) <= b.sigma, (b.value, b.sigma, true)
    assert b.sigma < 0.5 * true                          # an estimate, not a shrug
    assert b.missing_estimate == pytest.approx(b.value)
    assert len(warnings) == 1 and "shadow" in warnings[0] and "theta_in 0 deg" in warnings[0]
    assert out[1:] == incs[1:]


def test_without_a_measured_neighbour_energy_bounds_the_shadowed_peak():
    glass = get_sample("clear")
    seen = [SpecularSeen(0.0, 0.0, "front", None)]
    inc = IncidenceBRTF(0.0, 0.0, [30.0], [0.0], [0.0], [0.0], rho=budget(0.0), tau=budget(glass.tau_dh(0.0)))
    out, warnings = with_shadowed_specular([inc], seen, [2.5])
    b, true = out[0].rho, glass.rho_dh(0.0)
    # rho between 0 and 1 - tau_dh - rho_dh: its middle, sigma half its width
    half = b.sigma_missing
    assert abs(b.value - half) < 1e-4 and abs(b.value + half - (1.0 - glass.tau_dh(0.0))) < 1e-9
    assert abs(b.value - true) <= b.sigma + 1e-12
    assert "energy" in warnings[0]
