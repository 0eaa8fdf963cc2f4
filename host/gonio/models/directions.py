"""The incidence frame the models see directions in.

Sample frame (DESIGN.md 3): z is the front normal, theta from +z in [0, 180] deg
(theta_out > 90 is transmission), phi counter-clockwise from +x seen from the front.
Directions are unit vectors pointing away from the sample: x_in toward the source,
x_out toward the detector.  Degrees at the interfaces, radians inside; (theta, phi)
<-> unit vectors and the names of the sides are geometry/directions.py's.

Every model in this package describes one outgoing hemisphere ("side") for light
incident on the front (x_in . z > 0), in the *incidence frame* of that side:

    e1 = (cos phi_in, sin phi_in, 0)    in the sample plane, toward the source's azimuth
    e2 = (-sin phi_in, cos phi_in, 0)
    n  = -z (transmission) or +z (reflection), the normal of the outgoing hemisphere

phi_in is atan2(y_in, x_in), which is 0 at normal incidence -- the same choice the
1995 Radiance function file makes (cos(atan2(y, x)) in its lsx/lsy), so Python and
the exported .cal agree even at theta_in = 0.  A model sees x_out only through
o1 = x_out.e1, o2 = x_out.e2 and oc = x_out.n; oc > 0 inside its hemisphere.  The
forward direction (straight through, or the mirror direction in reflection) is
-sin(theta_in) e1 + cos(theta_in) n.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..geometry.directions import check_side


def normalise(v) -> np.ndarray:
    """Unit vectors along (..., 3) v; raises on zero or non-finite vectors."""
    v = np.asarray(v, dtype=float)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(~np.isfinite(norm)) or np.any(norm == 0):
        raise ValueError("direction vectors must be finite and non-zero")
    return v / norm


@dataclasses.dataclass(frozen=True)
class SideFrame:
    """x_out expressed in the incidence frame of one side (see the module docstring).

    All arrays broadcast to the common shape of x_in[..., 0] and x_out[..., 0].
    """

    theta_in_rad: np.ndarray
    o1: np.ndarray
    o2: np.ndarray
    oc: np.ndarray

    @property
    def cos_scatter(self) -> np.ndarray:
        """Cosine of the angle between x_out and the forward (or mirror) direction."""
        return -np.sin(self.theta_in_rad) * self.o1 + np.cos(self.theta_in_rad) * self.oc

    def cos_to_axis(self, tilt_rad) -> np.ndarray:
        """Cosine of the angle between x_out and the forward direction tilted by tilt_rad
        in the plane of incidence (positive tilt: away from the normal), as the 1995
        function file's lsx/lsy/lsz do."""
        a = self.theta_in_rad + tilt_rad
        return -np.sin(a) * self.o1 + np.cos(a) * self.oc


def side_frame(x_in, x_out, side: str) -> SideFrame:
    """Express x_out in the incidence frame of `side` for front incidence x_in.

    x_in: (3,) or (..., 3); x_out: (..., 3).  Vectors need not be normalised.
    Raises if an incident direction is not on the front (z <= 0).
    """
    check_side(side)
    x_in = normalise(x_in)
    x_out = normalise(x_out)
    if np.any(x_in[..., 2] <= 0.0):
        raise ValueError("the models describe front incidence only: x_in must have z > 0 "
                         "(theta_in < 90 deg); back incidence follows from reciprocity")
    ix, iy, iz = x_in[..., 0], x_in[..., 1], x_in[..., 2]
    s = np.hypot(ix, iy)
    safe = np.where(s > 0.0, s, 1.0)
    cphi = np.where(s > 0.0, ix / safe, 1.0)
    sphi = np.where(s > 0.0, iy / safe, 0.0)
    ox, oy, oz = x_out[..., 0], x_out[..., 1], x_out[..., 2]
    o1 = ox * cphi + oy * sphi
    o2 = -ox * sphi + oy * cphi
    oc = -oz if side == "transmission" else oz
    theta_in = np.arccos(np.clip(iz, -1.0, 1.0))
    theta_in, o1, o2, oc = np.broadcast_arrays(theta_in, o1, o2, oc)
    return SideFrame(theta_in_rad=theta_in, o1=o1, o2=o2, oc=oc)


def side_of(theta_out_deg) -> np.ndarray:
    """Array of 'transmission'/'reflection' labels for theta_out in degrees."""
    return np.where(np.asarray(theta_out_deg) > 90.0, "transmission", "reflection")


def forward_direction(x_in, side: str, tilt_rad: float = 0.0) -> np.ndarray:
    """The forward direction of `side` for front incidence x_in (3,): straight through
    (transmission) or the mirror direction (reflection), tilted by tilt_rad in the plane
    of incidence away from the normal."""
    check_side(side)
    x_in = normalise(np.asarray(x_in, dtype=float))
    s = np.hypot(x_in[0], x_in[1])
    e1 = np.array([x_in[0] / s, x_in[1] / s, 0.0]) if s > 0.0 else np.array([1.0, 0.0, 0.0])
    n = np.array([0.0, 0.0, -1.0 if side == "transmission" else 1.0])
    a = np.arccos(np.clip(x_in[2], -1.0, 1.0)) + tilt_rad
    return -np.sin(a) * e1 + np.cos(a) * n
