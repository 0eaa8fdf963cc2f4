"""The gain-ratio fit of one pair of stages (gonio.reduce.gain.combine_pair): the steps
of its switches are d_i = delta + r_i e + noise, e the pair's lag error (the true time
constants differ from the nominal ones the lag compensation used), known a priori to
sigma_e.  The fit must recover delta without bias and say its sigma honestly, both when
the signal rises and falls at the switches (e is then measured and taken off) and when
it only falls (e stays in delta's sigma through its prior)."""
import numpy as np
import pytest

from gonio.reduce.gain import combine_pair

SIGMA_E = 80e-6 * 0.05 / np.sqrt(3)    # stage 4 and 5 time constants, 5 % tolerance, rectangular


def _trials(rates_of, n_trials=2000, seed=11):
    rng = np.random.default_rng(seed)
    pulls, errors, sigmas, clipped = [], [], [], 0
    for _ in range(n_trials):
        delta, e = rng.normal(0, 3e-3), rng.normal(0, SIGMA_E)
        r = rates_of(rng)
        s = rng.uniform(2e-5, 8e-5, len(r))
        d = delta + r * e + rng.normal(0, s)
        est, sig, n, _, _ = combine_pair(d, s, r, SIGMA_E)
        clipped += n < len(r)
        pulls.append((est - delta) / sig)
        errors.append(est - delta)
        sigmas.append(sig)
    # a 4-sigma clip of Gaussian steps: ~1e-3 of the trials lose one switch
    assert clipped <= 0.01 * n_trials
    return np.array(pulls), np.array(errors), np.array(sigmas)


@pytest.mark.parametrize("case", ["both signs", "one sign"])
def test_the_pair_fit_is_unbiased_and_its_sigma_honest(case):
    if case == "both signs":
        rates_of = lambda rng: rng.choice([-1, 1], 12) * rng.uniform(2, 20, 12)   # d ln I / dt, 1/s
    else:
        rates_of = lambda rng: -rng.uniform(2, 20, 12)
    pulls, errors, _ = _trials(rates_of)
    # 2000 trials: the pulls' mean to +-0.07 and their rms to ~ +-0.05 (with the chi2
    # inflation of small samples a little above 1)
    assert abs(pulls.mean()) < 0.1
    assert 0.9 < np.sqrt(np.mean(pulls ** 2)) < 1.15
    assert 0.93 < np.mean(np.abs(pulls) <= 2.0) < 0.98


def test_rates_of_both_signs_measure_the_lag_error_and_beat_the_prior():
    both = lambda rng: rng.choice([-1, 1], 12) * rng.uniform(2, 20, 12)
    one = lambda rng: -rng.uniform(2, 20, 12)
    _, e_both, s_both = _trials(both, 500)
    _, e_one, s_one = _trials(one, 500)
    # with one sign the prior's r e (~ 10/s x 2.3 us = 2.3e-5) adds to the noise
    assert np.median(s_one) > 1.3 * np.median(s_both)
    assert np.sqrt(np.mean(e_one ** 2)) > 1.2 * np.sqrt(np.mean(e_both ** 2))


def test_an_outlier_switch_is_clipped_and_a_single_switch_carries_the_prior():
    rng = np.random.default_rng(5)
    r = rng.choice([-1, 1], 10) * 10.0
    s = np.full(10, 3e-5)
    d = 1e-3 + rng.normal(0, 3e-5, 10)
    d[3] += 2e-3                       # a switch on a glitch
    est, sig, n, _, _ = combine_pair(d, s, r, SIGMA_E)
    assert n == 9 and abs(est - 1e-3) < 4 * sig
    est1, sig1, n1, e1, _ = combine_pair(d[:1], s[:1], r[:1], SIGMA_E)
    assert n1 == 1 and abs(e1) < 1e-12 and sig1 == pytest.approx(np.hypot(3e-5, 10.0 * SIGMA_E))
