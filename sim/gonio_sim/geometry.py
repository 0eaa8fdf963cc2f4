"""The rig's geometry, the simulator's own implementation of DESIGN.md 3.

Lab frame: Z_lab up; the lamp on +X_lab, its beam travelling toward -X_lab, so the
direction toward the source is +X_lab.  At all sample axes zero the sample normal z is
+X_lab and the sample up y is +Z_lab (sample x is +Y_lab).

Axes, positive angles right-handed:
  1  sample rotation about the sample's own normal (+z of the rotation stage),
  2  sample swivel about +Z_lab, carrying the rotation stage,
  3  detector azimuth alpha about +Z_lab, alpha = 0 toward +X_lab,
  4  detector elevation epsilon along the 1 m arc; d = (cos e cos a, cos e sin a, sin e).

Misalignment (what the host's calibration from the reference beam must find): the
detector's true azimuth and elevation are the motor angles plus zero offsets, and the
sample normal may be tilted against the rotation stage's axis, so it wobbles as axis 1
turns.  Sample-frame vectors are mapped to the lab by
    M = Rz(swivel) . Rx(rotation) . M0 . T(tilt),
with M0 the zero pose above and T the tilt of the sample in its stage; a sample turned
over in its holder (RigGeometry.turned) adds TURN_OVER on the right, so that the frames
stay the sample's front frame and a back-lit sample sees x_in with z < 0.

The host package implements the same conventions independently; tests of one against
the other can fail.  Everything here is vectorised numpy, radians inside.
"""
from __future__ import annotations

import copy

import numpy as np

from .mechanics import REFERENCE_BUILD

# columns: sample x, y, z expressed in the lab at all sample axes zero
M0 = np.array([[0.0, 0.0, 1.0],
               [1.0, 0.0, 0.0],
               [0.0, 1.0, 0.0]])
SOURCE_DIRECTION_LAB = np.array([1.0, 0.0, 0.0])   # toward the lamp
BEAM_BASIS_LAB = np.array([[0.0, 1.0, 0.0],        # cross-section axes of the beam
                           [0.0, 0.0, 1.0]])
# the sample turned over in its holder: its front frame turned 180 deg about its y axis,
# (x, y, z) -> (-x, y, -z), so the back face looks where the front face did
TURN_OVER = np.diag([-1.0, 1.0, -1.0])


def rot_x(a):
    """Right-handed rotation matrices about x, shape a.shape + (3, 3)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def rot_y(a):
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rot_z(a):
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def tilt_matrix(tilt_rad: float, tilt_azimuth_rad: float) -> np.ndarray:
    """Rotation taking the stage axis (0, 0, 1) to the sample normal tilted by tilt_rad
    toward the sample-frame azimuth tilt_azimuth_rad."""
    return rot_z(tilt_azimuth_rad) @ rot_y(tilt_rad) @ rot_z(-tilt_azimuth_rad)


def sample_to_lab(rotation_rad, swivel_rad, tilt_rad: float = 0.0, tilt_azimuth_rad: float = 0.0):
    """Matrices (..., 3, 3) mapping sample-frame vectors to the lab."""
    return rot_z(swivel_rad) @ rot_x(rotation_rad) @ M0 @ tilt_matrix(tilt_rad, tilt_azimuth_rad)


def detector_direction_lab(az_rad, el_rad):
    """Unit vectors (..., 3) from the sample centre to the detector."""
    az, el = np.asarray(az_rad, dtype=float), np.asarray(el_rad, dtype=float)
    ce = np.cos(el)
    return np.stack([ce * np.cos(az), ce * np.sin(az), np.sin(el)], -1)


def detector_tangents_lab(az_rad, el_rad):
    """Unit tangents (..., 2, 3) at the detector direction: along increasing azimuth and
    along increasing elevation (the aperture's axes; smooth except at the poles)."""
    az, el = np.asarray(az_rad, dtype=float), np.asarray(el_rad, dtype=float)
    e_az = np.stack([-np.sin(az), np.cos(az), np.zeros_like(az)], -1)
    se = np.sin(el)
    e_el = np.stack([-se * np.cos(az), -se * np.sin(az), np.cos(el)], -1)
    return np.stack([e_az, e_el], -2)


def direction(theta_rad, phi_rad):
    """Sample-frame unit vectors from theta (from +z) and phi (from +x toward +y)."""
    t, p = np.asarray(theta_rad, dtype=float), np.asarray(phi_rad, dtype=float)
    st = np.sin(t)
    return np.stack([st * np.cos(p), st * np.sin(p), np.cos(t)], -1)


def theta_phi(v):
    """(theta_rad, phi_rad) of unit vectors (..., 3); phi in [0, 2 pi)."""
    v = np.asarray(v, dtype=float)
    theta = np.arccos(np.clip(v[..., 2], -1.0, 1.0))
    phi = np.mod(np.arctan2(v[..., 1], v[..., 0]), 2.0 * np.pi)
    return theta, phi


def normalize(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def pose_for_incidence(theta_in_rad: float, phi_in_rad: float) -> tuple[float, float]:
    """(rotation_rad, swivel_rad) of an aligned rig that puts the source at
    (theta_in, phi_in) in the sample frame: swivel = theta_in, rotation = pi - phi_in."""
    return float(np.pi - phi_in_rad), float(theta_in_rad)


def detector_angles(d_lab) -> tuple[np.ndarray, np.ndarray]:
    """(az_rad, el_rad) of lab directions (..., 3); az in (-pi, pi]."""
    d = np.asarray(d_lab, dtype=float)
    return np.arctan2(d[..., 1], d[..., 0]), np.arcsin(np.clip(d[..., 2], -1.0, 1.0))


class RigGeometry:
    """Motor positions to sample-frame directions, with the build's misalignment.

    misalign_az_deg / misalign_el_deg: the detector's true azimuth / elevation minus the
    motor angle; tilt_deg: angle between the sample normal and the rotation stage's axis,
    toward the sample-frame azimuth tilt_azimuth_deg."""

    def __init__(self, misalign_az_deg: float = 0.0, misalign_el_deg: float = 0.0,
                 tilt_deg: float = 0.0, tilt_azimuth_deg: float = 0.0, axes=REFERENCE_BUILD):
        self.axes = axes
        self.rad_per_step = np.array([np.pi / 180.0 / float(ax.increments_per_degree) for ax in axes])
        self.misalign_rad = np.deg2rad([misalign_az_deg, misalign_el_deg])
        self.tilt = tilt_matrix(np.deg2rad(tilt_deg), np.deg2rad(tilt_azimuth_deg))
        self.turned_over = False

    def turned(self) -> "RigGeometry":
        """The same rig with the sample turned over in its holder (TURN_OVER): frames()
        then gives every direction in the sample's own front frame, so a sample lit on
        its back face sees x_in with z < 0, as the sample models describe it."""
        other = copy.copy(self)
        other.tilt = self.tilt @ TURN_OVER
        other.turned_over = True
        return other

    def angles_rad(self, steps):
        """(J, 4) physical axis angles in radians for (J, 4) motor increments, with the
        detector's zero offsets applied."""
        a = np.asarray(steps, dtype=float) * self.rad_per_step
        a[..., 2] += self.misalign_rad[0]
        a[..., 3] += self.misalign_rad[1]
        return a

    def frames(self, steps) -> dict:
        """Sample-frame quantities for motor positions (J, 4):
        x_in (J, 3) toward the source, d (J, 3) toward the detector (and d_lab in the
        lab), beam_basis (J, 2, 3) the beam's cross-section axes, aperture_basis (J, 2, 3)."""
        steps = np.atleast_2d(steps)
        a = self.angles_rad(steps)
        d_lab = detector_direction_lab(a[:, 2], a[:, 3])
        tan_lab = detector_tangents_lab(a[:, 2], a[:, 3])
        if np.all(steps[:, :2] == steps[0, :2]):        # the sample stands still: one matrix
            m = rot_z(a[0, 1]) @ rot_x(a[0, 0]) @ M0 @ self.tilt
            j = len(steps)
            return {
                "x_in": np.broadcast_to(m.T @ SOURCE_DIRECTION_LAB, (j, 3)),
                "d": d_lab @ m,
                "d_lab": d_lab,
                "beam_basis": np.broadcast_to(BEAM_BASIS_LAB @ m, (j, 2, 3)),
                "aperture_basis": tan_lab @ m,
            }
        m = rot_z(a[:, 1]) @ rot_x(a[:, 0]) @ M0 @ self.tilt     # sample -> lab
        mt = np.swapaxes(m, -1, -2)                             # lab -> sample
        return {
            "x_in": mt @ SOURCE_DIRECTION_LAB,
            "d": (mt @ d_lab[..., None])[..., 0],
            "d_lab": d_lab,
            "beam_basis": np.swapaxes(mt @ BEAM_BASIS_LAB.T, -1, -2),
            "aperture_basis": np.swapaxes(mt @ np.swapaxes(tan_lab, -1, -2), -1, -2),
        }
