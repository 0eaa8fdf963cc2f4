"""Per-incidence fits on synthetic sweeps: the reported sigmas match the Monte-Carlo
spread, degenerate cases converge or say why, outliers are set aside, bad data is refused."""
import json

import numpy as np
import pytest

from gonio.brtf import IncidenceBRTF
from gonio.fit.per_incidence import fit_incidence
from gonio.fit.synthetic import sweep_directions, synthetic_incidence
from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models import make_model

TRUTH_30 = np.array([-0.0565344, 0.141663, 0.339184, 0.0539735, 0.559945, 0.210011])  # aerogel, 30 deg


def noisy_copies(model, params, theta_in, n, seed, sigma_abs=2e-3, sigma_rel=0.01, **sweep):
    rng = np.random.default_rng(seed)
    t, p = sweep_directions(theta_in, 0.0, rng=rng, **sweep)
    truth = model.brtf_deg(params, theta_in, 0.0, t, p)
    sigma = np.sqrt(sigma_abs ** 2 + (sigma_rel * truth) ** 2)
    for _ in range(n):
        yield IncidenceBRTF(theta_in, 0.0, t, p, truth + sigma * rng.standard_normal(t.size), sigma)


def monte_carlo(spec, params, theta_in, n=150, seed=11, **sweep):
    model = make_model(spec)
    est, sig, chi = [], [], []
    for inc in noisy_copies(model, params, theta_in, n, seed, **sweep):
        f = fit_incidence(inc, model, n_starts=1)
        assert f.converged and not f.undetermined and not f.at_bound, f.warnings
        est.append(f.params)
        sig.append([s for s in f.sigma])
        chi.append(f.chi2_per_dof)
    return np.array(est), np.array(sig, dtype=float), np.array(chi)


@pytest.mark.slow
def test_cosgauss_parameter_sigmas_match_the_monte_carlo_spread():
    est, sig, chi = monte_carlo("cosgauss", TRUTH_30, 30.0, azimuth_step_deg=15.0, elevation_step_deg=1.5)
    spread = est.std(axis=0, ddof=1)
    reported = np.median(sig, axis=0)
    ratio = spread / reported
    print("cosgauss MC: spread/reported sigma per parameter", np.round(ratio, 3))
    # 150 samples: the spread itself is known to ~6 %
    assert np.all((ratio > 0.8) & (ratio < 1.25)), ratio
    pulls = (est - TRUTH_30) / sig
    assert np.all(np.abs(pulls.mean(axis=0)) < 0.3), pulls.mean(axis=0)
    assert abs(chi.mean() - 1.0) < 0.01


def test_linear_model_sigmas_match_the_monte_carlo_spread():
    truth = np.array([0.05, 0.1, 0.25])
    est, sig, chi = monte_carlo("cospow2", truth, 20.0, n=120, seed=5, azimuth_step_deg=20.0, elevation_step_deg=2.0)
    ratio = est.std(axis=0, ddof=1) / np.median(sig, axis=0)
    assert np.all((ratio > 0.8) & (ratio < 1.25)), ratio
    assert abs(chi.mean() - 1.0) < 0.02


def test_fit_recovers_the_aerogel_parameters_from_one_noisy_incidence():
    m = make_model("cosgauss")
    inc = synthetic_incidence(lambda xi, xo: m.brtf(TRUTH_30, xi, xo), 30.0, 0.0, rng=2, azimuth_step_deg=10.0)
    f = fit_incidence(inc, m)
    assert f.converged
    assert np.all(np.abs(f.params - TRUTH_30) < 5 * np.array(f.sigma, dtype=float))
    assert f.chi2_per_dof == pytest.approx(1.0, abs=0.1)
    assert f.residuals.shape == (f.n_points,) and f.n_points == np.count_nonzero(inc.theta_out_deg > 90)


def test_a_vanishing_lobe_fixes_its_width_and_tilt_and_says_so():
    m = make_model("cosgauss")
    truth = [0.02, 0.15, 0.8, 0.0, 2.0, 0.0]
    inc = synthetic_incidence(lambda xi, xo: m.brtf(truth, xi, xo), 20.0, 0.0, rng=4, azimuth_step_deg=10.0)
    f = fit_incidence(inc, m)
    assert f.converged
    assert {"a5", "a6"} <= set(f.fixed)
    assert any("a4" in w and "not supported by the data" in w for w in f.warnings)
    sig = f.sigma_dict()
    assert sig["a5"] is None and sig["a6"] is None
    assert all(s is not None and np.isfinite(s) for k, s in sig.items() if k in ("a1", "a2", "a3", "a4"))
    assert abs(f.params[3]) < 4 * sig["a4"]      # a chance bump found by a 3-parameter search
    assert np.all(np.isfinite(f.covariance)) and np.all(np.isfinite(f.params))
    json.dumps(f.to_dict(), allow_nan=False)


def test_a_lobe_at_the_normal_converges_and_reports_the_correlation_with_the_cosine_term():
    # at normal incidence a sharp cosine power and a lobe on the normal look alike
    m = make_model("cosgauss")
    truth = [0.01, 0.3, 40.0, 0.2, 8.0, 0.0]
    inc = synthetic_incidence(lambda xi, xo: m.brtf(truth, xi, xo), 0.0, 0.0, rng=6, azimuth_step_deg=10.0)
    f = fit_incidence(inc, m)
    assert f.converged
    assert f.chi2_per_dof == pytest.approx(1.0, abs=0.1)
    assert np.all(np.isfinite(f.params)) and np.all(np.isfinite(f.covariance))
    corr = f.correlation()
    assert np.max(np.abs(corr - np.diag(np.diag(corr)))) > 0.9   # the degeneracy is visible
    # the model itself is recovered even where the split between the terms is uncertain
    d = unit_vectors_from_angles_deg(np.linspace(91, 179, 50), 0.0)
    x_in = unit_vectors_from_angles_deg(0.0, 0.0)
    assert np.allclose(m.brtf(f.params, x_in, d), m.brtf(truth, x_in, d), atol=5e-3)


def test_a_gaussian_lobe_on_the_normal_has_no_undetermined_azimuth():
    m = make_model("lambert+gauss")
    truth = [0.3, 2.0, 6.0, 0.0]
    inc = synthetic_incidence(lambda xi, xo: m.brtf(truth, xi, xo), 0.0, 0.0, rng=7, azimuth_step_deg=10.0)
    f = fit_incidence(inc, m)
    assert f.converged and not f.undetermined
    assert np.all(np.abs(f.params - truth) < 5 * np.array(f.sigma, dtype=float))


def test_robust_loss_sets_outliers_aside():
    m = make_model("cosgauss")
    inc = synthetic_incidence(lambda xi, xo: m.brtf(TRUTH_30, xi, xo), 30.0, 0.0, rng=8, azimuth_step_deg=10.0)
    rng = np.random.default_rng(9)
    trans = np.flatnonzero(inc.theta_out_deg > 90)
    bad = rng.choice(trans, 40, replace=False)
    inc.brtf[bad] += 0.5                       # stray light spikes, hundreds of sigma
    f = fit_incidence(inc, m)
    assert f.converged and f.n_outliers >= 40
    flagged = set(f.point_index[f.outlier])
    assert set(bad) <= flagged
    assert np.all(np.abs(f.params - TRUTH_30) < 5 * np.array(f.sigma, dtype=float))
    assert f.chi2_per_dof == pytest.approx(1.0, abs=0.1)


def test_bad_data_is_refused_with_a_reason():
    t, p = sweep_directions(10.0, azimuth_step_deg=30.0)
    good = IncidenceBRTF(10.0, 0.0, t, p, np.full(t.size, 0.1), np.full(t.size, 0.01))
    sig = good.sigma.copy()
    sig[t > 90][3] = 0.0
    sig[np.flatnonzero(t > 90)[3]] = 0.0
    with pytest.raises(ValueError, match="sigma <= 0"):
        fit_incidence(IncidenceBRTF(10.0, 0.0, t, p, good.brtf, sig), "cosgauss")
    val = good.brtf.copy()
    val[np.flatnonzero(t > 90)[0]] = np.nan
    with pytest.raises(ValueError, match="non-finite brtf"):
        fit_incidence(IncidenceBRTF(10.0, 0.0, t, p, val, good.sigma), "cosgauss")
    few = IncidenceBRTF(10.0, 0.0, [120, 130, 140], [0, 0, 0], [0.1, 0.1, 0.1], [0.01] * 3)
    with pytest.raises(ValueError, match="need at least 7"):
        fit_incidence(few, "cosgauss")
    with pytest.raises(ValueError, match="not parameters"):
        fit_incidence(good, "cosgauss", fixed={"b7": 1.0})
    with pytest.raises(ValueError, match="loss"):
        fit_incidence(good, "cosgauss", loss="l2")


def test_the_fit_does_not_depend_on_the_incident_azimuth():
    m = make_model("cosgauss")
    for phi_in in (37.0, 215.0):
        inc = synthetic_incidence(lambda xi, xo: m.brtf(TRUTH_30, xi, xo), 30.0, phi_in, rng=13,
                                  azimuth_step_deg=10.0)
        f = fit_incidence(inc, m)
        assert f.converged and f.phi_in_deg == phi_in
        assert np.all(np.abs(f.params - TRUTH_30) < 5 * np.array(f.sigma, dtype=float))
