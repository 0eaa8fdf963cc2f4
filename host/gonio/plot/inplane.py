"""In-plane cut (dissertation 6.1.1, figs. 6.9-6.14): the measured points within a few
degrees of the plane of incidence with their sigma bars, and the fitted model along the
plane.  The abscissa is the signed angle from the outgoing hemisphere's normal in the
plane of incidence, positive toward the forward side (the azimuth opposite the source),
so the straight-through direction of theta_in sits at +theta_in.
"""
from __future__ import annotations

import pathlib

import numpy as np
from matplotlib.figure import Figure

from ..fit.per_incidence import IncidenceFit, side_points
from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.directions import side_frame
from ..models.two_stage import TwoStageModel
from .style import new_figure, save_png


def in_plane_points(inc, side: str = "transmission", tolerance_deg: float = 2.0):
    """(indices, signed angle in degrees) of the points within tolerance_deg of the plane."""
    if tolerance_deg <= 0:
        raise ValueError("tolerance_deg must be positive")
    idx = side_points(inc, side)
    if idx.size == 0:
        return idx, np.zeros(0)
    x_in = unit_vectors_from_angles_deg(inc.theta_in_deg, inc.phi_in_deg)
    fr = side_frame(x_in, unit_vectors_from_angles_deg(inc.theta_out_deg[idx], inc.phi_out_deg[idx]), side)
    off_plane = np.degrees(np.arcsin(np.clip(np.abs(fr.o2), 0, 1)))
    keep = off_plane <= tolerance_deg
    signed = np.degrees(np.arctan2(-fr.o1, fr.oc))
    return idx[keep], signed[keep]


def plane_directions(theta_in_deg: float, phi_in_deg: float, side: str, angles_deg) -> np.ndarray:
    """Directions in the plane of incidence at signed angles from the side's normal."""
    a = np.radians(np.asarray(angles_deg, dtype=float))
    p = np.radians(phi_in_deg)
    e1 = np.array([np.cos(p), np.sin(p), 0.0])
    n = np.array([0.0, 0.0, -1.0 if side == "transmission" else 1.0])
    return np.cos(a)[:, None] * n - np.sin(a)[:, None] * e1


def in_plane_figure(inc, *, fit: IncidenceFit | None = None, model: TwoStageModel | None = None,
                    side: str = "transmission", tolerance_deg: float = 2.0, log: bool = False) -> Figure:
    idx, angle = in_plane_points(inc, side, tolerance_deg)
    fig, ax = new_figure(6.4, 4.2)
    ax.errorbar(angle, inc.brtf[idx], yerr=inc.sigma[idx], fmt=".", ms=3, lw=0.6, color="k",
                label=f"measured (within {tolerance_deg:g} deg of the plane)")
    grid = np.linspace(-89.9, 89.9, 721)
    d = plane_directions(inc.theta_in_deg, inc.phi_in_deg, side, grid)
    x_in = unit_vectors_from_angles_deg(inc.theta_in_deg, inc.phi_in_deg)
    if fit is not None:
        ax.plot(grid, fit.model.brtf(fit.params, x_in, d), color="C3", lw=1.4,
                label=f"fit {fit.model.spec}, chi2/dof = {fit.chi2_per_dof:.3g}" if fit.chi2_per_dof else "fit")
    if model is not None:
        ax.plot(grid, model.brtf(x_in, d), color="C0", lw=1.0, ls="--", label="two-stage model")
    ax.axvline(inc.theta_in_deg, color="0.6", lw=0.6, ls=":")
    ax.set_xlim(-90, 90)
    ax.set_xlabel(f"angle from the {'back' if side == 'transmission' else 'front'} normal in the plane of "
                  f"incidence [deg] (+: forward side)")
    ax.set_ylabel("BRTF [1/sr]")
    if log:
        ax.set_yscale("log")
    ax.set_title(f"in-plane cut, theta_in = {inc.theta_in_deg:g} deg, {side}", fontsize=9)
    ax.legend(fontsize=7)
    return fig


def save_in_plane(path, inc, **kwargs) -> pathlib.Path:
    return save_png(in_plane_figure(inc, **kwargs), path)
