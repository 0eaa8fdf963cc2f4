"""Scan strategies against the simulator's truth.

The strategy lab (bench/strategy_lab.py) measures a strategy's own plans on the
simulator's instrument-averaged truth with the rig's noise and costs them in rig time
with estimate_cost; these tests assert what each strategy must get right: uniform covers
the transmission hemisphere, the 1995 scheme puts its fine strips where the light is,
refine finds a delta-like peak that uniform scanning misses and integrates it, stops
on smooth samples without overspending, and plans deterministically from its data.
The end-to-end run through the firmware is in tests/integration/test_refine_on_rig.py.
"""
import numpy as np
import pytest

from bench.scoring import score_look
from bench.strategy_lab import incidence, run_strategy
from gonio.driver.kinematics import eds_kinematics
from gonio.geometry.frames import exit_direction
from gonio.scan.adaptive1995 import Adaptive1995
from gonio.scan.plan import validate
from gonio.scan.refine import Refine
from gonio.scan.uniform import Uniform


def _exit_directions(plan, inc):
    """Sample-frame exit direction at the middle of every sweep."""
    out = []
    for s in plan.sweeps:
        pos = dict(s.fixed)
        pos[s.axis] = 0.5 * (s.start_deg + s.end_deg)
        out.append(exit_direction(pos[1], pos[2], pos[3], pos[4]))
    return np.array(out)


@pytest.mark.parametrize("theta_in", [0.0, 30.0, 60.0])
def test_uniform_plan_is_valid_and_spans_the_transmission_hemisphere(theta_in):
    inc = incidence(theta_in)
    plan = Uniform(spacing_deg=10.0).plan(inc)
    validate(plan, eds_kinematics())
    assert len(plan.sweeps) == 18                      # 180 deg of detector azimuth / 10 deg
    az = np.array([s.fixed[3] for s in plan.sweeps])
    assert len(np.unique(np.round(az, 6))) == 18
    # every sweep's middle looks into the transmission hemisphere (z_out < 0)
    x = _exit_directions(plan, inc)
    assert np.all(x[:, 2] < 0.0)
    # serpentine: consecutive sweeps run in opposite directions
    d = np.sign([s.end_deg - s.start_deg for s in plan.sweeps])
    assert np.all(d[1:] == -d[:-1])


def test_uniform_scanning_misses_a_delta_that_refine_finds_and_integrates():
    uni = run_strategy(Uniform(spacing_deg=5.0), "clear", 0.0)
    ref = run_strategy(Refine(), "clear", 0.0)
    s_uni = score_look(uni.look, "clear", 0.0, brtf=False)
    s_ref = score_look(ref.look, "clear", 0.0, brtf=False)
    # 5-deg sweeps pass beside the 0.5-deg straight-through peak: almost nothing is seen
    assert s_uni.tau < 0.1 * s_uni.tau_true
    # refine: tau_dh of the Fresnel-weighted delta (0.9183) to 1 %, in less rig time
    assert abs(s_ref.tau_rel_error) < 0.01, s_ref
    assert ref.total_rig_time_s < uni.total_rig_time_s


def test_refine_stops_early_on_a_lambertian_and_is_right():
    run = run_strategy(Refine(), "lambert", 0.0)
    uni = run_strategy(Uniform(spacing_deg=10.0), "lambert", 0.0)
    s = score_look(run.look, "lambert", 0.0, brtf=False)
    s_uni = score_look(uni.look, "lambert", 0.0, brtf=False)
    assert abs(s.tau_rel_error) < 3e-3 and s.tau_true == pytest.approx(1.0)
    # a smooth sample needs little past the pre-scan: no more rig time than uniform at 10 deg
    assert run.total_rig_time_s <= 1.1 * uni.total_rig_time_s
    assert abs(s.tau_rel_error) <= abs(s_uni.tau_rel_error) + 1e-3


def test_refine_plans_are_a_function_of_the_data():
    a = run_strategy(Refine(), "honeycomb", 0.0, seed=3)
    b = run_strategy(Refine(), "honeycomb", 0.0, seed=3)
    assert [p.sweeps for p in a.plans] == [p.sweeps for p in b.plans]
    assert len(a.plans) >= 2, "the pre-scan alone cannot resolve a delta-like peak"


def test_adaptive1995_puts_its_fine_strips_around_the_peak():
    inc = incidence(0.0)
    strategy = Adaptive1995(prescan_spacing_deg=10.0, threshold=0.05, depth=1)
    run = run_strategy(strategy, "polymer", 0.0)
    assert len(run.plans) == 2
    pre, fine = run.plans
    # the polymer's forward lobe sits on the straight-through direction (0, 0, -1): every
    # fine strip crosses it within a few degrees, and covers far less than a hemisphere
    for s in fine.sweeps:
        assert abs(s.end_deg - s.start_deg) < 90.0
        lo, hi = sorted((s.start_deg, s.end_deg))
        assert lo < 0.0 < hi
    x = _exit_directions(fine, inc)
    assert np.all(np.degrees(np.arccos(-x[:, 2])) < 15.0)
    validate(fine, eds_kinematics())
