"""Incomplete is said (docs/reliability.md): a run stopped part-way (here by a Ctrl-C at
the rig, through the real measurement) is reduced as far as it goes, and `gonio reduce`
and `gonio integrate` -- text and --json, from the raw file and from the reduced one --
say that it did not finish, which incidences were planned but not measured, which one was
cut short, and where a hemisphere's coverage is too low to be a measurement."""
import json

import h5py
import pytest

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, measure
from gonio.scan.uniform import Uniform

from ..cli_in_process import gonio


class CtrlCAfter:
    """A progress display (what gonio measure passes the executor) through which the
    person at the rig presses Ctrl-C after `sweeps` sweeps of the plan numbered `plan`
    among those named `name` (uniform 0: the first incidence's, 1: the second's)."""

    def __init__(self, plan: int, sweeps: int, name: str = "uniform"):
        self.plan, self.sweeps, self.name = plan, sweeps, name
        self.plans, self.done = -1, 0

    def add_task(self, description, total):
        if description.startswith(self.name):
            self.plans += 1
            if self.plans == self.plan and self.sweeps == 0:
                raise KeyboardInterrupt
        return description

    def update(self, task, advance, description):
        if task.startswith(self.name) and self.plans == self.plan:
            self.done += 1
            if self.done == self.sweeps:
                raise KeyboardInterrupt


def _measured(path, progress=None):
    """The simulated Lambertian diffuser at theta_in 0 and 30 (six uniform sweeps each, 100
    samples/s): stopped by `progress`, or whole."""
    with Device(parse_bus_uri("sim?sample=lambert&seed=4")) as dev:
        opts = MeasureOptions("lambert", [0.0, 30.0], lag_calibration=False, closing_reference=False)
        strategy = Uniform(spacing_deg=30.0, velocity_deg_s=30.0, rate_hz=100)
        if progress is None:
            measure(dev, path, opts, strategy, say=lambda *a, **k: None)
            return path
        with pytest.raises(KeyboardInterrupt):
            measure(dev, path, opts, strategy, progress, say=lambda *a, **k: None)
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("incomplete")
    return {"cut": _measured(d / "cut.h5", CtrlCAfter(plan=1, sweeps=2)),
            "one": _measured(d / "one.h5", CtrlCAfter(plan=1, sweeps=0)),
            "early": _measured(d / "early.h5", CtrlCAfter(plan=0, sweeps=3, name="reference:")),
            "whole": _measured(d / "whole.h5"), "dir": d}


def _reduce_json(raw, out):
    r = gonio("reduce", str(raw), "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout)


def test_the_raw_file_of_a_stopped_run_says_it_is_planned_not_executed(runs):
    with h5py.File(runs["cut"]) as f:
        assert f.attrs["plan_status"] != "executed"
        assert len(f["incidence_00"]) == 6 and len(f["incidence_01"]) == 2


def test_reduce_says_the_run_did_not_finish_and_which_incidence_was_cut_short(runs):
    d = _reduce_json(runs["cut"], runs["dir"] / "cut-reduced.h5")
    assert d["complete"] is False
    first, cut = d["incomplete"]
    assert first.startswith("the run did not finish (plan_status '"), first
    assert cut == "incidence 1 (front face, theta_in 30 deg, phi_in 0 deg) stopped after 2 of its 6 planned sweeps"
    assert d["warnings"][:2] == d["incomplete"]
    at30 = d["incidences"][1]
    assert at30["coverage"] < 0.9 and any("of the hemisphere (below 90 %)" in w for w in at30["warnings"]), at30
    assert d["incidences"][0]["warnings"] == [], "the finished incidence has nothing to warn of"
    text = gonio("reduce", str(runs["cut"]), "-o", str(runs["dir"] / "cut-text.h5")).stdout
    assert "\nwarning: the run did not finish" in text and "stopped after 2 of its 6 planned sweeps" in text, text


def test_reduce_names_the_incidences_planned_but_not_measured(runs):
    d = _reduce_json(runs["one"], runs["dir"] / "one-reduced.h5")
    assert [i["theta_in_deg"] for i in d["incidences"]] == [0.0]
    assert d["complete"] is False
    assert "1 of the 2 planned incidences were not measured: incidence 1 (front face, theta_in 30 deg, " \
           "phi_in 0 deg)" in d["incomplete"], d["incomplete"]


def test_a_run_stopped_in_its_reference_beam_fails_saying_both_why(runs):
    r = gonio("reduce", str(runs["early"]), "-o", str(runs["dir"] / "early-reduced.h5"))
    assert r.returncode == 2, r.stdout + r.stderr
    assert "the reference raster has " in r.stderr, r.stderr
    assert " -- the run did not finish (plan_status '" in r.stderr
    assert "Traceback" not in r.stderr and not (runs["dir"] / "early-reduced.h5").exists()


def test_integrate_says_it_of_the_raw_file_and_of_the_reduced_one(runs):
    reduced = runs["dir"] / "one-for-integrate.h5"
    assert gonio("reduce", str(runs["one"]), "-o", str(reduced)).returncode == 0
    for source in (runs["one"], reduced):
        r = gonio("integrate", str(source), "--json")
        assert r.returncode == 0, r.stderr[-3000:]
        warnings = json.loads(r.stdout)["warnings"]
        assert warnings[0].startswith(f"{source}: the run did not finish"), warnings
        assert any("planned incidences were not measured" in w for w in warnings), warnings
        text = gonio("integrate", str(source)).stdout
        assert f"\nwarning: {source}: the run did not finish" in text, text


def test_a_finished_run_warns_of_nothing_of_the_kind(runs):
    d = _reduce_json(runs["whole"], runs["dir"] / "whole-reduced.h5")
    assert d["complete"] is True and d["incomplete"] == []
    assert not [w for w in d["warnings"] if "did not finish" in w or "hemisphere (below" in w], d["warnings"]
    assert all(i["coverage"] > 0.9 and i["non_physical"] is False for i in d["incidences"]), d["incidences"]
