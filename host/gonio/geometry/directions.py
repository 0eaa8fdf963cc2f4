"""Directions in the sample frame: (theta, phi) in degrees <-> unit vectors, and the
names of the two outgoing hemispheres ("sides").

Sample frame (DESIGN.md 3): z is the sample normal toward the front; theta in
[0, 180] deg from +z, theta > 90 is transmission; phi counter-clockwise from +x seen
from the front, in [0, 360).  Directions are unit vectors pointing away from the
sample: x_in toward the source, x_out toward the detector.

Both conversions broadcast over leading axes: angles of any (common) shape give
vectors of that shape + (3,), vectors (..., 3) give angles of shape (...).
"""
from __future__ import annotations

import numpy as np

from .checks import as_finite_array, as_unit_vectors

TRANSMISSION = "transmission"
REFLECTION = "reflection"
SIDES = (TRANSMISSION, REFLECTION)

# theta outside [0, 180] by less than this (round-off of angle arithmetic) is accepted.
_THETA_SLACK_DEG = 1e-9


def check_side(side: str) -> str:
    """Return side if it is 'transmission' or 'reflection', else raise."""
    if side not in SIDES:
        raise ValueError(f"side = {side!r}, expected one of {SIDES}")
    return side


def unit_vectors_from_angles_deg(theta_deg, phi_deg) -> np.ndarray:
    """Unit vectors (..., 3) in the sample frame for theta, phi in degrees (broadcast)."""
    t = as_finite_array(theta_deg, "theta_deg")
    p = as_finite_array(phi_deg, "phi_deg")
    if t.size and (t.min() < -_THETA_SLACK_DEG or t.max() > 180.0 + _THETA_SLACK_DEG):
        bad = t.ravel()[np.argmax((t.ravel() < -_THETA_SLACK_DEG) | (t.ravel() > 180 + _THETA_SLACK_DEG))]
        raise ValueError(f"theta_deg = {bad} is outside [0, 180], expected the polar angle from +z")
    t, p = np.broadcast_arrays(np.radians(np.clip(t, 0.0, 180.0)), np.radians(p))
    st = np.sin(t)
    return np.stack([st * np.cos(p), st * np.sin(p), np.cos(t)], axis=-1)


def angles_deg_from_unit_vectors(vectors) -> tuple[np.ndarray, np.ndarray]:
    """(theta_deg, phi_deg) of (..., 3) unit vectors; phi in [0, 360), 0 at the poles."""
    v = as_unit_vectors(vectors)
    rho = np.hypot(v[..., 0], v[..., 1])
    # atan2 keeps full precision near the poles, where arccos(z) loses half the digits.
    theta = np.degrees(np.arctan2(rho, v[..., 2]))
    phi = np.degrees(np.arctan2(v[..., 1], v[..., 0])) % 360.0
    phi = np.where(phi >= 360.0, 0.0, phi)[()]  # -0.0 % 360 and round-off can give 360
    return theta, phi


# The back face's frame is the front frame turned 180 deg about y (gonio.brtf):
# (x, y, z)_back = (-x, y, -z)_front.  The map is its own inverse.
OTHER_FACE = np.array([-1.0, 1.0, -1.0])


def in_other_face_frame(vectors) -> np.ndarray:
    """The same directions (..., 3) described in the other face's frame."""
    return as_unit_vectors(vectors) * OTHER_FACE


def other_face_angles_deg(theta_deg, phi_deg) -> tuple[np.ndarray, np.ndarray]:
    """(theta, phi) in degrees of the same directions in the other face's frame:
    (180 - theta, 180 - phi), phi in [0, 360)."""
    return angles_deg_from_unit_vectors(in_other_face_frame(unit_vectors_from_angles_deg(theta_deg, phi_deg)))
