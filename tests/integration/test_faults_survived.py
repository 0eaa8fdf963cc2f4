"""Transient faults are survived, and a run that cannot go on is continued with
gonio measure --resume: short simulated runs (a Lambertian diffuser at normal incidence,
a coarse uniform plan) with the simulator's fault hooks, each compared with the same run
without the fault.  The truth here is the simulator's: the fault is injected at a known
virtual instant, the sweeps it must not cost are counted in the file, and tau_dh of the
faulty run must agree with the clean run's within their combined sigma."""
import json
import math

import h5py
import numpy as np
import pytest

from gonio import cli
from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device, DeviceError
from gonio.measure import MeasureOptions, measure
from gonio.reduce.pipeline import reduce_run
from gonio.resume import resume
from gonio.scan.uniform import Uniform

BUS = "sim?sample=lambert&seed=1"
OPTIONS = MeasureOptions("lambert", [0.0], peak_block=False)
SPACING_DEG = 30.0
CLEAN_SWEEPS = {"dark": 16, "reference": 53, "calibration": 8, "incidence_00": 6}


def run(path, faults=(), bus=BUS):
    """One short run with faults [(kind, at_s, params)] scheduled; returns (device's SDO retries, result)."""
    with Device(parse_bus_uri(bus)) as dev:
        for kind, at_s, params in faults:
            dev.simulated_rig.schedule_fault(kind, at_s=at_s, **params)
        result = measure(dev, path, OPTIONS, Uniform(spacing_deg=SPACING_DEG), say=lambda *a: None)
        return dev.sdo_retries, result


def tau(path):
    reduced, _ = reduce_run(path)
    (inc,) = reduced.incidences
    return inc.tau.value, inc.tau.sigma


def sweep_counts(path):
    with h5py.File(path) as f:
        return {g: len(f[g]) for g in CLEAN_SWEEPS}


def events(path):
    with h5py.File(path) as f:
        return json.loads(f.attrs["events"])


def assert_within_sigma(path, clean):
    (t, s), (t0, s0) = tau(path), clean
    assert abs(t - t0) <= 2.0 * math.hypot(s, s0), f"tau_dh {t:.5f} +- {s:.5f} vs the clean run's {t0:.5f} +- {s0:.5f}"


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    path = tmp_path_factory.mktemp("clean") / "clean.h5"
    retries, _ = run(path)
    assert retries == 0 and sweep_counts(path) == CLEAN_SWEEPS
    return tau(path)


def test_a_burst_of_50_lost_frames_while_the_axes_position_costs_no_sweep(tmp_path, clean):
    # at 41.3 s of rig time the host positions the detector between two dark sweeps: the
    # rig is otherwise silent, so every one of the 50 frames lost is an SDO answer or a
    # statusword -- before the retries, the first lost answer ended the run
    path = tmp_path / "burst50.h5"
    retries, result = run(path, [("drop_to_host", 41.3, {"count": 50})])
    assert retries >= 10, "the lost answers were asked for again"
    assert sweep_counts(path) == CLEAN_SWEEPS and not result.lost_by_sweep
    transient = [e for e in events(path) if "transient" in e]
    assert transient and all(e["sweep"] == 8 for e in transient), "the sweep concerned, done again, is in the events"
    with h5py.File(path) as f:
        assert f.attrs["plan_status"] == "executed"
    assert_within_sigma(path, clean)


def test_one_percent_of_frames_lost_at_random_costs_only_the_samples_they_carried(tmp_path, clean):
    # from 0.5 s of rig time on, each frame the device sends is lost with probability 1 %:
    # stream frames (samples lost, said per sweep), SDO answers (asked again), reports
    path = tmp_path / "random1.h5"
    retries, result = run(path, [("drop_to_host_rate", 0.5, {"per_mille": 10, "seed": 7})])
    assert retries > 0, "answers were lost and asked for again"
    assert sweep_counts(path) == CLEAN_SWEEPS, "no sweep lost"
    lost = sum(result.lost_by_sweep.values())
    with h5py.File(path) as f:
        kept = sum(int(f[g][k].attrs["kept"]) for g in CLEAN_SWEEPS for k in f[g])
        assert f.attrs["plan_status"] == "executed"
    # two frames a sample: a sample is lost with 1 - 0.99^2 = 2 % probability
    assert 0.01 < lost / kept < 0.03, f"{lost} of {kept} samples lost"
    assert_within_sigma(path, clean)


def test_a_node_reset_mid_incidence_stops_the_run_and_resume_completes_it(tmp_path, clean, capsys):
    path = tmp_path / "reset.h5"
    with pytest.raises(DeviceError) as stop:
        run(path, [("node_reset", 150.0, {})])   # in the incidence's sweeps (90..170 s)
    assert "the controller restarted" in str(stop.value)
    assert f"gonio measure --resume {path}" in str(stop.value), "the message says how to go on"
    with h5py.File(path) as f:
        assert f.attrs["plan_status"] == "interrupted"
        before = {f"{g}/{k}": f[g][k]["detector_raw"][()] for g in f if g in CLEAN_SWEEPS for k in f[g]}
    (stopped,) = [e for e in events(path) if "stopped" in e]
    assert "restarted" in stopped["stopped"] and stopped["sweeps_kept"] == len(before)
    assert 0 < len([k for k in before if k.startswith("incidence_00/")]) < CLEAN_SWEEPS["incidence_00"]

    rc = cli.main(["measure", "--bus", BUS, "--resume", str(path)])   # a new session: a new rig, homed again
    out, err = capsys.readouterr()
    assert rc == 0, err[-3000:]
    assert sweep_counts(path) == CLEAN_SWEEPS, "the interrupted incidence continued, not measured again"
    with h5py.File(path) as f:
        assert f.attrs["plan_status"] == "executed"
        for name, data in before.items():   # nothing measured before the interruption is lost or changed
            np.testing.assert_array_equal(f[name]["detector_raw"][()], data, err_msg=name)
        plan = json.loads(f.attrs["plan"])
    # both sessions' sweeps, and the raster line the resumed one measured again to check the beam
    assert len(plan["sweeps"]) == sum(CLEAN_SWEEPS.values()) + 1, "the executed plan lists both sessions"
    assert any("resumed" in e for e in events(path)) and any("resume_check" in e for e in events(path))
    assert_within_sigma(path, clean)


def test_resume_refuses_a_finished_run_by_name(tmp_path, capsys):
    path = tmp_path / "done.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "gonio-raw/2"
        f.attrs["plan_status"] = "executed"
        f.attrs["measure_options"] = json.dumps({"sample_name": "lambert", "theta_in_deg": [0.0], "faces": ["front"]})
    rc = cli.main(["measure", "--bus", BUS, "--resume", str(path)])
    _, err = capsys.readouterr()
    assert rc == 2 and f"gonio measure: error: {path} is a finished run" in err and "Traceback" not in err
