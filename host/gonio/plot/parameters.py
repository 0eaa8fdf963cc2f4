"""Fit parameters against theta_in (dissertation fig. 6.15): the per-incidence values with
their sigmas and the stage-2 curves of the two-stage model.  Fixed or undetermined
values are drawn hollow, without a bar."""
from __future__ import annotations

import pathlib

import numpy as np
from matplotlib.figure import Figure

from ..fit.per_incidence import IncidenceFit
from ..models.two_stage import TwoStageModel
from .style import new_figure, save_png


def parameters_figure(fits: list[IncidenceFit], model: TwoStageModel | None = None,
                      side: str = "transmission") -> Figure:
    fits = [f for f in fits if f.side == side]
    if not fits:
        raise ValueError(f"no fits on the {side} side")
    m = fits[0].model
    n = m.n_params
    ncols = min(3, n)
    nrows = int(np.ceil(n / ncols))
    fig, axes = new_figure(3.0 * ncols, 2.4 * nrows, nrows, ncols)
    axes = np.atleast_1d(axes).ravel()
    theta = np.array([f.theta_in_deg for f in fits])
    grid = np.linspace(0.0, 89.0, 300)
    for k, (ax, par) in enumerate(zip(axes, m.parameters)):
        vals = np.array([f.params[k] for f in fits])
        sig = [f.sigma[k] for f in fits]
        ok = np.array([s is not None for s in sig])
        ax.errorbar(theta[ok], vals[ok], yerr=np.array([s for s in sig if s is not None]), fmt="o", ms=3,
                    color="k", lw=0.8)
        ax.plot(theta[~ok], vals[~ok], "o", ms=4, mfc="none", color="0.4")
        if model is not None and model.part(side) is not None:
            ax.plot(grid, model.params_at(side, grid)[:, k], color="C3", lw=1.2)
            lo, hi = model.theta_in_range_deg
            ax.axvspan(lo, hi, color="C3", alpha=0.06)
        ax.set_title(f"{par.name} [{par.unit}]", fontsize=8)
        ax.set_xlabel("theta_in [deg]", fontsize=7)
        ax.tick_params(labelsize=7)
    for ax in axes[n:]:
        ax.set_axis_off()
    fig.suptitle(f"{m.spec} parameters against theta_in ({side})", fontsize=9)
    return fig


def save_parameters(path, fits, model=None, side="transmission") -> pathlib.Path:
    return save_png(parameters_figure(fits, model, side), path)
