"""The slab model fitted to a measurement of the simulated slab, end to end: `gonio
measure` on the simulated rig (a coarse uniform scan at theta_in 0, 30, 60), `gonio
reduce`, `gonio fit --model slab:hg,n=1`.  The simulator's slab (omega 0.9, tau 2, g 0.6,
index-matched) has its own truth (pythonicdisort, sim/gonio_sim/samples/slab.py), so the
fit must find those parameters through the rig's kernel, noise and reduction.

About 40 s to measure, 45 s to reduce and 8 s to fit on an idle machine."""
import json

import numpy as np
import pytest

from .. import cli_in_process

TRUTH = {"omega": 0.9, "tau": 2.0, "g": 0.6}     # gonio_sim.samples.slab.Slab's defaults


def gonio(*args, cwd):
    r = cli_in_process.gonio(*args, cwd=cwd)
    assert r.returncode == 0, r.stderr[-3000:]
    return r


@pytest.fixture(scope="module")
def slab_fit(tmp_path_factory):
    d = tmp_path_factory.mktemp("slab")
    gonio("measure", "--sample", "slab", "--theta-in", "0,30,60", "--strategy", "uniform", "--spacing", "30",
          "--seed", "0", "-o", "raw.h5", cwd=d)
    gonio("reduce", "raw.h5", "-o", "run.h5", cwd=d)
    out = gonio("fit", "run.h5", "--model", "slab:hg,n=1", "-o", "fit.json", cwd=d)
    return json.loads((d / "fit.json").read_text()), out, d


@pytest.mark.slow
def test_slab_fit_finds_the_simulated_slabs_parameters_within_their_sigmas(slab_fit):
    doc, _, _ = slab_fit
    assert doc["format"] == "gonio-slab-fit" and doc["converged"]
    assert doc["undetermined"] == [] and doc["at_bound"] == []
    for name, value in TRUTH.items():
        sigma = doc["sigma"][name]
        # 5 sigma (scaled by chi^2/dof) plus 0.1 % of the value: the rig's systematics the
        # sigmas do not carry (lag, registration, the kernel's curvature), as for the aerogel
        assert abs(doc["params"][name] - value) < 5.0 * sigma + 1e-3 * value, (name, doc["params"][name], sigma)
    corr = np.array(doc["correlation"]["matrix"])
    assert doc["correlation"]["names"] == ["omega", "tau", "g"]
    assert np.allclose(corr, corr.T) and np.allclose(np.diag(corr), 1.0)


@pytest.mark.slow
def test_slab_models_diffuse_transmittance_is_the_measured_one(slab_fit):
    # the coarse uniform scan misses the unscattered beam, so the measured tau_dh is the
    # diffuse part; the model's (at the fitted parameters) must match it within 3 sigma + 0.5 %
    doc, out, _ = slab_fit
    for row in doc["incidences"]:
        assert row["tau_model_diffuse"] == pytest.approx(row["tau_measured"], rel=5e-3)
    assert "tau" in out.stdout and "+-" in out.stdout


def test_slab_fit_on_the_command_line_refuses_a_bad_model_string(tmp_path):
    r = cli_in_process.gonio("fit", "nonexistent.h5", "--model", "slab:mie", "-o", "fit.json", cwd=tmp_path)
    assert r.returncode == 2
    assert "gonio fit: error: slab model 'slab:mie': phase function 'mie' unknown" in r.stderr
    assert "Traceback" not in r.stderr
