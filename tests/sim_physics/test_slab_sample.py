"""The simulator's slab sample: its truth (pythonicdisort's node intensities, integrated
along the exit path here) against the host's slab solver, an independent implementation
(closed-form source-function integration), and against its own hemispherical fluxes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gonio.models.slab import SlabSpec, solve_slab
from gonio.models.slab.phase import HenyeyGreenstein
from gonio_sim.samples import get_sample
from gonio_sim.samples.base import incidence, numeric_flux


def _directions(theta_out_deg, phi_rel_rad, up):
    t = np.radians(theta_out_deg)
    z = np.cos(t) if up else -np.cos(t)
    return np.stack([np.sin(t) * np.cos(phi_rel_rad), np.sin(t) * np.sin(phi_rel_rad), z * np.ones_like(t)], -1)


@pytest.mark.parametrize("theta_in", [0.0, 30.0, 60.0])
def test_slab_truth_equals_the_host_solver_off_the_nodes(theta_in):
    omega, tau, g = 0.85, 1.5, 0.55
    sample = get_sample("slab", omega=omega, tau=tau, g=g)
    host = solve_slab(SlabSpec(1.0, omega, tau, HenyeyGreenstein(g), None, 48, False), theta_in)
    x_in = incidence(theta_in, 0.0)
    theta_out = np.array([0.0, 2.0, 13.0, 37.5, 55.0, 71.0, 84.0])
    for dphi in (0.0, 0.9, math.pi):
        for up in (True, False):
            # phi_out = phi_in + pi + dphi (dphi from the beam's travel)
            x_out = _directions(theta_out, math.pi + dphi, up)
            sim = sample.brtf(np.broadcast_to(x_in, x_out.shape), x_out)
            mu = np.cos(np.radians(theta_out)) * (1 if up else -1)
            assert sim == pytest.approx(host.brtf(mu, dphi), rel=5e-4)


def test_slab_fluxes_are_disorts_and_the_integral_of_its_brtf():
    sample = get_sample("slab", omega=0.9, tau=2.0, g=0.6)
    host = solve_slab(SlabSpec(1.0, 0.9, 2.0, HenyeyGreenstein(0.6), None, 48, False), 40.0)
    tau, rho = sample.flux(incidence(40.0, 0.0))
    assert tau == pytest.approx(host.total_transmittance, rel=1e-6)
    assert rho == pytest.approx(host.total_reflectance, rel=1e-6)
    tau_n, rho_n = numeric_flux(sample, incidence(40.0, 0.0), n_mu=48, n_phi=48)
    assert tau_n == pytest.approx(tau, rel=2e-4) and rho_n == pytest.approx(rho, rel=2e-4)


def test_a_conservative_slab_sample_conserves_energy():
    tau, rho = get_sample("slab", omega=1.0, tau=4.0, g=0.3).flux(incidence(25.0, 0.0))
    assert tau + rho == pytest.approx(1.0, abs=1e-6)


def test_slab_sample_refuses_parameters_its_truth_cannot_resolve():
    with pytest.raises(ValueError, match="g"):
        get_sample("slab", g=0.95)
