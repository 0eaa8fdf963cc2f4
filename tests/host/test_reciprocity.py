"""Reciprocity checked on data (gonio.reduce.reciprocity): synthetic runs sampled from a
sample's exact BRTF (the simulator's truth, both faces, each in its own frame) hold it
within their sigmas pair by pair; runs built to violate it -- one face's transmission
scaled, or a BRTF that depends on the incident direction alone, the same on both faces
(front/back symmetric, so only the right pairing of the directions finds it) -- are
flagged beyond 3 sigma, with a warning."""
import numpy as np
import pytest

from gonio.brtf import IncidenceBRTF, ReducedRun
from gonio.reduce.reciprocity import FAIL_SIGMAS, check_reciprocity
from gonio_sim import truth

REL_NOISE = 0.01
THETAS_IN = (0.0, 65.0)


def _directions():
    """Sweep-like lines: every 7.5 deg of phi, theta every 1.5 deg over both hemispheres
    (clear of grazing and of the poles' repeats)."""
    theta = np.concatenate([np.arange(0.75, 89.0, 1.5), np.arange(91.0, 179.5, 1.5)])
    phi = np.arange(0.0, 360.0, 7.5)
    tt, pp = np.meshgrid(theta, phi, indexing="ij")
    return tt.ravel(), pp.ravel()


def _incidence(brtf_of, face, theta_in, rng):
    t, p = _directions()
    f = brtf_of(face, theta_in, t, p)
    sigma = REL_NOISE * f
    return IncidenceBRTF(theta_in, 0.0, t, p, f + rng.normal(0.0, 1.0, f.shape) * sigma, sigma, face=face)


def _run(brtf_of, seed=3):
    rng = np.random.default_rng(seed)
    return ReducedRun("synthetic", [_incidence(brtf_of, face, t, rng) for face in ("front", "back")
                                    for t in THETAS_IN])


def laminate(face, theta_in, theta_out, phi_out):
    return truth.brtf("laminate", theta_in, 0.0, theta_out, phi_out, face=face)


def test_a_reciprocal_sample_with_two_different_faces_holds_within_its_sigmas():
    run = _run(laminate)
    check = check_reciprocity(run)
    kinds = sorted(p.kind for p in check.pairs)
    # within each face the two incidences make one reflection pair; between the faces every
    # front incidence pairs with every back one
    assert kinds == ["reflection"] * 2 + ["transmission"] * 4, (kinds, check.unmeasured)
    for p in check.pairs:
        assert abs(p.deviation) < FAIL_SIGMAS, p.describe(run)
        assert p.ratio == pytest.approx(1.0, abs=4 * p.ratio_sigma) and 0 < p.ratio_sigma < 0.05
    assert check.failures == [] and check.warnings(run) == []
    # the transmission pairs read the front at the back incidence's source, mapped into the
    # front frame (180 - theta, 180 - phi), and the back at the front's
    t = [p for p in check.pairs if p.kind == "transmission"]
    by_incidence = {(p.a.incidence, p.b.incidence): p for p in t}
    p = by_incidence[(0, 3)]            # front theta_in 0 with back theta_in 65
    assert (p.a.face, p.b.face) == ("front", "back")
    assert p.a.theta_out_deg == pytest.approx(115.0) and p.a.phi_out_deg == pytest.approx(180.0)
    assert p.b.theta_out_deg == pytest.approx(180.0)
    # reading the same angles on the two faces would not be a reciprocal pair: the laminate's
    # faces differ there by far more than the noise
    f_front = laminate("front", 0.0, np.array([115.0]), np.array([180.0]))[0]
    f_back = laminate("back", 0.0, np.array([115.0]), np.array([180.0]))[0]
    assert abs(f_front / f_back - 1) > 0.05


def test_one_faces_transmission_scaled_is_flagged():
    def broken(face, theta_in, theta_out, phi_out):
        f = laminate(face, theta_in, theta_out, phi_out)
        return np.where((face == "back") & (theta_out > 90), 1.15 * f, f)

    run = _run(broken)
    check = check_reciprocity(run)
    failed = {p.kind for p in check.failures}
    assert failed == {"transmission"} and len(check.failures) == 4
    assert all(p.ratio == pytest.approx(1 / 1.15, abs=4 * p.ratio_sigma) for p in check.failures)
    assert all(p.holds for p in check.pairs if p.kind == "reflection")
    warnings = check.warnings(run)
    assert len(warnings) == 4
    assert all(w.startswith("reciprocity fails beyond 3 sigma: transmission front") for w in warnings)
    assert check.to_dict()["failures"] == 4


def test_a_brtf_of_the_incident_direction_alone_is_flagged_though_its_faces_are_mirror_images():
    def one_way(face, theta_in, theta_out, phi_out):
        # BRTF proportional to the cosine of incidence: front and back alike, not reciprocal
        base = np.where(theta_out > 90, 0.2, 0.05)
        return base * (0.4 + 0.6 * np.cos(np.radians(theta_in))) * np.ones_like(theta_out)

    run = _run(one_way)
    check = check_reciprocity(run)
    # pairs between different theta_in fail; those between equal ones cannot see it
    for p in check.pairs:
        ta, tb = run.incidences[p.a.incidence].theta_in_deg, run.incidences[p.b.incidence].theta_in_deg
        assert p.holds == (ta == tb), p.describe(run)
    assert len(check.failures) == 4


def test_a_direction_outside_the_measured_region_leaves_the_pair_unmeasured():
    rng = np.random.default_rng(1)
    front = _incidence(laminate, "front", 0.0, rng)
    keep = front.theta_out_deg > 90                     # transmission only: no reflection hemisphere
    front_t = IncidenceBRTF(0.0, 0.0, front.theta_out_deg[keep], front.phi_out_deg[keep], front.brtf[keep],
                            front.sigma[keep], face="front")
    other = _incidence(laminate, "front", 40.0, rng)
    check = check_reciprocity(ReducedRun("s", [front_t, other]))
    assert check.pairs == [] and len(check.unmeasured) == 1
    assert check.unmeasured[0]["kind"] == "reflection" and "reflection" in check.unmeasured[0]["why"]
