"""The command line: every command has --help; bad input is refused, by name, before
anything moves; --json is machine-readable."""
import json
import subprocess
import sys

import pytest

COMMANDS = ["status", "home", "plan", "measure", "reduce", "lamp-stability", "integrate", "fit", "export", "plot"]


def gonio(*args):
    return subprocess.run([sys.executable, "-m", "gonio.cli", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("cmd", COMMANDS)
def test_every_command_has_help(cmd):
    r = gonio(cmd, "--help")
    assert r.returncode == 0 and "usage: gonio" in r.stdout


@pytest.mark.parametrize("args, message", [
    (["measure", "--sample", "lambert", "--theta-in", "95", "-o", "x.h5"], "0..90"),
    (["measure", "--sample", "lambert", "--theta-in", "a,b", "-o", "x.h5"], "comma-separated numbers"),
    (["measure", "--sample", "lambert", "--theta-in", "0", "--rate", "5000", "-o", "x.h5"], "3333"),
    (["measure", "--sample", "lambert", "--theta-in", "0", "--strategy", "random", "-o", "x.h5"],
     "expected one of adaptive, refine, uniform"),
    (["status", "--bus", "can0"], "not a bus URI"),
    (["plan", "--strategy", "uniform", "--theta-in", "0", "--spacing", "0.001"], "0.05..30"),
    (["reduce", "missing.h5", "-o", "r.h5"], "missing.h5"),
    (["export", "--format", "klems-xml", "-o", "k.xml"], "--fit fit.json"),
])
def test_bad_input_is_refused_before_anything_moves(args, message, tmp_path):
    r = subprocess.run([sys.executable, "-m", "gonio.cli", *args], capture_output=True, text=True, cwd=tmp_path,
                       timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert message in r.stderr, r.stderr
    assert not (tmp_path / "x.h5").exists(), "nothing may be written for refused input"


def test_existing_output_is_never_overwritten(tmp_path):
    (tmp_path / "run.h5").write_bytes(b"precious")
    r = subprocess.run([sys.executable, "-m", "gonio.cli", "measure", "--sample", "lambert", "--theta-in", "0",
                        "-o", "run.h5"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and "exists" in r.stderr
    assert (tmp_path / "run.h5").read_bytes() == b"precious"


def test_plan_costs_without_a_rig_as_json():
    r = gonio("plan", "--strategy", "uniform", "--theta-in", "0,30", "--spacing", "10", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # 180 deg of detector azimuth behind the sample at 10 deg: 18 elevation sweeps per incidence
    assert d["sweeps"] == 36 and d["incidences"] == [0.0, 30.0] and d["rig_time_s"] > 36 * 8.0


def test_status_of_the_simulated_rig_says_it_is_simulated():
    r = gonio("status")
    assert r.returncode == 0, r.stderr
    assert "SIMULATED RIG" in r.stderr and "gonio-fw" in r.stdout
    d = json.loads(gonio("status", "--json").stdout)
    assert d["simulated"] is True and d["axes"]["4"]["homed"] is False


# -- gonio integrate on every kind of input it takes ------------------------------------------

@pytest.fixture(scope="module")
def lambert_run(tmp_path_factory):
    """A short measurement of the simulated Lambertian diffuser (truth tau_dh = 1) at
    theta_in 0: its raw file, the reduced file, and the transmission side written as a
    pab-opto file by another goniophotometer (full precision, one file)."""
    d = tmp_path_factory.mktemp("lambert")
    raw, red = d / "run_raw.h5", d / "run.h5"
    r = subprocess.run([sys.executable, "-m", "gonio.cli", "measure", "--strategy", "uniform", "--spacing", "30",
                        "--theta-in", "0", "--sample", "lambert", "-o", str(raw)],
                       capture_output=True, text=True, timeout=600)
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
    return {"raw": raw, "reduced": red, "pabopto": pab, "tau_reduced": inc.tau}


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
    assert "other.h5 is an HDF5 file of format 'someone-else/3'" in r.stderr and "gonio-raw/1" in r.stderr
