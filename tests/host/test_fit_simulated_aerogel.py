"""The fit of a measurement of the simulated aerogel, end to end: `gonio measure` on the
simulated rig, `gonio reduce`, `gonio fit --model cosgauss`.  The simulator's aerogel is
the cosgauss model with the 1995 parameters (its diffuse part clipped at 0, as cosgauss
does; G, the glass panes' extra attenuation beyond 30 deg, scales a1, a2, a4), so the
fit must find those parameters and its model must give the measured tau_dh.

Without cosgauss keeping its diffuse part >= 0, the demo's fit of this sample has chi^2/dof
25 / 1463 / 335841 at 0 / 30 / 60 deg, sets 6-13 thousand points aside and its two-stage
model misses tau_dh by +7 % / +20 % / +4 %.

About 25 s to measure, 20-30 s to reduce and 25 s to fit on an idle machine (2-3 times
that under load): spacing 30 deg (6 sweeps per incidence) at the strategy's own rate; a
lower --rate makes this run's reduction worse (gain-stage steps, tau_dh low), which is
not what this test is about."""
import json
import math

import numpy as np
import pytest

from gonio.fit.run_fit import read_fit_json
from gonio.storage.reduced import read_reduced

from .. import cli_in_process

THETAS = (0.0, 30.0, 60.0)


def gonio(*args, cwd):
    r = cli_in_process.gonio(*args, cwd=cwd)
    assert r.returncode == 0, r.stderr[-3000:]
    return r


@pytest.fixture(scope="module")
def aerogel(tmp_path_factory):
    d = tmp_path_factory.mktemp("aerogel")
    gonio("measure", "--sample", "aerogel", "--theta-in", ",".join(f"{t:g}" for t in THETAS),
          "--strategy", "uniform", "--spacing", "30", "--seed", "0", "-o", "raw.h5", cwd=d)
    gonio("reduce", "raw.h5", "-o", "run.h5", cwd=d)
    fit = gonio("fit", "run.h5", "--model", "cosgauss", "-o", "fit.json", cwd=d)
    model, fits, doc = read_fit_json(d / "fit.json")
    return read_reduced(d / "run.h5"), model, fits, doc, fit, d


def true_parameters(theta_in_deg):
    from gonio_sim.samples.aerogel import parameters
    a1, a2, a3, a4, a5, a6, g = (float(v) for v in parameters(math.cos(math.radians(theta_in_deg))))
    return np.array([g * a1, g * a2, a3, g * a4, a5, a6])


@pytest.mark.slow
def test_each_incidence_fits_its_data(aerogel):
    run, _, fits, _, _, _ = aerogel
    assert [f.theta_in_deg for f in fits] == list(THETAS)
    for f in fits:
        # what is left above 1: the lamp's arc jumps offset whole sweeps by ~0.01-0.03 %
        # (line_offset_rel), a few times the per-point sigmas
        assert f.converged and f.chi2_per_dof < 10.0, (f.theta_in_deg, f.chi2_per_dof)
        # outliers: the lobe's cut-off and the kink of max(0, m1), which the instrument's
        # 0.5-deg kernel rounds (a few hundred points each)
        assert f.n_outliers < 0.05 * f.n_points, (f.theta_in_deg, f.n_outliers, f.n_points)
        assert f.covariance_scale == pytest.approx(f.chi2_per_dof, rel=1e-12)


@pytest.mark.slow
def test_fitted_parameters_are_the_simulators_within_their_sigmas(aerogel):
    _, _, fits, _, _, _ = aerogel
    for f in fits:
        truth = true_parameters(f.theta_in_deg)
        # sigma: the fit's (scaled by chi^2/dof, with the line-by-line offsets) and the run's
        # reference scale (a1, a2, a4 only), in quadrature
        sigma = np.hypot(np.array(f.sigma, dtype=float), np.array(f.sigma_reference_scale, dtype=float))
        # plus 0.1 % of each value: the rig's systematics the sigmas do not carry (lag,
        # registration, lamp pointing), which are of the size of the shape parameters' sigmas
        allowed = 5.0 * sigma + 1e-3 * np.abs(truth)
        diff = f.params - truth
        if f.theta_in_deg == 0.0:
            # a6's tilt has no direction at normal incidence: the file (and the simulator)
            # take atan2(y_in, x_in), which over the source cone's 0.5 deg takes every
            # azimuth, so the instrument averages the 0.12-deg tilt away (a fit to the
            # noise-free instrument-averaged truth gives a6 = 0.003)
            assert abs(f.params[5]) <= abs(truth[5]) + allowed[5], f.params[5]
            diff[5], allowed[5] = 0.0, 1.0
        assert np.all(np.abs(diff) <= allowed), (f.theta_in_deg, np.round(diff / sigma, 1).tolist())


@pytest.mark.slow
def test_the_two_stage_model_gives_the_measured_tau(aerogel):
    run, model, fits, doc, fit, _ = aerogel
    from gonio.fit.conservation import hemispherical
    for inc, row in zip(run.incidences, doc["summary"]):
        tau_model = hemispherical(model, "transmission", inc.theta_in_deg)[0]
        assert tau_model == pytest.approx(inc.tau.value, rel=0.02)
        assert row["tau_model"] == pytest.approx(tau_model, rel=1e-9)
        assert abs(row["tau_model_rel_diff"]) < 0.02
    # with three incidences 'auto' did not keep lines that miss them: no stage-2 warning
    assert not [w for w in doc["warnings"] if w.startswith("stage 2")]
    assert "stage 2" not in fit.stderr
    assert all(p["degree"] == 2 for p in doc["model"]["transmission"]["parameters"])
    # what the fit reports of its uncertainties is in the file
    for inc in doc["incidences"]:
        assert inc["covariance_scale"] >= 1.0 and set(inc["sigma_formal"]) == set(inc["params"])
        assert inc["reference_scale_rel"] > 0 and len(inc["residuals"]) == inc["n_points"]
    assert "chi^2/dof" in doc["settings"]["covariance"]


@pytest.mark.slow
def test_lines_for_the_three_incidences_miss_tau_and_say_so(aerogel, tmp_path):
    # --degree 1: each parameter a line through the three incidences, weighted by its own
    # sigma; the lines miss the curved a5 (1.84, 0.56, 0.31), and the model's tau_dh with them
    directory = aerogel[5]
    r = gonio("fit", str(directory / "run.h5"), "--model", "cosgauss", "--degree", "1", "--no-residuals",
              "-o", str(tmp_path / "line.json"), cwd=tmp_path)
    doc = json.loads((tmp_path / "line.json").read_text())
    print("--degree 1: tau_dh model/measured - 1:", [f"{100 * row['tau_model_rel_diff']:+.1f} %" for row in doc["summary"]])
    misses = [row for row in doc["summary"] if abs(row["tau_model_rel_diff"]) > 0.01]
    assert misses
    warned = [w for w in doc["warnings"] if w.startswith("stage 2")]
    assert len(warned) == len(misses)
    assert all(f"theta_in={row['theta_in_deg']:g} deg" in r.stderr for row in misses)
