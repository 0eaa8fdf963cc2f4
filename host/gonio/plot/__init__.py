"""Plots (matplotlib, Agg, PNG): mountain view, in-plane cut, parameters against theta_in,
residual map.  Each save_* writes a PNG and returns its path; each *_figure returns the
Figure for further use."""
from .inplane import in_plane_figure, save_in_plane
from .mountain import mountain_figure, save_mountain
from .parameters import parameters_figure, save_parameters
from .residuals import residual_figure, save_residuals

__all__ = ["mountain_figure", "save_mountain", "in_plane_figure", "save_in_plane", "parameters_figure",
           "save_parameters", "residual_figure", "save_residuals"]

# the names save_all and save_measured give their files (fnmatch): what `gonio plot` will
# not write over in its directory without --force
WRITTEN_PATTERNS = ("mountain_*.png", "inplane_*.png", "parameters_*.png", "residuals_*.png")


def save_all(directory, run, fit) -> list:
    """Every plot of a fitted run into `directory`: per incidence the mountain view of the
    model with the measured points, the in-plane cut and the residual map; the
    parameters against theta_in.  `fit` is a RunFit.  Returns the paths written."""
    import pathlib

    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for side in ("transmission", "reflection"):
        fits = fit.fits_for(side)
        if not fits:
            continue
        paths.append(save_parameters(directory / f"parameters_{side}.png", fit.fits, fit.model, side))
        for f in fits:
            inc = next((i for i in run.incidences if i.theta_in_deg == f.theta_in_deg
                        and i.phi_in_deg == f.phi_in_deg), None)
            if inc is None:
                continue
            tag = f"{side}_theta{f.theta_in_deg:05.1f}_phi{f.phi_in_deg:05.1f}"
            paths.append(save_mountain(directory / f"mountain_{tag}.png", model=fit.model, inc=inc, side=side))
            paths.append(save_in_plane(directory / f"inplane_{tag}.png", inc, fit=f, model=fit.model, side=side))
            if f.residuals.size == f.point_index.size and f.point_index.size:
                paths.append(save_residuals(directory / f"residuals_{tag}.png", inc, f))
    return paths


def save_measured(directory, run) -> list:
    """The plots of a run without a fit into `directory`: per incidence the mountain view
    of the measured transmission and the in-plane cut.  Returns the paths written."""
    import pathlib

    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for inc in run.incidences:
        # a back-face incidence has its own files (the front's at the same angles are another)
        face = "back_" if inc.face == "back" else ""
        tag = f"{face}theta{inc.theta_in_deg:05.1f}_phi{inc.phi_in_deg:05.1f}"
        paths.append(save_mountain(directory / f"mountain_transmission_{tag}.png", inc=inc, side="transmission",
                                   title=f"{run.sample_name}: {face.replace('_', ' face, ')}theta_in "
                                         f"{inc.theta_in_deg:g} deg"))
        paths.append(save_in_plane(directory / f"inplane_{tag}.png", inc))
    return paths


__all__ += ["save_all", "save_measured"]
