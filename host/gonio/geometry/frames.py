"""Lab and sample frames of the rig (DESIGN.md 3).

Lab: Z_lab up, the lamp on +X_lab (the beam travels toward -X_lab).  At all sample axes
zero the sample normal z is +X_lab and the sample's up y is +Z_lab (so sample x is
+Y_lab).  Axis 2 (swivel, sigma) turns the sample about +Z_lab, axis 1 (rotation, rho)
turns it about its own normal, both right-handed (counter-clockwise seen from above /
from the front); axis 3 (azimuth alpha) turns the detector arm about +Z_lab from +X_lab
toward +Y_lab, axis 4 (elevation eps) lifts it: d = (cos e cos a, cos e sin a, sin e).

Directions point away from the sample: x_in toward the source (+X_lab), x_out toward
the detector (theta, phi <-> vectors: directions.py).  Consequences: sigma sets
theta_in = |sigma|; for sigma > 0 the source lies at phi_in = 180 - rho; the
straight-through direction of any incidence is -x_in, reached at alpha = 180, eps = 0.
"""
from __future__ import annotations

import dataclasses

import numpy as np

# sample axes (columns) in lab coordinates at all axes zero: x = Y_lab, y = Z_lab, z = X_lab
_R0 = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@dataclasses.dataclass(frozen=True)
class DetectorOffsets:
    """Zero offsets of the detector axes (deg): the true angle is nominal + offset.
    Found by calibration from the reference beam (gonio.calibration)."""

    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def sample_orientation(rotation_deg, swivel_deg) -> np.ndarray:
    """(..., 3, 3): columns are the sample's x, y, z in lab coordinates."""
    rho, sig = np.radians(np.asarray(rotation_deg, float)), np.radians(np.asarray(swivel_deg, float))
    return _rz(sig) @ _R0 @ _rz(rho)


def detector_direction_lab(azimuth_deg, elevation_deg, offsets: DetectorOffsets = DetectorOffsets()) -> np.ndarray:
    a = np.radians(np.asarray(azimuth_deg, float) + offsets.azimuth_deg)
    e = np.radians(np.asarray(elevation_deg, float) + offsets.elevation_deg)
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], -1)


def incidence_direction(rotation_deg, swivel_deg) -> np.ndarray:
    """x_in in the sample frame: the lab direction toward the lamp, +X_lab."""
    R = sample_orientation(rotation_deg, swivel_deg)
    return np.swapaxes(R, -1, -2) @ np.array([1.0, 0.0, 0.0])


def exit_direction(rotation_deg, swivel_deg, azimuth_deg, elevation_deg,
                   offsets: DetectorOffsets = DetectorOffsets()) -> np.ndarray:
    """x_out in the sample frame for detector and sample axis angles (broadcasting)."""
    R = sample_orientation(rotation_deg, swivel_deg)
    d = detector_direction_lab(azimuth_deg, elevation_deg, offsets)
    return np.einsum("...ji,...j->...i", R, d)


def axes_for_incidence(theta_in_deg: float, phi_in_deg: float = 0.0) -> tuple[float, float]:
    """(rotation, swivel) in degrees that put the source at (theta_in, phi_in)."""
    if not 0.0 <= theta_in_deg <= 90.0:
        raise ValueError(f"theta_in {theta_in_deg} deg: the swivel sets 0..90 deg (transmission from the front)")
    if theta_in_deg == 0.0:
        return 0.0, 0.0
    rho = (180.0 - phi_in_deg + 180.0) % 360.0 - 180.0
    return rho, theta_in_deg


def detector_for_exit(rotation_deg, swivel_deg, x_out, offsets: DetectorOffsets = DetectorOffsets()):
    """Nominal (azimuth, elevation) in degrees that point the detector along x_out."""
    R = sample_orientation(rotation_deg, swivel_deg)
    d = np.einsum("...ij,...j->...i", R, np.asarray(x_out, float))
    az = np.degrees(np.arctan2(d[..., 1], d[..., 0]))
    el = np.degrees(np.arcsin(np.clip(d[..., 2], -1.0, 1.0)))
    return az - offsets.azimuth_deg, el - offsets.elevation_deg
