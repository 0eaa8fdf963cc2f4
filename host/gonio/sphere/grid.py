"""Resampling onto regular (theta, phi) grids in the sample frame, for plots and exports.

Each grid node is interpolated on the sphere inside its own hemisphere (the BRTF
jumps across the sample plane; nothing is interpolated across it): theta < 90 deg
from the reflection data, theta > 90 from the transmission data.  A node on the
equator (theta = 90 within the equator tolerance) belongs to both: it gets the mean
of the hemispheres that support it.  Nodes no data support are masked.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..geometry.directions import SIDES, unit_vectors_from_angles_deg
from .checks import as_finite_array
from .directions import DEFAULT_EQUATOR_TOL_RAD, hemisphere_mask, to_hemisphere_frame
from .hemisphere import EmptyHemisphereError, Hemisphere, prepare_hemisphere
from .interpolate import interpolate
from .locate import DEFAULT_BOUNDARY_TOL_RAD
from .merge import DEFAULT_MERGE_TOL_RAD


@dataclasses.dataclass(frozen=True)
class SphereGrid:
    """Values on a regular grid; values[i, j] belongs to (theta_deg[i], phi_deg[j])."""

    theta_deg: np.ndarray             # (n_theta,)
    phi_deg: np.ndarray               # (n_phi,)
    values: np.ma.MaskedArray         # (n_theta, n_phi), masked where no data support a value

    @property
    def supported(self) -> np.ndarray:
        return ~np.ma.getmaskarray(self.values)


def resample_hemispheres(hemispheres, theta_grid_deg, phi_grid_deg, *, method: str = "linear",
                         quantity: str = "value", boundary_tol_rad: float = DEFAULT_BOUNDARY_TOL_RAD,
                         max_edge_deg: float | None = None,
                         equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> SphereGrid:
    """Resample prepared hemispheres (one or both sides) onto the grid theta x phi (degrees).

    quantity: "value" (the merged BRTF) or "sigma" (its one-sigma, interpolated alike).
    """
    if quantity not in ("value", "sigma"):
        raise ValueError(f"quantity = {quantity!r}, expected 'value' or 'sigma'")
    th = as_finite_array(theta_grid_deg, "theta_grid_deg")
    ph = as_finite_array(phi_grid_deg, "phi_grid_deg")
    if th.ndim != 1 or ph.ndim != 1:
        raise ValueError(f"theta_grid_deg, phi_grid_deg have shapes {th.shape}, {ph.shape}, expected 1-D")
    by_side = {}
    for h in hemispheres:
        if not isinstance(h, Hemisphere):
            raise ValueError(f"hemispheres must hold Hemisphere objects (prepare_hemisphere), got {type(h).__name__}")
        if h.side in by_side:
            raise ValueError(f"two hemispheres for side {h.side!r}, expected at most one per side")
        by_side[h.side] = h
    tg, pg = np.meshgrid(th, ph, indexing="ij")
    dirs = unit_vectors_from_angles_deg(tg.ravel(), pg.ravel())
    total = np.zeros(len(dirs))
    count = np.zeros(len(dirs))
    for side, h in by_side.items():
        tri = h.require_triangulation()
        sel = np.flatnonzero(hemisphere_mask(dirs, side, equator_tol_rad))
        if len(sel) == 0:
            continue
        f = h.merged.values if quantity == "value" else h.merged.sigmas
        val = interpolate(tri, f, to_hemisphere_frame(dirs[sel], side, equator_tol_rad), method,
                          boundary_tol_rad=boundary_tol_rad,
                          max_edge_rad=None if max_edge_deg is None else np.radians(max_edge_deg))
        ok = ~np.ma.getmaskarray(val)
        total[sel[ok]] += val.data[ok]
        count[sel[ok]] += 1
    out = np.divide(total, count, out=np.zeros_like(total), where=count > 0)
    return SphereGrid(theta_deg=th, phi_deg=ph,
                      values=np.ma.MaskedArray(out.reshape(tg.shape), mask=(count == 0).reshape(tg.shape)))


def resample_to_grid(theta_out_deg, phi_out_deg, values, theta_grid_deg, phi_grid_deg, *, sigma=None,
                     method: str = "linear", sides=SIDES, merge_tol_rad: float = DEFAULT_MERGE_TOL_RAD,
                     equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD,
                     boundary_tol_rad: float = DEFAULT_BOUNDARY_TOL_RAD,
                     max_edge_deg: float | None = None) -> SphereGrid:
    """Resample measured points (N,) of both hemispheres onto a regular theta x phi grid (degrees).

    sigma (N,) weights the merging of repeated directions (plain means without it).
    A side without points leaves its part of the grid masked.
    """
    v = as_finite_array(values, "values")
    s = np.zeros_like(v) if sigma is None else sigma
    hemis = []
    for side in sides:
        try:
            hemis.append(prepare_hemisphere(theta_out_deg, phi_out_deg, v, s, side,
                                            merge_tol_rad=merge_tol_rad, equator_tol_rad=equator_tol_rad))
        except EmptyHemisphereError:
            pass  # that side of the grid stays masked
    return resample_hemispheres(hemis, theta_grid_deg, phi_grid_deg, method=method,
                                boundary_tol_rad=boundary_tol_rad, max_edge_deg=max_edge_deg,
                                equator_tol_rad=equator_tol_rad)
