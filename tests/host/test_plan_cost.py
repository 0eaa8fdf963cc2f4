"""A plan's rig time is known before it runs: the estimate from the axes' kinematics
against the rig time the simulated controller actually takes for it."""
import pytest

from gonio.driver.axes import all_axes
from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.driver.kinematics import eds_kinematics
from gonio.execute import Executor
from gonio.scan.plan import Plan, Sweep, estimate_cost
from gonio.storage.raw import RawRun, RawWriter


def test_estimated_rig_time_matches_the_rig(tmp_path):
    plan = Plan([
        Sweep(4, -30.0, 30.0, 20.0, 2000, fixed_deg=((3, 170.0),)),
        Sweep(4, 30.0, -30.0, 20.0, 2000, fixed_deg=((3, 175.0),)),
        Sweep(4, -10.0, 40.0, 5.0, 500, fixed_deg=((3, -170.0), (2, 10.0))),
        Sweep(3, 150.0, 178.0, 30.0, 1000, fixed_deg=((4, 5.0),)),
    ], strategy="cost-test")
    with Device(parse_bus_uri("sim")) as dev:
        axes = all_axes(dev)
        for a in axes.values():
            a.enable()
            a.home()
        start = {n: a.position_deg() for n, a in axes.items()}
        writer = RawWriter(tmp_path / "raw.h5", {"sample_name": "test"})
        ex = Executor(dev, writer)
        estimate = estimate_cost(plan, ex.kinematics, start)
        t0 = dev.rig_time_s()
        ex.run(plan)
        took = dev.rig_time_s() - t0
        writer.close()
    assert took == pytest.approx(estimate.total_s, rel=0.03), (took, estimate.total_s)
    assert estimate.acquiring_s == pytest.approx(60 / 20 * 2 + 50 / 5 + 28 / 30)
    with RawRun(tmp_path / "raw.h5") as run:
        sweeps = run.sweeps("measure")
        assert [int(g.attrs["kept"]) for g in sweeps] == [len(g["seq"]) for g in sweeps]
        assert abs(int(sweeps[0].attrs["kept"]) - 6000) <= 1


def test_costing_needs_no_rig():
    kin = eds_kinematics()
    assert float(kin[4].increments_per_degree) == 800.0
    assert kin[4].max_velocity_deg_s == pytest.approx(30.0)
    plan = Plan([Sweep(4, -89.0, 89.0, 20.0, 2000, fixed_deg=((3, 180.0),))])
    c = estimate_cost(plan, kin)
    assert c.acquiring_s == pytest.approx(178 / 20)
    assert c.total_s > c.acquiring_s


def test_a_plan_beyond_the_limits_is_refused_before_anything_moves():
    from gonio.scan.plan import PlanError, validate
    kin = eds_kinematics()
    with pytest.raises(PlanError, match="outside the limits"):
        validate(Plan([Sweep(3, 150.0, 210.0, 30.0, 1000)]), kin)  # the run-out passes 185 deg
    with pytest.raises(PlanError, match="faster than axis 4"):
        validate(Plan([Sweep(4, -10.0, 10.0, 45.0)]), kin)
    with pytest.raises(PlanError, match="axis 2 at 95.000"):
        validate(Plan([Sweep(4, -10.0, 10.0, 5.0, fixed_deg=((2, 95.0),))]), kin)
