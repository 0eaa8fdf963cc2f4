"""The two hemispheres of the sample frame, and the hemisphere frame the sphere
numerics work in.  (theta, phi) <-> unit vectors and the names of the sides are the
geometry's (geometry/directions.py); gonio.sphere exports them too.

Sample frame (DESIGN.md 3): z is the front normal; theta in [0, 180] deg from +z,
theta > 90 is transmission; phi counter-clockwise from +x seen from the front.

Numerical code works on one hemisphere at a time in a *hemisphere frame* in which
that hemisphere is z >= 0: reflection keeps (x, y, z), transmission uses
(x, y, -z).  In both, z = cos(alpha) = |cos(theta_out)| (the cosine weight of
eq. 2.59) and phi is unchanged, so the pole of the hemisphere frame is the sample
normal on that side.  The flip is a mirror, not a rotation; nothing downstream
depends on handedness (orientations are recomputed from the vectors).

The equator (theta = 90 deg) belongs to both hemispheres: a direction within
`equator_tol_rad` of it is snapped onto it (z = 0 exactly) and counted in both.
Snapping moves it by at most that tolerance (default 1e-6 rad, the merge
tolerance); it keeps a point and its mirror image apart from being "duplicates"
for the Voronoi construction.
"""
from __future__ import annotations

import numpy as np

from ..geometry.directions import REFLECTION, TRANSMISSION, check_side
from .checks import as_unit_vectors

DEFAULT_EQUATOR_TOL_RAD = 1e-6


def hemisphere_mask(vectors, side: str, equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> np.ndarray:
    """Mask of the sample-frame `vectors` in the `side` hemisphere, equator band included."""
    check_side(side)
    v = as_unit_vectors(vectors)
    z = v[:, 2] if side == REFLECTION else -v[:, 2]
    return z >= -np.sin(equator_tol_rad)


def on_equator_mask(vectors, equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> np.ndarray:
    """Mask of the `vectors` within `equator_tol_rad` of the equator (in both hemispheres)."""
    v = as_unit_vectors(vectors)
    return np.abs(v[:, 2]) <= np.sin(equator_tol_rad)


def to_hemisphere_frame(vectors, side: str, equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> np.ndarray:
    """Sample-frame unit vectors of one hemisphere -> hemisphere frame (z = cos alpha >= 0).

    Raises if a vector lies in the other hemisphere by more than `equator_tol_rad`;
    vectors within the tolerance of the equator are snapped onto it.
    """
    check_side(side)
    v = as_unit_vectors(vectors).copy()
    if side == TRANSMISSION:
        v[:, 2] = -v[:, 2]
    lim = np.sin(equator_tol_rad)
    if len(v) and v[:, 2].min() < -lim:
        bad = int(np.argmin(v[:, 2]))
        raise ValueError(f"vector {bad} is {np.degrees(np.arcsin(-v[bad, 2])):.6g} deg beyond the equator, "
                         f"outside the {side} hemisphere (select it with hemisphere_mask first)")
    eq = np.abs(v[:, 2]) <= lim
    if np.any(eq):
        rho = np.hypot(v[eq, 0], v[eq, 1])
        v[eq, 0] /= rho
        v[eq, 1] /= rho
        v[eq, 2] = 0.0
    return v


def from_hemisphere_frame(local_vectors, side: str) -> np.ndarray:
    """Hemisphere-frame unit vectors -> sample frame (the inverse of to_hemisphere_frame)."""
    check_side(side)
    v = as_unit_vectors(local_vectors, "local_vectors").copy()
    if side == TRANSMISSION:
        v[:, 2] = -v[:, 2]
    return v


def polar_angle_rad(local_vectors) -> np.ndarray:
    """Angle alpha from the hemisphere-frame pole (rad) of (N, 3) unit vectors."""
    v = np.asarray(local_vectors, dtype=float)
    return np.arctan2(np.hypot(v[..., 0], v[..., 1]), v[..., 2])
