"""CSV of reduced points: one row per point, units in the column names."""
import csv

import numpy as np

from gonio.brtf import IncidenceBRTF, ReducedRun
from gonio.export.csv_points import COLUMNS, write_csv
from gonio.export.direction_list import write_direction_list
from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models import make_model
from gonio.models.adaptive import achieved_error, adapt


def test_csv_has_one_row_per_point_with_units_in_the_header(tmp_path):
    a = IncidenceBRTF(0.0, 0.0, [10.0, 120.0], [0.0, 45.0], [0.1, 0.2], [0.01, 0.02], solid_angle_sr=[0.001, 0.002])
    b = IncidenceBRTF(30.0, 90.0, [170.0], [180.0], [1.5], [0.05])
    path = write_csv(ReducedRun("s", [a, b]), tmp_path / "points.csv")
    rows = list(csv.reader(path.open()))
    assert tuple(rows[0]) == COLUMNS
    assert "brtf_per_sr" in rows[0] and "theta_out_deg" in rows[0]
    assert len(rows) == 4
    assert rows[1][4] == "reflection" and rows[2][4] == "transmission"
    assert float(rows[3][5]) == 1.5 and float(rows[3][0]) == 30.0 and rows[3][7] == ""
    assert float(rows[2][7]) == 0.002


def test_direction_list_round_trips_the_directions(tmp_path):
    x_in = unit_vectors_from_angles_deg(20.0, 0.0)
    f = lambda d: make_model("gauss").brtf([1.0, 5.0, 0.0], x_in, d) + 0.02
    disc = adapt(f, "transmission", 0.02, peak_directions=-x_in)
    err = achieved_error(disc, f)
    path = write_direction_list(disc, tmp_path / "dirs.txt", achieved=err, theta_in_deg=20.0)
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# gonio direction list")
    header = lines.index("theta_out_deg phi_out_deg brtf_per_sr")
    data = np.array([[float(v) for v in ln.split()] for ln in lines[header + 1:]])
    assert data.shape == (disc.n_directions, 3)
    assert np.all(data[:, 0] >= 90.0)
    assert np.allclose(data[:, 2], f(unit_vectors_from_angles_deg(data[:, 0], data[:, 1])), rtol=1e-6, atol=1e-9)


def test_direction_list_export_reports_its_error_curve_and_a_depth_beyond_the_cap(tmp_path):
    from gonio.export.formats import write_export
    from gonio.models.examples import two_stage_from
    peaked = two_stage_from("lambert+gauss", {"lambert.r_hh": [0.2], "gauss.amplitude": [5.0],
                                             "gauss.width_deg": [1.5], "gauss.tilt_deg": [0.0]})
    res = write_export("directions", tmp_path / "dirs.txt", model=peaked, theta_in_deg=20.0, tolerance=0.02)
    curve = res["curve"]
    assert [r["tolerance"] for r in curve] == [0.1, 0.05, 0.02, 0.01]
    assert [r["n_directions"] for r in curve] == sorted(r["n_directions"] for r in curve)
    chosen = next(r for r in curve if r["tolerance"] == 0.02)
    assert chosen["n_directions"] == res["n_directions"] and chosen["max_rel"] == res["max_rel"]
    text = (tmp_path / "dirs.txt").read_text()
    assert "# error curve" in text
    for r in curve:
        assert f"#   {r['tolerance']:g} {r['n_directions']} " in text
    assert res["warnings"] and "caps it at 7" in res["warnings"][0]
    assert "# warning: " in text
    header = text.splitlines().index("theta_out_deg phi_out_deg brtf_per_sr")
    assert all(ln.startswith("#") for ln in text.splitlines()[:header])
