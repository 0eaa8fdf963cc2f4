"""Planning the reflection hemisphere: plans with sides=reflection or both stay within
the axes' limits (the EDS's, and a travel with its seam at the lamp, 5..355 deg, as
DESIGN.md 3 puts it), never sample inside the detector's shadow about the lamp, and with
sides=both cover both hemispheres; the choice is recorded in the plan's parameters.
Refine on the virtual rig (bench/strategy_lab.py, the simulator's instrument truth)
finds a pane's specular peak and integrates rho_dh to the truth."""
import dataclasses

import numpy as np
import pytest

from bench.strategy_lab import incidence, run_strategy
from gonio import sphere
from gonio.brtf import IncidenceBRTF
from gonio.driver.kinematics import eds_kinematics
from gonio.geometry import angles_deg_from_unit_vectors
from gonio.geometry.frames import exit_direction
from gonio.scan import detector_space
from gonio.scan.adaptive1995 import Adaptive1995
from gonio.scan.plan import validate
from gonio.scan.refine import Refine
from gonio.scan.retro_shadow import RETRO_EXCLUSION_DEG
from gonio.scan.strategy import first_stage_plan
from gonio.scan.uniform import Uniform
from gonio_sim import truth


def sampled_positions_deg(sweep, step_deg=0.01):
    """(azimuth, elevation) along a sweep's window, every step_deg."""
    n = max(2, int(abs(sweep.end_deg - sweep.start_deg) / step_deg) + 1)
    along = np.linspace(sweep.start_deg, sweep.end_deg, n)
    fixed = sweep.fixed
    az = along if sweep.axis == 3 else np.full(n, fixed[3])
    el = along if sweep.axis == 4 else np.full(n, fixed[4])
    return az, el


def angle_from_lamp_deg(az_deg, el_deg):
    """Angle of detector directions from +X_lab, the lamp (DESIGN.md 3)."""
    c = np.cos(np.radians(el_deg)) * np.cos(np.radians(az_deg))
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def first_plan(strategy, theta_in):
    return next(strategy.plans(incidence(theta_in)))


STRATEGIES = [lambda sides: Uniform(spacing_deg=2.0, sides=sides),
              lambda sides: Refine(sides=sides),
              lambda sides: Adaptive1995(prescan_spacing_deg=2.0, sides=sides)]


@pytest.mark.parametrize("make", STRATEGIES, ids=["uniform", "refine", "adaptive"])
@pytest.mark.parametrize("theta_in", [0.0, 1.0, 30.0, 60.0])
def test_reflection_sweeps_stay_out_of_the_shadow_and_within_the_limits(make, theta_in):
    plan = first_plan(make("reflection"), theta_in)
    validate(plan, eds_kinematics())
    assert plan.sweeps
    closest = min(angle_from_lamp_deg(*sampled_positions_deg(s)).min() for s in plan.sweeps)
    assert closest >= RETRO_EXCLUSION_DEG - 1e-6, f"a sweep samples {closest:.3f} deg from the lamp"
    # the lines reach the shadow's edge (they stop there, they are not dropped)
    assert closest < RETRO_EXCLUSION_DEG + 2.0
    mid = np.array([exit_direction(s.fixed[1], s.fixed[2], *(
        (0.5 * (s.start_deg + s.end_deg), s.fixed[4]) if s.axis == 3 else (s.fixed[3], 0.5 * (s.start_deg + s.end_deg))))
        for s in plan.sweeps])
    assert np.all(mid[:, 2] > 0.0), "every reflection sweep looks into the front hemisphere"


def test_a_wider_exclusion_is_planned_around():
    plan = first_plan(Uniform(spacing_deg=2.0, sides="reflection", retro_exclusion_deg=6.0), 0.0)
    closest = min(angle_from_lamp_deg(*sampled_positions_deg(s)).min() for s in plan.sweeps)
    assert 6.0 - 1e-6 <= closest < 7.0
    assert plan.parameters["retro_exclusion_deg"] == 6.0


@pytest.mark.parametrize("theta_in", [0.0, 45.0])
def test_sides_both_covers_both_hemispheres(theta_in):
    plan = first_plan(Uniform(spacing_deg=5.0, sides="both"), theta_in)
    validate(plan, eds_kinematics())
    assert plan.parameters["sides"] == "both"
    inc = incidence(theta_in)
    # sample-frame directions along every sweep: the polar angles from the front normal
    # of both hemispheres, each spanned from near its pole to near grazing, all round
    x = np.concatenate([exit_direction(inc.rotation_deg, inc.swivel_deg, *sampled_positions_deg(s, 0.5))
                        for s in plan.sweeps])
    theta, phi = angles_deg_from_unit_vectors(x)
    for front in (True, False):
        t = theta[theta < 90] if front else 180.0 - theta[theta > 90]
        p = phi[theta < 90] if front else phi[theta > 90]
        assert t.min() < 3.0 and t.max() > 87.0
        assert np.all(np.histogram(p, bins=36, range=(0, 360))[0] > 0)
    t_only = first_plan(Uniform(spacing_deg=5.0), theta_in)
    r_only = first_plan(Uniform(spacing_deg=5.0, sides="reflection"), theta_in)
    assert len(plan.sweeps) == len(t_only.sweeps) + len(r_only.sweeps)
    assert t_only.parameters["sides"] == "transmission"


def test_the_choice_of_sides_is_in_the_plan_that_is_saved():
    plan = first_stage_plan(Refine(sides="reflection"), [(0.0, 0.0), (30.0, 0.0)])
    assert plan.parameters["sides"] == "reflection"
    with pytest.raises(ValueError, match="sides 'front'"):
        Refine(sides="front")


@pytest.fixture
def seam_at_the_lamp(monkeypatch):
    """The azimuth axis' travel 5..355 deg: its seam at the lamp (DESIGN.md 3)."""
    kin = dict(eds_kinematics())
    kin[3] = dataclasses.replace(kin[3], limits_deg=(5.0, 355.0))
    monkeypatch.setattr(detector_space, "detector_kinematics", lambda axis: kin[axis])
    return kin


@pytest.mark.parametrize("theta_in", [0.0, 30.0, 60.0])
def test_plans_follow_a_travel_with_its_seam_at_the_lamp(seam_at_the_lamp, theta_in):
    for make in STRATEGIES[:2] + [lambda sides: Adaptive1995(prescan_spacing_deg=5.0, sides=sides)]:
        for s in first_plan(make("both"), theta_in).sweeps:
            az, el = sampled_positions_deg(s)
            assert np.all((az >= 5.0) & (az <= 355.0)), s
            assert angle_from_lamp_deg(az, el).min() >= RETRO_EXCLUSION_DEG - 1e-6, s
    for sides in ("transmission", "reflection"):
        plan = first_plan(Refine(sides=sides), theta_in)
        validate(plan, seam_at_the_lamp)
        for s in plan.sweeps:
            az, el = sampled_positions_deg(s)
            assert np.all((az >= 5.0) & (az <= 355.0))
            assert angle_from_lamp_deg(az, el).min() >= RETRO_EXCLUSION_DEG - 1e-6
        # the plane line (elevation 0) is still measured, in parts, on both sides of the seam
        plane = [s for s in plan.sweeps if s.axis == 3]
        span = sum(abs(s.end_deg - s.start_deg) for s in plane)
        assert span > 170.0 - 2 * RETRO_EXCLUSION_DEG - 12.0, span


@pytest.mark.parametrize("sample,theta_in", [("clear", 30.0), ("polymer", 30.0)])
def test_refine_finds_the_specular_peak_on_the_virtual_rig(sample, theta_in):
    strategy = Refine(sides="reflection")
    run = run_strategy(strategy, sample, theta_in)
    look = run.look
    merged = sphere.merge_directions(look.x_out, look.brtf, look.sigma)
    theta, phi = angles_deg_from_unit_vectors(merged.vectors)
    inc = sphere.integrate_incidence(IncidenceBRTF(theta_in, 0.0, theta, phi, merged.values, merged.sigmas))
    true = truth.rho_dh(sample, theta_in)
    assert abs(inc.rho.value - true) < 2e-3 * true, (inc.rho.value, true)
    # the brightest sample sits on the mirror direction theta_out = theta_in, phi_out = 180
    k = int(np.argmax(merged.values))
    assert abs(theta[k] - theta_in) < 0.1 and abs(((phi[k] - 180.0 + 180.0) % 360.0) - 180.0) < 0.2
    assert all(h["side"] == "reflection" for h in strategy.history[0])
