"""The export entry point the CLI calls: every format from a fit.json or a run."""
import json

import pytest

from gonio.export.formats import FORMATS, write_export
from gonio.export.radiance_tools import check_bsdf
from gonio.fit.run_fit import fit_run
from gonio.fit.synthetic import synthetic_run
from gonio.models.examples import aerogel_like
from gonio.plot import save_all


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmt")
    run = synthetic_run(aerogel_like().brtf, [0, 30, 60], rng=2, azimuth_step_deg=15.0)
    rf = fit_run(run, "cosgauss", degree=1)
    return d, run, rf, rf.write_json(d / "fit.json")


def test_every_format_writes_from_the_cli_inputs(fitted):
    d, run, rf, fit_json = fitted
    out = {}
    out["radiance-cal"] = write_export("radiance-cal", d / "m.cal", model=fit_json)
    out["klems-xml"] = write_export("klems-xml", d / "k.xml", model=fit_json, n_sub=4, n_incident=1)
    out["klems-data"] = write_export("klems-data", d / "kd.xml", run=run)
    out["tensor-tree"] = write_export("tensor-tree", d / "t.xml", model=fit_json, depth=5)
    out["ttree-data"] = write_export("ttree-data", d / "ttd.xml", run=run, depth=4)
    out["pabopto"] = write_export("pabopto", d / "pab", run=run)
    out["csv"] = write_export("csv", d / "points.csv", run=run)
    out["directions"] = write_export("directions", d / "dirs.txt", model=fit_json, theta_in_deg=30.0, tolerance=0.05)
    assert set(out) == set(FORMATS)
    json.dumps(out, allow_nan=False)
    assert "fit.json" in (d / "m.cal").read_text()
    assert check_bsdf(d / "k.xml")["type"] == "Klems_Full"
    assert check_bsdf(d / "kd.xml")["type"] == "Klems_Full"
    assert out["klems-data"]["components"]["Transmission Front"] == "measured"
    assert check_bsdf(d / "t.xml")["type"] == "Isotropic_Tensor_Tree"
    assert check_bsdf(d / "ttd.xml")["type"] == "Isotropic_Tensor_Tree"
    assert out["ttree-data"]["rank"] == 3 and "Transmission Front" in out["ttree-data"]["components"]
    assert len(out["pabopto"]["paths"]) == 6
    assert out["directions"]["max_rel"] <= 0.05 * 1.05


def test_formats_refuse_missing_inputs(fitted):
    d, run, rf, fit_json = fitted
    with pytest.raises(ValueError, match="fitted model"):
        write_export("klems-xml", d / "x.xml", run=run)
    with pytest.raises(ValueError, match="reduced data"):
        write_export("csv", d / "x.csv", model=fit_json)
    with pytest.raises(ValueError, match="unknown export format"):
        write_export("ies", d / "x.ies", model=fit_json)


def test_all_plots_of_a_run(fitted, tmp_path):
    d, run, rf, fit_json = fitted
    paths = save_all(tmp_path, run, rf)
    assert len(paths) == 1 + 3 * len(run.incidences)
    assert all(p.stat().st_size > 10000 for p in paths)
