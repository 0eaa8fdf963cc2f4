"""Fit the multiple-scattering slab (gonio.models.slab) to a whole run: one parameter set
(n, omega, tau and the phase function's) for every incidence and both hemispheres at once,
as `gonio fit run.h5 --model slab[:PHASE,...] -o fit.json` does.

Points near the straight-through and mirror directions (within exclude_deg) are left out:
there the measurement holds the unscattered beam, which the slab model carries as deltas
(direct_transmittance, specular_reflectance), not in its BRTF.  The rest are merged into
0.5-deg cells (inverse-variance means) before fitting.  Each model evaluation
solves the slab once per incidence; solutions are cached per parameter vector.

Uncertainties come from the Jacobian at the optimum, cov = (J^T J)^-1, scaled by
chi^2/dof where that exceeds 1.  A parameter is *undetermined* -- reported with its reason
and no sigma -- where the normalised J^T J is (nearly) singular along a direction that
involves it (a degenerate combination, e.g. n and tau, whose effects the data cannot tell
apart), where its sigma exceeds half its range or its value (a number with an error
larger than itself says nothing; the dissertation's 30 and 60 deg fits were of that kind),
or where chi^2 is not the parabola the sigma assumes: moved 3 sigma either way, chi^2
must rise by at least 4 (it would by 9 on the parabola; 4 is what 2 sigma would cost); a semi-infinite slab's
thickness, say, is bounded from below only, and is reported as that bound.

fit.json (format "gonio-slab-fit", version 1): model, description, params{}, sigma{} (null
where undetermined or at a bound), correlation {names, matrix}, undetermined [{name,
reason}], at_bound[], chi2, dof, chi2_per_dof, covariance_scale, n_points, n_evaluations,
seconds, incidences [{theta_in_deg, phi_in_deg, n_points, chi2_per_point, tau_measured,
tau_model, rho_measured, rho_model}] (hemispherical values include the deltas).
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time

import numpy as np
from scipy.optimize import least_squares

import gonio

from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.slab.parameterisation import SlabParameterisation, parse_slab_model
from ..models.slab.solver import solve_slab
from ..storage.safe_write import write_text
from .run_fit import _clean as json_clean   # one JSON cleaner for both kinds of fit.json

FORMAT = "gonio-slab-fit"
VERSION = 1
DEGENERATE_EIGENVALUE = 1e-8     # of the normalised J^T J (1 = a parameter alone, uncorrelated)
MIN_EXIT_COS = 2e-3              # the solver needs an exit direction off the horizon


def is_slab_model(model: str) -> bool:
    return isinstance(model, str) and model.split(",")[0].split(":")[0].strip() == "slab"


@dataclasses.dataclass
class SlabData:
    """One incidence's points that the slab model is fitted to."""

    theta_in_deg: float
    phi_in_deg: float
    mu_out: np.ndarray       # signed exit cosine in air (< 0: transmission)
    dphi_rad: np.ndarray     # azimuth from the beam's travel
    brtf: np.ndarray
    sigma: np.ndarray
    tau_measured: float | None = None
    rho_measured: float | None = None


def select_points(inc, exclude_deg: float, bin_deg: float = 0.5) -> SlabData:
    """The points of a reduced incidence away from the beam's deltas and the horizon,
    merged into bin_deg cells (0: every point as it is)."""
    x_in = unit_vectors_from_angles_deg(inc.theta_in_deg, inc.phi_in_deg)
    x_out = unit_vectors_from_angles_deg(inc.theta_out_deg, inc.phi_out_deg)
    cos_ex = math.cos(math.radians(exclude_deg))
    straight = -(x_out @ x_in) > cos_ex
    mirror = x_out @ (x_in * np.array([-1.0, -1.0, 1.0])) > cos_ex
    mu = x_out[:, 2]
    keep = ~straight & ~mirror & (np.abs(mu) > MIN_EXIT_COS) & (inc.sigma > 0) & np.isfinite(inc.brtf)
    x, y, s = _binned(x_out[keep], inc.brtf[keep], inc.sigma[keep], bin_deg)
    dphi = np.arctan2(x[:, 1], x[:, 0]) - math.radians(inc.phi_in_deg) - math.pi
    return SlabData(float(inc.theta_in_deg), float(inc.phi_in_deg), x[:, 2], dphi, y, s,
                    inc.tau.value if inc.tau is not None else None, inc.rho.value if inc.rho is not None else None)


def _binned(x_out, value, sigma, bin_deg):
    """Weighted means over cells of bin_deg x bin_deg in (theta, phi): a sweep samples the
    BRTF every few hundredths of a degree, far finer than the slab's BRTF changes, and the
    cost of a model evaluation grows with the number of directions.  The cell's mean
    direction, inverse-variance mean and sigma; the information (chi^2 curvature) stays."""
    if bin_deg <= 0:
        return x_out, value, sigma
    theta = np.degrees(np.arccos(np.clip(x_out[:, 2], -1.0, 1.0)))
    phi = np.degrees(np.arctan2(x_out[:, 1], x_out[:, 0]))
    keys = np.stack([np.floor(theta / bin_deg), np.floor(phi / bin_deg)], axis=1)
    _, cell = np.unique(keys, axis=0, return_inverse=True)
    cell = cell.ravel()
    wgt = 1.0 / sigma ** 2
    wsum = np.bincount(cell, wgt)
    mean = np.bincount(cell, wgt * value) / wsum
    direction = np.stack([np.bincount(cell, wgt * x_out[:, k]) for k in range(3)], axis=1)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    return direction, mean, 1.0 / np.sqrt(wsum)


@dataclasses.dataclass
class SlabFit:
    model: str
    param: SlabParameterisation
    values: dict[str, float]
    sigma: dict[str, float | None]
    correlation_names: list[str]
    correlation: np.ndarray
    undetermined: list[dict]
    at_bound: list[str]
    chi2: float
    dof: int
    covariance_scale: float
    n_evaluations: int
    seconds: float
    incidences: list[dict]
    converged: bool
    message: str

    @property
    def chi2_per_dof(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else float("nan")

    def to_dict(self) -> dict:
        return {"format": FORMAT, "version": VERSION, "generator": f"gonio {gonio.__version__} (gonio.fit.slab_fit)",
                "model": self.model, "description": self.param.describe(), "params": self.values,
                "sigma": self.sigma, "correlation": {"names": self.correlation_names,
                                                     "matrix": self.correlation.tolist()},
                "undetermined": self.undetermined, "at_bound": self.at_bound, "chi2": self.chi2, "dof": self.dof,
                "chi2_per_dof": self.chi2_per_dof, "covariance_scale": self.covariance_scale,
                "n_points": int(sum(i["n_points"] for i in self.incidences)),
                "n_evaluations": self.n_evaluations, "seconds": self.seconds, "converged": self.converged,
                "message": self.message, "incidences": self.incidences}

    def write_json(self, path) -> pathlib.Path:
        path = pathlib.Path(path)
        write_text(path, json.dumps(json_clean(self.to_dict()), indent=1, allow_nan=False) + "\n")
        return path



def _model_values(param: SlabParameterisation, x, data: list[SlabData]) -> list[np.ndarray]:
    spec = param.spec(x)
    return [solve_slab(spec, d.theta_in_deg).brtf(d.mu_out, d.dphi_rad) for d in data]


def _uncertainties(param, x, jac, active, chi2, dof):
    """sigma per free parameter (None where undetermined or at a bound), the correlation of
    the determined ones, the undetermined with reasons, and the covariance scale."""
    names = list(param.free)
    scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
    undetermined, sigma = [], {p: None for p in names}
    inner = [i for i in range(len(names)) if active[i] == 0]
    if not inner:
        return sigma, [], np.zeros((0, 0)), undetermined, scale
    j = jac[:, inner]
    jtj = j.T @ j
    d = np.sqrt(np.diag(jtj))
    for i, di in zip(inner, d):
        if not di > 0:
            undetermined.append({"name": names[i], "reason": "the data do not depend on it (zero derivative)"})
    ok = [k for k, di in enumerate(d) if di > 0]
    norm = jtj[np.ix_(ok, ok)] / np.outer(d[ok], d[ok])
    evals, evecs = np.linalg.eigh(norm)
    weak = set()
    for ev, vec in zip(evals, evecs.T):
        if ev < DEGENERATE_EIGENVALUE:
            big = [k for k in range(len(ok)) if abs(vec[k]) > 0.2]
            combo = " and ".join(names[inner[ok[k]]] for k in big)
            for k in big:
                if k not in weak:
                    undetermined.append({"name": names[inner[ok[k]]],
                                         "reason": f"degenerate: {combo} change the model the same way "
                                                   f"(normalised J^T J eigenvalue {ev:.1e}); the data fix only "
                                                   f"a combination of them"})
                weak.add(k)
    keep = [k for k in range(len(ok)) if k not in weak]
    if not keep:
        return sigma, [], np.zeros((0, 0)), undetermined, scale
    idx = [ok[k] for k in keep]
    sub = jtj[np.ix_(idx, idx)]
    cov = np.linalg.inv(sub) * scale
    s = np.sqrt(np.diag(cov))
    det_names, det_idx = [], []
    for m, (k, sk) in enumerate(zip(idx, s)):
        name = names[inner[k]]
        value = x[inner[k]]
        span = param.upper[inner[k]] - param.lower[inner[k]]
        if sk > 0.5 * span or (value != 0 and sk > abs(value)):
            undetermined.append({"name": name, "reason": f"not determined by the data: sigma {sk:.3g} exceeds "
                                                         f"{'half its range' if sk > 0.5 * span else 'its value'} "
                                                         f"({value:.4g})"})
        else:
            sigma[name] = float(sk)
            det_names.append(name)
            det_idx.append(m)
    corr = cov[np.ix_(det_idx, det_idx)] / np.outer(s[det_idx], s[det_idx])
    return sigma, det_names, corr, undetermined, scale


def _one_sided(param, x, name, sigma, chi2, scale, residuals) -> str | None:
    """Why `name` is not a value +- sigma: chi^2 (in units of the covariance scale) rises
    by less than 4 when it moves 3 sigma one way (others held), or None where it does not."""
    i = param.free.index(name)
    flat = []
    for sign in (-1.0, 1.0):
        xs = x.copy()
        xs[i] = np.clip(x[i] + sign * 3.0 * sigma, param.lower[i], param.upper[i])
        if xs[i] == x[i]:
            continue
        if (float(np.sum(residuals(xs) ** 2)) - chi2) / scale < 4.0:
            flat.append(sign)
    if not flat:
        return None
    if len(flat) == 2:
        return f"not determined by the data: chi^2 barely changes 3 sigma ({sigma:.3g}) either side of {x[i]:.4g}"
    side = "above" if flat[0] > 0 else "below"
    limit = "lower" if flat[0] > 0 else "upper"
    return (f"only a {limit} limit: the data allow any value {side} about {x[i]:.4g} (chi^2 rises by less than 4 "
            f"at 3 sigma = {3 * sigma:.3g} {side})")


def fit_slab(data: list[SlabData], model: str = "slab", x0=None) -> SlabFit:
    """Fit the slab of `model` (parameterisation.py) to the incidences' points."""
    param = parse_slab_model(model)
    if not param.free:
        raise ValueError(f"slab model {model!r} fixes every parameter: nothing to fit")
    if not data or sum(d.brtf.size for d in data) <= len(param.free):
        raise ValueError(f"slab fit needs more points than its {len(param.free)} free parameters, "
                         f"got {sum(d.brtf.size for d in data)} (after leaving out the beam's directions)")
    y = np.concatenate([d.brtf for d in data])
    w = 1.0 / np.concatenate([d.sigma for d in data])
    n_eval = [0]

    def residuals(x):
        n_eval[0] += 1
        return (np.concatenate(_model_values(param, x, data)) - y) * w

    t0 = time.perf_counter()
    if x0 is None:
        # a few starting thicknesses: chi^2 is far from quadratic across decades of tau
        starts = []
        for tau in (0.5, 2.0, 8.0):
            x = param.start.copy()
            if "tau" in param.free:
                x[param.free.index("tau")] = tau
            starts.append(x)
        x0 = min(starts, key=lambda x: float(np.sum(residuals(x) ** 2)))
    res = least_squares(residuals, np.clip(np.asarray(x0, dtype=float), param.lower, param.upper),
                        bounds=(param.lower, param.upper), x_scale="jac", method="trf", diff_step=1e-6,
                        max_nfev=200)
    chi2 = float(np.sum(res.fun ** 2))
    dof = y.size - len(param.free)
    sigma, names, corr, undetermined, scale = _uncertainties(param, res.x, res.jac, res.active_mask, chi2, dof)
    for name in list(names):
        reason = _one_sided(param, res.x, name, sigma[name], chi2, scale, residuals)
        if reason:
            undetermined.append({"name": name, "reason": reason})
            sigma[name] = None
            keep = [k for k, nm in enumerate(names) if nm != name]
            corr, names = corr[np.ix_(keep, keep)], [names[k] for k in keep]
    at_bound = [p for p, a in zip(param.free, res.active_mask) if a != 0]
    values = param.values(res.x)
    spec = param.spec(res.x)
    rows, start = [], 0
    for d in data:
        sol = solve_slab(spec, d.theta_in_deg)
        r = res.fun[start:start + d.brtf.size]
        start += d.brtf.size
        rows.append({"theta_in_deg": d.theta_in_deg, "phi_in_deg": d.phi_in_deg, "n_points": int(d.brtf.size),
                     "chi2_per_point": float(np.mean(r ** 2)),
                     "tau_measured": d.tau_measured, "tau_model": sol.total_transmittance,
                     "tau_model_diffuse": sol.diffuse_transmittance,
                     "rho_measured": d.rho_measured, "rho_model": sol.total_reflectance,
                     "rho_model_diffuse": sol.diffuse_reflectance})
    return SlabFit(model, param, values, {**{k: None for k, _ in param.fixed}, **sigma}, names, corr,
                   undetermined, at_bound, chi2, dof, scale, n_eval[0], time.perf_counter() - t0, rows,
                   bool(res.success), str(res.message))


def fit_slab_run(run, model: str = "slab", *, face: str = "front", exclude_deg: float = 5.0,
                 bin_deg: float = 0.5) -> SlabFit:
    """fit_slab on every incidence of `run` lit on `face`."""
    incs = [inc for inc in run.incidences if inc.face == face]
    if not incs:
        raise ValueError(f"run {run.sample_name!r} has no incidences on the {face} face")
    bad = [inc.theta_in_deg for inc in incs if not 0.0 <= inc.theta_in_deg < 90.0]
    if bad:
        raise ValueError(f"slab fit: theta_in must lie in [0, 90) deg, got {bad}")
    return fit_slab([select_points(inc, exclude_deg, bin_deg) for inc in incs], model)


def summary_text(fit: SlabFit, output) -> str:
    """What `gonio fit --model slab...` prints."""
    lines = [f"slab fit ({fit.param.describe()}) of {len(fit.incidences)} incidences, "
             f"{sum(i['n_points'] for i in fit.incidences)} points, written to {output}",
             f"  chi^2/dof {fit.chi2_per_dof:.3g}, {fit.n_evaluations} evaluations in {fit.seconds:.1f} s"
             + ("" if fit.converged else f"; NOT CONVERGED: {fit.message}")]
    undetermined = {u["name"] for u in fit.undetermined}
    for name in fit.param.all_names:
        value = fit.values[name]
        if name in dict(fit.param.fixed):
            lines.append(f"  {name:<11} {value:.5g} (fixed)")
        elif name in undetermined:
            lines.append(f"  {name:<11} undetermined (best value {value:.4g}; see below)")
        elif fit.sigma.get(name) is None:
            lines.append(f"  {name:<11} {value:.5g} (at its bound)")
        else:
            lines.append(f"  {name:<11} {value:.5g} +- {fit.sigma[name]:.2g}")
    for row in fit.incidences:
        parts = [f"  theta_in {row['theta_in_deg']:5.1f}: chi^2/point {row['chi2_per_point']:.3g}"]
        for key in ("tau", "rho"):
            if row.get(f"{key}_measured") is not None:
                parts.append(f"{key}_dh measured {row[f'{key}_measured']:.4f}, model {row[f'{key}_model']:.4f} "
                             f"(diffuse {row[f'{key}_model_diffuse']:.4f})")
        lines.append(", ".join(parts))
    return "\n".join(lines)
