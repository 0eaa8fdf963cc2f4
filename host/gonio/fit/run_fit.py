"""Fit a whole reduced run: every incidence, then the two-stage model, then the checks.
This is what `gonio fit run.h5 --model cosgauss -o fit.json` does and writes.

fit.json (format "gonio-fit", version 1), all angles in degrees, BRTF in 1/sr:

    sample_name, settings {model, reflection_model, degree, loss, f_scale, ...}
    incidences: [per-incidence fit: theta_in_deg, phi_in_deg, side, model, params{}, sigma{}
                 (null where fixed or undetermined), covariance, chi2, dof, chi2_per_dof,
                 n_points, n_outliers, residual_rms, residual_max_abs, converged, message,
                 fixed[], at_bound[], undetermined[], warnings[], tau_model,
                 sigma_formal{} (from the per-point sigmas alone), covariance_scale (chi^2/dof
                 where significantly > 1, applied to covariance and sigma), line_offset_rel,
                 n_lines (correlated line-by-line offsets included in covariance),
                 sigma_reference_scale{} and reference_scale_rel (the run's common scale,
                 not in covariance); with residuals (the default of `gonio fit`):
                 point_index[], residuals[] ((model - data) / sigma), outlier[]]
    failures:   [{theta_in_deg, phi_in_deg, side, reason}]   incidences that could not be fitted
    summary:    [per incidence: tau/rho measured (TauBudget, if any) +- sigma, of the
                 per-incidence fit, of the two-stage model and its relative difference from
                 the measured (tau_model_rel_diff); chi2 per point of the two-stage model on
                 the incidence's data]
    warnings:   [text]  what a user must know: a two-stage model whose tau_dh misses the
                 measured (stage 2), per-incidence chi^2/dof far above 1
    model:      the two-stage model (format "gonio-two-stage-model", see models/two_stage.py)
    checks:     {energy, abbe, negativity}: rows, violations, ok

No NaN or infinity is written (json allow_nan=False); missing values are null.
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np

import gonio
from gonio.brtf import IncidenceBRTF, ReducedRun

from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.registry import make_model
from ..models.two_stage import FORMAT as MODEL_FORMAT
from ..models.two_stage import TwoStageModel
from ..storage.safe_write import write_text
from .conservation import CheckReport, check_abbe, check_energy, check_negativity, hemispherical
from .per_incidence import IncidenceFit, fit_incidence, side_points
from .two_stage import fit_side_model

FORMAT = "gonio-fit"
VERSION = 1


@dataclasses.dataclass
class FitFailure:
    """An incidence and side that could not be fitted, and why."""

    theta_in_deg: float
    phi_in_deg: float
    side: str
    reason: str


@dataclasses.dataclass
class RunFit:
    """Everything `gonio fit` produces for one run."""

    sample_name: str
    fits: list[IncidenceFit]
    failures: list[FitFailure]
    model: TwoStageModel
    checks: dict[str, CheckReport]
    summary: list[dict]
    settings: dict
    warnings: list[str] = dataclasses.field(default_factory=list)

    @classmethod
    def read(cls, path, sample_name: str) -> "RunFit":
        """The two-stage model and the per-incidence fits of a fit.json (read_fit_json),
        enough to draw them with the run they were fitted to; what only the fitting itself
        knows (failures, checks, summary, settings) stays empty."""
        model, fits, _ = read_fit_json(path)
        return cls(sample_name, fits, [], model, {}, [], {})

    def fits_for(self, side: str) -> list[IncidenceFit]:
        return [f for f in self.fits if f.side == side]

    def to_dict(self, include_residuals: bool = False) -> dict:
        incs = []
        for f in self.fits:
            d = f.to_dict(include_residuals)
            tau, err = f.hemispherical()
            d["hemispherical_model"] = tau
            d["hemispherical_model_quadrature_error"] = err
            incs.append(d)
        return {
            "format": FORMAT, "version": VERSION, "generator": f"gonio {gonio.__version__} (gonio.fit.run_fit)",
            "sample_name": self.sample_name, "settings": self.settings,
            "incidences": incs,
            "failures": [dataclasses.asdict(x) for x in self.failures],
            "summary": self.summary,
            "warnings": list(self.warnings),
            "model": self.model.to_dict(),
            "checks": {k: v.to_dict() for k, v in self.checks.items()},
        }

    def write_json(self, path, include_residuals: bool = False) -> pathlib.Path:
        path = pathlib.Path(path)
        write_text(path, json.dumps(_clean(self.to_dict(include_residuals)), indent=1, allow_nan=False) + "\n")
        return path


def _clean(obj):
    """Replace non-finite floats by None and numpy scalars by Python ones (for JSON)."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    return obj


def model_chi2(model: TwoStageModel, inc: IncidenceBRTF, sides) -> tuple[float, int]:
    """chi^2 and number of points of the two-stage model on an incidence's data."""
    chi2, n = 0.0, 0
    for side in sides:
        idx = side_points(inc, side)
        if idx.size == 0:
            continue
        pred = model.brtf(unit_vectors_from_angles_deg(inc.theta_in_deg, inc.phi_in_deg),
                          unit_vectors_from_angles_deg(inc.theta_out_deg[idx], inc.phi_out_deg[idx]))
        chi2 += float(np.sum(((pred - inc.brtf[idx]) / inc.sigma[idx]) ** 2))
        n += idx.size
    return chi2, n


def fit_run(run: ReducedRun, model: str = "cosgauss", *, reflection_model: str | None = None,
            degree="auto", loss: str = "soft_l1", f_scale: float = 3.0, outlier_threshold: float = 6.0,
            run_checks: bool = True, face: str = "front") -> RunFit:
    """Fit every incidence of `run` on `face` with `model` on the transmission side (and
    `reflection_model` on the reflection side, if given), build the two-stage model and
    check it (energy, Abbe, negativity).  A model describes one face: the other face's
    incidences (another function of theta_in) are left out, and a warning says so."""
    other_face = [inc for inc in run.incidences if inc.face != face]
    if other_face:
        run = dataclasses.replace(run, incidences=[inc for inc in run.incidences if inc.face == face])
    if not run.incidences:
        raise ValueError(f"run {run.sample_name!r} has no incidences" + (
            f" on the {face} face (its {len(other_face)} are on the other)" if other_face else ""))
    specs = {"transmission": model}
    if reflection_model:
        specs["reflection"] = reflection_model
    for side, spec in specs.items():
        make_model(spec, side)           # a bad specification fails before any fitting
    fits: list[IncidenceFit] = []
    failures: list[FitFailure] = []
    for inc in run.incidences:
        for side, spec in specs.items():
            try:
                f = fit_incidence(inc, make_model(spec, side), loss=loss, f_scale=f_scale,
                                  outlier_threshold=outlier_threshold)
            except (ValueError, FloatingPointError) as exc:
                failures.append(FitFailure(float(inc.theta_in_deg), float(inc.phi_in_deg), side, str(exc)))
                continue
            if not f.converged:
                failures.append(FitFailure(f.theta_in_deg, f.phi_in_deg, side, f.message))
            fits.append(f)
    parts = {}
    for side in specs:
        side_fits = [f for f in fits if f.side == side]
        if not any(f.converged for f in side_fits):
            raise ValueError(f"no incidence of run {run.sample_name!r} could be fitted on the {side} side: "
                             + "; ".join(x.reason for x in failures if x.side == side))
        parts[side] = fit_side_model(side_fits, degree)
    thetas = [f.theta_in_deg for f in fits if f.converged]
    two = TwoStageModel(theta_in_range_deg=(min(thetas), max(thetas)), transmission=parts.get("transmission"),
                        reflection=parts.get("reflection"), sample_name=run.sample_name,
                        metadata={"fitted_incidences_deg": sorted(set(thetas)), "face": face})
    summary = []
    for inc in run.incidences:
        row = {"theta_in_deg": float(inc.theta_in_deg), "phi_in_deg": float(inc.phi_in_deg)}
        for side, key, budget in (("transmission", "tau", inc.tau), ("reflection", "rho", inc.rho)):
            if budget is not None:
                row[f"{key}_measured"] = budget.value
                row[f"{key}_measured_sigma"] = budget.sigma
            fit = next((f for f in fits if f.side == side and f.theta_in_deg == inc.theta_in_deg
                        and f.phi_in_deg == inc.phi_in_deg), None)
            if fit is not None:
                row[f"{key}_fit"] = fit.hemispherical()[0]
            if two.part(side) is not None and 0.0 <= inc.theta_in_deg < 90.0:
                row[f"{key}_model"] = hemispherical(two, side, inc.theta_in_deg, inc.phi_in_deg)[0]
            if row.get(f"{key}_model") is not None and row.get(f"{key}_measured"):
                row[f"{key}_model_rel_diff"] = row[f"{key}_model"] / row[f"{key}_measured"] - 1.0
        chi2, n = model_chi2(two, inc, specs)
        row["model_chi2_per_point"] = chi2 / n if n else None
        summary.append(row)
    warnings = stage2_warnings(summary)
    if other_face:
        warnings.append(f"{len(other_face)} incidences of the {other_face[0].face} face left out: the model "
                        f"describes the {face} face (fit the other with face={other_face[0].face!r}, "
                        f"`gonio fit --face {other_face[0].face}`)")
    for f in fits:
        if f.chi2_per_dof is not None and f.covariance_scale > 1.0:
            warnings.append(f"theta_in={f.theta_in_deg:g} deg, {f.side}: chi^2/dof = {f.chi2_per_dof:.3g}; "
                            f"the parameter covariance is scaled by it"
                            + (f" and includes line-by-line offsets of {100 * f.line_offset_rel:.2g} %"
                               if f.line_offset_rel > 0 else ""))
    checks = {}
    if run_checks:
        checks = {"energy": check_energy(two), "abbe": check_abbe(two), "negativity": check_negativity(two)}
    settings = {"model": model, "reflection_model": reflection_model, "degree": degree if not isinstance(degree, dict)
                else dict(degree), "loss": loss, "f_scale": f_scale, "outlier_threshold": outlier_threshold,
                "covariance": COVARIANCE_NOTE}
    return RunFit(sample_name=run.sample_name, fits=fits, failures=failures, model=two, checks=checks,
                  summary=summary, settings=settings, warnings=warnings)


STAGE2_REL_TOLERANCE = 0.01
COVARIANCE_NOTE = ("per incidence: the formal (J^T J)^-1 of the per-point sigmas (sigma_formal), scaled by "
                   "chi^2/dof where chi^2 exceeds its 99.7 % quantile (covariance_scale), plus the effect of "
                   "line-by-line offsets of the residuals where they are significant (line_offset_rel); the run's "
                   "common reference scale separately (sigma_reference_scale); fit/per_incidence.py")


def stage2_warnings(summary: list[dict], rel_tolerance: float = STAGE2_REL_TOLERANCE) -> list[str]:
    """A warning per incidence and side where the two-stage model's tau_dh (rho_dh) misses
    the measured one by more than rel_tolerance and 3 of its sigma: each parameter is fitted
    against theta_in alone, so small misses of several parameters can add up."""
    out = []
    for row in summary:
        for key in ("tau", "rho"):
            model, meas = row.get(f"{key}_model"), row.get(f"{key}_measured")
            if model is None or not meas:
                continue
            diff = model - meas
            sigma = row.get(f"{key}_measured_sigma") or 0.0
            if abs(diff) > max(rel_tolerance * abs(meas), 3.0 * sigma):
                fit = row.get(f"{key}_fit")
                fit_txt = f"; the per-incidence fit gives {fit:.4g}" if fit is not None else ""
                out.append(f"stage 2: at theta_in={row['theta_in_deg']:g} deg the two-stage model's {key}_dh "
                           f"is {model:.4g}, measured {meas:.4g} +- {sigma:.2g} ({100 * diff / meas:+.1f} %)"
                           f"{fit_txt}: its parameter curves do not reproduce this incidence (try --degree 3)")
    return out


def read_fit_json(path) -> tuple[TwoStageModel, list[IncidenceFit], dict]:
    """The two-stage model, the per-incidence fits and the whole document of a fit.json;
    a bare two-stage model file (format gonio-two-stage-model) gives no per-incidence fits."""
    path = pathlib.Path(path)
    try:
        doc = json.loads(path.read_text())
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: cannot read a fit file: not a text file (a measurement? a fit.json is "
                         f"what `gonio fit` writes)") from exc
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: cannot read a fit file: {exc}") from exc
    fmt = doc.get("format") if isinstance(doc, dict) else None
    if fmt == MODEL_FORMAT:
        return TwoStageModel.from_dict(doc), [], doc
    if fmt != FORMAT:
        raise ValueError(f"{path}: format is {fmt!r}, expected {FORMAT!r} or {MODEL_FORMAT!r}")
    if doc.get("version") != VERSION:
        raise ValueError(f"{path}: {FORMAT} version {doc.get('version')} not supported (expected {VERSION})")
    fits = [IncidenceFit.from_dict(d) for d in doc["incidences"]]
    return TwoStageModel.from_dict(doc["model"]), fits, doc
