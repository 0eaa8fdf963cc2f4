"""The amplifier's lag where the signal changes fastest in time: the 6<->7 gain switches on
a diffuser's grazing flank, swept at 20 deg/s (a hard case).

Stage 7's time constant is 4 ms nominally and known to its 5 % tolerance; the lag
compensation shifts each sample back by the stage's time constant, so one 5 % off puts
a sample 0.2 ms from where it belongs.  On the simulated aerogel's flank near 84 deg of
elevation (d ln I / dt ~ 9 per s at 20 deg/s) that is 0.15-0.2 % of the signal, of one
sign where the signal rises and of the other where it falls: the step at a gain-stage
boundary seen at --rate 200 and at the strategy's own rate alike (0.1-0.26 % at seed 0,
chi2/dof of the steps 74).  The run's switches measure the stages' lag errors
(gain.stage_lag_errors) and the reduction compensates with the measured time constants.
What is left at stage 7 reads the same way up and down: its gain ratio's error and the
first-order compensation's second-order rest, (d ln I / dt x tau)^2 / 2 (8e-4 at 10 per
s), both inside the pair's stated gain-ratio sigma.

Asserted against the simulator's truth (its seed's stage time constants, and
gonio_sim.truth.instrument_brtf): the measured time constants within 3 of their stated
sigmas, stage 7's measured (sigma below its prior's), the reduced BRTF continuous across
every 6<->7 switch within the noise of the two sides and the host's stated gain and lag
uncertainties, and the steps' part that changes sign with the signal's direction -- the
lag's -- less than half of what the nominal time constants leave.
"""
import dataclasses

import numpy as np

from gonio.geometry import angles_deg_from_unit_vectors, exit_direction
from gonio.reduce.electronics import Electronics
from gonio.reduce.gain import TAU_REL_SIGMA
from gonio.reduce.pipeline import GRAZING_COS, _samples, brtf_points, calibrate
from gonio.storage.raw import RawRun
from gonio_sim import truth
from gonio_sim.electronics import NOMINAL_TAU_US
from gonio_sim.physical_plant import make_plant

from .rigrun import SweepsThroughBeam, measure_run

SIDE = 10          # settled samples per side of a switch
SEED = 0           # stage 7's true time constant 4.0 % below nominal


def switch_steps_against_truth(sweeps, cal, lag_sigma_s):
    """Per 6<->7 switch: (from, to, elevation, d ln I / dt, step of log(BRTF / truth) from
    the earlier side to the later, its noise, the host's stated uncertainty of it)."""
    steps = []
    for s in sweeps:
        x, brtf, _, _, _, _ = brtf_points([s], cal, 0.0)
        m = np.flatnonzero(s.usable)
        # the samples brtf_points keeps: usable and off grazing
        exit_cos = np.abs(exit_direction(*(s.angles_deg[a][m] for a in (1, 2, 3, 4)), cal.offsets)[:, 2])
        m = m[exit_cos > GRAZING_COS]
        assert len(brtf) == len(m)
        stage, el = s.stage[m], s.angles_deg[4][m]
        theta, phi = angles_deg_from_unit_vectors(x)
        with np.errstate(invalid="ignore"):     # a noise-level point below zero has no log
            log_ratio = np.log(brtf / truth.instrument_brtf("aerogel", 0.0, 0.0, theta, phi))
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = np.gradient(np.log(s.current_a[m]), s.t_s[m])     # d ln I / dt, what the lag acts on
        for k in np.flatnonzero(stage[1:] != stage[:-1]):
            a, b = int(stage[k]), int(stage[k + 1])
            if {a, b} != {6, 7}:
                continue
            left, right = np.arange(k, k - SIDE, -1), np.arange(k + 1, k + 1 + SIDE)
            if left[-1] < 0 or right[-1] >= len(stage) or np.any(stage[left] != a) or np.any(stage[right] != b):
                continue
            d = log_ratio[right].mean() - log_ratio[left].mean()
            noise = np.hypot(log_ratio[left].std(ddof=1), log_ratio[right].std(ddof=1)) / np.sqrt(SIDE)
            rate = np.median(slope[np.concatenate([left, right])])
            stated = np.hypot(cal.gains.pairs["6-7"]["sigma"], rate * np.hypot(lag_sigma_s[6], lag_sigma_s[7]))
            steps.append((a, b, float(el[k]), float(rate), float(d), float(noise), float(stated)))
    return steps


def lag_slope_s(steps) -> float:
    """How stage 7 reads against stage 6 per unit of d ln I / dt (s): the part of the steps
    a lag error makes (-(dtau_7 - dtau_6) left uncompensated), by least squares."""
    r = np.array([t[3] for t in steps])
    seven_minus_six = np.array([t[4] if t[1] == 7 else -t[4] for t in steps])
    return float(np.polyfit(r, seven_minus_six, 1)[0])


def test_the_lag_of_every_stage_is_measured_and_the_brtf_has_no_step_on_a_grazing_flank(tmp_path):
    # twelve sweeps, alternately up and down: 24 switches 6<->7 on rising and falling flanks
    plan = SweepsThroughBeam(88.0, 20.0, azimuths_deg=np.linspace(100.0, 178.0, 12), rate_hz=500)
    raw = measure_run(tmp_path / "aerogel.h5", "aerogel", 0.0, plan, seed=SEED, rate_hz=500)
    with RawRun(raw) as run:
        cal = calibrate(run)
        nominal_tau = Electronics.from_metadata(run.attr("electronics")).time_constant_s
        group = run.incidences()[0]
        sweeps = _samples(run, group, cal.electronics, cal.dark, cal.scales, cal.reference.r0_counts)
        nominal = dataclasses.replace(cal.electronics, time_constant_s=nominal_tau)
        sweeps_nominal = _samples(run, group, nominal, cal.dark, cal.scales, cal.reference.r0_counts)
    stages = make_plant("aerogel", seed=SEED).detector.stages
    true = np.array([st.tau_s for st in stages]) - np.array(NOMINAL_TAU_US) * 1e-6
    est, sig = cal.gains.lag_correction_s, cal.gains.lag_sigma_s
    pulls = (est - true) / sig
    line = f"lag errors {np.round(est * 1e6, 1)} us, true {np.round(true * 1e6, 1)} us, sigmas {np.round(sig * 1e6, 1)} us"
    steps = switch_steps_against_truth(sweeps, cal, sig)
    table = "\n".join(f"  {a}->{b} at el {e:+7.3f} deg, d ln I/dt {r:+5.1f}/s: step {d * 1e6:+6.0f} ppm, noise "
                      f"{n * 1e6:4.0f} ppm, stated {u * 1e6:4.0f} ppm" for a, b, e, r, d, n, u in steps)
    k, k_nominal = lag_slope_s(steps), lag_slope_s(switch_steps_against_truth(sweeps_nominal, cal, sig))
    print(f"{line}\nstage 7 against 6 per d ln I/dt: {k * 1e6:+.0f} us with the measured time constants, "
          f"{k_nominal * 1e6:+.0f} us with the nominal ones (simulator: "
          f"{-(true[7] - true[6]) * 1e6:+.0f} us left by the nominal)\n{table}")
    assert np.all(np.abs(pulls) < 3.0), line
    assert sig[7] < 0.8 * TAU_REL_SIGMA * NOMINAL_TAU_US[7] * 1e-6, f"stage 7's lag not measured: {line}"
    assert len(steps) >= 8, f"only {len(steps)} 6<->7 switches on the flanks:\n{table}"
    bad = [t for t in steps if abs(t[4]) > 3.0 * np.hypot(t[5], t[6])]
    assert not bad, f"steps beyond 3 sigma of noise and stated uncertainty ({line}):\n{table}"
    # the part of the steps that changes sign with the signal's direction, the lag's, is
    # what the measured time constants take off: most of it
    assert abs(k) < 0.5 * abs(k_nominal), (k, k_nominal)
