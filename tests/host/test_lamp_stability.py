"""The lamp-stability constants (reduce/lamp_stability.py) and the lamp term they give an
incidence (reduce/pipeline.lamp_interpolation): the model's statistics against a Monte
Carlo of the model itself, the estimator against known constants, and the term's cases."""
import json
import math

import numpy as np
import pytest

from gonio.reduce import lamp_stability as ls
from gonio.reduce.lamp_stability import LampStability, estimate, rasters_agree
from gonio.reduce.pipeline import Calibration, lamp_interpolation


def simulate_runs(n, lam, s, rng, spans=(150.0, 600.0)):
    """n runs of the model: Poisson jumps in each span, each adding N(0, s) to the
    normalisation; returns spans and the net changes."""
    S = rng.uniform(*spans, n)
    k = rng.poisson(lam * S)
    d = np.array([rng.normal(0.0, s, m).sum() for m in k])
    return S, d


def test_expected_change_of_a_jump_run_is_the_model_mean():
    rng = np.random.default_rng(1)
    lam, s, span = 1 / 300, 6e-4, 340.0
    k = rng.poisson(lam * span, 400_000)
    d = rng.normal(0.0, 1.0, k.size) * s * np.sqrt(k)
    mc = np.mean(d[k > 0] ** 2)
    st = LampStability(lam, s)
    assert st.expected_change_sq(span) == pytest.approx(mc, rel=0.01)
    # with no time between the rasters a run that saw a change saw exactly one jump
    assert st.expected_change_sq(0.0) == pytest.approx(s * s)
    assert st.open_ended_change_sq(span) == pytest.approx(np.mean(d**2), rel=0.01)


def test_estimate_recovers_the_jump_rate_and_the_change_per_jump():
    rng = np.random.default_rng(7)
    lam, s = 1 / 300, 6e-4
    S, d = simulate_runs(3000, lam, s, rng)
    st = estimate(S, d)
    # binomial and chi-square spreads at 3000 runs are ~2 % (rate) and ~2 % (rms)
    assert st.jump_rate_per_s == pytest.approx(lam, rel=0.08)
    assert st.change_rms_rel == pytest.approx(s, rel=0.08)
    assert st.runs == 3000 and st.runs_with_jump == int(np.sum(np.abs(d) > ls.AGREE_FLOOR_REL))


def test_rasters_agree_within_their_noise_and_not_beyond():
    assert rasters_agree(1e-7)
    assert rasters_agree(-2.5e-6)
    assert not rasters_agree(1.5e-5)
    assert rasters_agree(5e-5, sigma_change=2e-5)       # noisy rasters: 5 sigma
    assert not rasters_agree(5e-4, sigma_change=2e-5)


@pytest.mark.parametrize("changes, spans, words", [
    ([1e-3] * 20, [300.0] * 20, "every one"),
    ([0.0] * 20, [300.0] * 20, "none of the 20"),
    ([1e-3] * 5, [300.0] * 5, "at least 10"),
    ([1e-3, 0.0] * 10, [300.0, -1.0] * 10, "spans > 0"),
    ([1e-3] * 12, [300.0] * 11, "equal 1-D"),
])
def test_estimate_says_what_it_cannot_do(changes, spans, words):
    with pytest.raises(ValueError, match=words):
        estimate(spans, changes)


def test_constants_file_round_trip_and_bad_files(tmp_path):
    st = LampStability(0.0031, 7e-4, 600, 350, "test")
    p = tmp_path / "lamp.json"
    p.write_text(json.dumps(st.to_dict()))
    assert LampStability.load(p) == st
    p.write_text(json.dumps({"jump_rate_per_s": 0.003}))
    with pytest.raises(ValueError, match="missing.*change_rms_rel"):
        LampStability.load(p)
    p.write_text("{not json")
    with pytest.raises(ValueError, match="lamp.json"):
        LampStability.load(p)
    with pytest.raises(ValueError, match="change_rms_rel"):
        LampStability(0.003, -1e-4)


def test_the_shipped_constants_are_measured():
    st = ls.DEFAULT
    assert st.runs >= 100 and 0 < st.runs_with_jump < st.runs
    assert 0 < st.jump_rate_per_s < 1.0 and 0 < st.change_rms_rel < 0.01


def _cal(change, times, sigma_change=0.0, st=LampStability(1 / 300, 6e-4)):
    cal = Calibration.__new__(Calibration)
    cal.lamp_change, cal.lamp_change_sigma, cal.reference_times_s, cal.lamp_stability = (
        change, sigma_change, times, st)
    return cal


def test_lamp_term_when_the_rasters_agree_is_the_observed_change():
    scale, rel = lamp_interpolation(_cal(1e-6, (0.0, 400.0)), 100.0, 300.0)
    # one jump of 1e-6 at a uniform time: the incidence [0.25, 0.75] of the span
    var = 0.25 + 0.5 / 3 - 0.5**2
    assert scale == pytest.approx(1 + 0.5e-6)
    assert rel == pytest.approx(1e-6 * math.sqrt(var), rel=1e-6)


def test_lamp_term_when_the_rasters_disagree_is_at_least_what_the_rig_expects():
    st = LampStability(1 / 300, 6e-4)
    var = 0.25 + 0.5 / 3 - 0.5**2
    # a change of 3e-5 seen: several jumps may have come back near the start
    _, rel = lamp_interpolation(_cal(3e-5, (0.0, 400.0), st=st), 100.0, 300.0)
    assert rel == pytest.approx(math.sqrt(st.expected_change_sq(400.0) * var), rel=1e-3)
    # a big change seen: its own size
    _, rel = lamp_interpolation(_cal(5e-3, (0.0, 400.0), st=st), 100.0, 300.0)
    assert rel == pytest.approx(5e-3 * math.sqrt(var) / (1 + 2.5e-3), rel=1e-6)


def test_lamp_term_without_a_closing_raster_grows_with_the_time_since_the_opening():
    st = LampStability(1 / 300, 6e-4)
    _, early = lamp_interpolation(_cal(0.0, (50.0,), st=st), 60.0, 80.0)
    _, late = lamp_interpolation(_cal(0.0, (50.0,), st=st), 600.0, 700.0)
    assert early == pytest.approx(math.sqrt(st.open_ended_change_sq(20.0)))
    assert late == pytest.approx(math.sqrt(st.open_ended_change_sq(600.0)))
    assert late > early > 0
