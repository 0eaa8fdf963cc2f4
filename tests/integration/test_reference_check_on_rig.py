"""The reference raster's check on the simulated rig: an arc jump inside the opening
raster (seed 2: at 72.4 s of rig time) moves the beam between its lines; without the
check Sigma, the integral of two beams, is 0.2 % off, and the closing reference's
disagreement makes the run's sigma 2.7e-3.  With the check the raster runs again, the
reduction takes the second, and tau_dh is right to 1e-4."""
import json

import h5py

from gonio.reduce.pipeline import reduce_run
from gonio.scan.uniform import Uniform
from gonio_sim import truth
from gonio_sim.lamp import Lamp

from ..hard_cases.rigrun import measure_run


def test_a_reference_raster_split_by_an_arc_jump_is_measured_again(tmp_path):
    path = measure_run(tmp_path / "lambert.h5", "lambert", 0.0, Uniform(10.0, 30.0, 200), seed=2)
    lamp = Lamp(2)
    with h5py.File(path) as f:
        ref = f["reference"]
        superseded = json.loads(ref.attrs["superseded"])
        sweeps = {n: json.loads(ref[n].attrs["sweep"])["tag"] for n in ref if n.startswith("sweep_")}
        checks = [f"/reference/{n}" for n, t in sorted(sweeps.items()) if t in ("check:first", "check:last")]
        times = {n: (int(f[n]["time_us"][0]), int(f[n]["time_us"][-1])) for n in checks}
    # two attempts at the opening raster, each bracketed by its check line; the first
    # one had the jump inside it and is superseded, the second had none
    assert len(checks) == 4
    (a0, _), (_, a1), (b0, _), (_, b1) = (times[n] for n in checks)
    assert lamp.epoch(a1) > lamp.epoch(a0) and lamp.epoch(b1) == lamp.epoch(b0)
    assert checks[0] in superseded and checks[1] in superseded
    assert checks[2] not in superseded and checks[3] not in superseded
    assert len(superseded) == 33              # 31 raster lines and the two check passes
    run, cal = reduce_run(path)
    b = run.incidences[0].tau
    assert abs(cal.lamp_change) < 1e-4, cal.lamp_change      # opening and closing Sigma agree
    assert b.sigma < 3e-4 and abs(b.value - truth.tau_dh("lambert", 0.0)) <= 2 * b.sigma, b
