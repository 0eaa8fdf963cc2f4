"""A model describes one face: fitting a run of both faces takes the incidences of the
face asked for (default the front) and says that the other face's were left out, so
two faces' transmittances are never blended into one function of theta_in."""
import dataclasses

import numpy as np
import pytest

from gonio.brtf import ReducedRun
from gonio.fit.run_fit import fit_run
from gonio.fit.synthetic import synthetic_run

TAU = {"front": 0.62, "back": 0.41}


def _lambertian(tau):
    return lambda x_in, x_out: np.where(x_out[:, 2] < 0, tau / np.pi, 0.0)


def _two_faced_run():
    incs = []
    for face, seed in (("front", 1), ("back", 2)):
        run = synthetic_run(_lambertian(TAU[face]), [0.0, 30.0], rng=seed)
        incs += [dataclasses.replace(i, face=face) for i in run.incidences]
    return ReducedRun("two faces", incs)


@pytest.mark.parametrize("face", ["front", "back"])
def test_the_fit_takes_one_faces_incidences(face):
    rf = fit_run(_two_faced_run(), "lambert", face=face, run_checks=False)
    assert [r["theta_in_deg"] for r in rf.summary] == [0.0, 30.0]
    for row in rf.summary:
        assert row["tau_model"] == pytest.approx(TAU[face], abs=2e-3)
    other = "back" if face == "front" else "front"
    assert any(w.startswith(f"2 incidences of the {other} face left out") for w in rf.warnings)
    assert rf.model.metadata["face"] == face


def test_a_face_the_run_does_not_have_is_refused_by_name():
    front_only = ReducedRun("front", [i for i in _two_faced_run().incidences if i.face == "front"])
    with pytest.raises(ValueError, match="no incidences on the back face"):
        fit_run(front_only, "lambert", face="back")
