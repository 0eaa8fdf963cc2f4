"""A run that stops in the middle keeps what it measured and what it meant to measure:
the raw file's `plan` attribute is written when the run starts (plan_status "planned"),
replaced by the plan as executed only at its end, and a run that stops keeps the plan
as planned with plan_status "interrupted" and a "stopped" event naming the cause.  Here the controller resets
(gonio_sim fault node_reset) during the dark; the run fails at once, naming
the restart, and the file still tells what was planned."""
import json

import h5py
import pytest

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device, DeviceError
from gonio.measure import MeasureOptions, measure
from gonio.scan.uniform import Uniform


def test_an_interrupted_run_has_its_plan_and_names_the_restart(tmp_path):
    raw = tmp_path / "interrupted.h5"
    with Device(parse_bus_uri("sim?sample=lambert&seed=1")) as dev:
        dev.simulated_rig.schedule_fault("node_reset", at_s=40.0)   # in the dark, after homing
        with pytest.raises(DeviceError, match=r"the controller restarted \(boot-up seen at 40\.0"):
            measure(dev, raw, MeasureOptions("lambert", [0.0, 30.0]), Uniform(spacing_deg=30.0), say=lambda *a: None)
    with h5py.File(raw) as f:
        assert f.attrs["plan_status"] == "interrupted"
        stop = [e for e in json.loads(f.attrs["events"]) if "stopped" in e]
        assert len(stop) == 1 and "the controller restarted" in stop[0]["stopped"]
        plan = json.loads(f.attrs["plan"])
        assert 0 < len(f["dark"]) < 16 and "reference" not in f and "incidence_00" not in f
    assert plan["strategy"] == "uniform" and plan["incidences"] == [[0.0, 0.0], [30.0, 0.0]]
    expect = [s.to_dict() for k, t in enumerate((0.0, 30.0))
              for s in Uniform(spacing_deg=30.0).plan(_incidence(k, t)).sweeps]
    assert plan["sweeps"] == expect


def _incidence(k, theta):
    from gonio.geometry import axes_for_incidence
    from gonio.scan.strategy import Incidence
    return Incidence(k, theta, 0.0, *axes_for_incidence(theta, 0.0))
