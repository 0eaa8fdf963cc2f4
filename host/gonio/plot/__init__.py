"""Plots (matplotlib, Agg, PNG): mountain view, in-plane cut, parameters against theta_in,
residual map.  Each save_* writes a PNG and returns its path; each *_figure returns the
Figure for further use."""
from .inplane import in_plane_figure, save_in_plane
from .mountain import mountain_figure, save_mountain
from .parameters import parameters_figure, save_parameters
from .residuals import residual_figure, save_residuals

__all__ = ["mountain_figure", "save_mountain", "in_plane_figure", "save_in_plane", "parameters_figure",
           "save_parameters", "residual_figure", "save_residuals"]
