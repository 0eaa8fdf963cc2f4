"""`gonio measure --theta-in auto`: the run starts from a few incidences, integrates each
finished one quickly and adds the theta_in where the interpolation between them is least
certain, until the tolerance is met.  On the simulated Lambertian diffuser (tau_dh 1 at
every incidence) up to 30 deg: it starts from 0, 15, 26.2 deg, and only the stretch
beyond the last one is uncertain, so it adds 30 deg and stops."""
import json

import h5py
import numpy as np
import pytest
from gonio_sim.samples import get_sample

from .. import cli_in_process


def gonio(*args, cwd):
    return cli_in_process.gonio(*args, cwd=cwd)


def test_auto_options_are_refused_where_they_do_not_apply(tmp_path):
    r = gonio("measure", "--sample", "lambert", "--theta-in", "0,30", "--incidence-tolerance", "0.01",
              "-o", "x.h5", cwd=tmp_path)
    assert r.returncode != 0 and "--theta-in auto" in r.stderr
    r = gonio("measure", "--sample", "lambert", "--theta-in", "auto", "--incidence-tolerance", "0",
              "-o", "x.h5", cwd=tmp_path)
    assert r.returncode != 0 and "expected > 0" in r.stderr
    r = gonio("measure", "--sample", "lambert", "--theta-in", "auto", "--max-incidences", "2",
              "-o", "x.h5", cwd=tmp_path)
    assert r.returncode != 0 and "at least the 3" in r.stderr
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.slow
def test_auto_adds_the_incidence_the_interpolation_needs_and_stops(tmp_path):
    r = gonio("measure", "--sample", "lambert", "--theta-in", "auto", "--incidence-tolerance", "0.05",
              "--theta-max", "30", "--max-incidences", "6", "--strategy", "uniform", "--spacing", "30",
              "--no-peak-block", "--seed", "1", "-o", "raw.h5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    with h5py.File(tmp_path / "raw.h5", "r") as f:
        thetas = json.loads(f.attrs["theta_in_deg"])
        groups = sorted(k for k in f if k.startswith("incidence_"))
        measured = [float(f[g].attrs["theta_in_deg"]) for g in groups]
        choices = [e["incidence_choice"] for e in json.loads(f.attrs["events"]) if "incidence_choice" in e]
    assert thetas == measured == [0.0, 15.0, 26.2, 30.0], (thetas, measured)
    assert [c["next_theta_in_deg"] for c in choices] == [30.0, None]
    assert choices[-1]["worst_interpolation_error"] < 0.05 < choices[0]["worst_interpolation_error"]
    # the quick values the choice was made from are the sample's tau_dh
    truth = np.array([get_sample("lambert").tau_dh(t) for t in thetas])
    quick = np.array(choices[-1]["values"])[:, 0]
    assert quick == pytest.approx(truth, rel=0.02), quick
    assert "theta_in 30 deg added" in r.stdout + r.stderr
