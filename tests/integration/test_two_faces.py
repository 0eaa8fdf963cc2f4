"""A run of both faces (gonio measure --faces both) on the simulated rig, of a sample
whose faces differ (the laminate: a diffusing film on a pane): the operator turns the
sample over between the faces, the raw file records every incidence's and sweep's face,
the reduction gives IncidenceBRTFs on the right faces whose tau_dh match the
simulator's truth for that face within sigma (and not the other face's), reciprocity
between the faces holds on the data, and a gonio-raw/1 file (front face only) still
reduces.  Short: one incidence per face, 20-deg sweeps at 200 samples/s."""
import json
import shutil

import h5py
import numpy as np
import pytest

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, measure
from gonio.reduce.pipeline import reduce_run
from gonio.scan.uniform import Uniform
from gonio.storage.file_kind import RAW, file_kind
from gonio.storage.raw import RawFileError, RawRun
from gonio_sim import truth

SAMPLE, THETA_IN = "laminate", 20.0


@pytest.fixture(scope="module")
def two_faced_run(tmp_path_factory):
    raw = tmp_path_factory.mktemp("faces") / "laminate.h5"
    said = []
    with Device(parse_bus_uri(f"sim?sample={SAMPLE}&seed=4")) as dev:
        result = measure(dev, raw, MeasureOptions(SAMPLE, [THETA_IN], lag_calibration=False,
                                                  faces=("front", "back")),
                         Uniform(spacing_deg=20.0, rate_hz=200), say=said.append)
        hands = [a for _, a in dev.simulated_rig.operator.log]
    reduced, cal = reduce_run(raw)
    return raw, result, said, hands, reduced, cal


def test_the_operator_turns_the_sample_between_the_faces(two_faced_run):
    raw, result, said, hands, _, _ = two_faced_run
    assert hands == ["remove_sample", "insert_sample", "turn_sample", "remove_sample"]
    assert any("turned over, back face to the lamp" in s for s in said)
    with h5py.File(raw) as f:
        assert f.attrs["format"] == "gonio-raw/2"
        assert json.loads(f.attrs["faces"]) == ["front", "back"]
        assert json.loads(f.attrs["incidence_faces"]) == ["front", "back"]
        assert [f[g].attrs["face"] for g in ("incidence_00", "incidence_01")] == ["front", "back"]
        # the same axis angles set the incidence on either face (the frame turns with the sample)
        assert f["incidence_00"].attrs["swivel_deg"] == f["incidence_01"].attrs["swivel_deg"]
        for g, face in (("incidence_00", "front"), ("incidence_01", "back")):
            assert {f[g][s].attrs["face"] for s in f[g]} == {face}
        # the holder was empty for the reference beam, and the dark has no face either
        assert not any("face" in f["reference"][s].attrs for s in f["reference"])
        events = json.loads(f.attrs["events"])
        assert [e["face"] for e in events if e.get("operator") == "turn_sample"] == ["back"]
    plan = result.plan
    assert plan.incidences == [(THETA_IN, 0.0), (THETA_IN, 0.0)]
    assert {s.incidence for s in plan.sweeps if s.kind == "measure"} == {0, 1}


def test_each_face_reduces_to_its_own_transmittance(two_faced_run):
    _, _, _, _, reduced, _ = two_faced_run
    assert [(i.face, i.theta_in_deg) for i in reduced.incidences] == [("front", THETA_IN), ("back", THETA_IN)]
    tau = {}
    for inc in reduced.incidences:
        expected = truth.tau_dh(SAMPLE, THETA_IN, face=inc.face)
        t = inc.tau
        assert abs(t.value - expected) <= 3 * t.sigma + 2e-4, (inc.face, t.value, expected, t.sigma)
        assert np.all(inc.theta_out_deg[inc.transmission] >= 90)
        tau[inc.face] = t
    # the faces differ by far more than either sigma, as the truth says they do (5.4 %)
    front, back = truth.tau_dh(SAMPLE, THETA_IN), truth.tau_dh(SAMPLE, THETA_IN, face="back")
    assert front / back - 1 > 0.05
    assert abs(tau["front"].value - tau["back"].value) > 10 * np.hypot(tau["front"].sigma, tau["back"].sigma)


def test_reciprocity_between_the_faces_holds_on_the_data(two_faced_run):
    _, _, _, _, reduced, _ = two_faced_run
    rec = reduced.metadata["reciprocity"]
    assert rec["failures"] == 0 and rec["warnings"] == []
    (pair,) = rec["pairs"]
    assert pair["kind"] == "transmission"
    assert (pair["a"]["face"], pair["b"]["face"]) == ("front", "back")
    # front lit from (20, 0) read at the back source's direction in the front frame, (160, 180)
    assert pair["a"]["theta_out_deg"] == pytest.approx(180.0 - THETA_IN)
    assert pair["a"]["phi_out_deg"] == pytest.approx(180.0)
    assert abs(pair["deviation_sigma"]) < 3.0
    assert abs(pair["ratio"] - 1.0) < 3.0 * pair["ratio_sigma"] and pair["ratio_sigma"] < 0.01


def test_a_raw_1_file_reads_as_the_front_face(two_faced_run, tmp_path):
    raw, _, _, _, reduced, _ = two_faced_run
    old = tmp_path / "old.h5"
    shutil.copy(raw, old)
    with h5py.File(old, "r+") as f:          # as the version before faces wrote it
        f.attrs["format"] = "gonio-raw/1"
        for k in ("faces", "incidence_faces"):
            del f.attrs[k]
        del f["incidence_01"]
        for g in ("incidence_00",):
            del f[g].attrs["face"]
            for s in f[g]:
                del f[g][s].attrs["face"]
    assert file_kind(old) == RAW
    with RawRun(old) as run:
        assert run.face("incidence_00") == "front"
    again, _ = reduce_run(old)
    (inc,) = again.incidences
    assert inc.face == "front"
    # the same within a tenth of its sigma: the gain ratios and the proportional noise are
    # calibrated on every incidence's samples, and the copy has lost the back face's
    assert abs(inc.tau.value - reduced.incidences[0].tau.value) < 0.1 * inc.tau.sigma
    # a gonio-raw/2 incidence without its face is refused, naming the format
    broken = tmp_path / "broken.h5"
    shutil.copy(raw, broken)
    with h5py.File(broken, "r+") as f:
        del f["incidence_01"].attrs["face"]
    with RawRun(broken) as run, pytest.raises(RawFileError, match="gonio-raw/2 incidence names its face"):
        run.face("incidence_01")


@pytest.fixture(scope="module")
def back_face_reflection_run(tmp_path_factory):
    """The back face alone (--faces back), its reflection hemisphere at two incidences.
    The film's matte face has no delta-like peak, so there is no peak block to run."""
    raw = tmp_path_factory.mktemp("back") / "laminate_back.h5"
    with Device(parse_bus_uri(f"sim?sample={SAMPLE}&seed=5")) as dev:
        measure(dev, raw, MeasureOptions(SAMPLE, [20.0, 50.0], lag_calibration=False, peak_block=False,
                                         faces=("back",)),
                Uniform(spacing_deg=20.0, rate_hz=200, sides="reflection"), say=lambda *a: None)
        hands = [a for _, a in dev.simulated_rig.operator.log]
    reduced, _ = reduce_run(raw)
    return hands, reduced


def test_the_back_face_alone_reflects_as_its_truth_and_reciprocally(back_face_reflection_run):
    hands, reduced = back_face_reflection_run
    assert hands == ["remove_sample", "insert_sample", "turn_sample", "remove_sample"]
    assert [(i.face, i.theta_in_deg) for i in reduced.incidences] == [("back", 20.0), ("back", 50.0)]
    for inc in reduced.incidences:
        expected = truth.rho_dh(SAMPLE, inc.theta_in_deg, face="back")
        assert inc.tau is None
        assert abs(inc.rho.value - expected) <= 3 * inc.rho.sigma + 2e-4, (inc.theta_in_deg, inc.rho, expected)
        # not the front face's reflectance, which is 0.1 lower
        assert abs(inc.rho.value - truth.rho_dh(SAMPLE, inc.theta_in_deg)) > 0.05
    rec = reduced.metadata["reciprocity"]
    (pair,) = rec["pairs"]
    assert pair["kind"] == "reflection" and pair["holds"] and rec["warnings"] == []
    # incidence 20 seen at the other's source (50, 0) and incidence 50 seen at (20, 0)
    assert (pair["a"]["theta_out_deg"], pair["b"]["theta_out_deg"]) == pytest.approx((50.0, 20.0))
    assert pair["a"]["phi_out_deg"] == pytest.approx(0.0) and pair["b"]["phi_out_deg"] == pytest.approx(0.0)
    assert abs(pair["ratio"] - 1) < 3 * pair["ratio_sigma"] < 0.01


def test_an_ideal_rig_measures_the_back_face_as_the_instrument_averaged_truth(tmp_path):
    """On an ideal rig (no noise, no drift) every reduced BRTF value of a back-face
    incidence equals the simulator's instrument-averaged BRTF of the back face at its
    direction in the back face's frame -- the whole chain, the turn included: the rig
    turns the sample, the host maps the same axis angles to the back frame."""
    raw = tmp_path / "ideal_back.h5"
    with Device(parse_bus_uri(f"sim?sample={SAMPLE}&ideal=1&seed=2")) as dev:
        measure(dev, raw, MeasureOptions(SAMPLE, [30.0], lag_calibration=False, closing_reference=False,
                                         faces=("back",)),
                Uniform(spacing_deg=30.0, rate_hz=200), say=lambda *a: None)
    run, cal = reduce_run(raw)
    (inc,) = run.incidences
    assert inc.face == "back"
    keep = np.abs(np.cos(np.radians(inc.theta_out_deg))) > 0.2     # away from grazing (eq. 3.3 divides by ~0)
    t = truth.instrument_brtf(SAMPLE, 30.0, 0.0, inc.theta_out_deg[keep], inc.phi_out_deg[keep], face="back")
    r = inc.brtf[keep] / t - 1.0
    assert keep.sum() > 2000
    # the gains are exact, but the host calibrates their ratios on the run within a few 1e-4
    tol = 1e-5 + float(np.max(np.abs(np.asarray(cal.gains.correction) - 1.0)))
    assert np.median(np.abs(r)) < tol and np.max(np.abs(r)) < tol + 4e-5, (np.median(np.abs(r)), np.max(np.abs(r)))
    # the front face's values at the same angles are not these (up to 13 % apart near grazing)
    front = truth.instrument_brtf(SAMPLE, 30.0, 0.0, inc.theta_out_deg[keep], inc.phi_out_deg[keep])
    assert np.max(np.abs(inc.brtf[keep] / front - 1.0)) > 0.05
