"""Stage 2 even in theta_in: the two-stage model of the simulator's aerogel, fitted to
truth-sampled scan-like point sets, against the simulator's exact tau_dh between and
beyond the fitted incidences.  A polynomial in theta_in itself has a kink at normal
incidence, where tau_dh is flat: from 0, 30 and 60 deg it gave tau_dh 7 / 12 / 13 % low
at 5 / 10 / 20 deg."""
import numpy as np
import pytest
from gonio_sim.samples import get_sample

from gonio.fit.conservation import hemispherical
from gonio.fit.run_fit import fit_run
from gonio.fit.synthetic import synthetic_run
from gonio.fit.two_stage import fit_parameter_curve
from gonio.models.two_stage import TwoStageModel

AEROGEL = get_sample("aerogel")


def _fitted(thetas, seed):
    run = synthetic_run(lambda x_in, x_out: AEROGEL.brtf(np.broadcast_to(x_in, x_out.shape), x_out), thetas,
                        rng=seed, azimuth_step_deg=10.0, sample_name="aerogel")
    return fit_run(run, "cosgauss", run_checks=False).model


@pytest.fixture(scope="module")
def from_three():
    return _fitted([0.0, 30.0, 60.0], 3)


@pytest.fixture(scope="module")
def from_nine():
    return _fitted([0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0], 3)


def _rel_error(model, theta):
    return hemispherical(model, "transmission", theta)[0] / AEROGEL.tau_dh(theta) - 1.0


def test_parameters_are_flat_at_normal_incidence(from_three):
    p = {t: from_three.params_at("transmission", t) for t in (0.0, 1.0, 2.0)}
    # even and smooth: p(t) - p(0) grows like t^2, so doubling t quadruples it
    d1, d2 = p[1.0] - p[0.0], p[2.0] - p[0.0]
    moving = np.abs(d2) > 1e-9
    assert np.all(np.abs(d2[moving] / d1[moving] - 4.0) < 0.05), (d1, d2)


def test_aerogel_from_0_30_60_is_right_next_to_normal_incidence(from_three):
    for t in (0.0, 30.0, 60.0):                   # the fitted incidences themselves
        assert abs(_rel_error(from_three, t)) < 2e-3, t
    # near normal incidence the data allow 1 %: tau_dh is flat there
    for t in (5.0, 10.0):
        assert abs(_rel_error(from_three, t)) < 0.01, (t, _rel_error(from_three, t))
    # 20 deg lies half-way to 30, where aerogel's tau_dh falls steeply: a few % from 3 incidences
    assert abs(_rel_error(from_three, 20.0)) < 0.03, _rel_error(from_three, 20.0)


def test_aerogel_from_nine_incidences_is_within_1_percent_everywhere(from_nine):
    errors = {t: _rel_error(from_nine, t) for t in (5.0, 10.0, 20.0, 45.0, 70.0, 80.0)}
    assert all(abs(e) < 0.01 for e in errors.values()), errors
    # the model went through every parameter's fitted values (piecewise curves), which a
    # cubic could not follow, and says so
    assert all(c.piecewise and "through the fitted values" in c.note for c in from_nine.transmission.curves)


def test_piecewise_curves_survive_the_json_file(from_nine):
    back = TwoStageModel.from_json(from_nine.to_json())
    t = np.linspace(0.0, 80.0, 33)
    for a, b in zip(from_nine.transmission.curves, back.transmission.curves):
        assert np.array_equal(a(t), b(t)) and b.piecewise


def test_piecewise_curve_is_the_rule_between_incidences():
    from gonio.bsdf.theta_in import interpolate_theta_in
    t = np.array([0.0, 12.0, 25.0, 41.0, 58.0, 73.0])
    v = np.array([1.8, 1.7, 1.2, 0.6, 0.45, 0.31])
    curve = fit_parameter_curve("a5", t, v, [0.01] * t.size, degree="pchip")
    q = np.linspace(0.0, 73.0, 50)
    assert curve(q) == pytest.approx(interpolate_theta_in(t, v, None, q)[0], abs=1e-12)
    assert curve(t) == pytest.approx(v, abs=1e-12)


def test_a_version_1_model_file_is_read_in_its_own_variable():
    from gonio.models.examples import aerogel_like
    doc = aerogel_like().to_dict()
    doc["version"] = 1
    del doc["transmission"]["theta_in_variable"]
    old = TwoStageModel.from_dict(doc)
    a5 = next(c for c in old.transmission.curves if c.name == "a5")
    assert a5.variable == "theta/90" and a5(45.0) == pytest.approx(1.8 - 1.4 * 0.5)
    doc["version"] = 2
    with pytest.raises(ValueError, match="theta_in_variable"):
        TwoStageModel.from_dict(doc)
