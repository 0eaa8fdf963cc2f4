"""The host's geometry against first principles (DESIGN.md 3)."""
import numpy as np
import pytest

from gonio.geometry import (DetectorOffsets, angles_deg_from_unit_vectors, axes_for_incidence, detector_for_exit,
                            exit_direction, incidence_direction, unit_vectors_from_angles_deg)


@pytest.mark.parametrize("theta_in", [0.0, 10.0, 30.0, 45.0, 60.0, 85.0])
@pytest.mark.parametrize("phi_in", [0.0, 37.0, 90.0, 180.0, 271.0])
def test_straight_through_is_180_minus_theta_in(theta_in, phi_in):
    rot, sw = axes_for_incidence(theta_in, phi_in)
    t_in, p_in = angles_deg_from_unit_vectors(incidence_direction(rot, sw))
    assert t_in == pytest.approx(theta_in, abs=1e-9)
    if theta_in > 0:
        assert (p_in - phi_in + 180) % 360 - 180 == pytest.approx(0, abs=1e-9)
    t_out, p_out = angles_deg_from_unit_vectors(exit_direction(rot, sw, 180.0, 0.0))  # the unscattered beam
    assert t_out == pytest.approx(180.0 - theta_in, abs=1e-9)
    if theta_in > 0:
        assert (p_out - (phi_in + 180) + 180) % 360 - 180 == pytest.approx(0, abs=1e-9)


def test_lab_frame_at_zero():
    # sample normal +X_lab, up +Z_lab, x = +Y_lab: the detector at azimuth 90 looks along sample +x
    assert np.allclose(exit_direction(0, 0, 90.0, 0.0), [1, 0, 0])
    assert np.allclose(exit_direction(0, 0, 0.0, 90.0), [0, 1, 0])
    assert np.allclose(exit_direction(0, 0, 0.0, 0.0), [0, 0, 1])


def test_sample_rotation_turns_phi_counter_clockwise_seen_from_the_front():
    # turning the sample by +10 deg about its normal moves a lab-fixed direction to phi - 10
    _, p0 = angles_deg_from_unit_vectors(exit_direction(0.0, 0.0, 90.0, 0.0))
    _, p1 = angles_deg_from_unit_vectors(exit_direction(10.0, 0.0, 90.0, 0.0))
    assert (p1 - p0) % 360 == pytest.approx(350.0)


def test_detector_for_exit_inverts_exit_direction():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(1000, 3))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    off = DetectorOffsets(0.17, -0.22)
    for rot, sw in [(0, 0), (35, 20), (-120, 70)]:
        az, el = detector_for_exit(rot, sw, x, off)
        assert np.allclose(exit_direction(rot, sw, az, el, off), x, atol=1e-12)


def test_theta_in_outside_the_swivel_range_is_refused():
    with pytest.raises(ValueError, match="0..90"):
        axes_for_incidence(95.0)


def test_round_trip_theta_phi():
    t, p = np.meshgrid(np.linspace(0, 180, 19), np.linspace(0, 350, 36))
    v = unit_vectors_from_angles_deg(t, p)
    t2, p2 = angles_deg_from_unit_vectors(v)
    inner = (t > 0) & (t < 180)
    assert np.allclose(t2, t) and np.allclose(p2[inner], p[inner])
