"""One measurement on the simulated rig and its reduction, as a study needs it: the
host's own code path (gonio.measure.measure through the bus URI `sim?...`, then
gonio.reduce.pipeline.reduce_run), a temporary raw file, and the result against the
simulator's truth (benchmarks may ask the simulator; the host never does)."""
from __future__ import annotations

import dataclasses
import os
import pathlib
import tempfile
import time

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, measure
from gonio.reduce.pipeline import reduce_run


def incidence_rig_time_s(path) -> float:
    """Rig time of the first incidence: from the end of the lag calibration (where the
    strategy lab starts too) to the end of the incidence's last sweep."""
    import json
    from gonio.storage.raw import RawRun
    with RawRun(path) as run:
        end = lambda groups: max(json.loads(g.attrs["rig_time_s"])[1] for g in groups)  # noqa: E731
        return end(run.sweeps(run.incidences()[0])) - end(run.sweeps("calibration"))


def measure_and_reduce(sample: str, theta_in_deg: float, phi_in_deg: float, seed: int, strategy,
                       rate_hz: int = 2000, sim_options: dict | None = None, keep: str | None = None,
                       reduce: bool = True) -> dict:
    """tau_dh and its budget for one incidence, the truth, and the wall and rig time it took
    (rig_s the whole run, incidence_rig_s the incidence's own sweeps and moves).  keep: a
    path to keep the raw file at (with its measuring facts beside it, <keep>.json), so that
    reduce_and_score can reduce it again later without the rig."""
    import json
    opts = {"sample": sample, "seed": seed} | (sim_options or {})
    spec = parse_bus_uri("sim?" + "&".join(f"{k}={v}" for k, v in opts.items()), "bench")
    with tempfile.TemporaryDirectory(prefix="gonio-bench-") as tmp:
        path = pathlib.Path(keep) if keep else pathlib.Path(tmp) / "run.h5"
        t0 = time.perf_counter()
        with Device(spec) as dev:
            rig_s = measure(dev, path, MeasureOptions(sample, [theta_in_deg], phi_in_deg, rate_hz), strategy,
                            say=lambda *a, **k: None).rig_time_s
        measured = {"sample": sample, "theta_in_deg": theta_in_deg, "phi_in_deg": phi_in_deg, "seed": seed,
                    "rig_s": rig_s, "measure_wall_s": time.perf_counter() - t0}
        if keep:
            pathlib.Path(str(keep) + ".json").write_text(json.dumps(measured))
        return reduce_and_score(path, measured) if reduce else measured


def reduce_and_score(path, measured: dict) -> dict:
    """Reduces the raw file at `path` (gonio.reduce) and scores tau_dh against the truth of
    the run `measured` describes (sample, theta_in_deg, phi_in_deg, seed, rig_s, measure_wall_s)."""
    from gonio_sim import truth
    t1 = time.perf_counter()
    run, cal = reduce_run(path)
    t2 = time.perf_counter()
    inc_rig_s = incidence_rig_time_s(path)
    inc = run.incidences[0]
    b = inc.tau
    sample, theta_in_deg, phi_in_deg = measured["sample"], measured["theta_in_deg"], measured["phi_in_deg"]
    true = truth.tau_dh(sample, theta_in_deg, phi_in_deg)
    return {"sample": sample, "theta_in_deg": theta_in_deg, "phi_in_deg": phi_in_deg, "seed": measured["seed"],
            "truth": true, "tau": b.value, "sigma": b.sigma, "error": b.value - true,
            "budget": dataclasses.asdict(b), "points": int(len(inc.brtf)), "rig_s": measured["rig_s"],
            "incidence_rig_s": inc_rig_s,
            "measure_wall_s": measured["measure_wall_s"], "reduce_wall_s": t2 - t1, "pid": os.getpid(),
            "lamp_rel_uncertainty": cal.lamp_rel_uncertainty, "proportional_noise": cal.proportional_noise,
            "sigma_rel_reference": cal.reference.sigma_rel_uncertainty,
            "gain_sigma_rel": cal.gains.sigma_rel.tolist(), "gains_calibrated": cal.gains.calibrated.tolist()}
