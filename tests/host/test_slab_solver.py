"""The slab solver (gonio.models.slab) against independent solvers and physical facts:
pythonicdisort (DISORT in Python) at the quadrature angles, iadpython (adding-doubling)
for total reflectance and transmittance with index mismatch and glass panes, closed-form
single scattering off the nodes, energy conservation at albedo 1, reciprocity."""
from __future__ import annotations

import numpy as np
import pytest
from PythonicDISORT import pydisort
import iadpython

from gonio.models.slab import SlabSpec, solve_slab
from gonio.models.slab.discrete_ordinates import ModeSolution
from gonio.models.slab.phase import (AerogelMixture, HenyeyGreenstein, Isotropic, Rayleigh, Tabulated,
                                     TwoTermHG, evaluate_moments)
from gonio.models.slab.solver import SlabSolution
from gonio.models.slab.source_function import face_intensities

DISORT_CASES = {
    "isotropic": (0.9, 1.0, Isotropic(), False),
    "hg_0.9_delta_m": (0.9, 2.0, HenyeyGreenstein(0.9), True),
    "omega_0.9999": (0.9999, 5.0, HenyeyGreenstein(0.5), True),
    "thick_T50": (0.99, 50.0, HenyeyGreenstein(0.7), True),
    "rayleigh": (0.8, 0.5, Rayleigh(), False),
}


@pytest.mark.parametrize("case", sorted(DISORT_CASES))
def test_intensity_at_the_nodes_equals_pythonicdisort(case):
    omega, tau, phase, delta_m = DISORT_CASES[case]
    n_streams, theta_in = 16, 30.0
    mu0 = np.cos(np.radians(theta_in))
    chi = phase.moments(n_streams + 8)
    mu, _, _, _, u = pydisort(tau, omega, n_streams, chi[None, :], mu0, 1.0, 0.0, NLeg=n_streams,
                              f_arr=chi[n_streams] if delta_m else 0.0)
    phis = np.array([0.0, 1.0, 2.5])
    sol = solve_slab(SlabSpec(1.0, omega, tau, phase, None, n_streams, delta_m), theta_in)
    half = n_streams // 2
    # BRTF = I / (mu0 I0); DISORT's phi is the azimuth from the beam's travel, as ours
    top = np.array([sol.brtf(mu[:half], p) * mu0 for p in phis]).T
    bottom = np.array([sol.brtf(mu[half:], p) * mu0 for p in phis]).T
    ref_top, ref_bottom = u(0.0, phis)[:half], u(tau, phis)[half:]
    assert np.max(np.abs(top - ref_top)) < 1e-8 * np.max(ref_top)
    assert np.max(np.abs(bottom - ref_bottom)) < 1e-8 * np.max(ref_bottom)


IAD_CASES = {
    "n1.4_hg0.5": (0.9, 2.0, 0.5, 1.4, None),
    "n1.4_glass": (0.9, 2.0, 0.5, 1.4, 1.5),
    "n1.33_omega0.9999_hg0.9": (0.9999, 5.0, 0.9, 1.33, None),
    "aerogel_like_T50_glass": (0.99, 50.0, 0.7, 1.388, 1.5),
    "matched_glass_isotropic": (0.9, 1.0, 0.0, 1.0, 1.5),
}


@pytest.mark.parametrize("case", sorted(IAD_CASES))
def test_total_reflectance_and_transmittance_equal_adding_doubling(case):
    omega, tau, g, n, pane = IAD_CASES[case]
    glass = pane or 1.0
    ur1, ut1, _, _ = iadpython.Sample(a=omega, b=tau, g=g, d=1, n=n, n_above=glass, n_below=glass,
                                      quad_pts=32).rt()
    sol = solve_slab(SlabSpec(n, omega, tau, HenyeyGreenstein(g), pane, 32, True, "unpolarised"), 0.0)
    # both are discretisations of the same equation: 32 streams agree to 0.2 % (docs/models.md)
    assert sol.total_reflectance == pytest.approx(ur1, rel=2e-3)
    assert sol.total_transmittance == pytest.approx(ut1, rel=2e-3)


@pytest.mark.parametrize("pane", [None, 1.5])
@pytest.mark.parametrize("theta_in", [0.0, 40.0, 75.0])
def test_albedo_one_with_matched_index_conserves_energy(theta_in, pane):
    sol = solve_slab(SlabSpec(1.0, 1.0, 3.0, HenyeyGreenstein(0.8), pane, 16), theta_in)
    assert sol.total_reflectance + sol.total_transmittance == pytest.approx(1.0, abs=1e-5)


def test_albedo_one_with_index_mismatch_loses_no_light_as_streams_grow():
    # light trapped by total internal reflection must come out in the end
    losses = [1.0 - sum((s.total_reflectance, s.total_transmittance))
              for s in (solve_slab(SlabSpec(1.4, 1.0, 2.0, HenyeyGreenstein(0.7), None, n), 30.0)
                        for n in (16, 32))]
    assert abs(losses[0]) < 5e-3 and abs(losses[1]) < 1e-3


def test_thin_slab_off_node_brtf_is_single_scattering():
    """For tau << 1 the BRTF is omega p(Theta) / (4 pi) over a path factor, at any angle."""
    omega, tau, g, theta_in = 0.6, 1e-4, 0.3, 35.0
    phase = HenyeyGreenstein(g)
    sol = solve_slab(SlabSpec(1.0, omega, tau, phase, None, 32, False), theta_in)
    mu0 = np.cos(np.radians(theta_in))
    theta_out = np.radians(np.array([3.0, 17.0, 44.4, 61.0, 83.0]))
    for dphi in (0.0, 0.7, np.pi):
        for sign in (1.0, -1.0):
            mu = sign * np.cos(theta_out)
            cos_scatter = -mu0 * mu + np.sqrt(1 - mu0 ** 2) * np.sin(theta_out) * np.cos(dphi)
            if sign < 0:
                cos_scatter = mu0 * np.abs(mu) + np.sqrt(1 - mu0 ** 2) * np.sin(theta_out) * np.cos(dphi)
            # optically thin: path length tau/mu0 in, escape free; first order in tau
            expected = omega * phase.value(cos_scatter) / (4 * np.pi) * tau / (mu0 * np.abs(mu))
            got = sol.brtf(mu, dphi)
            assert got == pytest.approx(expected, rel=2e-3)


def test_reflection_obeys_reciprocity_with_fresnel_faces_and_panes():
    spec = SlabSpec(1.388, 0.9, 3.0, HenyeyGreenstein(0.6), 1.5, 32)
    for a, b in ((10.0, 50.0), (25.0, 70.0)):
        forward = solve_slab(spec, a).brtf(np.cos(np.radians(b)), 0.8)
        backward = solve_slab(spec, b).brtf(np.cos(np.radians(a)), 0.8)
        assert forward == pytest.approx(backward, rel=5e-3)


def test_source_function_at_the_nodes_reproduces_the_discrete_ordinates():
    sol = SlabSolution(SlabSpec(1.3, 0.95, 2.0, HenyeyGreenstein(0.6), 1.5, 16), 40.0)
    for mode in sol.modes[:4]:
        assert isinstance(mode, ModeSolution)
        top, bottom = face_intensities(mode, mode.mu, sol.spec.face_r(mode.mu))
        up0, _ = mode.node_intensity(0.0)
        _, down_t = mode.node_intensity(mode.tau)
        scale = max(np.max(np.abs(up0)), 1e-30)
        assert np.max(np.abs(top - up0)) < 1e-9 * scale
        assert np.max(np.abs(bottom - down_t)) < 1e-9 * max(np.max(np.abs(down_t)), 1e-30)


def test_projected_moments_of_a_tabulated_hg_are_powers_of_g():
    theta = np.linspace(0.0, 180.0, 20001)
    hg = HenyeyGreenstein(0.6)
    chi = Tabulated(theta, hg.value(np.cos(np.radians(theta)))).moments(12)
    assert chi == pytest.approx(0.6 ** np.arange(13), abs=2e-4)


def test_aerogel_mixture_is_normalised_and_its_series_converges_to_it():
    phase = AerogelMixture(1.388, 0.7)
    chi = phase.moments(60)
    assert chi[0] == 1.0
    c = np.cos(np.radians([20.0, 60.0, 120.0, 170.0]))
    assert evaluate_moments(chi, c) == pytest.approx(phase.value(c), rel=1e-3)
    # the mixture at f_g = 0 is pure Rayleigh: chi_2 = 1/10
    assert AerogelMixture(1.388, 0.0).moments(4) == pytest.approx([1, 0, 0.1, 0, 0], abs=1e-12)


def test_two_term_hg_moments_mix_the_lobes():
    assert TwoTermHG(0.7, 0.8, -0.3).moments(3) == pytest.approx(
        0.7 * 0.8 ** np.arange(4) + 0.3 * (-0.3) ** np.arange(4))


@pytest.mark.parametrize("kwargs, words", [
    (dict(n=0.9), "index n"), (dict(omega=1.2), "albedo"), (dict(tau=-1.0), "optical thickness"),
    (dict(n_streams=7), "even"), (dict(pane_rule="coherent"), "pane_rule"),
])
def test_bad_slab_parameters_are_refused_with_what_was_expected(kwargs, words):
    base = dict(n=1.2, omega=0.9, tau=1.0, phase=Isotropic())
    with pytest.raises(ValueError, match=words):
        SlabSpec(**{**base, **kwargs})


def test_aerogel_mixture_refuses_negative_phase_functions():
    with pytest.raises(ValueError, match="negative"):
        AerogelMixture(1.388, 5.0)
