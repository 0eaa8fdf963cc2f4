"""Tensor trees written from measured data (gonio.bsdf.tensor_tree), checked against
Radiance's own reader of the files (pyradiance's BSDF library, checkBSDF) and against the
closed forms of an analytic stand-in with MeasuredBSDF's methods (bsdf_standin.py)."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from gonio.bsdf import tensor_tree as tt
from gonio.export.radiance_tools import check_bsdf, direct_hemispherical, environment, run_tool

from .bsdf_standin import AnalyticBSDF

_QUERY_SCRIPT = r"""
import json, sys
import pyradiance.bsdf as b
req = json.loads(sys.stdin.read())
sd = b.load_file(req["path"])
print(json.dumps([float(b.query(sd, *q)[1]) for q in req["queries"]]))
"""


def radiance_query(path, queries):
    """BSDF values of a file by Radiance's library, for (theta_in, phi_in, theta_out,
    phi_out) in degrees in Radiance's BSDF frame (one process per file: the binding has
    crashed with several files loaded)."""
    proc = subprocess.run([sys.executable, "-c", _QUERY_SCRIPT], capture_output=True, text=True, env=environment(),
                          input=json.dumps({"path": str(path), "queries": [list(map(float, q)) for q in queries]}),
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    return np.array(json.loads(proc.stdout))


def radiance_angles(v):
    v = np.asarray(v, dtype=float)
    return math.degrees(math.acos(np.clip(v[2], -1, 1))), math.degrees(math.atan2(v[1], v[0])) % 360.0


def problems(report) -> list[str]:
    """checkBSDF's lines that report an error or a warning (its table header names the
    reciprocity error column: not one)."""
    return [line for line in report["text"].splitlines()
            if ("rror" in line or "arning" in line) and not line.startswith("Component\tReciprocity Error")]


def wrapped(tmp_path, grid, rank, depth, flag="-tf"):
    tree = tmp_path / "c.tre"
    tree.write_text(tt.reduce_grid(grid, rank, depth, 0.0))
    proc = run_tool("wrapBSDF", ["-a", "t3" if rank == 3 else "t4", "-s", "CIE-Y", flag, str(tree)], cwd=tmp_path)
    path = tmp_path / "encoded.xml"
    path.write_text(proc.stdout)
    return path


def test_square_and_disk_maps_are_inverse_and_equal_area():
    rng = np.random.default_rng(1)
    sx, sy = rng.uniform(0, 1, (2, 20000))
    dx, dy = tt.square_to_disk(sx, sy)
    bx, by = tt.disk_to_square(dx, dy)
    assert np.allclose(bx, sx, atol=1e-9) and np.allclose(by, sy, atol=1e-9)
    # equal area: uniform points of the square fall uniformly on the disk (rings of equal area)
    r2 = dx ** 2 + dy ** 2
    counts, _ = np.histogram(r2, bins=10, range=(0, 1))
    assert np.all(np.abs(counts / counts.mean() - 1) < 0.08), counts


def test_rank4_grid_layout_is_what_radiances_reader_looks_up(tmp_path):
    """Every value of a rank-4 grid encodes its index; Radiance's library, queried at the
    centre directions of cells, returns the value of exactly the cell the grid put there."""
    depth, n = 2, 4
    grid = (1.0 + np.arange(n ** 4, dtype=np.float32)).reshape(n, n, n, n)
    path = wrapped(tmp_path, grid, 4, depth)
    rng = np.random.default_rng(2)
    idx = rng.integers(0, n, (40, 4))
    queries = []
    for ix, iy, ox, oy in idx:
        dx, dy = tt.square_to_disk((ix + 0.5) / n, (iy + 0.5) / n)
        v_in = np.array([-dx, -dy, -math.sqrt(1 - dx * dx - dy * dy)])        # from the outside (z < 0)
        ex, ey = tt.square_to_disk((ox + 0.5) / n, (oy + 0.5) / n)
        v_out = np.array([ex, ey, math.sqrt(1 - ex * ex - ey * ey)])
        queries.append((*radiance_angles(v_in), *radiance_angles(v_out)))
    got = radiance_query(path, queries)
    want = 1.0 + np.ravel_multi_index(idx.T, (n, n, n, n))
    assert np.allclose(got, want, rtol=5e-4), np.c_[got, want][:8]


def test_rank3_grid_layout_and_its_rotation_are_what_radiances_reader_looks_up(tmp_path):
    """Rank 3: the incident index runs with 0.5 - 0.5 sin(theta_in) over half the range,
    the outgoing cells in the frame turned so that the incidence lies at azimuth 180 deg;
    turning incidence and exit together about the normal finds the same cell."""
    depth, n = 3, 8
    grid = (1.0 + np.arange(n // 2 * n * n, dtype=np.float32)).reshape(n // 2, n, n)
    path = wrapped(tmp_path, grid, 3, depth)
    rng = np.random.default_rng(3)
    idx = np.c_[rng.integers(0, n // 2, 40), rng.integers(0, n, (40, 2))]
    turns = rng.uniform(0, 2 * math.pi, 40)
    queries = []
    for (ix, ox, oy), a in zip(idx, turns):
        s = 1.0 - 2.0 * (ix + 0.5) / n
        v_in = tt._spin_z(np.array([-s, 0.0, -math.sqrt(1 - s * s)]), a)
        ex, ey = tt.square_to_disk((ox + 0.5) / n, (oy + 0.5) / n)
        v_out = tt._spin_z(np.array([ex, ey, math.sqrt(1 - ex * ex - ey * ey)]), a)
        queries.append((*radiance_angles(v_in), *radiance_angles(v_out)))
    got = radiance_query(path, queries)
    want = 1.0 + np.ravel_multi_index(idx.T, (n // 2, n, n))
    assert np.allclose(got, want, rtol=5e-4), np.c_[got, want][:8]


def test_tree_text_read_back_is_the_grid_where_nothing_is_culled():
    rng = np.random.default_rng(4)
    grid = rng.uniform(0.1, 2.0, (8, 16, 16)).astype(np.float32)
    full = tt.read_tree(tt.reduce_grid(grid, 3, 4, 0.0), 3, 4)
    assert np.allclose(full[:8], grid, rtol=1e-6)


PEAKED = AnalyticBSDF(lambert_t=0.15, lobe_amp=25.0, lobe_width_deg=3.0, lobe_tilt_deg=0.0, ring_amp=0.6,
                      ring_theta_deg=25.0, ring_width_deg=1.5, delta_t=0.1, lambert_r=0.08)


@pytest.fixture(scope="module")
def peaked_tree(tmp_path_factory):
    path = tmp_path_factory.mktemp("ttd") / "peaked.xml"
    res = tt.write_data_tensor_tree(PEAKED, path, measured={"front": [(0.0, 0.0), (30.0, 0.0), (60.0, 0.0)]},
                                    depth=5)
    return res


def test_hemispherical_sums_are_the_datas_at_measured_and_other_incidences(peaked_tree):
    res = peaked_tree
    assert res.rank == 3 and set(res.components) == {"Transmission Front", "Reflection Front"}
    report = check_bsdf(res.path)
    assert report["type"] == "Isotropic_Tensor_Tree", report["text"]
    assert {"Ext->Int Trans", "Exterior Refl"} <= set(report["components"]), report["text"]
    assert not problems(report), report["text"]
    for theta, rel in ((0.0, 0.01), (30.0, 0.01), (60.0, 0.01), (15.0, 0.02), (45.0, 0.02)):
        tau = PEAKED.hemispherical("Transmission Front", theta, 0.0)[0]
        got_t = direct_hemispherical(res.path, [(180.0 - theta, 0.0)], "transmission")[0]
        got_r = direct_hemispherical(res.path, [(180.0 - theta, 0.0)], "reflection")[0]
        print(f"theta_in {theta:4.1f}: tau {tau:.5f}, file {got_t:.5f} ({got_t / tau - 1:+.4f}); rho file {got_r:.5f}")
        assert got_t == pytest.approx(tau, rel=rel)
        assert got_r == pytest.approx(PEAKED.lambert_r, rel=0.005)
    comp = res.components["Transmission Front"]
    assert comp["moved_flux"] <= res.tolerance and comp["hemispherical_change"] <= 0.25 * res.tolerance
    # the peaked data keep fine leaves where they are peaked, and the flat reflection is culled to a few
    assert comp["leaves"] > 20 * res.components["Reflection Front"]["leaves"]


def test_the_delta_and_the_lobe_keep_their_flux_in_their_cells(peaked_tree):
    """At normal incidence the straight-through delta (0.1 of the flux) and the lobe sit
    in the four cells around the normal: Radiance's value there, times the cells'
    projected solid angle, is their flux."""
    res = peaked_tree
    n = 1 << res.depth
    cell_psa = math.pi / n ** 2
    # one of the four cells at the disk's centre, looked up by Radiance from normal incidence
    ex, ey = tt.square_to_disk(0.5 + 0.5 / n, 0.5 + 0.5 / n)
    v_out = np.array([ex, ey, math.sqrt(1 - ex * ex - ey * ey)])
    value = radiance_query(res.path, [(180.0, 0.0, *radiance_angles(v_out))])[0]
    # the lobe's flux in that cell (its value ~ the lobe's peak), plus the delta's whole flux
    # if the delta lies in it; the centre is the corner of four cells, the delta goes to one
    lobe_cell = PEAKED.lobe_amp * math.exp(-0.5 * (math.degrees(math.asin(math.hypot(ex, ey))) / 3.0) ** 2)
    print(f"cell at the normal: {value:.1f} 1/sr, delta alone {PEAKED.delta_t / cell_psa:.1f}, lobe ~{lobe_cell:.1f}")
    others = [tt.square_to_disk(0.5 + sx * 0.5 / n, 0.5 + sy * 0.5 / n) for sx, sy in ((-1, 1), (1, -1), (-1, -1))]
    vals = [value] + list(radiance_query(res.path, [(180.0, 0.0, *radiance_angles(
        np.array([x, y, math.sqrt(1 - x * x - y * y)]))) for x, y in others]))
    delta_flux = (max(vals) - min(vals)) * cell_psa
    assert delta_flux == pytest.approx(PEAKED.delta_t, rel=0.05)


def test_rank4_where_phi_in_was_measured_at_several_values(tmp_path):
    tilted = AnalyticBSDF(lambert_t=0.1, lobe_amp=8.0, lobe_width_deg=6.0, lobe_tilt_deg=15.0, spacing_deg=3.0)
    measured = {"front": [(0.0, 0.0), (40.0, 0.0), (40.0, 90.0)]}
    assert tt.rank_for(measured) == 4
    res = tt.write_data_tensor_tree(tilted, tmp_path / "r4.xml", measured=measured, depth=4,
                                    components=["Transmission Front"])
    report = check_bsdf(res.path)
    assert report["type"] == "Anisotropic_Tensor_Tree", report["text"]
    for theta, phi in ((40.0, 0.0), (40.0, 90.0)):
        tau = tilted.hemispherical("Transmission Front", theta, phi)[0]
        v = tt.radiance_from_lit("Transmission Front", tt._unit(theta, phi))
        got = direct_hemispherical(res.path, [radiance_angles(v)], "transmission")[0]
        print(f"rank 4, theta_in {theta:g} phi_in {phi:g}: tau {tau:.5f}, file {got:.5f}")
        assert got == pytest.approx(tau, rel=0.01)


def test_gonio_export_ttree_data_writes_a_tree_radiance_reads(tmp_path):
    """`gonio export run.h5 --format ttree-data` on a reduced file of the simulator's
    polymer (a 3-deg lobe) made from its truth: Radiance's library reads the measured
    tau_dh back at the measured incidences."""
    from gonio.bsdf.measured import MeasuredBSDF
    from gonio.storage.reduced import write_reduced

    from .truth_runs import truth_run
    run = truth_run("polymer", (0.0, 30.0, 60.0))
    h5 = tmp_path / "polymer_reduced.h5"
    write_reduced(h5, run)
    out = tmp_path / "polymer_tt.xml"
    proc = subprocess.run([sys.executable, "-m", "gonio.cli", "export", str(h5), "--format", "ttree-data", "--depth", "4",
                           "--tolerance", "0.02", "-o", str(out), "--json"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["format"] == "ttree-data" and summary["rank"] == 3 and summary["depth"] == 4
    # Transmission Back by reciprocity is left to Radiance's reader, which answers both
    # directions from the one transmission tree (checkBSDF reports Int->Ext Trans)
    assert set(summary["components"]) == {"Transmission Front", "Reflection Front"}
    report = check_bsdf(out)
    assert report["type"] == "Isotropic_Tensor_Tree" and not problems(report), report["text"]
    assert {"Ext->Int Trans", "Int->Ext Trans", "Exterior Refl"} <= set(report["components"]), report["text"]
    bsdf = MeasuredBSDF.from_run(run)
    for inc in run.incidences:
        t = inc.theta_in_deg
        got = direct_hemispherical(out, [(180.0 - t, 0.0)], "transmission")[0]
        print(f"polymer theta_in {t:g}: file tau {got:.5f}, measured {inc.tau.value:.5f}")
        assert got == pytest.approx(inc.tau.value, rel=0.01)
        assert got == pytest.approx(bsdf.hemispherical("Transmission Front", t, 0.0)[0], rel=0.01)
    # a --depth that is not a tensor tree's is refused with what is allowed
    bad = subprocess.run([sys.executable, "-m", "gonio.cli", "export", str(h5), "--format", "ttree-data", "--depth", "12",
                          "-o", str(tmp_path / "bad.xml")], capture_output=True, text=True, timeout=300)
    assert bad.returncode != 0 and "depth" in bad.stderr and "2..8" in bad.stderr, bad.stderr
