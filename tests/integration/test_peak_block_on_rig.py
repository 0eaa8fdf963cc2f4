"""The peak block on the simulated rig with its real lamp: arc jumps at instants the host
does not know move the beam by ~0.02 deg (gonio_sim.lamp).  The simulator knows when
they happened; the host's check must tell an attempt with a jump from one without, and
a raster the jump split must come out right once the block has re-measured the peak."""
import json

import h5py
import numpy as np
import pytest

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, measure
from gonio.reduce.pipeline import reduce_run
from gonio.scan import peak_block
from gonio.scan.refine import Refine
from gonio_sim import truth
from gonio_sim.lamp import Lamp

from ..hard_cases.rigrun import SweepsThroughBeam, measure_run


def attempt_windows(path):
    """Per block attempt: (device time of its first and last sample in us, its check)."""
    with h5py.File(path) as f:
        rec = json.loads(f["incidence_00"].attrs["peak_block"])
        out = [(int(f[a["sweeps"][0]]["time_us"][0]), int(f[a["sweeps"][-1]]["time_us"][-1]), a["check"])
               for a in rec["attempts"]]
        return out, rec


@pytest.mark.parametrize("seed", [2, 3])
def test_the_check_fails_exactly_the_attempts_during_which_the_lamp_jumped(tmp_path, seed):
    # a raster of 15 elevation lines 0.1 deg apart over a clear sample's delta, and a lamp
    # that jumps every 20 s on average: the ~20-s block meets a jump more often than not
    interval = 20.0
    raster = np.round(np.arange(179.3, 180.71, 0.1), 6)
    path = measure_run(tmp_path / "clear.h5", "clear", 0.0, SweepsThroughBeam(3.0, 10.0, azimuths_deg=raster),
                       seed=seed, arc_jump_interval_s=interval)
    lamp = Lamp(seed, jump_interval_s=interval)
    windows, rec = attempt_windows(path)
    jumped = [lamp.epoch(t1) != lamp.epoch(t0) for t0, t1, _ in windows]
    assert any(jumped), "premise: a jump inside one of the attempts"
    for (t0, t1, check), j in zip(windows, jumped):
        assert check["stable"] == (not j), (t0 * 1e-6, t1 * 1e-6, check)
        if j:   # a jump's shift is ~0.02 deg: percents on the flank line, or mdeg along it
            assert abs(check["change_rel"]) > 1e-2 or abs(check["shift_deg"]) > 3e-3
    assert rec["accepted"] == rec["attempts"][-1]["sweeps"]
    if not windows[-1][2]["stable"]:
        # every attempt met a jump (seed 2: the ~20-s block against jumps every 20 s):
        # the last one is used, and the file says so
        assert len(windows) == peak_block.MAX_ATTEMPTS
        with h5py.File(path) as f:
            events = json.loads(f.attrs["events"])
        assert any("beam moved in each of" in e.get("warning", "") for e in events), events
    # the box rastered evenly (its own lines, not the strategy's 15), the check line twice
    box = peak_block.PeakBox.from_dict(rec["box"])
    assert len(rec["accepted"]) == len(peak_block.grid_lines(box)) + 1 > len(raster) + 1


def test_a_raster_split_by_an_arc_jump_comes_out_right_after_the_block(tmp_path):
    # seed 26: the lamp jumps between refine's passes over the delta (the premise, asserted
    # below); merged without the block, such passes make tau_dh 1.57 % high with a sigma
    # of 1e-4
    raw = tmp_path / "clear.h5"
    with Device(parse_bus_uri("sim?sample=clear&seed=26")) as dev:
        measure(dev, raw, MeasureOptions("clear", [0.0]), Refine(), say=lambda *a, **k: None)
    lamp = Lamp(26)
    windows, rec = attempt_windows(raw)
    with h5py.File(raw) as f:
        inside = [n for n in f["incidence_00"] if n not in {p.split("/")[-1] for p in rec["accepted"]}]
        t_first = int(f["incidence_00"][inside[0]]["time_us"][0])
        t_last = int(f["incidence_00"][inside[-1]]["time_us"][-1])
    assert lamp.epoch(t_last) > lamp.epoch(t_first), "premise: the lamp jumped during the strategy's passes"
    t0, t1, check = windows[-1]
    assert lamp.epoch(t0) == lamp.epoch(t1) and check["stable"]
    run, _ = reduce_run(raw)
    b = run.incidences[0].tau
    true = truth.tau_dh("clear", 0.0, 0.0)
    assert abs(b.value - true) <= 2 * b.sigma, f"tau {b.value:.6f} +- {b.sigma:.6f}, truth {true:.6f}"
    assert abs(b.value - true) <= 3e-4 * true
