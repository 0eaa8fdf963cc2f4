"""One hemisphere of one incidence, prepared once for integration, areas and interpolation.

Selecting the hemisphere's points (equator included), turning them into the
hemisphere frame (z = cos alpha), merging repeated directions and triangulating
is the expensive part (one Qhull run); everything else reuses it.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..geometry.directions import check_side, unit_vectors_from_angles_deg
from .checks import as_finite_array, as_sigmas
from .directions import DEFAULT_EQUATOR_TOL_RAD, hemisphere_mask, to_hemisphere_frame
from .merge import DEFAULT_MERGE_TOL_RAD, MergedDirections, merge_directions
from .triangulation import (MIN_SEPARATION_RAD, DegenerateDirectionsError, HemisphereTriangulation,
                            triangulate_hemisphere)


class EmptyHemisphereError(ValueError):
    """No measured direction lies in the requested hemisphere."""


@dataclasses.dataclass(frozen=True, eq=False)
class Hemisphere:
    """The merged, triangulated data of one hemisphere (hemisphere frame, z = cos alpha >= 0)."""

    side: str                        # "transmission" or "reflection"
    source_index: np.ndarray         # (n,) indices of the caller's points in this hemisphere
    merged: MergedDirections         # merged[...].inverse maps source_index -> merged point
    triangulation: HemisphereTriangulation | None  # None if the points span no area
    degenerate_reason: str = ""      # why there is no triangulation

    @property
    def vectors(self) -> np.ndarray:
        return self.merged.vectors

    def require_triangulation(self) -> HemisphereTriangulation:
        """The triangulation, or a DegenerateDirectionsError saying why there is none."""
        if self.triangulation is None:
            raise DegenerateDirectionsError(f"{self.side} hemisphere: {self.degenerate_reason}")
        return self.triangulation


def prepare_hemisphere(theta_out_deg, phi_out_deg, values, sigma, side: str, *,
                       merge_tol_rad: float = DEFAULT_MERGE_TOL_RAD,
                       equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> Hemisphere:
    """Select, merge and triangulate the points of one hemisphere.

    theta_out_deg, phi_out_deg, values, sigma: (N,) for all measured directions of an
    incidence (both hemispheres); sigma >= 0 (one sigma; pass zeros if unknown --
    merged values are then plain means).  Raises ValueError on bad input and if the
    hemisphere holds no point.
    """
    check_side(side)
    t = as_finite_array(theta_out_deg, "theta_out_deg")
    if t.ndim != 1:
        raise ValueError(f"theta_out_deg has shape {t.shape}, expected (N,)")
    n = t.shape
    p = as_finite_array(phi_out_deg, "phi_out_deg", n)
    x = as_finite_array(values, "values", n)
    s = as_sigmas(sigma, "sigma", n)
    v = unit_vectors_from_angles_deg(t, p)
    sel = np.flatnonzero(hemisphere_mask(v, side, equator_tol_rad))
    if len(sel) == 0:
        raise EmptyHemisphereError(f"no direction in the {side} hemisphere (theta_out "
                         f"{'>= 90' if side == 'transmission' else '<= 90'} deg) among {len(t)} points")
    local = to_hemisphere_frame(v[sel], side, equator_tol_rad)
    merged = merge_directions(local, x[sel], s[sel], merge_tol_rad)
    try:
        # the merge's last pass already proved the separation Qhull needs, if it looked that close
        separated = merged.tree if merged.separation_rad >= MIN_SEPARATION_RAD else None
        tri = triangulate_hemisphere(merged.vectors, separated_tree=separated)
        reason = ""
    except DegenerateDirectionsError as exc:
        tri, reason = None, str(exc)
    return Hemisphere(side=side, source_index=sel, merged=merged, triangulation=tri, degenerate_reason=reason)
