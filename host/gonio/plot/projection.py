"""The azimuthal-equidistant ("mountain") projection of one hemisphere (dissertation 6.1.2):
the hemisphere's normal at the centre, directions parallel to the sample on the rim at
radius 90, radius = angle from the normal in degrees, and lines of constant phi straight
through the centre.  x = r cos(phi), y = r sin(phi), phi counter-clockwise from +x seen
from the front of the sample -- the sample frame, unrotated.
"""
from __future__ import annotations

import numpy as np

from ..geometry.directions import check_side


def radius_deg(theta_out_deg, side: str) -> np.ndarray:
    """Angle from the outgoing hemisphere's normal (0 at the normal, 90 at grazing)."""
    t = np.asarray(theta_out_deg, dtype=float)
    return 180.0 - t if check_side(side) == "transmission" else t


def project(theta_out_deg, phi_out_deg, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) in degrees of the projection for directions on `side`."""
    r = radius_deg(theta_out_deg, side)
    p = np.radians(np.asarray(phi_out_deg, dtype=float))
    return r * np.cos(p), r * np.sin(p)


def unproject(x, y, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(theta_out_deg, phi_out_deg) of projection coordinates (degrees)."""
    r = np.hypot(x, y)
    phi = np.degrees(np.arctan2(y, x)) % 360.0
    theta = 180.0 - r if check_side(side) == "transmission" else r
    return theta, phi


def contour_levels(vmax: float, fractions=(0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)) -> np.ndarray:
    """Contour values at the dissertation's 10 .. 95 % of the maximum."""
    if not (np.isfinite(vmax) and vmax > 0):
        raise ValueError(f"contours need a positive finite maximum, got {vmax}")
    return vmax * np.asarray(fractions, dtype=float)
