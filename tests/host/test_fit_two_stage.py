"""The two-stage model: parameter curves against theta_in, one model for every incidence,
its JSON form, and the energy / Abbe / negativity checks of a fitted model."""
import json

import numpy as np
import pytest

from gonio.fit.conservation import check_abbe, check_energy, check_negativity, hemispherical
from gonio.fit.run_fit import fit_run, read_fit_json
from gonio.fit.synthetic import synthetic_run
from gonio.fit.two_stage import fit_parameter_curve
from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models import make_model
from gonio.models.two_stage import ParameterCurve, SideModel, TwoStageModel


def two_stage(spec, coeffs, side="transmission", theta_range=(0.0, 89.0), variable="1-cos", **parts):
    m = make_model(spec, side)
    part = SideModel(m, [ParameterCurve(n, coeffs[n], variable=variable) for n in m.param_names])
    return TwoStageModel(theta_range, **{side: part}, **parts)


AEROGEL_LIKE = {"a1": [0.01], "a2": [0.20, -0.12], "a3": [0.7, -0.4], "a4": [0.06, -0.01],
                "a5": [1.8, -1.4], "a6": [0.01, 0.2, 0.0, -0.6]}


@pytest.fixture(scope="module")
def aerogel_fit():
    truth = two_stage("cosgauss", AEROGEL_LIKE)
    run = synthetic_run(truth.brtf, [0, 10, 20, 30, 40, 50, 60, 70], rng=21, azimuth_step_deg=10.0,
                        sample_name="aerogel-like")
    return truth, run, fit_run(run, "cosgauss")


def test_two_stage_model_predicts_unmeasured_incidences(aerogel_fit):
    truth, _, rf = aerogel_fit
    d = unit_vectors_from_angles_deg(*np.meshgrid(np.linspace(91, 179, 45), np.linspace(0, 180, 19)))
    d = d.reshape(-1, 3)
    for theta_in in (5.0, 25.0, 45.0, 65.0):
        x_in = unit_vectors_from_angles_deg(theta_in, 0.0)
        fitted, true = rf.model.brtf(x_in, d), truth.brtf(x_in, d)
        assert np.max(np.abs(fitted - true)) < 0.01 * np.max(true)
        tau_fit = hemispherical(rf.model, "transmission", theta_in)[0]
        tau_true = hemispherical(truth, "transmission", theta_in)[0]
        assert tau_fit == pytest.approx(tau_true, rel=3e-3)


def test_cubic_chosen_for_the_cubic_tilt_and_linear_for_the_linear_width(aerogel_fit):
    _, _, rf = aerogel_fit
    degree = {c.name: c.degree for c in rf.model.transmission.curves}
    assert degree["a6"] == 3 and degree["a5"] == 1


def test_fit_json_round_trip_gives_the_same_model(aerogel_fit, tmp_path):
    _, run, rf = aerogel_fit
    path = rf.write_json(tmp_path / "fit.json")
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    doc = json.loads(text)
    assert doc["format"] == "gonio-fit" and len(doc["incidences"]) == len(run.incidences)
    model, fits, _ = read_fit_json(path)
    d = unit_vectors_from_angles_deg(np.linspace(0.5, 179.5, 200), np.linspace(0, 350, 200))
    for theta_in in (0.0, 33.0, 80.0):
        x_in = unit_vectors_from_angles_deg(theta_in, 40.0)
        assert np.array_equal(model.brtf(x_in, d), rf.model.brtf(x_in, d))
    for a, b in zip(fits, rf.fits):
        assert np.array_equal(a.params, b.params) and a.sigma == b.sigma


def test_measured_run_summary_compares_the_model_with_each_incidence(aerogel_fit):
    _, run, rf = aerogel_fit
    for row in rf.summary:
        assert row["tau_fit"] == pytest.approx(row["tau_model"], rel=0.01)
        assert row["model_chi2_per_point"] < 3.0
    assert rf.checks["energy"].ok and rf.checks["abbe"].ok and rf.checks["negativity"].ok


def test_back_incidence_follows_from_reciprocity_and_back_reflection_is_zero():
    m = two_stage("cosgauss", AEROGEL_LIKE)
    rng = np.random.default_rng(1)
    a = unit_vectors_from_angles_deg(rng.uniform(0, 89, 100), rng.uniform(0, 360, 100))        # front
    b = unit_vectors_from_angles_deg(rng.uniform(91, 180, 100), rng.uniform(0, 360, 100))      # back
    assert np.array_equal(m.brtf(b, a), m.brtf(a, b))
    assert np.all(m.brtf(b, unit_vectors_from_angles_deg(rng.uniform(91, 180, 100), 0.0)) == 0.0)
    assert np.all(m.brtf(a, a) == 0.0)                 # no reflection part fitted


def test_parameters_are_held_outside_the_fitted_range_and_clipped_to_bounds():
    m = two_stage("cosgauss", {**AEROGEL_LIKE, "a5": [1.0, -1.2]}, theta_range=(0.0, 60.0))
    p60 = m.params_at("transmission", 60.0)
    assert np.array_equal(m.params_at("transmission", 85.0), p60)
    assert p60[4] == pytest.approx(1.0 - 1.2 * (1.0 - np.cos(np.radians(60.0))))     # x = 1 - cos(theta_in)
    m2 = two_stage("cosgauss", {**AEROGEL_LIKE, "a5": [1.0, -1.5]}, theta_range=(0.0, 80.0))   # < 0 at 80
    assert m2.params_at("transmission", 80.0)[4] == make_model("cosgauss").lower[4]


def test_energy_violation_is_reported():
    m = two_stage("cospow0", {"a0": [0.4]})           # tau_dh = 0.4 pi = 1.257
    report = check_energy(m, [0.0, 45.0])
    assert not report.ok and len(report.violations) == 2
    assert report.rows[0]["tau_dh"] == pytest.approx(0.4 * np.pi, rel=1e-6)
    assert "> 1" in report.violations[0]


def test_abbe_violation_is_reported_where_energy_is_conserved():
    # a lobe that every incidence sends toward the normal: each tau_dh ~ 0.4, but under a
    # uniform sky the normal direction would shine with 0.5 pi = 1.57 times the sky; the
    # tilt -theta_in is a line in theta_in itself (kinked at 0, as such a lobe's tilt is)
    m = two_stage("gauss", {"amplitude": [0.5], "width_deg": [20.0], "tilt_deg": [0.0, -90.0]},
                  variable="theta/90")
    energy = check_energy(m, [0.0, 30.0, 60.0, 85.0])
    assert energy.ok, energy.violations
    abbe = check_abbe(m, [0.0, 30.0])
    assert not abbe.ok
    assert abbe.rows[0]["gain"] == pytest.approx(0.5 * np.pi, rel=0.02)


def test_lambert_gain_equals_its_hemispherical_fraction():
    m = two_stage("lambert", {"r_hh": [0.6]}, reflection=SideModel(make_model("lambert", "reflection"),
                                                                      [ParameterCurve("r_hh", [0.3])]))
    report = check_abbe(m, [0.0, 60.0])
    assert report.ok
    gains = {(r["side"], r["theta_out_deg"]): r["gain"] for r in report.rows}
    assert gains[("transmission", 180.0)] == pytest.approx(0.6, rel=1e-5)
    assert gains[("reflection", 60.0)] == pytest.approx(0.3, rel=1e-5)
    assert check_energy(m, [10.0]).rows[0]["total"] == pytest.approx(0.9, rel=1e-6)


def test_negative_brtf_of_the_1995_aerogel_parameters_is_reported():
    # the verbatim 1995 function file (cosgauss1995); cosgauss keeps its diffuse part >= 0
    p0 = [-0.0281151, 0.21526, 0.688977, 0.0626942, 1.83586, 0.0120551]
    m = two_stage("cosgauss1995", {n: [v] for n, v in zip(("a1", "a2", "a3", "a4", "a5", "a6"), p0)})
    report = check_negativity(m)
    assert not report.ok
    assert report.worst["brtf"] < 0 and report.worst["theta_out_deg"] > 90


def test_parameter_curve_degrees_and_their_notes():
    t = np.array([0.0, 20.0, 40.0, 60.0, 75.0])
    u = 1.0 - np.cos(np.radians(t))                     # the curves' variable
    u50 = 1.0 - np.cos(np.radians(50.0))
    lin = fit_parameter_curve("p", t, 0.3 + 0.2 * u, [1e-3] * 5)
    assert lin.degree == 1 and lin(50.0) == pytest.approx(0.3 + 0.2 * u50)
    cub = fit_parameter_curve("p", t, 0.3 + u ** 3, [1e-3] * 5)
    assert cub.degree == 3 and cub(50.0) == pytest.approx(0.3 + u50 ** 3)
    few = fit_parameter_curve("p", [0.0, 30.0], [1.0, 2.0], [0.1, 0.1], degree=3)
    assert few.degree == 1 and "lowered" in few.note
    with pytest.raises(ValueError, match="degree"):
        fit_parameter_curve("p", t, t, [1.0] * 5, degree=2)


def test_a_reflection_model_is_fitted_and_enters_the_energy_balance():
    truth = two_stage("lambert+gauss", {"lambert.r_hh": [0.3], "gauss.amplitude": [1.0], "gauss.width_deg": [8.0],
                                        "gauss.tilt_deg": [0.0]},
                      reflection=SideModel(make_model("lambert", "reflection"), [ParameterCurve("r_hh", [0.1, 0.05])]))
    run = synthetic_run(truth.brtf, [0, 20, 40, 60], rng=12, azimuth_step_deg=15.0)
    rf = fit_run(run, "lambert+gauss", reflection_model="lambert", degree=1)
    refl = rf.fits_for("reflection")
    assert len(refl) == 4 and all(f.converged for f in refl)
    for f in refl:
        assert f.params[0] == pytest.approx(0.1 + 0.05 * (1.0 - np.cos(np.radians(f.theta_in_deg))),
                                            abs=5 * f.sigma[0])
    row = next(r for r in rf.checks["energy"].rows if r["theta_in_deg"] == 45.0)
    assert row["rho_dh"] == pytest.approx(0.1 + 0.05 * (1.0 - np.cos(np.radians(45.0))), rel=0.02)
    assert row["total"] == pytest.approx(row["tau_dh"] + row["rho_dh"])
    assert any("rho_model" in r for r in rf.summary)
