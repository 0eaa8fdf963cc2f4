"""Impossible input is refused or flagged before anything moves or is computed
(docs/reliability.md): pab-opto values that are not finite, negative beyond the noise or
absurd, named by file and line; tau_dh above 1 beyond its sigma flagged as non-physical;
options that are not numbers refused as the command line is read; HDF5 files of the wrong
kind or cut short named as such by every command, and with mixed inputs the bad one."""
import json

import numpy as np
import pytest

from gonio.fit.synthetic import synthetic_run
from gonio.models.examples import aerogel_like
from gonio.storage.reduced import write_reduced

from ..cli_in_process import gonio

HEADER = '#sample_name "diffuser"\n#format: theta phi BSDF\n#intheta 0\n#inphi 0\n#upphi 90\n#colorimetry: CIE-Y\n'
HEADER_LINES = HEADER.count("\n")


def _pabopto(path, value_per_sr: float = 1 / np.pi, bad_row: int | None = None, bad: str = ""):
    """A transmission file of a Lambertian diffuser at normal incidence (tau_dh = pi
    value), every 2 deg of theta_out and 10 deg of phi_out; row bad_row's value replaced by
    `bad`.  Returns the file's line number of that row."""
    rows = [f"{t:g} {p:g} {value_per_sr!r}" for t in range(92, 181, 2) for p in range(0, 360, 10)]
    if bad_row is not None:
        t, p, _ = rows[bad_row].split()
        rows[bad_row] = f"{t} {p} {bad}"
    path.write_text(HEADER + "\n".join(rows) + "\n")
    return None if bad_row is None else HEADER_LINES + bad_row + 1


@pytest.mark.parametrize("bad, message", [
    ("-0.5", "BSDF value -0.5 1/sr is negative beyond the noise"),
    ("1e30", "BSDF value 1e+30 1/sr is not a measured value"),
    ("nan", "non-finite number"),
    ("-inf", "non-finite number"),
    ("1e999", "non-finite number"),
])
@pytest.mark.parametrize("command", [["integrate"], ["fit", "--model", "lambert", "-o", "fit.json"],
                                     ["export", "--format", "csv", "-o", "points.csv"], ["plot", "-o", "plots"]])
def test_an_impossible_pabopto_value_is_refused_naming_file_and_line(bad, message, command, tmp_path):
    line = _pabopto(tmp_path / "t0.dat", bad_row=100, bad=bad)
    r = gonio(command[0], "t0.dat", *command[1:], cwd=tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"t0.dat:{line}: " in r.stderr and message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t0.dat"], "nothing written"


def test_noise_just_below_zero_is_data_not_an_error(tmp_path):
    _pabopto(tmp_path / "t0.dat", bad_row=100, bad="-0.0002")     # the rig's own noise: ~2e-5 1/sr
    r = gonio("integrate", "t0.dat", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr


def test_a_tau_dh_above_one_beyond_sigma_is_flagged_as_non_physical(tmp_path):
    _pabopto(tmp_path / "right.dat")
    _pabopto(tmp_path / "bright.dat", value_per_sr=2 / np.pi)      # gives out twice what falls on it
    r = gonio("integrate", "right.dat", "--json", cwd=tmp_path)
    (row,) = json.loads(r.stdout)["incidences"]
    assert abs(row["tau_dh"] - 1.0) < 0.02 and row["non_physical"] is False and row["warnings"] == [], row
    r = gonio("integrate", "bright.dat", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    (row,) = d["incidences"]
    assert row["tau_dh"] > 1.9 and row["non_physical"] is True
    assert any("is non-physical (above 1 by" in w for w in row["warnings"]), row["warnings"]
    assert d["warnings"] and d["warnings"][0].startswith("bright.dat: theta_in 0 deg: tau_dh = ")
    text = gonio("integrate", "bright.dat", cwd=tmp_path).stdout
    assert "warning: bright.dat: theta_in 0 deg: tau_dh = " in text and "non-physical" in text, text


@pytest.mark.parametrize("option, value", [
    ("--theta-in", ""), ("--theta-in", "0,,30"), ("--theta-in", "0,nan"), ("--theta-in", "inf"),
    ("--phi-in", "nan"), ("--phi-in", "inf"), ("--phi-in", ""), ("--spacing", "nan"),
    ("--retro-exclusion-deg", "inf"),
])
@pytest.mark.parametrize("command", ["measure", "plan"])
def test_an_option_that_is_not_a_number_is_refused_before_anything_moves(option, value, command, tmp_path):
    args = {"--theta-in": "0", "--phi-in": "0", option: value}
    r = gonio(command, "--strategy", "uniform", *[x for kv in args.items() for x in kv],
              *(["--sample", "lambert"] if command == "measure" else []), "-o", "x.h5", cwd=tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"argument {option}: {value!r}: expected" in r.stderr, r.stderr
    assert "SIMULATED RIG" not in r.stderr and not (tmp_path / "x.h5").exists(), "nothing moved, nothing written"


@pytest.mark.parametrize("args", [["export", "--format", "directions", "--fit", "f.json", "--tolerance", "nan",
                                   "-o", "d.txt"],
                                  ["measure", "--sample", "lambert", "--theta-in", "auto", "--theta-max", "nan",
                                   "-o", "x.h5"],
                                  ["home", "--axes", "1,5"]])
def test_other_options_that_are_not_numbers_are_refused(args, tmp_path):
    r = gonio(*args, cwd=tmp_path)
    assert r.returncode == 2 and "argument --" in r.stderr and "expected" in r.stderr, r.stderr


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A good reduced file, a copy of it cut short in its data, one cut inside the HDF5
    signature, and an HDF5 file of somebody else's."""
    import h5py
    d = tmp_path_factory.mktemp("kinds")
    run = synthetic_run(aerogel_like().brtf, [0], rng=2, azimuth_step_deg=30.0, sample_name="aerogel-like")
    write_reduced(d / "good.h5", run)
    data = (d / "good.h5").read_bytes()
    (d / "cut.h5").write_bytes(data[: len(data) // 2])
    (d / "stub.h5").write_bytes(data[:6])
    with h5py.File(d / "other.h5", "w") as f:
        f.attrs["format"] = "someone-else/3"
    return d


COMMANDS = {"integrate": [], "fit": ["--model", "lambert", "-o", "fit.json"],
            "export": ["--format", "csv", "-o", "p.csv"], "plot": ["-o", "plots"], "reduce": ["-o", "r.h5"],
            "lamp-stability": ["-o", "lamp.json"]}


@pytest.mark.parametrize("command", list(COMMANDS))
@pytest.mark.parametrize("bad, message", [("cut.h5", "cut.h5 is a truncated HDF5 file ("),
                                          ("stub.h5", "stub.h5 is a truncated HDF5 file (6 bytes)"),
                                          ("other.h5", "other.h5 is an HDF5 file of format 'someone-else/3'")])
def test_every_command_names_a_truncated_or_foreign_hdf5_file(command, bad, message, files):
    r = gonio(command, bad, *COMMANDS[command], cwd=files)
    if command == "lamp-stability":       # a batch tool: leaves the bad file out and says why
        assert bad in r.stderr, r.stderr
    else:
        assert r.returncode == 2, r.stdout + r.stderr
        assert (message if bad != "other.h5" or command != "reduce" else "has format 'someone-else/3'") in r.stderr, \
            r.stderr
    assert "utf-8" not in r.stderr and "Traceback" not in r.stderr, r.stderr


@pytest.mark.parametrize("command", ["integrate", "fit", "plot"])
def test_with_mixed_inputs_the_bad_file_is_the_one_named(command, files):
    for bad in ("cut.h5", "stub.h5"):
        r = gonio(command, "good.h5", bad, *COMMANDS[command], cwd=files)
        assert r.returncode == 2, r.stdout + r.stderr
        assert r.stderr.startswith(f"gonio {command}: error: {bad} is a truncated HDF5 file"), r.stderr
        assert "good.h5" not in r.stderr, "the good file is not blamed"


def test_a_measurement_given_where_a_json_file_belongs_is_named(files):
    r = gonio("plot", "good.h5", "--fit", "good.h5", "-o", "plots", cwd=files)
    assert r.returncode == 2 and "good.h5: cannot read a fit file: not a text file" in r.stderr, r.stderr
    r = gonio("reduce", "good.h5", "--lamp-stability", "good.h5", "-o", "r.h5", cwd=files)
    assert r.returncode == 2 and "lamp stability file good.h5: not a text file" in r.stderr, r.stderr
