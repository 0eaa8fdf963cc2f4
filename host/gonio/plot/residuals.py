"""Residual map: (model - data) / sigma of a fit at every point, in the mountain
projection, diverging colours clipped at +-5, outliers (left out of the refit) crossed."""
from __future__ import annotations

import pathlib

import numpy as np
from matplotlib import colors
from matplotlib.figure import Figure

from ..fit.per_incidence import IncidenceFit
from .mountain import _frame
from .projection import project
from .style import new_figure, save_png


def residual_figure(inc, fit: IncidenceFit, clip: float = 5.0) -> Figure:
    if fit.residuals.size != fit.point_index.size or fit.point_index.size == 0:
        raise ValueError("the fit carries no residuals (read from a fit.json written without them?)")
    idx = fit.point_index
    x, y = project(inc.theta_out_deg[idx], inc.phi_out_deg[idx], fit.side)
    fig, ax = new_figure(5.6, 5.0)
    sc = ax.scatter(x, y, c=np.clip(fit.residuals, -clip, clip), s=4, cmap="RdBu_r",
                    norm=colors.Normalize(-clip, clip), linewidths=0)
    if np.any(fit.outlier):
        ax.plot(x[fit.outlier], y[fit.outlier], "x", color="k", ms=4, label=f"{fit.n_outliers} outliers")
        ax.legend(fontsize=7, loc="lower left")
    cb = fig.colorbar(sc, ax=ax, shrink=0.8)
    cb.set_label("(model - data) / sigma")
    chi = f"{fit.chi2_per_dof:.3g}" if fit.chi2_per_dof is not None else "n/a"
    _frame(ax, f"residuals of {fit.model.spec}, theta_in = {fit.theta_in_deg:g} deg, {fit.side}\n"
               f"chi2/dof = {chi}, rms = {np.sqrt(np.mean(fit.residuals[~fit.outlier] ** 2)):.3g}")
    return fig


def save_residuals(path, inc, fit, **kw) -> pathlib.Path:
    return save_png(residual_figure(inc, fit, **kw), path)
