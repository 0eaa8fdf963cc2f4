"""Interpolation on one hemisphere: linear on the spherical Delaunay triangles, or smooth.

Never on the raw (theta, phi) plane: the pole would be a line and the phi seam a
cut (REFERENCE.md 2).

* linear: value = sum lambda_k f_k with the gnomonic barycentrics of the
  containing spherical triangle (locate.py): exact for the data, continuous,
  linear along great circles through the vertices, never outside the range of
  the three vertex values.  The trapezoid rule integrates exactly this function.
* smooth: piecewise-cubic Clough-Tocher (C1, scipy's CloughTocher2DInterpolator)
  in the stereographic plane of the hemisphere, (u, v) = (x, y) / (1 + z).  The
  projection is conformal and regular over the whole closed hemisphere (the pole
  maps to the origin, the equator to the unit circle, no seam), and it maps the
  spherical Delaunay triangulation to the planar one, so the cubic patches sit on
  the same triangles.  Error O(h^3) against O(h^2) for linear on smooth data; it
  can overshoot beside sharp peaks (values are not clipped).  In the sliver
  between the spherical hull and its stereographic image's straight-edged hull
  it falls back to the linear value.

Both return a numpy masked array: masked where no data support a value (outside
the measured region by more than `boundary_tol_rad`, or, if `max_edge_rad` is
given, inside a triangle with an edge longer than that -- a gap in the data).
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CloughTocher2DInterpolator

from .checks import as_finite_array, as_unit_vectors
from .locate import DEFAULT_BOUNDARY_TOL_RAD, locate_directions
from .spatial_order import z_order
from .triangulation import HemisphereTriangulation

METHODS = ("linear", "smooth")


def _support(tri: HemisphereTriangulation, q, boundary_tol_rad, max_edge_rad):
    t, bary = locate_directions(tri, q, boundary_tol_rad)
    ok = t >= 0
    if max_edge_rad is not None:
        v = tri.vertices[tri.triangles[np.where(ok, t, 0)]]             # (Q, 3, 3)
        cosmin = np.min(np.einsum("qkj,qkj->qk", v, np.roll(v, 1, axis=1)), axis=1)
        ok &= cosmin >= np.cos(max_edge_rad)
    return t, bary, ok


def stereographic(local_vectors) -> np.ndarray:
    """(N, 2) stereographic coordinates (x, y) / (1 + z) of hemisphere-frame unit vectors."""
    v = np.asarray(local_vectors, dtype=float)
    return v[:, :2] / (1.0 + v[:, 2:3])


def interpolate(tri: HemisphereTriangulation, values, local_queries, method: str = "linear", *,
                boundary_tol_rad: float = DEFAULT_BOUNDARY_TOL_RAD,
                max_edge_rad: float | None = None) -> np.ma.MaskedArray:
    """Values (Q,) at hemisphere-frame query directions (Q, 3) from values (N,) at the vertices."""
    if method not in METHODS:
        raise ValueError(f"method = {method!r}, expected one of {METHODS}")
    f = as_finite_array(values, "values", (len(tri.vertices),))
    q = as_unit_vectors(local_queries, "local_queries")
    t, bary, ok = _support(tri, q, boundary_tol_rad, max_edge_rad)
    out = np.zeros(len(q))
    idx = np.flatnonzero(ok)
    out[idx] = np.einsum("qk,qk->q", bary[idx], f[tri.triangles[t[idx]]])
    if method == "smooth" and len(idx):
        ct = CloughTocher2DInterpolator(stereographic(tri.vertices), f, fill_value=np.nan)
        uv = stereographic(q[idx])
        order = z_order(uv)  # scipy's simplex search walks from the previous query's triangle
        sm = np.empty(len(idx))
        sm[order] = ct(uv[order])
        inside_planar = np.isfinite(sm)
        out[idx[inside_planar]] = sm[inside_planar]
    return np.ma.MaskedArray(out, mask=~ok)
