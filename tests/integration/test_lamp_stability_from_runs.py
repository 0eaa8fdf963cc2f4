"""`gonio lamp-stability RAW...` end to end on raw files of the simulated rig: it reads
each file's opening and closing reference rasters, counts the runs whose rasters
disagree (an arc jump came between them: the simulator's lamp says which), leaves out
a file it cannot read and says why, and writes constants `gonio reduce` accepts.  (Without
it, the command's helpers could be lost in an edit and no other test would notice.)"""
import json
import shutil

import h5py

from gonio.reduce.lamp_stability import LampStability
from gonio.reduce.lamp_stability_from_raw import raster_pair
from gonio_sim.lamp import Lamp

from ..cli_in_process import gonio
from ..hard_cases.rigrun import SweepsThroughBeam, measure_run


def _epochs_of_the_rasters(path, seed, interval_s):
    lamp = Lamp(seed, jump_interval_s=interval_s)
    with h5py.File(path) as f:
        ref = f["reference"]
        times = {json.loads(ref[n].attrs["sweep"])["tag"].split(":")[0]: int(ref[n]["time_us"][0])
                 for n in ref if n.startswith("sweep_")}
    return lamp.epoch(times["raster"]), lamp.epoch(times["closing"])


def test_the_jump_rate_and_change_come_from_the_runs_whose_rasters_disagree(tmp_path):
    plan = SweepsThroughBeam(3.0, 20.0, azimuths_deg=(178.0, 180.0, 182.0))   # three lines: an area to reduce
    steady = measure_run(tmp_path / "steady.h5", "clear", 0.0, plan, seed=4, arc_jump_interval_s=1e7)
    jumpy = measure_run(tmp_path / "jumpy.h5", "clear", 0.0, plan, seed=4, arc_jump_interval_s=5.0)
    o, c = _epochs_of_the_rasters(steady, 4, 1e7)
    assert o == c                                     # the simulator's lamp: no jump between the rasters
    o, c = _epochs_of_the_rasters(jumpy, 4, 5.0)
    assert c > o                                      # several
    p_steady, p_jumpy = raster_pair(steady), raster_pair(jumpy)
    assert p_steady.span_s > 0 and abs(p_steady.change) < 3e-6
    assert abs(p_jumpy.change) > 1e-5

    files = []
    for k in range(5):
        for name, src in (("steady", steady), ("jumpy", jumpy)):
            files.append(tmp_path / f"{name}-{k}.h5")
            shutil.copy(src, files[-1])
    (tmp_path / "broken.h5").write_bytes(b"not an HDF5 file")
    out = tmp_path / "lamp.json"
    r = gonio("lamp-stability", *map(str, files), str(tmp_path / "broken.h5"), "-o", str(out), "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    report = json.loads(r.stdout)
    assert list(report["skipped"]) == [str(tmp_path / "broken.h5")]
    st = LampStability.load(out)
    assert (st.runs, st.runs_with_jump) == (10, 5)
    assert st.jump_rate_per_s > 0 and abs(st.change_rms_rel - abs(p_jumpy.change)) < 0.5 * abs(p_jumpy.change)

    reduced = gonio("reduce", str(jumpy), "-o", str(tmp_path / "jumpy-reduced.h5"), "--lamp-stability", str(out),
                    "--json")
    assert reduced.returncode == 0, reduced.stdout + reduced.stderr
    assert json.loads(reduced.stdout)["calibration"]["lamp_stability"]["runs"] == 10
    assert not any("lamp constants" in w for w in json.loads(reduced.stdout)["warnings"])

    # a run from a real rig reduced without its lamp's constants is told that the lamp term
    # is the simulated rig's; with them, not
    hardware = tmp_path / "hardware.h5"
    shutil.copy(jumpy, hardware)
    with h5py.File(hardware, "a") as f:
        f.attrs["rig"] = "hardware"
    for extra, warned in (([], True), (["--lamp-stability", str(out)], False)):
        r = gonio("reduce", str(hardware), "-o", str(tmp_path / "hardware-reduced.h5"), *extra, "--json", "--force")
        assert r.returncode == 0, r.stdout + r.stderr
        w = [x for x in json.loads(r.stdout)["warnings"] if "lamp constants" in x]
        assert (len(w) == 1 and "simulated rig's lamp constants" in w[0] and "gonio lamp-stability" in w[0]) == warned, w
        # one incidence: nothing to take the slope of tau_dh in theta_in from, and it says so
        assert any("no neighbouring incidence" in x for x in json.loads(r.stdout)["warnings"])
