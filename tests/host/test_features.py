"""The feature-following strategy against the simulator's truth, on samples it was not
tuned on (a honeycomb of another aspect ratio at another incidence, smooth samples).

The strategy sees the data only; the truth here is the simulator's: the ring's polar
angle (Honeycomb.ring_polar_angles) and tau_dh (gonio_sim.truth.tau_dh).
"""
import json
import math

import numpy as np
import pytest

from bench.scoring import tau_value_of_points
from bench.strategy_lab import VirtualRig, incidence, run_strategy
from gonio.driver.kinematics import eds_kinematics
from gonio.scan.crossings import all_crossings
from gonio.scan.detector_space import Frame
from gonio.scan.feature_paths import find_paths
from gonio.scan.features import Features
from gonio.scan.line_errors import measured_lines
from gonio.scan.plan import validate
from gonio.scan.strategies import make_strategy
from gonio_sim import truth
from gonio_sim.samples import get_sample

from ..cli_in_process import gonio


def _prescan_paths(sample, theta_in):
    inc = incidence(theta_in)
    plan = next(Features().plans(inc))
    look = VirtualRig(sample, inc).measure(plan)
    return find_paths(all_crossings(measured_lines(look, Frame(inc))))


def test_the_pre_scan_finds_the_ring_of_a_honeycomb_it_has_not_seen():
    sample = get_sample("honeycomb", aspect=5.0)
    theta_in = 40.0
    paths = _prescan_paths(sample, theta_in)
    assert len(paths) == 1, paths
    x_in = np.array([math.sin(math.radians(theta_in)), 0.0, math.cos(math.radians(theta_in))])
    ring = math.degrees(math.pi - sample.ring_polar_angles(x_in)[0])   # its angle from the back normal
    p = paths[0]
    assert p.radius_deg == pytest.approx(ring, abs=0.2)
    # the ring is a circle about the sample normal: u = 0, e = 0 in detector coordinates
    assert math.degrees(math.acos(min(1.0, abs(float(p.n[0]))))) < 0.5


@pytest.mark.parametrize("name", ["lambert", "aerogel"])
def test_smooth_light_makes_no_path(name):
    assert _prescan_paths(get_sample(name), 30.0) == []


def test_the_rings_flux_and_the_estimate_of_what_the_reduction_makes_of_it_are_honest():
    """After the pre-scan and one pass of cross-sections: the cross-sections' flux is the
    ring's (the whole tau_dh of this honeycomb, which has no straight-through part at
    this incidence), and the strategy's estimate of the reduction's error in the strip
    bounds the error the reduction's value actually has."""
    sample = get_sample("honeycomb", aspect=6.0)
    theta_in = 45.0
    strategy = Features()
    run = run_strategy(strategy, sample, theta_in, seed=2, max_plans=3)
    tau_true = truth.tau_dh(sample, theta_in)
    assert sample.unobstructed_fraction(math.cos(math.radians(theta_in))) == 0.0
    for plan in run.plans:
        validate(plan, eds_kinematics())
    est = strategy.history[-1][1]                   # after the first pass of cross-sections
    (path,) = est["paths"]
    assert path["flux"] == pytest.approx(tau_true, rel=5e-3)
    n = len(run.plans[0].sweeps) + len(run.plans[1].sweeps)
    m = run.look.sweep < n
    value, _ = tau_value_of_points(run.look.x_out[m], run.look.brtf[m], run.look.sigma[m])
    actual = abs(value - tau_true)
    assert abs(path["reduction"] - value) < 0.01 * tau_true      # the strip holds the light
    assert actual <= path["err"] + est["err_rest"] * tau_true + 1e-3 * tau_true, (actual, path)


def test_features_is_a_named_strategy_and_takes_the_common_options():
    s = make_strategy("features", rate_hz=1000, spacing_deg=20.0, sides="both")
    assert isinstance(s, Features) and s.rate_hz == 1000 and s.spacing == 20.0
    assert s.parameters()["sides"] == "both"


def test_plan_uses_features_unless_told_otherwise():
    r = gonio("plan", "--theta-in", "30", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["strategy"] == "features"
    r = gonio("plan", "--strategy", "uniform", "--spacing", "10", "--theta-in", "30", "--json")
    assert json.loads(r.stdout)["strategy"] == "uniform"


def test_a_delta_on_the_ring_is_left_out_of_the_rings_flux():
    """A short honeycomb (aspect 1) at 20 deg sends part of its light straight on, a delta
    that lies on its ring: the ring's cross-sections leave the delta's box to refine, so
    their flux is the ring's alone, tau_dh less the straight-through part."""
    sample = get_sample("honeycomb", aspect=1.0)
    theta_in = 20.0
    strategy = Features()
    run_strategy(strategy, sample, theta_in, seed=1, max_plans=3)
    straight = sample.f_open * sample.unobstructed_fraction(math.cos(math.radians(theta_in)))
    assert straight > 0.3
    (path,) = strategy.history[-1][1]["paths"]      # after the first pass of cross-sections
    assert path["flux"] == pytest.approx(truth.tau_dh(sample, theta_in) - straight, rel=1e-2)
