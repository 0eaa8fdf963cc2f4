"""The incidences of a run of both faces, as planned: every theta_in on the front face,
then every one on the back, set by the same axis angles; a replayed plan runs its
sweeps on each face, renumbered to the run's incidences."""
from gonio.measure import MeasureOptions, Replay, planned, run_incidences
from gonio.scan.plan import Plan, Sweep
from gonio.scan.uniform import Uniform


def test_the_front_faces_incidences_come_first_then_the_back_faces():
    o = MeasureOptions("s", [0.0, 30.0], faces=("front", "back"))
    assert run_incidences(o) == [("front", 0.0), ("front", 30.0), ("back", 0.0), ("back", 30.0)]
    assert run_incidences(MeasureOptions("s", [10.0])) == [("front", 10.0)]
    plan = planned(Uniform(spacing_deg=30.0), o)
    assert plan.incidences == [(0.0, 0.0), (30.0, 0.0), (0.0, 0.0), (30.0, 0.0)]
    by_incidence = [[(s.fixed_deg, s.start_deg, s.end_deg) for s in plan.sweeps if s.incidence == k] for k in range(4)]
    # the same axis angles on either face: the sample frame turns with the sample
    assert by_incidence[0] == by_incidence[2] and by_incidence[1] == by_incidence[3] and by_incidence[0]


def test_a_replayed_plan_runs_on_each_face():
    sweeps = [Sweep(4, -80.0, 80.0, 20.0, 500, fixed_deg=((1, 180.0), (2, 0.0), (3, 170.0)), incidence=0, tag="a"),
              Sweep(4, -80.0, 80.0, 20.0, 500, fixed_deg=((1, 180.0), (2, 30.0), (3, 200.0)), incidence=1, tag="b")]
    replay = Replay(Plan(sweeps, [(0.0, 0.0), (30.0, 0.0)], "test"), "plan.json")
    plan = planned(replay, MeasureOptions("s", [0.0, 30.0], faces=("front", "back")))
    assert [(s.tag, s.incidence) for s in plan.sweeps] == [("a", 0), ("b", 1), ("a", 2), ("b", 3)]
