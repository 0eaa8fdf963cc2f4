"""What the viewer's server hands the page for pab-opto files (without a browser): the
transmission and reflection files of one incidence become one entry whose points are the
files' lines, each on the hemisphere of its theta, with tau_dh and rho_dh integrated; a
malformed file is an entry naming the file and its line."""
import numpy as np

from gonio.view.data import load_view_files


def pabopto(path, theta_in, rows):
    path.write_text(f'#sample_name "foreign"\n#format: theta phi BSDF\n#intheta {theta_in}\n#inphi 0\n'
                    "#upphi 90\n" + "".join(f"{t} {p} {v}\n" for t, p, v in rows))
    return path


def test_pabopto_files_of_one_incidence_are_one_entry_with_their_points(tmp_path):
    grid = [(t, p) for t in range(5, 90, 10) for p in range(0, 360, 30)]
    t_rows = [(180 - t, p, 0.2 + 0.001 * t) for t, p in grid]
    r_rows = [(t, p, 0.01) for t, p in grid]
    t_file, r_file = pabopto(tmp_path / "t0.dat", 0, t_rows), pabopto(tmp_path / "r0.dat", 0, r_rows)
    bad = tmp_path / "broken.dat"
    bad.write_text("#intheta 0\n12 oops 3\n")
    files = load_view_files([str(t_file), str(bad), str(r_file)])
    errors = [f.error for f in files if f.error]
    assert len(errors) == 1 and str(bad) in errors[0] and ":2" in errors[0]
    (entry,) = [f for f in files if not f.error]
    assert entry.name == "t0.dat, r0.dat"
    (inc,) = entry.incidences
    got = sorted(zip(inc["points"]["theta_out_deg"], inc["points"]["phi_out_deg"], inc["points"]["brtf"]))
    assert np.allclose(got, sorted(t_rows + r_rows))
    assert len(inc["sides"]["transmission"]["index"]) == len(t_rows)
    assert len(inc["sides"]["reflection"]["index"]) == len(r_rows)
    assert inc["tau"]["value"] > 0.5 and inc["tau"]["sigma"] > 0 and 0 < inc["rho"]["value"] < 0.05


def test_a_raw_file_is_shown_as_gonio_reduce_reduces_it(tmp_path):
    """A raw file is reduced on the way: the page gets the points and tau_dh that `gonio
    reduce` writes for the same file."""
    from gonio.storage.reduced import read_reduced

    from ..cli_in_process import gonio
    raw, red = tmp_path / "lambert_raw.h5", tmp_path / "lambert.h5"
    r = gonio("measure", "--bus", "sim", "--sample", "lambert", "--theta-in", "20", "--strategy", "uniform",
              "--spacing", "30", "--seed", "5", "-o", str(raw))
    assert r.returncode == 0, r.stderr
    r = gonio("reduce", str(raw), "-o", str(red))
    assert r.returncode == 0, r.stderr
    reduced = read_reduced(red).incidences[0]
    (entry,) = load_view_files([str(raw)])
    assert entry.error is None and str(raw) in entry.name
    (inc,) = entry.incidences
    assert len(inc["points"]["brtf"]) == len(reduced.brtf)
    assert np.allclose(sorted(inc["points"]["brtf"]), sorted(reduced.brtf))
    assert abs(inc["tau"]["value"] - reduced.tau.value) <= 1e-12 * reduced.tau.value
    assert abs(inc["tau"]["sigma"] - reduced.tau.sigma) <= 1e-9 * reduced.tau.sigma
    assert 0.9 < inc["tau"]["value"] < 1.1          # a Lambertian diffuser transmits all (REFERENCE.md)
