"""The rule between measured incidences (gonio.bsdf.theta_in): even at normal incidence,
monotone where the data are, and an error estimate that covers the actual error against
the simulator's exact tau_dh, from 0/30/60 deg and from the adaptively chosen incidences."""
import numpy as np
import pytest
from gonio_sim.samples import get_sample

from gonio.bsdf.theta_in import interpolate_theta_in, interpolate_theta_in_parts
from gonio.scan.incidences import start_incidences, suggest_incidences

SAMPLES = ("aerogel", "polymer", "lambert", "honeycomb", "clear", "lamella")
QUERIES = np.arange(1.0, 90.0, 1.0)
DATA_SIGMA = 0.002          # relative sigma of a measured tau_dh (realistic for gonio integrate)


def _tau(sample, thetas):
    return np.array([sample.tau_dh(float(t)) for t in thetas])


def test_even_at_normal_incidence_and_keeps_the_measured_value_there():
    theta = [0.0, 20.0, 45.0, 70.0]
    values = np.cos(np.radians(theta)) ** 1.7 + 0.1 * np.sin(np.radians(theta))
    v0, _ = interpolate_theta_in(theta, values, None, [0.0])
    assert v0[0] == pytest.approx(values[0], abs=1e-12)
    # even: the same value at +t and -t, and a slope that vanishes at 0 (f(d) - f(0) = O(d^2))
    vp, _ = interpolate_theta_in(theta, values, None, [3.0])
    vm, _ = interpolate_theta_in(theta, values, None, [-3.0])
    assert vp[0] == vm[0]
    for d in (0.4, 0.1, 0.025):
        vd, _ = interpolate_theta_in(theta, values, None, [d])
        slope = (vd[0] - values[0]) / d
        assert abs(slope) < 0.02 * d, f"slope {slope:.3g} per deg at {d} deg: expected 0 at normal incidence"


def test_monotone_data_stay_monotone_without_overshoot():
    rng = np.random.default_rng(7)
    for _ in range(20):
        theta = np.sort(np.concatenate([[0.0], rng.uniform(2.0, 85.0, 5)]))
        values = np.sort(rng.uniform(0.0, 1.0, theta.size))[::-1]     # falling with theta_in
        q = np.linspace(0.0, theta[-1], 600)
        v, _ = interpolate_theta_in(theta, values, None, q)
        assert np.all(np.diff(v) <= 1e-12), f"not monotone between {theta.round(1).tolist()}"
        assert v.max() <= values[0] + 1e-12 and v.min() >= values[-1] - 1e-12


def test_sigma_at_a_measured_incidence_is_its_own_and_grows_beyond_the_last():
    theta, values = [0.0, 30.0, 60.0], np.array([0.5, 0.4, 0.2])
    sigmas = np.array([0.004, 0.003, 0.002])
    parts = interpolate_theta_in_parts(theta, values, sigmas, [0.0, 30.0, 60.0, 70.0, 80.0, 89.0])
    assert parts.sigma[:3] == pytest.approx(sigmas, rel=1e-6)
    assert np.all(parts.extrapolated == [False, False, False, True, True, True])
    assert np.all(np.diff(parts.sigma[2:]) > 0)
    # anchored at 90 deg: the grazing value there, and a sigma that shrinks again towards it
    anchored = interpolate_theta_in_parts(theta, values, sigmas, [75.0, 89.0, 90.0], grazing_value=0.0)
    assert anchored.value[-1] == pytest.approx(0.0, abs=1e-12)
    assert anchored.sigma[1] < anchored.sigma[0]


def test_trailing_axes_are_interpolated_alone():
    theta = [0.0, 25.0, 50.0, 75.0]
    table = np.array([[1.0, 0.2], [0.9, 0.25], [0.6, 0.3], [0.2, 0.5]])
    both, sig = interpolate_theta_in(theta, table, 0.01, [10.0, 60.0, 85.0])
    for k in range(2):
        one, s1 = interpolate_theta_in(theta, table[:, k], 0.01, [10.0, 60.0, 85.0])
        assert both[:, k] == pytest.approx(one) and sig[:, k] == pytest.approx(s1)


def test_bad_input_is_refused_with_what_was_expected():
    with pytest.raises(ValueError, match="one row per measured incidence"):
        interpolate_theta_in([0, 30], [1.0, 2.0, 3.0], None, [10])
    with pytest.raises(ValueError, match="within \\[0, 90\\]"):
        interpolate_theta_in([0, 30], [1.0, 2.0], None, [95])
    with pytest.raises(ValueError, match="sigmas must be finite and >= 0"):
        interpolate_theta_in([0, 30], [1.0, 2.0], [-1, 0.1], [10])


def _assert_covered(name, theta, anchored=False):
    sample = get_sample(name)
    values = _tau(sample, theta)
    grazing = sample.tau_dh(89.999) if anchored else None
    value, sigma = interpolate_theta_in(theta, values, DATA_SIGMA * values, QUERIES, grazing_value=grazing)
    truth = _tau(sample, QUERIES)
    err = np.abs(value - truth)
    # sigma is a standard uncertainty: the actual error within 2 sigma (plus the data
    # noise that the truth-sampled values do not carry, so nothing to add) everywhere
    worst = int(np.argmax(err / np.maximum(sigma, 1e-15)))
    assert np.all(err <= 2.0 * sigma + 1e-12), (
        f"{name} from {list(theta)}: at {QUERIES[worst]:g} deg the error {err[worst]:.4g} exceeds twice "
        f"the estimate {sigma[worst]:.4g} (value {value[worst]:.4g}, truth {truth[worst]:.4g})")


@pytest.mark.parametrize("name", SAMPLES)
def test_estimated_error_covers_the_truth_from_0_30_60(name):
    _assert_covered(name, [0.0, 30.0, 60.0])
    _assert_covered(name, [0.0, 30.0, 60.0], anchored=True)


@pytest.mark.parametrize("name", SAMPLES)
def test_estimated_error_covers_the_truth_from_the_adaptive_incidences(name):
    sample = get_sample(name)
    theta = start_incidences(80.0)
    while len(theta) < 20:
        values = _tau(sample, theta)
        nxt = suggest_incidences(theta, values, DATA_SIGMA * values, tolerance=0.01, theta_max_deg=80.0)
        if nxt is None:
            break
        assert all(abs(nxt - t) >= 2.0 for t in theta), f"{nxt} repeats one of {theta}"
        theta = sorted(theta + [nxt])
    assert len(theta) < 20, f"{name}: the rule did not meet 1 % within 20 incidences ({theta})"
    _assert_covered(name, theta)
    # and what the rule promised: within 1 % of the truth up to theta_max (where it is
    # not tiny), a few times better than the estimate at most incidences
    values = _tau(sample, theta)
    q = QUERIES[QUERIES <= 80.0]
    value, _ = interpolate_theta_in(theta, values, DATA_SIGMA * values, q)
    truth = _tau(sample, q)
    rel = np.abs(value - truth) / np.maximum(truth, 0.1 * truth.max())
    assert rel.max() < 0.01, f"{name} from {theta}: {rel.max():.4f} at {q[np.argmax(rel)]:g} deg, expected < 1 %"
