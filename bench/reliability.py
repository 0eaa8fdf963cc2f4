"""Study: faults survived -- the figures of docs/reliability.md "Faults survived".

Each scenario is the same short run (a Lambertian diffuser at normal incidence, uniform
sweeps 30 deg apart, no peak block, simulator seed 1) with one of the simulator's fault
hooks, or an interruption followed by gonio measure --resume; it is reduced and its
tau_dh compared with the clean run's.  What the table says per scenario: what the system
did, the SDO transfers asked again, the sweeps done again after a transient fault, the
samples lost in sequence gaps, the sweeps lost (stored sweeps missing against the clean
run), and tau_dh - tau_dh(clean) in units of their combined sigma.

    python -m bench.reliability [--quick]     (--quick: no 500-frame burst at idle)
"""
from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import h5py

from bench.stamp import write_result
from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device, DeviceError
from gonio.execute import executor
from gonio.measure import MeasureOptions, measure
from gonio.reduce.pipeline import reduce_run
from gonio.resume import ResumeError, resume
from gonio.scan.uniform import Uniform

BUS = "sim?sample=lambert&seed=1"
OPTIONS = MeasureOptions("lambert", [0.0], peak_block=False)
INTERRUPT_AT_SWEEP = 62     # of the run's 83 sweeps: the incidence's fourth (dark 16, reference 35, calibration 8)


def _quiet(*a):
    pass


class _InterruptAt:
    """run_sweep that raises KeyboardInterrupt (a Ctrl-C) at its n-th call."""

    def __init__(self, n):
        self.n, self.calls, self.real = n, 0, executor.run_sweep

    def __call__(self, *a, **kw):
        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return self.real(*a, **kw)


def one_run(path: Path, faults=(), interrupt_at: int | None = None) -> dict:
    """A run, and a resume when it stopped; what happened."""
    out = {"sdo_retries": 0, "stopped": None}
    t0 = time.monotonic()
    with Device(parse_bus_uri(BUS)) as dev:
        for kind, at_s, params in faults:
            dev.simulated_rig.schedule_fault(kind, at_s=at_s, **params)
        hook = _InterruptAt(interrupt_at) if interrupt_at else None
        if hook:
            executor.run_sweep = hook
        try:
            r = measure(dev, path, OPTIONS, Uniform(spacing_deg=30.0), say=_quiet)
            out["lost_by_sweep"] = r.lost_by_sweep
        except (DeviceError, KeyboardInterrupt) as e:
            out["stopped"] = str(e).splitlines()[0] if str(e) else "Ctrl-C"
        finally:
            if hook:
                executor.run_sweep = hook.real
        out["sdo_retries"] = dev.sdo_retries
    if out["stopped"]:
        with Device(parse_bus_uri(BUS)) as dev:
            r = resume(dev, path, say=_quiet)
            out["lost_by_sweep"] = r.lost_by_sweep
            out["sdo_retries"] += dev.sdo_retries
    out["wall_s"] = time.monotonic() - t0
    with h5py.File(path) as f:
        events = json.loads(f.attrs["events"])
        out["sweeps"] = {g: len(f[g]) for g in f if g in ("dark", "reference", "calibration", "incidence_00")}
        out["plan_status"] = str(f.attrs["plan_status"])
    out["sweeps_retried"] = sum(1 for e in events if "transient" in e)
    out["samples_lost"] = sum(out.pop("lost_by_sweep").values())
    reduced, _ = reduce_run(path)
    (inc,) = reduced.incidences
    out["tau_dh"], out["tau_sigma"] = inc.tau.value, inc.tau.sigma
    return out


def scenarios(quick: bool):
    yield "clean run", "", {}
    yield "1 % of frames dropped at random, whole run", "drop_to_host_rate", {
        "faults": [("drop_to_host_rate", 0.5, {"per_mille": 10, "seed": 7})]}
    yield "burst of 50 lost frames while positioning (SDO answers)", "", {
        "faults": [("drop_to_host", 41.3, {"count": 50})]}
    yield "burst of 500 lost frames in a sweep (stream)", "", {"faults": [("drop_to_host", 93.0, {"count": 500})]}
    if not quick:
        yield "burst of 500 lost frames while positioning (SDO answers)", "", {
            "faults": [("drop_to_host", 41.3, {"count": 500})]}
    yield "node reset mid-incidence, then --resume", "", {"faults": [("node_reset", 150.0, {})]}
    yield "SIGINT (Ctrl-C) mid-incidence, then --resume", "", {"interrupt_at": INTERRUPT_AT_SWEEP}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, _, kw) in enumerate(scenarios(args.quick)):
            try:
                row = {"scenario": name, **one_run(Path(tmp) / f"run{i}.h5", **kw)}
            except (DeviceError, ResumeError) as e:   # not survived: said in the table, not hidden
                row = {"scenario": name, "not_survived": str(e).splitlines()[0]}
            rows.append(row)
            print(json.dumps(row), flush=True)
    clean = rows[0]
    for r in rows:
        if "not_survived" in r:
            continue
        s = math.hypot(r["tau_sigma"], clean["tau_sigma"])
        r["tau_difference"] = r["tau_dh"] - clean["tau_dh"]
        r["difference_in_sigma"] = r["tau_difference"] / s if r is not clean else 0.0
        # sweeps of the clean run missing from this one (a resumed closing raster's superseded
        # sweeps are extra, not lost)
        r["sweeps_lost"] = sum(max(0, n - r["sweeps"].get(g, 0)) for g, n in clean["sweeps"].items())
    out = write_result("reliability", {"run": "lambert, theta_in 0, uniform 30 deg, no peak block, sim seed 1",
                                       "scenarios": rows})
    print(f"wrote {out}")
    for r in (r for r in rows if "not_survived" not in r):
        print(f"| {r['scenario']} | {r['stopped'] or 'completed'} | {r['sdo_retries']} | {r['sweeps_retried']} | "
              f"{r['samples_lost']} | {r['sweeps_lost']} | {r['tau_difference']:+.5f} ({r['difference_in_sigma']:+.2f} "
              f"sigma) |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
