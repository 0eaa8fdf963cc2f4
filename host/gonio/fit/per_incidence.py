"""Fit a model to the points of one incidence and one side (first stage of [5.2.2]).

chi^2 = sum ((f_i - model_i) / sigma_i)^2 is minimised with scipy's least_squares
('trf', bounds, x_scale='jac'):

1. a robust fit (soft_l1 or cauchy, f_scale in units of sigma) from the model's start
   vectors, the best of them kept;
2. points whose normalised residual exceeds `outlier_threshold` times the robust scale
   (1.4826 MAD, at least 1) are set aside;
3. a refit with the linear loss on the rest, from the robust solution, whose Jacobian
   (3-point differences) gives the formal covariance A = (J^T J)^-1 (sigma_formal).

Uncertainties (sigma, covariance): the formal A assumes the per-point sigmas describe
independent errors.  Two departures from that are measured on the residuals and, when
significant, added:
- chi^2 above its 99.7 % quantile for dof: A is scaled by chi^2/dof (covariance_scale),
  the standard remedy when the model or the sigmas do not fully describe the scatter;
- residuals offset line by line: the points are taken in their stored order (a reduced
  file keeps the sweeps' order), cut into lines where consecutive directions jump, and
  each line's relative offset d_l = sum(m r) / sum(m^2) (m = model / sigma) tested
  against the white-noise expectation (Cochran's Q > its 99.7 % quantile); the between-
  line variance s^2 (DerSimonian-Laird) then adds s^2 A U^T U A, U_l = sum over line l of
  J m, the parameters' response to the lines' unknown offsets (line_offset_rel = s).
  On the simulated rig the lamp's arc jumps offset whole sweeps by ~0.03-0.1 %, many
  per-point sigmas (1.5e-4 relative); chi^2/dof scaling alone then understates the
  shape parameters' sigmas by 10-30 times (lag-1 autocorrelation of the residuals 0.7).
Separately, sigma_reference_scale is each parameter's one-sigma from the run's reference
scale (TauBudget.sigma_reference / value: Sigma and the gain ratios, common to every
point and every incidence): |A J^T m| times that relative sigma.  It is not in
`covariance` (it would weight the incidences of the second stage by an error they share).

Degenerate parameters are handled, not hidden: when an amplitude is not clearly
significant (within 5 sigma of 0, or at its bound) the fit is repeated without its term;
if chi^2 rises by less than the 99.7 % quantile of chi^2 for the term's parameters, the
data do not support the term, the parameters it controls (a lobe's width and tilt) are
fixed and the amplitude refitted alone, and the result says so; parameters at a bound are left
out of the covariance; a (near) singular J^T J marks the parameters in its null space as
undetermined; strong correlations (|r| > 0.999) are reported.  Sigmas of undetermined or
fixed parameters are None, never NaN or inf.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import chi2 as chi2_dist

from gonio.brtf import IncidenceBRTF

from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.base import Model
from ..models.directions import side_frame
from ..models.quadrature import model_hemispherical
from ..models.registry import make_model

LOSSES = ("soft_l1", "cauchy", "huber", "arctan", "linear")


@dataclasses.dataclass
class IncidenceFit:
    """Result of fitting one model to one incidence and side."""

    theta_in_deg: float
    phi_in_deg: float
    model: Model
    params: np.ndarray                   # (P,) best fit
    sigma: tuple                         # (P,) one-sigma, float or None (fixed / undetermined)
    covariance: np.ndarray               # (P, P); rows/columns of fixed or undetermined parameters are 0
    chi2: float                          # over the points kept (not outliers)
    dof: int
    n_points: int                        # points of this side offered to the fit
    point_index: np.ndarray              # indices of those points in the IncidenceBRTF arrays
    residuals: np.ndarray                # (n_points,) (model - data) / sigma at the best fit
    outlier: np.ndarray                  # (n_points,) bool, set aside for the linear refit
    converged: bool
    message: str
    fixed: tuple = ()                    # parameters held fixed (given, or degenerate)
    at_bound: tuple = ()                 # parameters that ended on a bound
    undetermined: tuple = ()             # parameters the data do not determine
    warnings: tuple = ()
    loss: str = "soft_l1"
    nfev: int = 0
    sigma_formal: tuple = ()             # from the per-point sigmas alone, (J^T J)^-1
    covariance_scale: float = 1.0        # chi^2/dof where it is significantly > 1, else 1
    line_offset_rel: float = 0.0         # rms relative offset between lines added to the covariance
    n_lines: int = 0                     # lines found in the point order (0: not examined)
    sigma_reference_scale: tuple = ()    # (P,) from the run's common reference scale (not in covariance)
    reference_scale_rel: float | None = None

    @property
    def side(self) -> str:
        return self.model.side

    @property
    def chi2_per_dof(self) -> float | None:
        return self.chi2 / self.dof if self.dof > 0 else None

    @property
    def n_outliers(self) -> int:
        return int(np.count_nonzero(self.outlier))

    def param_dict(self) -> dict[str, float]:
        return dict(zip(self.model.param_names, (float(v) for v in self.params)))

    def sigma_dict(self) -> dict[str, float | None]:
        return dict(zip(self.model.param_names, self.sigma))

    def correlation(self) -> np.ndarray:
        """Correlation matrix of the determined parameters (0 elsewhere, 1 on their diagonal)."""
        d = np.sqrt(np.diag(self.covariance))
        with np.errstate(all="ignore"):
            r = self.covariance / np.outer(d, d)
        return np.where(np.outer(d, d) > 0, r, 0.0)

    def hemispherical(self, **kwargs) -> tuple[float, float]:
        """tau_dh (or rho_dh) of the fitted model and the quadrature error estimate."""
        x_in = unit_vectors_from_angles_deg(self.theta_in_deg, self.phi_in_deg)
        return model_hemispherical(self.model, self.params, x_in, **kwargs)

    def to_dict(self, include_residuals: bool = False) -> dict:
        r = self.residuals[~self.outlier]
        d = {
            "theta_in_deg": float(self.theta_in_deg), "phi_in_deg": float(self.phi_in_deg),
            "side": self.side, "model": self.model.spec,
            "params": self.param_dict(), "sigma": self.sigma_dict(),
            "covariance": [[float(v) for v in row] for row in self.covariance],
            "chi2": float(self.chi2), "dof": int(self.dof), "chi2_per_dof": self.chi2_per_dof,
            "n_points": int(self.n_points), "n_outliers": self.n_outliers,
            "residual_rms": float(np.sqrt(np.mean(r ** 2))) if r.size else None,
            "residual_max_abs": float(np.max(np.abs(r))) if r.size else None,
            "converged": bool(self.converged), "message": self.message,
            "fixed": list(self.fixed), "at_bound": list(self.at_bound),
            "undetermined": list(self.undetermined), "warnings": list(self.warnings),
            "loss": self.loss, "nfev": int(self.nfev),
            "sigma_formal": dict(zip(self.model.param_names, self.sigma_formal)) if self.sigma_formal else None,
            "covariance_scale": float(self.covariance_scale),
            "line_offset_rel": float(self.line_offset_rel), "n_lines": int(self.n_lines),
            "sigma_reference_scale": (dict(zip(self.model.param_names, self.sigma_reference_scale))
                                      if self.sigma_reference_scale else None),
            "reference_scale_rel": self.reference_scale_rel,
        }
        if include_residuals:
            d["point_index"] = [int(i) for i in self.point_index]
            # 4 significant digits of a residual in sigma units are plenty for the maps
            d["residuals"] = [float(f"{v:.4g}") for v in self.residuals]
            d["outlier"] = [bool(v) for v in self.outlier]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "IncidenceFit":
        model = make_model(d["model"], d["side"])
        names = model.param_names
        n = int(d["n_points"])
        idx = np.asarray(d.get("point_index", []), dtype=int)
        res = np.asarray(d.get("residuals", []), dtype=float)
        out = np.asarray(d.get("outlier", []), dtype=bool)
        if res.size != n:             # residuals not stored: an empty record of them
            idx, res, out = np.zeros(0, int), np.zeros(0), np.zeros(0, bool)
        return cls(theta_in_deg=float(d["theta_in_deg"]), phi_in_deg=float(d["phi_in_deg"]), model=model,
                   params=np.array([d["params"][k] for k in names], dtype=float),
                   sigma=tuple(d["sigma"][k] for k in names),
                   covariance=np.asarray(d["covariance"], dtype=float), chi2=float(d["chi2"]),
                   dof=int(d["dof"]), n_points=n, point_index=idx, residuals=res, outlier=out,
                   converged=bool(d["converged"]), message=d["message"], fixed=tuple(d["fixed"]),
                   at_bound=tuple(d["at_bound"]), undetermined=tuple(d["undetermined"]),
                   warnings=tuple(d["warnings"]), loss=d["loss"], nfev=int(d["nfev"]),
                   sigma_formal=_names_tuple(d.get("sigma_formal"), names),
                   covariance_scale=float(d.get("covariance_scale") or 1.0),
                   line_offset_rel=float(d.get("line_offset_rel") or 0.0), n_lines=int(d.get("n_lines") or 0),
                   sigma_reference_scale=_names_tuple(d.get("sigma_reference_scale"), names),
                   reference_scale_rel=d.get("reference_scale_rel"))


def _names_tuple(values: dict | None, names) -> tuple:
    return tuple(values.get(k) for k in names) if isinstance(values, dict) else ()


def side_points(inc: IncidenceBRTF, side: str) -> np.ndarray:
    """Indices of an incidence's points in one hemisphere (theta_out = 90 belongs to neither)."""
    t = inc.theta_out_deg
    return np.flatnonzero(t > 90.0) if side == "transmission" else np.flatnonzero(t < 90.0)


def _check_data(inc: IncidenceBRTF, idx: np.ndarray, side: str):
    where = f"incidence theta_in={inc.theta_in_deg:g} deg, phi_in={inc.phi_in_deg:g} deg, {side}"
    if not (0.0 <= inc.theta_in_deg < 90.0):
        raise ValueError(f"{where}: the fit handles front incidence, theta_in in [0, 90) deg")
    f, s = inc.brtf[idx], inc.sigma[idx]
    for name, arr in (("brtf", f), ("sigma", s), ("theta_out_deg", inc.theta_out_deg[idx]),
                      ("phi_out_deg", inc.phi_out_deg[idx])):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"{where}: {bad.size} non-finite {name} values (first at point {idx[bad[0]]})")
    bad = np.flatnonzero(s <= 0.0)
    if bad.size:
        raise ValueError(f"{where}: {bad.size} points with sigma <= 0 (first at point {idx[bad[0]]}); "
                         f"a weighted fit needs a positive sigma per point")


def fit_incidence(inc: IncidenceBRTF, model: Model | str, *, side: str | None = None,
                  loss: str = "soft_l1", f_scale: float = 3.0, outlier_threshold: float = 6.0,
                  x0=None, fixed: dict | None = None, n_starts: int = 3,
                  max_nfev: int | None = None) -> IncidenceFit:
    """Fit `model` to the points of `inc` on the model's side (see the module docstring).

    model: a Model or a specification string (then `side`, default 'transmission').
    fixed: {parameter name: value} held fixed.  x0: one start vector instead of the
    model's start values.  Raises ValueError on unusable data (too few points, sigma <= 0,
    non-finite values).
    """
    if isinstance(model, str):
        model = make_model(model, side or "transmission")
    elif side is not None and side != model.side:
        raise ValueError(f"side={side!r} contradicts the model's side {model.side!r}")
    if loss not in LOSSES:
        raise ValueError(f"loss must be one of {LOSSES}, got {loss!r}")
    if not (f_scale > 0 and outlier_threshold > 0):
        raise ValueError("f_scale and outlier_threshold must be positive")
    side = model.side
    idx = side_points(inc, side)
    _check_data(inc, idx, side)
    names = model.param_names
    fixed = dict(fixed or {})
    unknown = set(fixed) - set(names)
    if unknown:
        raise ValueError(f"fixed parameters {sorted(unknown)} are not parameters of {model.spec} {names}")
    n_free = model.n_params - len(fixed)
    if idx.size < n_free + 1:
        raise ValueError(f"incidence theta_in={inc.theta_in_deg:g} deg, {side}: {idx.size} points for "
                         f"{n_free} free parameters of {model.spec}; need at least {n_free + 1}")

    x_in = unit_vectors_from_angles_deg(inc.theta_in_deg, inc.phi_in_deg)
    x_out = unit_vectors_from_angles_deg(inc.theta_out_deg[idx], inc.phi_out_deg[idx])
    frame = side_frame(x_in, x_out, side)
    f, s = inc.brtf[idx], inc.sigma[idx]

    if x0 is not None:
        starts = [model.clip_to_bounds(model.check_params(x0))]
    else:
        starts = _distinct(model.initial_guesses(frame, f, s))[:max(1, n_starts)]
    for k, v in fixed.items():
        j = names.index(k)
        for st in starts:
            st[j] = v

    state = _Solver(model, frame, f, s, max_nfev)
    fixed_mask = np.array([n in fixed for n in names])
    notes: list[str] = []

    # 0. a model with a kink (cosgauss's max(0, m1)) can stall in a local minimum from the
    #    start values; its smooth variant, fitted first, gives it one more start
    smooth = model.smooth_variant() if x0 is None else None
    if smooth is not None:
        smooth_state = _Solver(smooth, frame, f, s, max_nfev)
        r = smooth_state.solve(starts[0], fixed_mask, loss, f_scale)
        state.nfev += smooth_state.nfev
        starts = starts + [smooth_state.full(r.x, fixed_mask, starts[0])]

    # 1. robust fit from each start
    best = None
    for st in starts:
        r = state.solve(st, fixed_mask, loss, f_scale)
        if best is None or r.cost < best.cost:
            best = r
    p_robust = state.full(best.x, fixed_mask, starts[0])

    # 2. outliers relative to the robust scale
    resid = state.residuals(p_robust)
    mad = 1.4826 * float(np.median(np.abs(resid - np.median(resid))))
    outlier = np.abs(resid) > outlier_threshold * max(1.0, mad)
    if np.count_nonzero(~outlier) < n_free + 1:
        outlier[:] = False
        notes.append("outlier rejection skipped: it would leave too few points")
    keep = ~outlier

    # 3. linear refit, repeated while a term the data do not support is found: its shape
    #    parameters are then fixed (likelihood-ratio test against the fit without the term)
    degenerate: list[str] = []
    params = p_robust
    tested: set[str] = set()
    for _ in range(model.n_params + 1):
        res = state.solve(params, fixed_mask, "linear", 1.0, keep=keep, jac="3-point")
        params = state.full(res.x, fixed_mask, params)
        cov, sig, at_bound, undetermined = _covariance(model, res, fixed_mask, params)
        chi2_full = float(np.sum(state.residuals(params)[keep] ** 2))
        found = None
        for amp, deps in _weak_terms(model, params, sig, fixed_mask, at_bound, tested):
            tested.add(amp)
            trial_mask = fixed_mask.copy()
            trial = params.copy()
            trial[names.index(amp)] = 0.0
            for d in [amp] + deps:
                trial_mask[names.index(d)] = True
            if np.all(trial_mask):
                chi2_0 = float(np.sum(state.residuals(trial)[keep] ** 2))
            else:
                r0 = state.solve(trial, trial_mask, "linear", 1.0, keep=keep)
                chi2_0 = float(np.sum(state.residuals(state.full(r0.x, trial_mask, trial))[keep] ** 2))
            limit = float(chi2_dist.ppf(0.997, len(deps) + 1))
            if chi2_0 - chi2_full < limit:
                found = (amp, deps, chi2_0 - chi2_full, limit)
                break
        if found is None:
            break
        amp, deps, dchi2, limit = found
        j = names.index(amp)
        sig_txt = f" +- {sig[j]:.3g}" if sig[j] is not None else ""
        notes.append(f"{amp} = {params[j]:.4g}{sig_txt}: the term it scales is not supported by the data "
                     f"(chi^2 rises by only {dchi2:.3g} < {limit:.3g} without it), so {', '.join(deps)} "
                     f"are not determined and were held at "
                     f"{', '.join(f'{params[names.index(d)]:.4g}' for d in deps)}; {amp} stays free")
        for d in deps:
            fixed_mask[names.index(d)] = True
            degenerate.append(d)

    resid = state.residuals(params)
    chi2 = float(np.sum(resid[keep] ** 2))
    n_fit = int(np.count_nonzero(~fixed_mask)) - len(at_bound) - len(undetermined)
    dof = int(np.count_nonzero(keep)) - max(n_fit, 0)
    warnings = list(notes)
    if at_bound:
        warnings.append(f"at a bound (left out of the covariance): {', '.join(at_bound)}")
    if undetermined:
        warnings.append(f"not determined by the data (singular J^T J): {', '.join(undetermined)}")
    corr = _strong_correlations(names, cov)
    if corr:
        warnings.append("strongly correlated: " + "; ".join(corr))
    budget = inc.tau if side == "transmission" else inc.rho
    rel_ref = (float(budget.sigma_reference) / float(budget.value)
               if budget is not None and budget.value and np.isfinite(budget.sigma_reference) else None)
    unc = _uncertainty(model, res, fixed_mask, params, cov, state, keep, frame, chi2, dof, x_out, rel_ref)
    sigma_formal = sig
    cov, sig = unc["covariance"], unc["sigma"]
    warnings.extend(unc["notes"])
    converged = bool(res.status > 0)
    message = res.message if converged else f"not converged: {res.message}"
    if np.count_nonzero(outlier):
        warnings.append(f"{np.count_nonzero(outlier)} outliers beyond {outlier_threshold:g} robust sigma "
                        f"left out of the linear refit")
    return IncidenceFit(theta_in_deg=float(inc.theta_in_deg), phi_in_deg=float(inc.phi_in_deg), model=model,
                        params=params, sigma=sig, covariance=cov, chi2=chi2, dof=dof, n_points=int(idx.size),
                        point_index=idx, residuals=resid, outlier=outlier, converged=converged,
                        message=message, fixed=tuple(n for n, m in zip(names, fixed_mask) if m and n not in degenerate)
                        + tuple(degenerate),
                        at_bound=tuple(at_bound), undetermined=tuple(undetermined), warnings=tuple(warnings),
                        loss=loss, nfev=int(state.nfev), sigma_formal=tuple(sigma_formal),
                        covariance_scale=unc["scale"], line_offset_rel=unc["line_offset_rel"],
                        n_lines=unc["n_lines"], sigma_reference_scale=unc["sigma_reference_scale"],
                        reference_scale_rel=rel_ref)


def _distinct(starts) -> list[np.ndarray]:
    """Start vectors without repeats (in their order)."""
    out: list[np.ndarray] = []
    for st in starts:
        if not any(np.allclose(st, o, rtol=1e-9, atol=1e-12) for o in out):
            out.append(st)
    return out


def point_lines(x_out: np.ndarray, jump_factor: float = 5.0, max_median_step_deg: float = 3.0) -> np.ndarray | None:
    """Line label (0, 1, ...) of each direction (N, 3) taken in order: a new line starts
    where consecutive directions are more than jump_factor times the median step apart.
    None when the order does not look like lines (median step above max_median_step_deg,
    e.g. points sorted by something else)."""
    if len(x_out) < 3:
        return None
    step = np.degrees(np.arccos(np.clip(np.sum(x_out[1:] * x_out[:-1], axis=-1), -1.0, 1.0)))
    med = float(np.median(step))
    if not med < max_median_step_deg:
        return None
    start = np.zeros(len(x_out), dtype=int)
    start[1:] = step > jump_factor * max(med, 1e-9)
    return np.cumsum(start)


def _uncertainty(model, res, fixed_mask, params, cov, state, keep, frame, chi2, dof, x_out, rel_ref) -> dict:
    """The fit's covariance beyond the formal one (module docstring): chi^2/dof scaling,
    line-by-line offsets, and the reference scale's share per parameter."""
    names = model.param_names
    P = model.n_params
    notes: list[str] = []
    free_idx = np.flatnonzero(~fixed_mask)
    J = np.zeros((int(np.count_nonzero(keep)), P))
    J[:, free_idx] = np.asarray(res.jac, dtype=float)
    determined = np.diag(cov) > 0
    J[:, ~determined] = 0.0
    m = state.model.brtf_frame(params, frame)[keep] / state.s[keep]
    r = state.residuals(params)[keep]
    scale = 1.0
    if dof > 0 and chi2 > chi2_dist.ppf(0.997, dof):
        scale = chi2 / dof
        notes.append(f"chi^2/dof = {scale:.3g}: the per-point sigmas do not cover the scatter about the model, "
                     f"so the covariance is scaled by chi^2/dof (sigma by {np.sqrt(scale):.3g}); sigma_formal "
                     f"is the unscaled one")
    total = cov * scale
    line_rel, n_lines = 0.0, 0
    labels = point_lines(x_out[keep])
    if labels is not None:
        n_lines = int(labels.max()) + 1
        w = np.bincount(labels, m * m, n_lines)
        num = np.bincount(labels, m * r, n_lines)
        ok = w > 0
        w_s = w[ok] / scale                       # weights in units of the scaled sigma
        d = num[ok] / w[ok]                        # each line's relative offset (model above data > 0)
        n_ok = int(np.count_nonzero(ok))
        if n_ok >= max(8, 2 * len(free_idx)):
            dbar = float(np.sum(w_s * d) / np.sum(w_s))
            q = float(np.sum(w_s * (d - dbar) ** 2))
            if q > chi2_dist.ppf(0.997, n_ok - 1):
                s2 = max(0.0, (q - (n_ok - 1)) / (np.sum(w_s) - np.sum(w_s ** 2) / np.sum(w_s)))
                if s2 > 0.0:
                    U = np.zeros((n_lines, P))
                    np.add.at(U, labels, J * m[:, None])
                    total = total + s2 * cov @ (U.T @ U) @ cov
                    line_rel = float(np.sqrt(s2))
                    notes.append(f"the residuals are offset line by line ({n_ok} lines, rms offset "
                                 f"{100 * line_rel:.2g} % of the BRTF, Cochran's Q = {q:.3g} for {n_ok - 1} dof): "
                                 f"the covariance includes these correlated offsets")
    total = 0.5 * (total + total.T)
    sig = tuple(float(np.sqrt(total[j, j])) if determined[j] and total[j, j] > 0 and np.isfinite(total[j, j])
                else None for j in range(P))
    sig_ref = ()
    if rel_ref is not None and np.isfinite(rel_ref):
        direction = cov @ (J.T @ m)               # d params / d (relative scale of the data)
        sig_ref = tuple(float(abs(direction[j]) * rel_ref) if determined[j] else None for j in range(P))
    return {"covariance": total, "sigma": sig, "scale": float(scale), "line_offset_rel": line_rel,
            "n_lines": n_lines, "sigma_reference_scale": sig_ref, "notes": notes}


class _Solver:
    """least_squares over the free parameters of a model for one data set."""

    def __init__(self, model: Model, frame, f, s, max_nfev):
        self.model, self.frame, self.f, self.s = model, frame, f, s
        self.max_nfev = max_nfev
        self.nfev = 0

    def residuals(self, params):
        return (self.model.brtf_frame(params, self.frame) - self.f) / self.s

    @staticmethod
    def full(x_free, fixed_mask, template):
        p = np.array(template, dtype=float)
        p[~fixed_mask] = x_free
        return p

    def solve(self, start, fixed_mask, loss, f_scale, keep=None, jac="2-point"):
        model = self.model
        free = ~fixed_mask
        lo, hi = model.lower[free], model.upper[free]
        template = np.array(start, dtype=float)
        x0 = model.clip_to_bounds(template)[free]
        sel = slice(None) if keep is None else keep

        def fun(x):
            return self.residuals(self.full(x, fixed_mask, template))[sel]

        res = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac",
                            loss=loss, f_scale=f_scale, max_nfev=self.max_nfev)
        self.nfev += int(res.nfev)
        return res


def _covariance(model: Model, res, fixed_mask, params):
    """Covariance (P, P), sigmas, parameters at a bound, undetermined parameters."""
    names = model.param_names
    free_idx = np.flatnonzero(~fixed_mask)
    cov = np.zeros((model.n_params, model.n_params))
    sig: list = [None] * model.n_params
    at_bound = [names[free_idx[k]] for k, a in enumerate(res.active_mask) if a != 0]
    use = np.array([a == 0 for a in res.active_mask], dtype=bool)
    undetermined: list[str] = []
    J = np.asarray(res.jac, dtype=float)[:, use]
    cols = free_idx[use]
    if J.shape[1]:
        norms = np.linalg.norm(J, axis=0)
        zero = norms == 0.0
        for k in np.flatnonzero(zero):
            undetermined.append(names[cols[k]])
        Jn = J[:, ~zero] / norms[~zero]
        cols_nz = cols[~zero]
        if Jn.shape[1]:
            u, sv, vt = np.linalg.svd(Jn, full_matrices=False)
            tol = sv[0] * max(Jn.shape) * np.finfo(float).eps * 1e3
            small = sv <= tol
            if np.any(small):
                null = np.abs(vt[small]).max(axis=0)
                for k in np.flatnonzero(null > 0.3):
                    undetermined.append(names[cols_nz[k]])
            inv_s2 = np.where(small, 0.0, 1.0 / np.where(small, 1.0, sv) ** 2)
            c = (vt.T * inv_s2) @ vt / np.outer(norms[~zero], norms[~zero])
            for a, ia in enumerate(cols_nz):
                for b, ib in enumerate(cols_nz):
                    cov[ia, ib] = c[a, b]
    for n in undetermined:
        j = names.index(n)
        cov[j, :] = 0.0
        cov[:, j] = 0.0
    for j in range(model.n_params):
        if names[j] not in undetermined and cov[j, j] > 0 and math.isfinite(cov[j, j]):
            sig[j] = float(np.sqrt(cov[j, j]))
    return cov, tuple(sig), at_bound, undetermined


def _weak_terms(model: Model, params, sig, fixed_mask, at_bound, tested) -> list[tuple[str, list[str]]]:
    """[(amplitude, [its free shape parameters])] for amplitudes not clearly significant
    (at a bound, without a sigma, or within 5 sigma of 0), least significant first."""
    names = model.param_names
    groups: dict[str, list[str]] = {}
    for dep, amp in model.amplitude_of.items():
        if not fixed_mask[names.index(dep)]:
            groups.setdefault(amp, []).append(dep)
    out = []
    for amp, deps in groups.items():
        j = names.index(amp)
        if amp in tested:
            continue
        if fixed_mask[j]:
            if params[j] == 0.0:
                out.append((0.0, amp, deps))
            continue
        sa = sig[j]
        if amp in at_bound or sa is None:
            out.append((0.0, amp, deps))
        elif abs(params[j]) < 5.0 * sa:
            out.append((abs(params[j]) / sa, amp, deps))
    out.sort(key=lambda t: t[0])
    return [(amp, deps) for _, amp, deps in out]


def _strong_correlations(names, cov, limit: float = 0.999) -> list[str]:
    d = np.sqrt(np.diag(cov))
    out = []
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            if d[a] > 0 and d[b] > 0:
                r = cov[a, b] / (d[a] * d[b])
                if abs(r) > limit:
                    out.append(f"{names[a]}/{names[b]} r = {r:+.4f}")
    return out
