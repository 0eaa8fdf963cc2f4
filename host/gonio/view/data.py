"""What the viewer page draws, as JSON: the measured points of every incidence of the files
it was given (reduced, raw -- reduced on the way -- or pab-opto), each hemisphere with its
points in the azimuthal-equidistant projection (plot.projection), their triangulation in that
plane (a plot only, like the static mountain view), the colour ranges chosen from the data
(plot.color_range) and tau_dh / rho_dh with sigma.

A file that cannot be read becomes an entry with an error naming the file, so the page and
the terminal both say what was wrong while the other files are still shown."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from scipy.interpolate import LinearNDInterpolator
from scipy.spatial import Delaunay, QhullError

from ..brtf import IncidenceBRTF
from ..plot.color_range import flux_log_range, linear_range, point_flux
from ..plot.projection import project

SIDES = ("transmission", "reflection")
GRID_STEP_DEG = 1.0         # the map's grid (181 x 181); the markers show finer detail where measured


@dataclasses.dataclass
class ViewFile:
    """One entry of the page's file list: what was read from `paths`, or why it could not be."""
    name: str
    incidences: list[dict]
    error: str | None = None
    quantity: str = "BRTF [1/sr]"          # what the values are (the live page's: detector signal)


def side_of_points(theta_out_deg) -> np.ndarray:
    """'transmission' for theta_out >= 90, else 'reflection' -- every point on exactly one side."""
    return np.where(np.asarray(theta_out_deg) >= 90.0, "transmission", "reflection")


def _delaunay(x, y) -> Delaunay | None:
    """Delaunay triangulation of the projected points (None where they span no area)."""
    if x.size < 3:
        return None
    try:
        return Delaunay(np.column_stack([x, y]))
    except QhullError:
        return None


def _grid(tri: Delaunay | None, values) -> dict | None:
    """Values interpolated linearly on the triangulation at a square grid of the projection
    (GRID_STEP_DEG), None outside the measured points' hull: the map's colours and contours."""
    if tri is None:
        return None
    axis = np.arange(-90.0, 90.0 + 1e-9, GRID_STEP_DEG)
    X, Y = np.meshgrid(axis, axis)              # rows along y, as plotly's heatmap z[y][x]
    v = LinearNDInterpolator(tri, values)(X, Y)
    v[np.hypot(X, Y) > 90.0] = np.nan
    rows = [[None if not np.isfinite(c) else float(f"{c:.5g}") for c in row] for row in v]
    return {"axis_deg": axis.tolist(), "values": rows}


def _budget(b) -> dict | None:
    return None if b is None else {"value": float(b.value), "sigma": float(b.sigma)}


def side_json(inc: IncidenceBRTF, side: str, model_values=None) -> dict | None:
    """The points of one hemisphere: indices into the incidence's points, projection, triangles,
    the map's grid (and the model's, if given), colour ranges."""
    idx = np.flatnonzero(side_of_points(inc.theta_out_deg) == side)
    if idx.size == 0:
        return None
    x, y = project(inc.theta_out_deg[idx], inc.phi_out_deg[idx], side)
    v = inc.brtf[idx]
    sa = None if inc.solid_angle_sr is None else inc.solid_angle_sr[idx]
    try:
        log_range = list(flux_log_range(v, point_flux(v, inc.theta_out_deg[idx], sa)))
    except ValueError:
        log_range = None                      # no positive value: the page offers the linear scale only
    tri = _delaunay(x, y)
    return {"index": idx.tolist(), "x_deg": x.tolist(), "y_deg": y.tolist(),
            "triangles": [] if tri is None else tri.simplices.tolist(), "grid": _grid(tri, v),
            "model_grid": None if model_values is None else _grid(tri, np.asarray(model_values)[idx]),
            "log_range": log_range, "linear_range": list(linear_range(v))}


def model_at_points(model, inc: IncidenceBRTF) -> np.ndarray:
    """The fitted two-stage model's BRTF at the incidence's measured directions."""
    from ..geometry.directions import unit_vectors_from_angles_deg
    return np.asarray(model.brtf(unit_vectors_from_angles_deg(inc.theta_in_deg, inc.phi_in_deg),
                                 unit_vectors_from_angles_deg(inc.theta_out_deg, inc.phi_out_deg)), dtype=float)


def residuals_at_points(inc: IncidenceBRTF, fits) -> list:
    """(model - data) / sigma of the per-incidence fits at their points, None where not fitted."""
    out = [None] * inc.brtf.size
    for f in fits:
        if (f.theta_in_deg, f.phi_in_deg) == (inc.theta_in_deg, inc.phi_in_deg) and f.residuals.size == f.point_index.size:
            for i, r in zip(f.point_index.tolist(), f.residuals.tolist()):
                out[i] = float(r)
    return out


def incidence_json(inc: IncidenceBRTF, fit=None) -> dict:
    """One incidence: its direction, all its points (as stored), both hemispheres, tau and rho;
    with a fit (a RunFit), the model's BRTF and the fits' residuals at every point."""
    points = {name: getattr(inc, name).tolist() for name in ("theta_out_deg", "phi_out_deg", "brtf", "sigma")}
    model = None
    if fit is not None:
        model = model_at_points(fit.model, inc)
        points["model"] = model.tolist()
        points["residual"] = residuals_at_points(inc, fit.fits)
    return {"theta_in_deg": float(inc.theta_in_deg), "phi_in_deg": float(inc.phi_in_deg), "face": inc.face,
            "n_points": int(inc.brtf.size), "points": points,
            "sides": {side: side_json(inc, side, model) for side in SIDES},
            "has_fit": fit is not None,
            "tau": _budget(inc.tau), "rho": _budget(inc.rho)}


def _with_budgets(inc: IncidenceBRTF) -> IncidenceBRTF:
    """inc with tau, rho and solid angles (pab-opto files carry none: integrate them here)."""
    if inc.solid_angle_sr is not None and (inc.tau is not None or inc.rho is not None):
        return inc
    from ..sphere import integrate_incidence
    return integrate_incidence(inc)


def _read(paths) -> list[tuple[str, list[IncidenceBRTF]]]:
    from ..inputs import read_labelled_incidences
    return read_labelled_incidences(paths)


def read_fit(fit_path, sample_name: str):
    """The RunFit of a fit.json (gonio fit), with the fit file named in any error."""
    from ..fit.run_fit import RunFit
    try:
        return RunFit.read(fit_path, sample_name)
    except (ValueError, KeyError, OSError) as e:
        raise ValueError(f"--fit {fit_path}: {e}; expected a fit.json written by gonio fit") from e


def load_view_files(paths, fit_path=None) -> list[ViewFile]:
    """One ViewFile per reduced or raw file and per pab-opto incidence (its files read together);
    a file that cannot be read is an entry with its error.  With fit_path (a fit.json), the
    model and residuals go with the first reduced or raw file (the run it was fitted to)."""
    from ..storage.file_kind import TEXT, file_kind
    out, text = [], []
    fit_left = fit_path
    for path in paths:
        try:
            if file_kind(path) == TEXT:
                _read([path])                  # checked alone, so a bad one is named alone ...
                text.append(path)
            else:
                ((label, incs),) = _read([path])
                fit = read_fit(fit_left, label) if fit_left else None
                fit_left = None
                out.append(ViewFile(label, [incidence_json(_with_budgets(i), fit) for i in incs]))
        except (ValueError, OSError, KeyError) as e:
            msg = str(e) if str(path) in str(e) else f"{path}: {e}"
            out.append(ViewFile(str(path), [], msg))
    if text:                                   # ... and read together, so T and R files of one incidence merge
        for label, incs in _read(text):
            out.append(ViewFile(label, [incidence_json(_with_budgets(i)) for i in incs]))
    return out


def file_list_json(files: list[ViewFile]) -> list[dict]:
    """The page's file list: id, name, error, and the incidences' directions."""
    return [{"id": k, "name": Path(f.name).name if not f.error else f.name, "path": f.name, "error": f.error,
             "incidences": [{"theta_in_deg": i["theta_in_deg"], "phi_in_deg": i["phi_in_deg"], "face": i["face"]}
                            for i in f.incidences]} for k, f in enumerate(files)]


__all__ = ["ViewFile", "load_view_files", "incidence_json", "file_list_json", "side_of_points", "SIDES"]
