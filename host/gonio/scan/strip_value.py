"""What the reduction will make of the light near a feature's path: its value of tau_dh
per measured point, summed over the points of the path's strip.

The reduction's value (sphere.hemisphere_values: the trapezoid rule on the spherical
Delaunay triangles, its P2 correction and the grazing band) is linear in the data, so
every merged point carries a weight and its share w_i f_i of the value.  The shares of
the points within a path's reach are what the reduction counts for the feature; the
cross-sections' own flux (feature_paths.flux) is an independent estimate of the same
light, and the difference between the two is how far the reduction's triangles (and
the P2 correction's gradients across a thin ring, meaningless at 40:1 anisotropy) are
from what the cross-sections measure.

The directions of a Look are in the sample's frame (x_out); the paths are in the
detector's (u, e).  The two are one rotation apart for an incidence, found from the
Look's own samples (Kabsch), so that no geometry is assumed here.
"""
from __future__ import annotations

import numpy as np

from .. import sphere
from ..geometry import angles_deg_from_unit_vectors
from ..sphere.quadratic import quadratic_correction_weights
from ..sphere.trapezoid import trapezoid_cos_weights_sr
from .detector_space import Frame
from .feature_paths import vec
from .strategy import Look


def detector_to_sample(look: Look, frame: Frame) -> np.ndarray:
    """The rotation R with x_out = R v(u, e) for this Look's samples (least squares)."""
    v = vec(frame.u_of_azimuth(look.azimuth_deg), look.elevation_deg)
    u, _, vt = np.linalg.svd(look.x_out.T @ v)
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt


def point_shares(look: Look, side: str) -> tuple[np.ndarray, np.ndarray, float]:
    """(merged directions (M, 3), each one's share of the reduction's value, the value)."""
    merged = sphere.merge_directions(look.x_out, look.brtf, look.sigma)
    theta, phi = angles_deg_from_unit_vectors(merged.vectors)
    hemi = sphere.prepare_hemisphere(theta, phi, merged.values, merged.sigmas, side)
    tri = hemi.require_triangulation()
    f = hemi.merged.values
    w = trapezoid_cos_weights_sr(tri) + quadratic_correction_weights(tri)
    # the hemisphere's vectors are in its local frame (sphere.directions)
    return sphere.from_hemisphere_frame(hemi.merged.vectors, side), w * f, float(sphere.hemisphere_value(hemi))
