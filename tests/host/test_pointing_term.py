"""The lamp's pointing in tau_dh's budget (gonio.reduce.pointing): |d tau / d theta_in|
from the run's neighbouring incidences times the pointing spread of the rig's history
(gonio.reduce.lamp_stability.pointing_rms_deg).  Checked against the simulator's own
tau_dh(theta_in) for the honeycomb (its cusp at normal incidence) and the lamella, and
for what it must not do: invent a term without a neighbour."""
import math

import numpy as np
import pytest

from gonio.brtf import IncidenceBRTF, TauBudget
from gonio.reduce.lamp_stability import pointing_rms_deg
from gonio.reduce.pointing import slope_per_deg, with_pointing_terms
from gonio_sim import truth


def _inc(theta, phi, tau, rho=None):
    b = lambda v: None if v is None else TauBudget(v, 1e-6, 1e-5, 1e-6)  # noqa: E731
    z = np.zeros(1)
    return IncidenceBRTF(theta, phi, z + 170.0, z, z + 0.1, z, tau=b(tau), rho=b(rho))


def _run(sample, thetas, phi=0.0):
    return [_inc(t, phi, truth.tau_dh(sample, t, phi)) for t in thetas]


def test_the_honeycombs_cusp_at_normal_incidence_gives_its_slope_times_the_tilts_magnitude():
    incs = _run("honeycomb", [0.0, 5.0, 10.0])
    local = (truth.tau_dh("honeycomb", 0.02) - truth.tau_dh("honeycomb", 0.0)) / 0.02   # -0.0084 per deg
    slope = slope_per_deg(incs, 0, "tau")
    assert slope == pytest.approx(abs(local), rel=0.05)
    out = with_pointing_terms(incs, 0.0125)
    assert out[0].tau.sigma_pointing == pytest.approx(slope * 0.0125 * math.sqrt(2.0))
    # inside the range, the steeper of the two sides; the total sigma carries the term
    s1 = slope_per_deg(incs, 1, "tau")
    assert s1 == pytest.approx(max(abs(incs[1].tau.value - incs[0].tau.value) / 5.0,
                                   abs(incs[2].tau.value - incs[1].tau.value) / 5.0))
    assert out[1].tau.sigma_pointing == pytest.approx(s1 * 0.0125)
    assert out[1].tau.sigma == pytest.approx(math.hypot(incs[1].tau.sigma, s1 * 0.0125))


def test_a_lone_incidence_or_one_in_another_plane_gets_none_not_zero():
    alone = with_pointing_terms(_run("aerogel", [30.0]), 0.0125)
    assert alone[0].tau.sigma_pointing is None
    assert alone[0].tau.sigma == _run("aerogel", [30.0])[0].tau.sigma
    incs = [_inc(30.0, 0.0, 0.40), _inc(45.0, 90.0, 0.35)]
    assert [i.tau.sigma_pointing for i in with_pointing_terms(incs, 0.0125)] == [None, None]
    # normal incidence belongs to every plane: both are its neighbours, and it is theirs
    incs = [_inc(0.0, 0.0, 0.44), _inc(30.0, 0.0, 0.40), _inc(45.0, 90.0, 0.35)]
    s = slope_per_deg(incs, 0, "tau")
    assert s == pytest.approx(max(0.04 / 30.0, 0.09 / 45.0))
    assert slope_per_deg(incs, 2, "tau") == pytest.approx(0.09 / 45.0)
    assert slope_per_deg(incs, 0, "rho") is None


def test_the_reduction_warns_of_the_incidences_without_a_pointing_term():
    from types import SimpleNamespace

    from gonio.reduce.pipeline import reduction_warnings
    from gonio.brtf import ReducedRun
    incs = with_pointing_terms([_inc(30.0, 0.0, 0.40), _inc(45.0, 90.0, 0.35), _inc(60.0, 90.0, 0.3)], 0.0125)
    cal = SimpleNamespace(warnings=["from the calibration"], lamp_stability=SimpleNamespace(pointing_rms_deg=0.0125))
    first, lonely = reduction_warnings(ReducedRun("s", incs, {}), cal)
    assert first == "from the calibration"
    assert lonely.startswith("theta_in 30 deg: no neighbouring incidence (same phi_in), so sigma has no "
                             "lamp-pointing term (|d tau_dh / d theta_in| x 0.0125 deg rms)")
    # a rig whose beam does not wander has no term to leave out
    cal.lamp_stability.pointing_rms_deg = 0.0
    assert reduction_warnings(ReducedRun("s", incs, {}), cal) == ["from the calibration"]


def test_coarse_incidences_see_only_the_secant_of_a_lamellas_steep_start():
    # the documented limit: 15 deg apart, a lamella's slope at normal incidence comes out 4x low
    local = (truth.tau_dh("lamella", 0.02, 90.0) - truth.tau_dh("lamella", 0.0, 90.0)) / 0.02
    fine = slope_per_deg(_run("lamella", [0.0, 2.0], 90.0), 0, "tau")
    coarse = slope_per_deg(_run("lamella", [0.0, 15.0], 90.0), 0, "tau")
    assert fine == pytest.approx(local, rel=0.05)
    assert coarse < 0.3 * local


def test_the_pointing_spread_is_the_rms_of_the_beam_centres_about_their_median():
    centres = [(180.0, 0.0)] * 6 + [(180.02, -0.01), (179.99, 0.03)]
    d = np.array([(0.02, -0.01), (-0.01, 0.03)])
    assert pointing_rms_deg(centres) == pytest.approx(math.sqrt(np.sum(d * d) / 16.0))
    with pytest.raises(ValueError, match="expected finite"):
        pointing_rms_deg([(180.0, float("nan"))])
    with pytest.raises(ValueError, match="pointing_rms_deg"):
        with_pointing_terms(_run("honeycomb", [0.0, 5.0]), -1.0)
