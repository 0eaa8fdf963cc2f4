"""The tabulated optical current against direct evaluation of the instrument average:
the tables must not be what the truth tests test, so they are tested against it."""
import numpy as np
import pytest

from gonio_sim.beam import Beam
from gonio_sim.geometry import RigGeometry
from gonio_sim.optics import Optics, evaluate
from gonio_sim.samples import get_sample

# (sample, fixed axes 1..3 in increments, elevation range in degrees): lines that cross the
# interesting structure of each sample
CASES = [
    ("empty", (0, 0, 144000), (-1.5, 1.5)),                   # the beam itself
    ("clear", (0, 24000, 144000), (-1.0, 1.0)),                # transmitted delta at theta_in 30
    ("aerogel", (0, 24000, 130000), (-60.0, 60.0)),            # the tilted forward lobe
    ("polymer", (0, 8000, 144000), (-20.0, 20.0)),             # the 3 deg lobe
    ("honeycomb", (0, 2400, 144000), (-5.0, 5.0)),             # ring of radius 3 deg and its centre
    ("lamella", (44444, 32000, -89436), (-20.0, -2.0)),        # across the band at theta_in 40, phi_in 80
]


@pytest.mark.parametrize("name,fixed,el_range", CASES)
def test_tables_along_a_sweep_match_direct_evaluation(name, fixed, el_range):
    sample = get_sample(name)
    geo = RigGeometry()
    beam = Beam()
    optics = Optics(sample, geo, beam, 1.0)
    rng = np.random.default_rng(7)
    el = np.sort(rng.uniform(el_range[0] * 800, el_range[1] * 800, 600)).astype(np.int64)
    steps = np.array([(fixed[0], fixed[1], fixed[2], e) for e in el], dtype=np.int64)
    tabulated = np.array([optics.current(tuple(int(v) for v in s)) for s in steps])
    direct = evaluate(sample, geo, beam, steps)
    scale = np.max(np.abs(direct))
    assert scale > 0
    assert np.max(np.abs(tabulated - np.maximum(direct, 0))) < 5e-5 * scale
    assert optics.direct_evaluations == 0


def test_table_values_do_not_depend_on_the_path_taken():
    sample = get_sample("aerogel")
    geo, beam = RigGeometry(), Beam()
    a, b = Optics(sample, geo, beam, 1.0), Optics(sample, geo, beam, 1.0)
    pos = [(0, 24000, 130000, e) for e in range(-4000, 4000, 37)]
    va = [a.current(p) for p in pos]
    vb = [b.current(p) for p in reversed(pos)][::-1]
    assert va == vb


def test_two_axes_moving_at_once_fall_back_to_direct_evaluation():
    sample = get_sample("lambert")
    geo, beam = RigGeometry(), Beam()
    o = Optics(sample, geo, beam, 1.0)
    o.current((0, 0, 144000, 0))
    v = o.current((0, 0, 144010, 10))
    assert o.direct_evaluations == 1
    assert v == pytest.approx(float(evaluate(sample, geo, beam, [(0, 0, 144010, 10)])[0]), rel=1e-12)
