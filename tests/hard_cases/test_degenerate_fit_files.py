"""Fits near degenerate parameters, all the way into files (a hard case): a
cosgauss lobe whose amplitude vanishes (exactly zero at some incidences, so its width
and tilt are undetermined) and a lobe sitting on the normal at normal incidence.  The
per-incidence fits themselves are tested in tests/host/test_fit_per_incidence.py
(test_a_vanishing_lobe_fixes_its_width_and_tilt_and_says_so, test_a_lobe_at_the_normal_
converges_and_reports_the_correlation_with_the_cosine_term); here: the two-stage model
built from such fits, fit.json, the reduced file and every export written from them
hold finite numbers only, and what the model predicts is still the data's BRTF."""
import dataclasses
import json
import re

import numpy as np
import pytest

from gonio.brtf import ReducedRun
from gonio.export.formats import write_export
from gonio.fit.run_fit import fit_run, read_fit_json
from gonio.fit.synthetic import synthetic_incidence
from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models import make_model
from gonio.storage.reduced import read_reduced, write_reduced

NON_FINITE = re.compile(r"(?<![A-Za-z_])(nan|inf|infinity)(?![A-Za-z_])", re.IGNORECASE)


def _strict_json(path):
    def refuse(token):
        raise AssertionError(f"{path} holds {token}")
    return json.loads(path.read_text(), parse_constant=refuse)


def _finite_text(path):
    """The file's text without its comments (Radiance {...}, XML <!-- -->) holds no
    non-finite number."""
    text = re.sub(r"\{[^{}]*\}|<!--.*?-->", " ", path.read_text(), flags=re.DOTALL)
    m = NON_FINITE.search(text)
    assert m is None, f"{path.name} holds {m.group(0)!r} at {m.start()}: {text[max(0, m.start() - 80):m.end() + 40]!r}"
    return text


TRUTH = {0.0: 0.2, 20.0: 0.1, 40.0: 0.0, 60.0: 0.0}   # the lobe's amplitude a4 per theta_in


@pytest.fixture(scope="module")
def degenerate_run():
    # the lobe's amplitude falls to exactly 0 from 40 deg on; at 0 deg the lobe is on the normal
    m = make_model("cosgauss")
    rng = np.random.default_rng(3)
    incs = [synthetic_incidence(lambda xi, xo, a4=a4: m.brtf([0.02, 0.15, 0.8, a4, 8.0, 0.0], xi, xo), t, 0.0,
                                rng=rng, azimuth_step_deg=15.0) for t, a4 in TRUTH.items()]
    return ReducedRun("degenerate-lobe", incs, {"synthetic": True}), m


def test_degenerate_fits_reach_files_as_finite_numbers_or_not_at_all(tmp_path, degenerate_run):
    run, m = degenerate_run
    # 'auto': a4 falls linearly in theta_in itself (kinked at 0), which no line in the
    # curves' even variable 1 - cos(theta_in) follows; auto takes the cubic through the points
    rf = fit_run(run, "cosgauss", degree="auto")
    fits = {f.theta_in_deg: f for f in rf.fits}
    assert set(fits) == {0.0, 20.0, 40.0, 60.0}, [f.reason for f in rf.failures]
    for t in (40.0, 60.0):
        f = fits[t]
        assert f.converged, f.message
        assert {"a5", "a6"} <= set(f.fixed) and any("not supported by the data" in w for w in f.warnings), \
            (t, f.fixed, f.warnings)
        assert abs(f.params[3]) < 4 * f.sigma_dict()["a4"]
    assert fits[0.0].converged and np.all(np.isfinite(fits[0.0].covariance))
    fit_json = rf.write_json(tmp_path / "fit.json", include_residuals=True)
    _strict_json(fit_json)
    model, back, _ = read_fit_json(fit_json)
    # the two-stage model built from those fits is finite everywhere and still the data's BRTF
    d = unit_vectors_from_angles_deg(np.linspace(91, 179.9, 60), 180.0)
    for t, a4 in TRUTH.items():
        x_in = unit_vectors_from_angles_deg(t, 0.0)
        pred = model.brtf(x_in, d)
        true = m.brtf([0.02, 0.15, 0.8, a4, 8.0, 0.0], x_in, d)
        assert np.all(np.isfinite(pred))
        assert np.max(np.abs(pred - true)) < 0.1 * np.max(true) + 5e-3, (t, np.max(np.abs(pred - true)))
    out = {"radiance-cal": write_export("radiance-cal", tmp_path / "m.cal", model=fit_json),
           "klems-xml": write_export("klems-xml", tmp_path / "k.xml", model=fit_json, n_sub=4, n_incident=1),
           "tensor-tree": write_export("tensor-tree", tmp_path / "t.xml", model=fit_json, depth=5),
           "csv": write_export("csv", tmp_path / "points.csv", run=run)}
    json.dumps(out, allow_nan=False)
    for name in ("m.cal", "k.xml", "t.xml", "points.csv"):
        _finite_text(tmp_path / name)
    write_reduced(tmp_path / "run.h5", run)
    again = read_reduced(tmp_path / "run.h5")
    for inc in again.incidences:
        assert np.all(np.isfinite(inc.brtf)) and np.all(np.isfinite(inc.sigma))


def test_a_non_finite_value_is_refused_by_the_reduced_file_with_a_clear_error(tmp_path, degenerate_run):
    run, _ = degenerate_run
    inc = run.incidences[2]
    bad = ReducedRun(run.sample_name, [dataclasses.replace(inc, brtf=np.where(np.arange(inc.brtf.size) == 7, np.inf,
                                                                               inc.brtf))], run.metadata)
    with pytest.raises(ValueError, match="non-finite"):
        write_reduced(tmp_path / "bad.h5", bad)
    assert not (tmp_path / "bad.h5").exists() or not read_reduced_ok(tmp_path / "bad.h5")


def read_reduced_ok(path) -> bool:
    try:
        read_reduced(path)
        return True
    except Exception:
        return False
