"""Raw and reduced files: what is written is what is read, and a file that is not
what it claims is refused by name."""
import json

import numpy as np
import pytest

from gonio.brtf import IncidenceBRTF, ReducedRun, TauBudget
from gonio.scan.plan import Plan, PlanError, Sweep
from gonio.storage.raw import RawFileError, RawRun, RawWriter
from gonio.storage.reduced import ReducedFileError, read_reduced, write_reduced
from gonio.stream import DecodedStream


class _Result:  # what driver.acquisition.run_sweep returns, for the writer
    def __init__(self, n):
        rng = np.random.default_rng(n)
        self.axis, self.start, self.end, self.velocity, self.rate_hz = 4, -800, 800, 16000, 2000
        self.period_us, self.counter, self.kept = 500, 7, n
        self.positions = {1: 0, 2: 0, 3: 144000, 4: -900}
        self.rig_time_s = (1.5, 2.5)
        self.emergencies = []
        self.missing = 0
        flags = rng.integers(0, 256, n)
        self.stream = DecodedStream(
            seq=(np.arange(n) % 256).astype(np.uint8), time_us=np.arange(n, dtype=np.int64) * 500 + 2**32 - 1000,
            fields={"detector_raw": rng.integers(-2**23, 2**23, n), "reference_raw": rng.integers(-2**23, 2**23, n),
                    "latched_position": np.arange(n) - 800, "gain_and_flags": flags},
            flags={"gain_stage": flags & 7}, lost=0, unpaired=0)


def test_raw_file_round_trip(tmp_path):
    path = tmp_path / "run.h5"
    w = RawWriter(path, {"sample_name": "aerogel", "operator_notes": "", "scales": {1: [4000, 9]}})
    sweep = Sweep(4, -1.0, 1.0, 20.0, 2000, fixed_deg=((3, 180.0),))
    r = _Result(321)
    w.add_sweep("incidence_00", sweep.to_dict(), r)
    w.add_event({"sweep": 0, "warning": "test"})
    w.close()
    with RawRun(path) as run:
        assert run.attr("sample_name") == "aerogel" and run.attr("operator_notes") == ""
        assert run.attr("scales") == {"1": [4000, 9]}
        (g,) = run.sweeps("incidence_00")
        assert np.array_equal(g["detector_raw"][()], r.stream.fields["detector_raw"])
        assert np.array_equal(g["time_us"][()], r.stream.time_us)  # beyond 2^32: unwrapped
        assert np.array_equal(g["position"][()], r.stream.fields["latched_position"])
        assert Sweep.from_dict(json.loads(g.attrs["sweep"])) == sweep
        assert json.loads(g.attrs["positions_before"]) == {"1": 0, "2": 0, "3": 144000, "4": -900}
        assert run.attr("events") == [{"sweep": 0, "warning": "test"}]


def test_raw_writer_never_overwrites(tmp_path):
    p = tmp_path / "run.h5"
    RawWriter(p, {}).close()
    with pytest.raises(FileExistsError, match="nothing already measured is overwritten"):
        RawWriter(p, {})


def test_reduced_round_trip_and_refusal_of_a_raw_file(tmp_path):
    rng = np.random.default_rng(3)
    inc = IncidenceBRTF(30.0, 0.0, rng.uniform(90, 180, 50), rng.uniform(0, 360, 50), rng.normal(0.3, 0.1, 50),
                        np.full(50, 0.01), rng.uniform(0, 0.1, 50),
                        TauBudget(0.5, 1e-3, 2e-3, 3e-3, 4e-4, 0.49, 0.5, 1e-3, 0.99), None)
    run = ReducedRun("s", [inc], {"raw_file": "x"})
    write_reduced(tmp_path / "r.h5", run, {"reference": {"sigma_a_sr": 1e-7}})
    back = read_reduced(tmp_path / "r.h5")
    b = back.incidences[0]
    for name in ("theta_out_deg", "phi_out_deg", "brtf", "sigma", "solid_angle_sr"):
        assert np.array_equal(getattr(b, name), getattr(inc, name))
    assert b.tau == inc.tau and b.rho is None
    assert back.metadata["calibration"]["reference"]["sigma_a_sr"] == 1e-7
    RawWriter(tmp_path / "raw.h5", {}).close()
    with pytest.raises(ReducedFileError, match="reduce it first"):
        read_reduced(tmp_path / "raw.h5")
    with pytest.raises(RawFileError, match="gonio-raw/1"):
        RawRun(tmp_path / "r.h5")
    (tmp_path / "junk.h5").write_text("not hdf5")
    with pytest.raises(RawFileError, match="not an HDF5 file"):
        RawRun(tmp_path / "junk.h5")


def test_plan_json_round_trip():
    p = Plan([Sweep(4, -88.0, 88.0, 20.0, 500, fixed_deg=((1, 0.0), (2, 30.0), (3, 150.0)), tag="a"),
              Sweep(3, 150.0, 170.0, 10.0, 2000, gain_stage=3, shutter_open=False, kind="dark")],
             [(30.0, 0.0)], "test", {"k": 1})
    q = Plan.from_json(p.to_json())
    assert q.sweeps == p.sweeps and q.incidences == p.incidences and q.parameters == p.parameters
    with pytest.raises(ValueError, match="gonio-plan/1"):
        Plan.from_json('{"format": "other"}')


def _plan_dict():
    return json.loads(Plan([Sweep(4, -88.0, 88.0, 20.0, 500, fixed_deg=((1, 0.0), (2, 30.0)), incidence=0),
                            Sweep(4, 88.0, -88.0, 20.0, 500, fixed_deg=((1, 0.0), (2, 30.0)), incidence=0)],
                           [(30.0, 0.0)], "test").to_json())


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["sweeps"][1].update(gain_stage=9), "p.json: sweep 1: gain stage 9: expected 0..7"),
    (lambda d: d["sweeps"][0].update(speed=9), "p.json: sweep 0 has unknown fields ['speed']"),
    (lambda d: d["sweeps"][1].pop("axis"), "p.json: sweep 1 lacks ['axis']"),
    (lambda d: d["sweeps"].__setitem__(0, 7), "p.json: sweep 0 is 7, not an object"),
    (lambda d: d.update(sweeps=[]), "p.json: 'sweeps' is []; expected a list of sweeps"),
    (lambda d: d.update(incidences=[[0, 0, 1]]), "p.json: 'incidences' is [[0, 0, 1]]; expected a list of "
                                                 "[theta_in, phi_in] pairs in degrees"),
    (lambda d: d.update(format="gonio-plan/0"), "p.json: format 'gonio-plan/0', expected 'gonio-plan/1'"),
])
def test_a_malformed_plan_file_is_refused_naming_the_file_the_sweep_and_what_is_wrong(edit, message, tmp_path):
    d = _plan_dict()
    edit(d)
    path = tmp_path / "p.json"
    path.write_text(json.dumps(d))
    with pytest.raises(PlanError) as err:
        Plan.load(path)
    assert str(err.value).startswith(f"{tmp_path}/{message}"), str(err.value)


def test_a_plan_file_that_is_no_json_or_no_text_is_refused_naming_it(tmp_path):
    (tmp_path / "p.json").write_text('{"format": "gonio-plan/1", "sweeps": [')
    with pytest.raises(PlanError, match=r"p.json: not JSON \(.*\); a plan is the JSON that `gonio plan"):
        Plan.load(tmp_path / "p.json")
    (tmp_path / "p.bin").write_bytes(b"\xff\xfe\x00plan")
    with pytest.raises(PlanError, match=r"p.bin: cannot read it as a text file"):
        Plan.load(tmp_path / "p.bin")
    with pytest.raises(PlanError, match=r"missing.json: cannot read it as a text file"):
        Plan.load(tmp_path / "missing.json")
    with pytest.raises(PlanError, match=r"^plan: format 'list', expected 'gonio-plan/1'"):
        Plan.from_json("[1, 2]")
