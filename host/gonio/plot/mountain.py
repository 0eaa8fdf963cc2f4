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
from matplotlib.tri import Triangulation

from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.two_stage import TwoStageModel
from .projection import contour_levels, project, radius_deg
from .style import new_figure, save_png

CMAP = "jet"          # blue-green-yellow-red, as the dissertation's plots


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


def _norm(values, scale: str):
    vmax = float(np.nanmax(values))
    if scale == "log":
        positive = values[values > 0]
        if positive.size == 0:
            raise ValueError("a log-scaled mountain needs positive values")
        vmin = max(float(positive.min()), vmax * 1e-4)
        return colors.LogNorm(vmin=vmin, vmax=vmax)
    if scale == "linear":
        return colors.Normalize(vmin=min(0.0, float(np.nanmin(values))), vmax=vmax)
    raise ValueError(f"scale must be 'log' or 'linear', got {scale!r}")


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


def mountain_figure(*, model: TwoStageModel | None = None, inc=None, theta_in_deg: float | None = None,
                    phi_in_deg: float | None = None, side: str = "transmission", scale: str = "log",
                    mark_points: bool = True, title: str = "") -> Figure:
    """The mountain view of a model (if given) or of the measured points of `inc`
    (an IncidenceBRTF); with both, the model is drawn and the points marked."""
    if model is None and inc is None:
        raise ValueError("need a model or measured points (inc)")
    theta_in = theta_in_deg if theta_in_deg is not None else inc.theta_in_deg
    phi_in = phi_in_deg if phi_in_deg is not None else (inc.phi_in_deg if inc is not None else 0.0)
    fig, ax = new_figure(5.6, 5.0)
    if model is not None:
        x, y, v = model_grid(model, theta_in, phi_in, side)
        norm = _norm(v, scale)
        mesh = ax.pcolormesh(x, y, np.clip(v, norm.vmin, None), norm=norm, cmap=CMAP, shading="gouraud")
        vmax, vmin = float(v.max()), float(v.min())
        cs_args = (x, y, v)
        contour = ax.contour
    else:
        keep = radius_deg(inc.theta_out_deg, side) < 90.0
        keep &= (inc.theta_out_deg > 90.0) if side == "transmission" else (inc.theta_out_deg < 90.0)
        if np.count_nonzero(keep) < 3:
            raise ValueError(f"fewer than 3 measured points on the {side} side")
        x, y = project(inc.theta_out_deg[keep], inc.phi_out_deg[keep], side)
        v = inc.brtf[keep]
        tri = Triangulation(x, y)
        norm = _norm(v, scale)
        mesh = ax.tripcolor(tri, np.clip(v, norm.vmin, None), norm=norm, cmap=CMAP, shading="gouraud")
        vmax, vmin = float(v.max()), float(v.min())
        cs_args = (tri, v)
        contour = ax.tricontour
    levels = contour_levels(vmax)
    contour(*cs_args, levels=[lv for lv in levels if not np.isclose(lv, 0.5 * vmax)], colors="k", linewidths=0.5)
    contour(*cs_args, levels=[0.5 * vmax], colors="white", linewidths=2.0)
    if mark_points and inc is not None:
        on = (inc.theta_out_deg > 90.0) if side == "transmission" else (inc.theta_out_deg < 90.0)
        px, py = project(inc.theta_out_deg[on], inc.phi_out_deg[on], side)
        ax.plot(px, py, ",", color="k", alpha=0.6)
    cb = fig.colorbar(mesh, ax=ax, shrink=0.8)
    cb.set_label("BRTF [1/sr]")
    label = title or (model.sample_name if model is not None else "")
    _frame(ax, f"{label} {side}, theta_in = {theta_in:g}, phi_in = {phi_in:g} deg\n"
               f"min {vmin:.4g}, max {vmax:.4g} 1/sr; contours 10..95 % of max, 50 % white")
    return fig


def save_mountain(path, **kwargs) -> pathlib.Path:
    """Write the mountain view as PNG (arguments as mountain_figure)."""
    return save_png(mountain_figure(**kwargs), path)


__all__ = ["mountain_figure", "save_mountain", "model_grid"]
