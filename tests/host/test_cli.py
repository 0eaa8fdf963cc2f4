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
