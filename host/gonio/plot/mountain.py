"""The "mountain" view (dissertation figs. 6.5-6.8, 6.19): the BRTF over one hemisphere in
the azimuthal-equidistant projection, coloured by value (log or linear), contour lines at
10, 20, ..., 90 and 95 % of the maximum with the 50 % line highlighted, the measured
points optionally marked, and min/max in the title.

From a model the view is sampled on a polar grid; from measured points it is drawn on
their Delaunay triangulation in the projection plane (a plot only -- no integral uses
that triangulation).
"""
from __future__ import annotations

import pathlib

import numpy as np
from matplotlib import colors
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.tri import Triangulation

from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.two_stage import TwoStageModel
from .color_range import flux_log_range, linear_range, point_flux
from .projection import contour_levels, project, radius_deg
from .style import new_figure, save_png

CMAP = "jet"          # blue-green-yellow-red, as the dissertation's plots
INSET_FLUX_SHARE = 0.9      # the inset frames the points holding this share of the flux ...
INSET_MAX_SPAN_DEG = 30.0   # ... when they fit in a square this wide (a third of the map's radius)
MARK_CELL_DEG = 1.5         # one marker per cell this wide on the map (the inset's is scaled to its zoom)


def model_grid(model: TwoStageModel, theta_in_deg: float, phi_in_deg: float = 0.0, side: str = "transmission",
               n_radius: int = 181, n_phi: int = 361) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, value) on a polar grid of the projection (radius 0..90 deg, phi 0..360)."""
    r = np.linspace(0.0, 90.0 - 1e-6, n_radius)
    p = np.linspace(0.0, 360.0, n_phi)
    R, P = np.meshgrid(r, p, indexing="ij")
    theta = 180.0 - R if side == "transmission" else R
    values = model.brtf(unit_vectors_from_angles_deg(theta_in_deg, phi_in_deg),
                        unit_vectors_from_angles_deg(theta, P).reshape(-1, 3))
    x, y = R * np.cos(np.radians(P)), R * np.sin(np.radians(P))
    return x, y, values.reshape(R.shape)


def _norm(values, scale: str, flux):
    """The colour scale: log over the decades that hold the flux (plot.color_range), or linear."""
    if scale == "log":
        try:
            vmin, vmax = flux_log_range(values, flux)
        except ValueError as e:
            raise ValueError(f"a log-scaled mountain needs positive values: {e}") from e
        return colors.LogNorm(vmin=vmin, vmax=vmax)
    if scale == "linear":
        return colors.Normalize(*linear_range(values))
    raise ValueError(f"scale must be 'log' or 'linear', got {scale!r}")


def _grid_flux(x, y, v) -> np.ndarray:
    """Flux of each cell of the polar model grid: BRTF x cos(r) x sin(r) (equal dr, dphi cells)."""
    r = np.radians(np.hypot(x, y))
    return np.clip(v, 0.0, None) * np.cos(r) * np.sin(r)


def narrow_feature_box(x, y, flux, share: float = INSET_FLUX_SHARE, max_span_deg: float = INSET_MAX_SPAN_DEG):
    """(x0, x1, y0, y1) in projection degrees around the points that hold `share` of the flux,
    if they fit in a square of max_span_deg (a narrow peak or ring); else None."""
    f = np.clip(np.asarray(flux, dtype=float), 0.0, None)
    if f.sum() <= 0:
        return None
    order = np.argsort(f)[::-1]
    top = order[:np.searchsorted(np.cumsum(f[order]), share * f.sum()) + 1]
    x0, x1, y0, y1 = x[top].min(), x[top].max(), y[top].min(), y[top].max()
    half = 0.5 * max(x1 - x0, y1 - y0) * 1.25 + 0.5      # a margin, so the feature's skirt shows too
    if 2 * half > max_span_deg:
        return None
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return cx - half, cx + half, cy - half, cy + half


def thinned_points(px, py, cell_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """One marker per square cell of cell_deg: dense fine scans show where they are without
    painting over the peak they measured."""
    if px.size == 0:
        return px, py
    _, keep = np.unique(np.column_stack([np.floor(px / cell_deg), np.floor(py / cell_deg)]), axis=0,
                        return_index=True)
    return px[keep], py[keep]


def _frame(ax, title):
    for r in (30, 60, 90):
        t = np.linspace(0, 2 * np.pi, 361)
        ax.plot(r * np.cos(t), r * np.sin(t), color="0.5", lw=0.5)
    for a in range(0, 360, 45):
        ax.plot([0, 90 * np.cos(np.radians(a))], [0, 90 * np.sin(np.radians(a))], color="0.5", lw=0.5)
        ax.text(97 * np.cos(np.radians(a)), 97 * np.sin(np.radians(a)), f"{a}\u00b0", ha="center", va="center",
                fontsize=7, color="0.3")
    ax.set_xlim(-104, 104)
    ax.set_ylim(-104, 104)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(title, fontsize=8)


def _surface(ax, data, norm):
    """Colours and contour lines of data -- ("grid", x, y, v) or ("tri", Triangulation, v) -- on ax."""
    if data[0] == "grid":
        _, x, y, v = data
        mesh = ax.pcolormesh(x, y, np.clip(v, norm.vmin, None), norm=norm, cmap=CMAP, shading="gouraud")
        cs_args, contour = (x, y, v), ax.contour
    else:
        _, tri, v = data
        mesh = ax.tripcolor(tri, np.clip(v, norm.vmin, None), norm=norm, cmap=CMAP, shading="gouraud")
        cs_args, contour = (tri, v), ax.tricontour
    vmax = float(np.max(v))
    levels = contour_levels(vmax)
    contour(*cs_args, levels=[lv for lv in levels if not np.isclose(lv, 0.5 * vmax)], colors="k", linewidths=0.5)
    contour(*cs_args, levels=[0.5 * vmax], colors="white", linewidths=2.0)
    return mesh


def _mark(ax, px, py, cell_deg):
    if px.size:
        ax.plot(*thinned_points(px, py, cell_deg), ".", ms=1.2, color="k", alpha=0.45)


def _measured(inc, side):
    """(x, y, values, flux) of the measured points on `side`, projected."""
    keep = radius_deg(inc.theta_out_deg, side) < 90.0
    keep &= (inc.theta_out_deg > 90.0) if side == "transmission" else (inc.theta_out_deg < 90.0)
    if np.count_nonzero(keep) < 3:
        raise ValueError(f"fewer than 3 measured points on the {side} side")
    x, y = project(inc.theta_out_deg[keep], inc.phi_out_deg[keep], side)
    v = inc.brtf[keep]
    sa = None if inc.solid_angle_sr is None else inc.solid_angle_sr[keep]
    return x, y, v, point_flux(v, inc.theta_out_deg[keep], sa)


def mountain_color_norm(*, model=None, inc=None, theta_in_deg=None, phi_in_deg=0.0, side="transmission",
                        scale="log"):
    """The colour scale mountain_figure chooses (matplotlib Normalize: .vmin, .vmax)."""
    if model is not None:
        x, y, v = model_grid(model, theta_in_deg, phi_in_deg, side)
        return _norm(v, scale, _grid_flux(x, y, v))
    _, _, v, flux = _measured(inc, side)
    return _norm(v, scale, flux)


def mountain_figure(*, model: TwoStageModel | None = None, inc=None, theta_in_deg: float | None = None,
                    phi_in_deg: float | None = None, side: str = "transmission", scale: str = "log",
                    mark_points: bool = True, title: str = "") -> Figure:
    """The mountain view of a model (if given) or of the measured points of `inc`
    (an IncidenceBRTF); with both, the model is drawn and the points marked.  Where most of
    the flux lies in a small region (a narrow peak or ring), a second panel zooms onto it."""
    if model is None and inc is None:
        raise ValueError("need a model or measured points (inc)")
    theta_in = theta_in_deg if theta_in_deg is not None else inc.theta_in_deg
    phi_in = phi_in_deg if phi_in_deg is not None else (inc.phi_in_deg if inc is not None else 0.0)
    if model is not None:
        x, y, v = model_grid(model, theta_in, phi_in, side)
        data, flux = ("grid", x, y, v), _grid_flux(x, y, v)
    else:
        x, y, v, flux = _measured(inc, side)
        data = ("tri", Triangulation(x, y), v)
    norm = _norm(v, scale, flux)
    box = narrow_feature_box(np.ravel(x), np.ravel(y), np.ravel(flux))
    fig, axes = new_figure(5.6, 5.0) if box is None else new_figure(10.0, 5.0, 1, 2)
    if box is not None:
        axes = axes.ravel()                     # new_figure keeps a 1 x 2 grid two-dimensional
    ax = axes if box is None else axes[0]
    mesh = _surface(ax, data, norm)
    px = py = np.empty(0)
    if mark_points and inc is not None:
        on = (inc.theta_out_deg > 90.0) if side == "transmission" else (inc.theta_out_deg < 90.0)
        px, py = project(inc.theta_out_deg[on], inc.phi_out_deg[on], side)
    _mark(ax, px, py, MARK_CELL_DEG)
    vmax, vmin = float(np.max(v)), float(np.min(v))
    if box is not None:
        zoom = axes[1]
        _surface(zoom, data, norm)
        _mark(zoom, px, py, MARK_CELL_DEG * (box[1] - box[0]) / 208.0)
        zoom.set_xlim(box[0], box[1])
        zoom.set_ylim(box[2], box[3])
        zoom.set_aspect("equal")
        zoom.tick_params(labelsize=7)
        zoom.set_xlabel("x [deg]", fontsize=7)
        zoom.set_ylabel("y [deg]", fontsize=7)
        zoom.set_title(f"zoom: {INSET_FLUX_SHARE:.0%} of the flux", fontsize=8)
        ax.add_patch(Rectangle((box[0], box[2]), box[1] - box[0], box[3] - box[2], fill=False, ec="k", lw=0.8))
    cb = fig.colorbar(mesh, ax=axes, shrink=0.8)
    cb.set_label("BRTF [1/sr]")
    label = title or (model.sample_name if model is not None else "")
    _frame(ax, f"{label} {side}, theta_in = {theta_in:g}, phi_in = {phi_in:g} deg\n"
               f"min {vmin:.4g}, max {vmax:.4g} 1/sr; contours 10..95 % of max, 50 % white")
    return fig


def save_mountain(path, **kwargs) -> pathlib.Path:
    """Write the mountain view as PNG (arguments as mountain_figure)."""
    return save_png(mountain_figure(**kwargs), path)


__all__ = ["mountain_figure", "save_mountain", "model_grid", "mountain_color_norm", "narrow_feature_box"]
