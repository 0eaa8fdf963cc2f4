"""Seven decades in one sweep, gain switches on the flanks of a peak (a hard case):
the detector swept across the straight-through beam of clear glass at normal
incidence, auto-ranging, up and back down.  The current goes from the dark floor
(~1e-14 A) to 0.8 mA and back; the firmware switches through all eight stages on each
flank, settling after each switch.  After the host's reduction (dark, lamp
normalisation, gain ratios calibrated on the run, lag compensation) the reduced BRTF
divided by the simulator's truth (gonio_sim.truth.instrument_brtf) must not jump at a
switch by more than the noise of the two sides and the host's own stated uncertainty
of that pair's gain ratio.

The sweep is slow (0.25 deg/s): the host compensates the amplifier lag to first order
(a shift by tau), and on the beam's steepest flank (d ln I / d el ~ 25/deg) the second
order (s tau)^2 / 2 left at stage 7 (tau 4 ms) is 0.9 % at 1 deg/s, 0.06 % at 0.25
deg/s; at 1 deg/s the settling gap after a 6->7 switch is also too long for the run's
gain calibration to use that switch.  At 1 deg/s this test would fail at the 6<->7
switches: that is a limit of the first-order lag compensation, not covered here.
"""
import numpy as np

from gonio.geometry import angles_deg_from_unit_vectors
from gonio.reduce.pipeline import _samples, brtf_points, calibrate
from gonio.storage.raw import RawRun
from gonio_sim import truth
from gonio_sim.physical_plant import make_plant

from .rigrun import SweepsThroughBeam, measure_run

SIDE = 40          # settled samples per side of a switch


def _side_stats(values, positions):
    """Mean of ln(ratio) on one side and its sigma: the samples within one latched motor
    increment share the position's quantisation error, so each increment counts once."""
    n_eff = max(2, min(len(values), len(np.unique(positions))))
    return float(np.mean(values)), float(np.std(values, ddof=1) / np.sqrt(n_eff))


def test_no_step_at_any_gain_switch_across_seven_decades(tmp_path):
    raw = measure_run(tmp_path / "range.h5", "clear", 0.0, SweepsThroughBeam(1.5, 0.25, (180.0, 180.0)),
                      seed=3, closing_reference=False)
    with RawRun(raw) as run:
        cal = calibrate(run)
        sweeps = _samples(run, run.incidences()[0], cal.electronics, cal.dark, cal.scales, cal.reference.r0_counts)
    # the gain ratios against the simulator's true stage gains (its seed's draw): within
    # 3 of their stated sigmas, every stage the run's switches linked to stage 0
    stages = make_plant("clear", seed=3).detector.stages
    true = np.array([st.gain_v_per_a for st in stages]) / np.array([1e3 * 10.0 ** k for k in range(8)])
    error = np.log(cal.gains.correction / (true / true[0]))
    assert cal.gains.calibrated.all(), f"stages not linked to stage 0: {np.flatnonzero(~cal.gains.calibrated)}"
    pulls = error[1:] / cal.gains.sigma_rel[1:]
    assert np.all(np.abs(pulls) < 3.0), (f"gain corrections off their truth by {np.round(error[1:] * 1e6)} ppm, "
                                         f"sigmas {np.round(cal.gains.sigma_rel[1:] * 1e6)} ppm")
    spans, jumps = [], []
    for s in sweeps:
        x, brtf, _, _, _, _ = brtf_points([s], cal, 0.0)
        m = s.usable
        assert len(brtf) == m.sum(), "every usable sample of this sweep is off grazing"
        stage, current, pos = s.stage[m], s.current_a[m], s.angles_deg[4][m]
        noise = s.sigma_dark_a[m]
        lit = current > 5 * noise
        spans.append(current.max() / current[lit].min())
        theta, phi = angles_deg_from_unit_vectors(x)
        ratio = np.full(len(brtf), np.nan)
        t = truth.instrument_brtf("clear", 0.0, 0.0, theta[lit], phi[lit])
        ratio[lit] = brtf[lit] / t
        top = stage <= 3
        assert abs(np.median(ratio[top]) - 1.0) < 1e-3, "the bright part of the beam matches the truth"
        for k in np.flatnonzero(stage[1:] != stage[:-1]):
            a, b = int(stage[k]), int(stage[k + 1])
            left = np.arange(k, max(-1, k - SIDE), -1)
            right = np.arange(k + 1, min(len(stage), k + 1 + SIDE))
            left, right = left[stage[left] == a], right[stage[right] == b]
            if len(left) < SIDE // 2 or len(right) < SIDE // 2 or not (lit[left].all() and lit[right].all()):
                continue
            mL, sL = _side_stats(np.log(ratio[left]), pos[left])
            mR, sR = _side_stats(np.log(ratio[right]), pos[right])
            pair = cal.gains.pairs.get(f"{min(a, b)}-{max(a, b)}")
            s_gain = pair["sigma"] if pair else float(np.hypot(cal.gains.sigma_rel[a], cal.gains.sigma_rel[b]))
            jumps.append((a, b, float(pos[k]), float(current[k]), mR - mL, float(np.hypot(sL, sR)), s_gain))
    table = "\n".join(f"  {a}->{b} at el {e:+.3f} deg, {i:.1e} A: jump {d * 1e6:+8.0f} ppm, noise {sn * 1e6:6.0f} ppm, "
                      f"gain ratio sigma {sg * 1e6:6.0f} ppm" for a, b, e, i, d, sn, sg in jumps)
    print(table)
    assert min(spans) >= 1e7, f"each sweep spans {min(spans):.1e} of its lit samples' current (need 1e7)"
    assert len(jumps) >= 20, f"only {len(jumps)} switches analysed:\n{table}"
    # the switches must not be made unanalysable by huge sigmas: at least 4 per sweep are tight
    tight = [j for j in jumps if np.hypot(j[5], j[6]) < 1e-3]
    assert len(tight) >= 8, f"only {len(tight)} switches with a combined sigma below 1e-3:\n{table}"
    bad = [j for j in jumps if abs(j[4]) > 3.0 * np.hypot(j[5], j[6])]
    assert not bad, f"steps larger than 3 sigma of noise and stated gain-ratio uncertainty:\n{table}"
    # the pairs the host calibrated tightly (sigma < 1e-3) show no step beyond the noise alone
    bad = [j for j in jumps if j[6] < 1e-3 and abs(j[4]) > 3.0 * np.hypot(j[5], j[6]) + 1e-4]
    assert not bad, table
