"""The simulator's rig geometry against DESIGN.md 3, stated as physical facts."""
import math
from fractions import Fraction
import re

import numpy as np
import pytest

from gonio_sim import geometry as g
from gonio_sim.mechanics import REFERENCE_BUILD
from .rigsession import EDS

DEG = math.pi / 180


def steps_for(rot_deg=0.0, swv_deg=0.0, az_deg=180.0, el_deg=0.0):
    return [round(v * float(ax.increments_per_degree)) for v, ax in zip((rot_deg, swv_deg, az_deg, el_deg), REFERENCE_BUILD)]


def test_zero_pose_normal_is_plus_x_lab_and_up_is_plus_z_lab():
    m = g.sample_to_lab(0.0, 0.0)
    assert np.allclose(m @ [0, 0, 1], [1, 0, 0])
    assert np.allclose(m @ [0, 1, 0], [0, 0, 1])
    assert np.allclose(m @ [1, 0, 0], [0, 1, 0])


@pytest.mark.parametrize("rot,swv", [(0, 0), (37, 12), (-120, 75), (200, -45)])
def test_sample_rotations_are_proper_and_orthonormal(rot, swv):
    m = g.sample_to_lab(rot * DEG, swv * DEG, 0.3 * DEG, 1.0)
    assert np.allclose(m @ m.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(m) == pytest.approx(1.0, abs=1e-14)


def test_positive_swivel_turns_the_normal_toward_plus_y_lab():
    m = g.sample_to_lab(0.0, 90 * DEG)
    assert np.allclose(m @ [0, 0, 1], [0, 1, 0], atol=1e-15)


def test_positive_rotation_is_right_handed_about_the_normal():
    # sample x starts on +Y_lab; a right-handed quarter turn about +X_lab takes it to +Z_lab
    m = g.sample_to_lab(90 * DEG, 0.0)
    assert np.allclose(m @ [1, 0, 0], [0, 0, 1], atol=1e-15)
    assert np.allclose(m @ [0, 0, 1], [1, 0, 0], atol=1e-15)


def test_detector_direction_formula():
    a, e = 33 * DEG, -21 * DEG
    assert np.allclose(g.detector_direction_lab(a, e), [math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    assert np.allclose(g.detector_direction_lab(0.0, 0.0), [1, 0, 0])


@pytest.mark.parametrize("swv", [0.0, 10.0, 30.0, 45.0, 60.0, 85.0, -40.0])
@pytest.mark.parametrize("rot", [0.0, 57.0, 190.0])
def test_straight_through_beam_is_theta_out_180_minus_theta_in(rot, swv):
    f = g.RigGeometry().frames([steps_for(rot, swv, 180.0, 0.0)])
    th_in, _ = g.theta_phi(f["x_in"][0])
    th_out, _ = g.theta_phi(f["d"][0])
    assert math.degrees(th_in) == pytest.approx(abs(swv), abs=1e-9)
    assert math.degrees(th_out) == pytest.approx(180.0 - abs(swv), abs=1e-9)
    assert np.allclose(f["d"][0], -f["x_in"][0], atol=1e-12)


def test_theta_in_zero_straight_through_is_at_azimuth_180_elevation_0():
    f = g.RigGeometry().frames([steps_for(0, 0, 180, 0)])
    assert np.allclose(f["x_in"][0], [0, 0, 1])
    assert np.allclose(f["d"][0], [0, 0, -1], atol=1e-15)


@pytest.mark.parametrize("theta_in,phi_in", [(0.0, 0.0), (30.0, 0.0), (30.0, 90.0), (61.0, 233.0), (85.0, 359.0)])
def test_pose_for_incidence_round_trips(theta_in, phi_in):
    rot, swv = g.pose_for_incidence(theta_in * DEG, phi_in * DEG)
    m = g.sample_to_lab(rot, swv)
    x_in = m.T @ g.SOURCE_DIRECTION_LAB
    th, ph = g.theta_phi(x_in)
    assert math.degrees(th) == pytest.approx(theta_in, abs=1e-9)
    if theta_in > 0:
        assert (math.degrees(ph) - phi_in + 180) % 360 - 180 == pytest.approx(0.0, abs=1e-9)


def test_detector_angles_round_trip_through_the_sample_frame():
    rng = np.random.default_rng(1)
    rot, swv = g.pose_for_incidence(40 * DEG, 100 * DEG)
    m = g.sample_to_lab(rot, swv)
    x_out = g.normalize(rng.normal(size=(50, 3)))
    az, el = g.detector_angles(x_out @ m.T)
    back = g.detector_direction_lab(az, el) @ m
    assert np.allclose(back, x_out, atol=1e-13)


def test_motor_increments_map_through_increments_per_degree():
    geo = g.RigGeometry()
    a = geo.angles_rad(np.array([[4000, 800, 800 * 180, -800 * 45]]))
    assert np.allclose(np.degrees(a[0]), [9.0, 1.0, 180.0, -45.0])


def test_mechanics_scales_agree_with_the_device_dictionary():
    text = EDS.read_text()
    for n, ax in enumerate(REFERENCE_BUILD, 1):
        inc = int(re.search(rf"\[20{0x10 + n - 1:02X}sub1\][^\[]*?DefaultValue=(\d+)", text).group(1))
        deg = int(re.search(rf"\[20{0x10 + n - 1:02X}sub2\][^\[]*?DefaultValue=(\d+)", text).group(1))
        assert ax.increments_per_degree == Fraction(inc, deg)


def test_detector_zero_offsets_shift_the_true_direction():
    geo = g.RigGeometry(misalign_az_deg=0.2, misalign_el_deg=-0.15)
    f = geo.frames([steps_for(0, 0, 180, 0)])
    d_lab = g.sample_to_lab(0, 0) @ f["d"][0]
    az, el = g.detector_angles(d_lab)
    assert math.degrees(az) == pytest.approx(-179.8, abs=1e-9)
    assert math.degrees(el) == pytest.approx(-0.15, abs=1e-9)


def test_sample_tilt_makes_the_normal_wobble_about_the_rotation_axis():
    geo = g.RigGeometry(tilt_deg=0.3, tilt_azimuth_deg=0.0)
    normals = []
    for rot in (0.0, 90.0, 180.0, 270.0):
        a = geo.angles_rad(np.array([steps_for(rot, 0, 180, 0)]))[0]
        m = g.rot_z(a[1]) @ g.rot_x(a[0]) @ g.M0 @ geo.tilt
        normals.append(m @ [0, 0, 1])
    normals = np.array(normals)
    angles = np.degrees(np.arccos(normals @ [1, 0, 0]))
    assert np.allclose(angles, 0.3, atol=1e-9)                       # a cone of 0.3 deg about the axis
    assert np.allclose(normals[0], -normals[2] * [-1, 1, 1], atol=1e-12)  # opposite sides at 0 and 180 deg
    assert np.linalg.norm(normals[0] - normals[2]) == pytest.approx(2 * math.sin(0.3 * DEG), rel=1e-9)
