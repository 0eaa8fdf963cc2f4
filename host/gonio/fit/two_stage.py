"""Second stage of the fit [5.2.2]: each parameter of the per-incidence fits as a linear or
cubic polynomial (dissertation fig. 6.15) in x = 1 - cos(theta_in), weighted by the
parameter sigmas.  x is even in theta_in (models/two_stage.py): the curves are flat at
normal incidence, as a sample's parameters are, and a line in x is not a kinked line in
theta_in.

degree: 1, 3, 'pchip', 'auto' or {parameter: degree}.  'auto' takes the cubic when at
least five incidences determine the parameter and the cubic lowers chi^2 by more than 4
(Akaike's criterion for two more coefficients), else the linear; and where even that
polynomial misses the fitted values (chi^2 beyond its 99.7 % quantile: a parameter with
a change of regime between incidences, as aerogel's from 9 incidences, chi^2/dof 2047
for a5, the model's tau_dh 11-13 % off at 50 and 60 deg), the piecewise cubic through
them by the rule between incidences (bsdf/theta_in.py; 'pchip' asks for it always).  With three or four incidences
'auto' keeps the line only where it is consistent with the fitted values (chi^2 below its
99.7 % quantile), else it takes the cubic, which then drops to the polynomial through the
incidences: the parameters of a nonlinear curve (aerogel's a5 falls from 1.84 at 0 deg to
0.56 at 30 and 0.31 at 60) weighted by their small sigmas pull a line far from every
incidence, and since each parameter is weighted alone, the combined model's tau_dh can
miss the measured one by 7-20 % (the demo's 0.470 vs 0.438 at 0 deg, 0.302 vs 0.251 at
30).  run_fit compares that tau_dh with the measured one and warns.  With fewer
incidences than a degree needs, the degree drops (to a constant for a single incidence)
and the curve says so in its note.  Incidences where a parameter was fixed, undetermined or the fit did not
converge do not enter that parameter's curve.
"""
from __future__ import annotations

import numpy as np
from scipy.stats import chi2 as chi2_dist

from ..bsdf.theta_in import combined_incidences, cosine_pchip_pieces
from ..models.two_stage import EVEN_VARIABLE, ParameterCurve, SideModel, curve_variable
from ..geometry import unit_vectors_from_angles_deg
from ..models.quadrature import model_hemispherical
from .per_incidence import IncidenceFit

PIECEWISE = "pchip"
DEGREES = (0, 1, 3)


def _weighted_polyfit(x, y, w, degree):
    """Coefficients (low order first) and chi^2 of a weighted polynomial fit."""
    cols = np.stack([x ** k for k in range(degree + 1)], axis=-1)
    coef, *_ = np.linalg.lstsq(cols * w[:, None], y * w, rcond=None)
    chi2 = float(np.sum(((cols @ coef - y) * w) ** 2))
    return coef, chi2


def fit_parameter_curve(name: str, theta_in_deg, values, sigmas, degree="auto",
                        variable: str = EVEN_VARIABLE) -> ParameterCurve:
    """One parameter against theta_in; sigmas may contain None (then unweighted)."""
    t = np.asarray(theta_in_deg, dtype=float)
    v = np.asarray(values, dtype=float)
    if t.size == 0:
        raise ValueError(f"parameter {name}: no incidence determines it")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ValueError(f"parameter {name}: non-finite theta_in or value")
    have_sigma = all(s is not None and s > 0 for s in sigmas)
    w = np.array([1.0 / s for s in sigmas]) if have_sigma else np.ones_like(v)
    x = curve_variable(variable)(t)
    n_distinct = np.unique(np.round(t, 9)).size
    notes = [] if have_sigma else ["unweighted (a sigma was missing)"]
    if degree == PIECEWISE:
        return _piecewise_curve(name, t, v, sigmas, variable, notes)
    if degree == "auto":
        if n_distinct >= 5:
            c1, chi1 = _weighted_polyfit(x, v, w, 1)
            c3, chi3 = _weighted_polyfit(x, v, w, 3)
            deg = 3 if chi1 - chi3 > 4.0 else 1
            chi_deg = chi3 if deg == 3 else chi1
            if have_sigma and variable == EVEN_VARIABLE and chi_deg > chi2_dist.ppf(0.997, v.size - deg - 1):
                notes.append(f"auto: no cubic follows the fitted values (chi^2/dof = "
                             f"{chi_deg / (v.size - deg - 1):.3g}), so the piecewise cubic through them")
                return _piecewise_curve(name, t, v, sigmas, variable, notes)
        elif n_distinct >= 3:
            c1, chi1 = _weighted_polyfit(x, v, w, 1)
            dof1 = v.size - 2
            if have_sigma and chi1 > chi2_dist.ppf(0.997, dof1):
                deg = 3
                notes.append(f"auto: the line misses the fitted values (chi^2/dof = {chi1 / dof1:.3g}), so the cubic")
            else:
                deg = 1
        else:
            deg = 1
    else:
        if degree not in DEGREES:
            raise ValueError(f"degree must be one of {DEGREES}, {PIECEWISE!r} or 'auto', got {degree!r}")
        deg = degree
    if deg > n_distinct - 1:
        notes.append(f"degree {deg} lowered to {n_distinct - 1}: only {n_distinct} incidences")
        deg = n_distinct - 1
    coef, chi2 = _weighted_polyfit(x, v, w, deg)
    dof = v.size - (deg + 1)
    return ParameterCurve(name=name, coefficients=coef, chi2_per_dof=(chi2 / dof if dof > 0 and have_sigma else None),
                          n_incidences=int(v.size), note="; ".join(notes), variable=variable)


def _piecewise_curve(name, t, v, sigmas, variable, notes) -> ParameterCurve:
    """The parameter through its fitted values by the rule between incidences
    (bsdf/theta_in.py: PCHIP in x = 1 - cos(theta_in), monotone between the incidences, no
    overshoot), as a piecewise cubic in x; repeated incidences by their weighted mean."""
    if variable != EVEN_VARIABLE:
        raise ValueError(f"parameter {name}: the piecewise curve is in x = 1 - cos(theta_in), not {variable}")
    sig = None if any(s is None for s in sigmas) else np.asarray(sigmas, dtype=float)
    tt, vv, _ = combined_incidences(t, v, sig)
    if tt.size < 2:
        coef = _weighted_polyfit(np.zeros(1), vv, np.ones(1), 0)[0]
        return ParameterCurve(name=name, coefficients=coef, n_incidences=int(v.size), variable=variable,
                              note="; ".join(notes + ["one incidence: constant"]))
    breaks, coef = cosine_pchip_pieces(tt, vv)
    return ParameterCurve(name=name, coefficients=coef, breaks=breaks, n_incidences=int(v.size), variable=variable,
                          note="; ".join(notes))


def fit_side_model(fits: list[IncidenceFit], degree="auto") -> SideModel:
    """The curves of every parameter of one side's per-incidence fits."""
    if not fits:
        raise ValueError("no per-incidence fits to build a two-stage model from")
    model = fits[0].model
    for f in fits:
        if f.model.spec != model.spec or f.side != model.side:
            raise ValueError(f"all fits must use the same model and side; got {f.model.spec}/{f.side} "
                             f"and {model.spec}/{model.side}")
    def curves_of(degree_of) -> list[ParameterCurve]:
        curves = []
        for k, name in enumerate(model.param_names):
            usable = [f for f in fits if f.converged and f.sigma[k] is not None
                      and name not in f.fixed and name not in f.undetermined]
            if usable:
                curve = fit_parameter_curve(name, [f.theta_in_deg for f in usable], [f.params[k] for f in usable],
                                            [f.sigma[k] for f in usable], degree_of(name))
            else:
                # nothing determines it anywhere: hold it at the median of what the fits used
                vals = np.array([f.params[k] for f in fits])
                curve = ParameterCurve(name=name, coefficients=[float(np.median(vals))], n_incidences=0,
                                       note="not determined at any incidence: constant at the median of the fits")
            curves.append(curve)
        return curves

    def asked(name):
        return degree.get(name, "auto") if isinstance(degree, dict) else degree

    side = SideModel(model=model, curves=curves_of(asked))
    worst = _worst_hemispherical_miss(side, fits)
    if worst > CONSISTENCY_REL and len({round(f.theta_in_deg, 9) for f in fits if f.converged}) >= 5:
        # each curve alone follows its parameter, yet together they miss an incidence's
        # tau_dh (the parameters are correlated; each curve is weighted by its own sigma):
        # the curves 'auto' chose go through the fitted values instead
        side = SideModel(model=model, curves=curves_of(lambda n: PIECEWISE if asked(n) == "auto" else asked(n)))
        for c in side.curves:
            if c.piecewise:
                c.note = "; ".join(x for x in (c.note, f"auto: the polynomials together missed a fitted tau_dh by "
                                                     f"{100 * worst:.2g} %, so through the fitted values") if x)
    return side


# the two-stage model's hemispherical value at a fitted incidence against that fit's own
CONSISTENCY_REL = 2e-3


def _worst_hemispherical_miss(side: SideModel, fits: list[IncidenceFit]) -> float:
    """The largest relative difference between the side model's tau_dh (rho_dh) and the
    per-incidence fits' own, over the converged fits."""
    used = [f for f in fits if f.converged]
    if not used:
        return 0.0
    span = (min(f.theta_in_deg for f in used), max(f.theta_in_deg for f in used))
    worst = 0.0
    for f in used:
        own = f.hemispherical()[0]
        params = side.params_at(f.theta_in_deg, span)
        mod = model_hemispherical(side.model, params, unit_vectors_from_angles_deg(f.theta_in_deg, f.phi_in_deg))[0]
        if abs(own) > 0:
            worst = max(worst, abs(mod / own - 1.0))
    return worst
