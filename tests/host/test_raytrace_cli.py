"""`gonio raytrace`: a profile file in, pab-opto files and a summary out, read back by the
pab-opto importer and by `gonio integrate` like a measurement; bad input refused with
exit 2.  The lamella geometry is hand-computed: horizontal perfect mirrors, p = 12 mm,
w = 15 mm, lit at 45 deg in the profile plane: u = w tan(45) / p = 1.25, so a quarter
of the light reflects twice and leaves straight on, three quarters once and leave at the
profile-plane mirror image (theta_out 135, phi_out 90 instead of 270)."""
import json
import pathlib

import numpy as np
import pytest

from gonio.cli import main
from gonio.export.pabopto import read_pabopto
from gonio.raytrace.bins import direction_bins

PROFILE = {"name": "lamella test", "period_mm": 12,
           "elements": [{"type": "mirror", "polyline": [[0, 0], [0, -15]], "reflectance": 1.0}]}


def run_cli(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_raytrace_writes_what_integrate_and_the_importer_read(tmp_path, capsys):
    prof = tmp_path / "lam.json"
    prof.write_text(json.dumps(PROFILE))
    out = tmp_path / "out"
    code, text, err = run_cli(capsys, "raytrace", str(prof), "--theta-in", "0,45", "--rays", "20000",
                              "-o", str(out), "--json")
    assert code == 0, err
    summary = json.loads((out / "raytrace_summary.json").read_text())
    rows = {r["theta_in_deg"]: r for r in summary["incidences"]}
    assert rows[45.0]["tau"] == pytest.approx(1.0, abs=1e-12)
    files = sorted(out.glob("*.dat"))
    assert len(files) == 4
    run = read_pabopto(files)
    inc = {i.theta_in_deg: i for i in run.incidences}[45.0]
    bins = direction_bins(2.0)
    # the files hold the bins' centres: the BRTF times each bin's projected solid angle is
    # the flux fraction in it
    order = np.lexsort((np.round(inc.phi_out_deg, 6), np.round(inc.theta_out_deg, 6)))
    ref = np.lexsort((np.round(bins.phi_c, 6), np.round(bins.theta_c, 6)))
    frac = np.zeros(len(bins.theta_c))
    frac[ref] = inc.brtf[order] * bins.projected_sr[ref]
    assert frac.sum() == pytest.approx(1.0, abs=1e-6)
    mirrored = bins.index(np.array([[0.0, np.sin(np.pi / 4), -np.cos(np.pi / 4)]]))[0]
    straight = bins.index(np.array([[0.0, -np.sin(np.pi / 4), -np.cos(np.pi / 4)]]))[0]
    assert frac[mirrored] == pytest.approx(0.75, abs=0.01)
    assert frac[straight] == pytest.approx(0.25, abs=0.01)
    # a delta-like peak in one bin is no input for a point integrator (its Voronoi cell is
    # not the bin); blurred by 1 deg, as a real beam and real slats blur it, the traced
    # BRTF integrates back to the traced tau
    blurred = tmp_path / "blurred"
    code, text, err = run_cli(capsys, "raytrace", str(prof), "--theta-in", "0,45", "--rays", "20000",
                              "--spread", "1", "-o", str(blurred))
    assert code == 0, err
    code, text, err = run_cli(capsys, "integrate", *map(str, sorted(blurred.glob("*.dat"))), "--json")
    assert code == 0, err
    tau = {r["theta_in_deg"]: r for r in json.loads(text)["incidences"]}
    assert tau[45.0]["tau_dh"] == pytest.approx(1.0, abs=0.01)
    assert tau[0.0]["tau_dh"] == pytest.approx(1.0, abs=0.03)
    assert tau[45.0]["rho_dh"] == pytest.approx(0.0, abs=1e-3)


@pytest.mark.parametrize("profile,argv,expected", [
    ({"period_mm": 12}, (), "elements"),
    ({"period_mm": 12, "elements": [{"type": "lens"}]}, (), "type 'mirror', 'interface' or 'prism'"),
    (PROFILE, ("--theta-in", "95"), "0 <= theta_in < 90"),
    (PROFILE, ("--rays", "0"), "at least 1 ray"),
    (PROFILE, ("--spread", "-1"), "expected 0..10 deg"),
    (PROFILE, ("--bin-step", "7"), "90 / step a whole number"),
    ("{not json", (), "expected a JSON object"),
])
def test_bad_input_is_refused_with_exit_2(tmp_path, capsys, profile, argv, expected):
    prof = tmp_path / "p.json"
    prof.write_text(profile if isinstance(profile, str) else json.dumps(profile))
    code, text, err = run_cli(capsys, "raytrace", str(prof), "-o", str(tmp_path / "o"), "--rays", "10", *argv)
    assert code == 2
    assert err.startswith("gonio raytrace: error:") and expected in err
    assert "Traceback" not in err


def test_existing_output_needs_force(tmp_path, capsys):
    prof = tmp_path / "lam.json"
    prof.write_text(json.dumps(PROFILE))
    args = ("raytrace", str(prof), "--theta-in", "10", "--rays", "100", "-o", str(tmp_path / "o"))
    assert run_cli(capsys, *args)[0] == 0
    code, _, err = run_cli(capsys, *args)
    assert code == 2 and "--force" in err
    assert run_cli(capsys, *args, "--force")[0] == 0


def test_a_cell_file_is_traced_in_3d(tmp_path, capsys):
    """A file with depth_mm is a honeycomb cell: square, a = 3.5, h = 35, perfect walls,
    at theta_in 0 nothing touches a wall, at 30 deg (phi_in 90) every ray leaves at
    theta_out 150."""
    prof = tmp_path / "cell.json"
    prof.write_text(json.dumps({"name": "square cell", "depth_mm": 35, "elements": [
        {"type": "mirror", "polyline": [[0, 0], [3.5, 0], [3.5, 3.5], [0, 3.5], [0, 0]], "reflectance": 1.0}]}))
    code, text, err = run_cli(capsys, "raytrace", str(prof), "--theta-in", "0,30", "--rays", "5000",
                              "-o", str(tmp_path / "o"), "--json")
    assert code == 0, err
    rows = {r["theta_in_deg"]: r for r in json.loads(text)["incidences"]}
    assert rows[0.0]["tau"] == 1.0 and rows[30.0]["tau"] == pytest.approx(1.0, abs=1e-12)
    run = read_pabopto(sorted((tmp_path / "o").glob("*_T_*theta030*.dat")))
    inc = run.incidences[0]
    held = inc.brtf > 1e-3
    assert np.all(np.abs(inc.theta_out_deg[held] - 150.0) <= 1.0)
