"""Samples lost on the way to the host (sequence gaps in the stream) are told to the
person measuring, not only stored: a warning event per sweep in the raw file, a line in
the output as it happens, and the total in gonio measure's result.  The simulator's
drop_to_host fault (an adapter overrun) takes ten frames out of the first sweep of the
incidence."""
import json

import h5py

from gonio import cli
from gonio.driver.device import Device


def test_lost_samples_are_reported_per_sweep_and_in_the_result(tmp_path, monkeypatch, capsys):
    connect = Device.connect

    def connect_and_drop(self, *a, **kw):
        ident = connect(self, *a, **kw)
        # the incidence's first sweep streams from about 90 to 97 s of rig time
        self.simulated_rig.schedule_fault("drop_to_host", at_s=93.0, count=10)
        return ident

    monkeypatch.setattr(Device, "connect", connect_and_drop)
    raw = tmp_path / "run.h5"
    rc = cli.main(["measure", "--strategy", "uniform", "--spacing", "30", "--theta-in", "0", "--sample", "lambert",
                   "--no-peak-block", "-o", str(raw)])
    out, err = capsys.readouterr()
    assert rc == 0, err[-3000:]
    with h5py.File(raw) as f:
        a = f["incidence_00/sweep_0000"].attrs
        lost, kept = int(a["lost"]), int(a["kept"])
        events = json.loads(f.attrs["events"])
        others = [int(f[g][k].attrs["lost"]) for g in ("dark", "reference", "calibration", "incidence_00")
                  for k in f[g] if (g, k) != ("incidence_00", "sweep_0000")]
    assert 5 <= lost <= 10 and not any(others), "ten frames of two-frame samples: five to ten samples"
    (ev,) = [e for e in events if e.get("lost")]
    assert ev["sweep_group"] == "/incidence_00/sweep_0000" and ev["lost"] == lost
    assert f"{lost} of {kept} samples lost in sequence gaps" in ev["warning"]
    assert f"warning: /incidence_00/sweep_0000: {lost} of" in " ".join(err.split()), "said as it happened"
    assert f"warning: {lost} samples lost in sequence gaps in 1 sweeps" in out
    assert f"samples lost in 1 sweeps (events in the raw file)" in " ".join(err.split())
