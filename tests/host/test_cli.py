"""The command line: every command has --help; bad input is refused, by name, before
anything moves; --json is machine-readable.  The commands run in this interpreter; the
status of the simulated rig and the measurement behind the integrate tests run as
`python -m gonio.cli` in a fresh one, as a person would."""
import json
import subprocess
import sys

import pytest

from ..cli_in_process import gonio

COMMANDS = ["status", "home", "plan", "measure", "reduce", "lamp-stability", "integrate", "fit", "export", "plot"]


def gonio_subprocess(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "gonio.cli", *args], capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("cmd", COMMANDS)
def test_every_command_has_help(cmd):
    r = gonio(cmd, "--help")
    assert r.returncode == 0 and "usage: gonio" in r.stdout


@pytest.mark.parametrize("args, message", [
    (["measure", "--sample", "lambert", "--theta-in", "95", "-o", "x.h5"], "0..90"),
    (["measure", "--sample", "lambert", "--theta-in", "a,b", "-o", "x.h5"], "comma-separated numbers"),
    (["measure", "--sample", "lambert", "--theta-in", "0", "--rate", "5000", "-o", "x.h5"], "3333"),
    (["measure", "--sample", "lambert", "--theta-in", "0", "--strategy", "random", "-o", "x.h5"],
     "expected one of adaptive, features, refine, uniform"),
    (["status", "--bus", "can0"], "not a bus URI"),
    (["plan", "--strategy", "uniform", "--theta-in", "0", "--spacing", "0.001"], "0.05..30"),
    (["reduce", "missing.h5", "-o", "r.h5"], "missing.h5"),
    (["export", "--format", "klems-xml", "-o", "k.xml"], "--fit fit.json"),
    (["measure", "--sample", "lambert", "--theta-in", "0", "--faces", "top", "-o", "x.h5"],
     "argument --faces: invalid choice: 'top'"),
])
def test_bad_input_is_refused_before_anything_moves(args, message, tmp_path):
    r = gonio(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    assert message in r.stderr, r.stderr
    assert not (tmp_path / "x.h5").exists(), "nothing may be written for refused input"


def test_existing_output_is_never_overwritten(tmp_path):
    (tmp_path / "run.h5").write_bytes(b"precious")
    r = gonio("measure", "--sample", "lambert", "--theta-in", "0", "-o", "run.h5", cwd=tmp_path)
    assert r.returncode == 2 and "exists" in r.stderr
    assert (tmp_path / "run.h5").read_bytes() == b"precious"


def test_plan_costs_without_a_rig_as_json():
    r = gonio("plan", "--strategy", "uniform", "--theta-in", "0,30", "--spacing", "10", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # 180 deg of detector azimuth behind the sample at 10 deg: 18 elevation sweeps per incidence
    assert d["sweeps"] == 36 and d["incidences"] == [0.0, 30.0] and d["rig_time_s"] > 36 * 8.0


def test_status_of_the_simulated_rig_says_it_is_simulated():
    r = gonio_subprocess("status")
    assert r.returncode == 0, r.stderr
    assert "SIMULATED RIG" in r.stderr and "gonio-fw" in r.stdout
    d = json.loads(gonio_subprocess("status", "--json").stdout)
    assert d["simulated"] is True and d["axes"]["4"]["homed"] is False


# -- gonio integrate on every kind of input it takes ------------------------------------------

@pytest.fixture(scope="module")
def lambert_run(tmp_path_factory):
    """A short measurement of the simulated Lambertian diffuser (truth tau_dh = 1) at
    theta_in 0, made by replaying a saved plan (gonio plan -o; gonio measure --plan): the
    plan, its raw file, the reduced file, and the transmission side written as a pab-opto
    file by another goniophotometer (full precision, one file)."""
    d = tmp_path_factory.mktemp("lambert")
    plan, raw, red = d / "plan.json", d / "run_raw.h5", d / "run.h5"
    r = gonio("plan", "--strategy", "uniform", "--spacing", "30", "--theta-in", "0", "-o", str(plan))
    assert r.returncode == 0, r.stderr[-3000:]
    r = gonio_subprocess("measure", "--plan", str(plan), "--sample", "lambert", "-o", str(raw), timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    r = gonio("reduce", str(raw), "-o", str(red), "--json")
    assert r.returncode == 0, r.stderr[-3000:]
    from gonio.storage.reduced import read_reduced
    inc = read_reduced(red).incidences[0]
    pab = d / "foreign_T_theta0.dat"
    side = inc.theta_out_deg >= 90.0
    with pab.open("w") as fh:
        fh.write('#sample_name "lambert"\n#format: theta phi BSDF\n#intheta 0\n#inphi 0\n#upphi 90\n'
                 "#colorimetry: CIE-Y\n")
        for t, p, v in zip(inc.theta_out_deg[side], inc.phi_out_deg[side], inc.brtf[side]):
            fh.write(f"{float(t)!r} {float(p)!r} {float(v)!r}\n")
    return {"plan": plan, "raw": raw, "reduced": red, "pabopto": pab, "tau_reduced": inc.tau}


def integrate_json(*files):
    r = gonio("integrate", *map(str, files), "--json")
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout)["incidences"]


def _truth():
    from gonio_sim import truth
    return truth.tau_dh("lambert", 0.0)


def test_integrate_a_reduced_file_gives_the_truth_within_sigma(lambert_run):
    (row,) = integrate_json(lambert_run["reduced"])
    assert row["theta_in_deg"] == 0.0
    assert row["sigma"] < 1e-3 and abs(row["tau_dh"] - _truth()) <= 3 * row["sigma"], row


def test_integrate_a_raw_file_reduces_it_on_the_way(lambert_run):
    (row,) = integrate_json(lambert_run["raw"])
    assert row["tau_dh"] == pytest.approx(lambert_run["tau_reduced"].value, abs=1e-12), \
        "the raw file reduced on the way gives what gonio reduce gave"
    assert abs(row["tau_dh"] - _truth()) <= 3 * row["sigma"], row


def test_integrate_pabopto_files_from_another_goniophotometer(lambert_run):
    (row,) = integrate_json(lambert_run["pabopto"])
    assert row["file"] == lambert_run["pabopto"].name and row["theta_in_deg"] == 0.0
    # pab-opto files carry no uncertainty: the importer assumes 3 % per point
    assert row["sigma"] < 5e-3 and abs(row["tau_dh"] - _truth()) <= 3 * row["sigma"], row
    assert row["tau_dh"] == pytest.approx(lambert_run["tau_reduced"].value, abs=3e-4), \
        "the same points integrate to the same tau_dh whichever file they come in"


@pytest.mark.parametrize("content, message", [
    (b"#format: theta phi BSDF\n#intheta 0\n#inphi 0\n91 0 0.3\n92 x 0.3\n", "bad.dat:5: expected a data line"),
    (b"\x89HDF\r\n\x1a\n\xff\xfe not text", "bad.dat"),
])
def test_integrate_refuses_malformed_input_by_name(content, message, tmp_path):
    (tmp_path / "bad.dat").write_bytes(content)
    r = gonio("integrate", str(tmp_path / "bad.dat"))
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_integrate_refuses_an_hdf5_file_of_another_kind(tmp_path):
    import h5py
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["format"] = "someone-else/3"
    r = gonio("integrate", str(tmp_path / "other.h5"))
    assert r.returncode == 2, r.stderr
    assert "other.h5 is an HDF5 file of format 'someone-else/3'" in r.stderr and "gonio-raw/2" in r.stderr


# -- gonio measure --plan: a saved plan replayed ---------------------------------------------

def test_a_saved_plan_replays_sweep_for_sweep(lambert_run):
    import h5py
    saved = json.loads(lambert_run["plan"].read_text())
    with h5py.File(lambert_run["raw"]) as f:
        assert f.attrs["strategy"] == "replay:uniform" and f.attrs["plan_status"] == "executed"
        executed = json.loads(f.attrs["plan"])
        measured = [json.loads(f["incidence_00"][k].attrs["sweep"]) for k in sorted(f["incidence_00"])]
    assert executed["incidences"] == saved["incidences"] == [[0.0, 0.0]]
    assert [s for s in executed["sweeps"] if s["kind"] == "measure"] == saved["sweeps"] == measured


def test_a_multi_incidence_plan_keeps_every_incidence(tmp_path):
    r = gonio("plan", "--strategy", "uniform", "--spacing", "30", "--theta-in", "0,30", "-o", str(tmp_path / "p.json"))
    assert r.returncode == 0, r.stderr
    d = json.loads((tmp_path / "p.json").read_text())
    assert d["incidences"] == [[0.0, 0.0], [30.0, 0.0]]
    assert sorted({s["incidence"] for s in d["sweeps"]}) == [0, 1]


def _edited_plan(tmp_path, edit):
    r = gonio("plan", "--strategy", "uniform", "--spacing", "30", "--theta-in", "0,30", "-o", str(tmp_path / "p.json"))
    assert r.returncode == 0, r.stderr
    d = json.loads((tmp_path / "p.json").read_text())
    edit(d)
    (tmp_path / "bad.json").write_text(json.dumps(d))
    return "bad.json"


def _set(path, value):
    def edit(d):
        *head, last = path
        for k in head:
            d = d[k]
        d[last] = value
    return edit


@pytest.mark.parametrize("edit, message", [
    (_set(["sweeps", 2, "gain_stage"], 9), "bad.json: sweep 2: gain stage 9: expected 0..7"),
    (_set(["sweeps", 2, "speed"], 9), "bad.json: sweep 2 has unknown fields ['speed']"),
    (_set(["format"], "gonio-plan/0"), "format 'gonio-plan/0', expected 'gonio-plan/1'"),
    (_set(["incidences"], [[0, 0, 1]]), "'incidences' is [[0, 0, 1]]; expected a list of [theta_in, phi_in]"),
    (lambda d: d["sweeps"][1].pop("axis"), "bad.json: sweep 1 lacks ['axis']"),
    # checked against the rig's kinematics, on the rig, before anything moves
    (_set(["sweeps", 3, "velocity_deg_s"], 500.0), "bad.json: sweep 3 (uniform:3): 500.0 deg/s is faster than axis 4"),
    (_set(["sweeps", 7, "fixed_deg", 1, 1], 20.0), "sweep 7 (uniform:1) stands axis 2 at 20 deg, but its incidence 1 "
                                                   "(theta_in 30, phi_in 0 deg) needs 30 deg"),
    (_set(["sweeps", 0, "fixed_deg", 2, 1], 200.0), "bad.json: sweep 0 (uniform:0): axis 3 at 200.000 deg is outside"),
    (_set(["sweeps", 0, "incidence"], 5), "sweep 0 (uniform:0) belongs to incidence 5; the plan has incidences 0..1"),
])
def test_a_malformed_or_impossible_plan_is_refused_before_anything_moves(edit, message, tmp_path):
    name = _edited_plan(tmp_path, edit)
    r = gonio("measure", "--plan", name, "--sample", "lambert", "-o", "x.h5", cwd=tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    assert message in r.stderr, r.stderr
    assert "homed" not in r.stderr and not (tmp_path / "x.h5").exists(), "nothing moved, nothing written"


def test_a_plan_that_is_not_json_or_comes_with_its_own_options_is_refused(tmp_path):
    (tmp_path / "p.json").write_text('{"format": "gonio-plan/1", "sweeps": [')
    r = gonio("measure", "--plan", str(tmp_path / "p.json"), "--sample", "lambert", "-o", str(tmp_path / "x.h5"))
    assert r.returncode == 2 and "p.json: not JSON" in r.stderr, r.stderr
    r = gonio("measure", "--plan", str(tmp_path / "p.json"), "--theta-in", "0", "--sample", "lambert",
              "-o", str(tmp_path / "x.h5"))
    assert r.returncode == 2 and "--theta-in cannot go with it" in r.stderr, r.stderr
    r = gonio("measure", "--sample", "lambert", "-o", str(tmp_path / "x.h5"))
    assert r.returncode == 2 and "give --theta-in" in r.stderr, r.stderr


def test_rate_is_the_strategys_and_the_calibration_keeps_its_own(tmp_path):
    # at 100 samples/s the 0.5-deg reference beam would get a handful of samples per line
    # (at 50 samples/s: Sigma 9 % uncertain and tau_dh 12 % low), so the calibration plans
    # keep their own rate
    raw = tmp_path / "slow.h5"
    r = gonio("measure", "--sample", "lambert", "--theta-in", "0", "--strategy", "uniform", "--spacing", "30",
              "--rate", "100", "-o", str(raw))
    assert r.returncode == 0, r.stderr[-3000:]
    import h5py
    with h5py.File(raw) as f:
        rates = {group: {json.loads(f[group][n].attrs["sweep"])["rate_hz"] for n in f[group] if n.startswith("sweep_")}
                 for group in ("dark", "reference", "incidence_00")}
    assert rates == {"dark": {2000}, "reference": {2000}, "incidence_00": {100}}, rates
    red = gonio("reduce", str(raw), "-o", str(tmp_path / "slow_reduced.h5"), "--json")
    assert red.returncode == 0, red.stderr[-3000:]
    inc = json.loads(red.stdout)["incidences"][0]
    assert inc["budget"]["sigma_reference"] < 2e-3 and abs(inc["tau_dh"] - _truth()) <= 3 * inc["sigma"], inc
