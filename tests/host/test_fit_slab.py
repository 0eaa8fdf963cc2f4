"""The slab fit (gonio.fit.slab_fit) on synthetic measurements from an independent solver:
pythonicdisort's BRTF at its quadrature angles for theta_in 0, 30, 60 deg, with Gaussian
noise of 1 % plus a floor, must give back the parameters within their sigmas; a parameter
the data cannot fix is reported as undetermined, not as a number."""
from __future__ import annotations

import numpy as np
import pytest
from PythonicDISORT import pydisort

from gonio.fit.slab_fit import SlabData, fit_slab, is_slab_model
from gonio.models.slab.parameterisation import parse_slab_model

THETAS = (0.0, 30.0, 60.0)
N_STREAMS = 16


def disort_incidence(theta_in, omega, tau, g, rng, floor=1e-4):
    mu0 = np.cos(np.radians(theta_in))
    chi = g ** np.arange(N_STREAMS + 1)
    mu, _, _, _, u = pydisort(tau, omega, N_STREAMS, chi[None, :], mu0, 1.0, 0.0, NLeg=N_STREAMS,
                              f_arr=chi[N_STREAMS])
    phis = np.radians(np.arange(0.0, 360.0, 30.0))
    half = N_STREAMS // 2
    top, bottom = u(0.0, phis)[:half] / mu0, u(tau, phis)[half:] / mu0     # BRTF = I / (mu0 I0)
    mu_out = np.concatenate([np.repeat(mu[:half], phis.size), np.repeat(mu[half:], phis.size)])
    dphi = np.tile(phis, 2 * half)
    truth = np.concatenate([top.ravel(), bottom.ravel()])
    sigma = 0.01 * truth + floor
    return SlabData(theta_in, 0.0, mu_out, dphi, truth + sigma * rng.standard_normal(truth.size), sigma)


def test_fit_recovers_omega_tau_g_from_disort_data_within_their_sigmas():
    rng = np.random.default_rng(7)
    truth = {"omega": 0.93, "tau": 3.0, "g": 0.65}
    data = [disort_incidence(t, truth["omega"], truth["tau"], truth["g"], rng) for t in THETAS]
    fit = fit_slab(data, "slab:hg,n=1")
    assert fit.converged and not fit.undetermined and not fit.at_bound
    assert 0.7 < fit.chi2_per_dof < 1.3
    for name, value in truth.items():
        assert abs(fit.values[name] - value) < 3.0 * fit.sigma[name], (name, fit.values[name], fit.sigma[name])
        assert fit.sigma[name] < 0.05 * value
    assert fit.correlation.shape == (3, 3)
    assert np.allclose(np.diag(fit.correlation), 1.0)


def test_thickness_of_an_optically_semi_infinite_slab_is_reported_undetermined():
    # at T = 60 nothing gets through above the noise floor and the reflection no longer
    # depends on T: the fit must say so rather than return a number with a huge error
    rng = np.random.default_rng(3)
    data = [disort_incidence(t, 0.9, 60.0, 0.5, rng, floor=1e-3) for t in (0.0, 30.0)]
    fit = fit_slab(data, "slab:hg,n=1")
    names = {u["name"] for u in fit.undetermined} | set(fit.at_bound)
    assert "tau" in names
    assert fit.sigma["tau"] is None
    assert fit.sigma["omega"] is not None and abs(fit.values["omega"] - 0.9) < 3 * fit.sigma["omega"]


@pytest.mark.parametrize("text, words", [
    ("slab:mie", "phase function 'mie' unknown"), ("slab:hg,panes=plastic", "panes"),
    ("slab:hg,streams=7", "even number"), ("slab:hg,omega=2", "outside"), ("slab:hg,colour=red", "unknown option"),
    ("slab:hg,n", "KEY=VALUE"),
])
def test_bad_slab_model_strings_say_what_was_expected(text, words):
    with pytest.raises(ValueError, match=words):
        parse_slab_model(text)


def test_slab_model_strings_free_and_fix_what_they_say():
    p = parse_slab_model("slab:aerogel,n=1.02,panes=glass,streams=24")
    assert p.free == ("omega", "tau", "n_particle", "f_g")
    assert p.n_pane == 1.5 and p.n_streams == 24
    assert parse_slab_model("slab").free == ("n", "omega", "tau", "g")
    assert is_slab_model("slab:hg,n=1") and not is_slab_model("cosgauss")
