"""Physical checks of a fitted model, by integration of the model itself.

Energy conservation [2.60]: tau_dh(x_in) + rho_dh(x_in) <= 1 for every incidence, with
tau_dh = integral over the transmission hemisphere of BRTF cos(theta_out) dOmega.

Abbe: a passive sample must not show a radiance larger than the largest radiance that
falls on it from the same side.  Under a uniform radiance L on the front hemisphere a
model gives L_out(x_out) = L * G(x_out) with

    G(x_out) = integral over the front hemisphere of BRTF(x_in, x_out) cos(theta_in) dOmega_in,

so Abbe's law is G(x_out) <= 1 for every outgoing direction (computed for the
transmission side and, if modelled, the reflection side).

Negative values: the model (e.g. cosgauss1995 with a negative a1 near grazing) is sampled on
a dense grid of theta_in, theta_out and azimuth difference and the most negative value
reported.

Every check reports a violation in its `violations` list; nothing is clipped or hidden.
The quadrature (models/quadrature.py) error estimate enters the tolerance of each test.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.quadrature import integrate_projected, model_hemispherical
from ..models.two_stage import TwoStageModel


@dataclasses.dataclass
class CheckReport:
    """Rows of one check and the violations found."""

    name: str
    rows: list[dict]
    violations: list[str]
    limit: float

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def worst(self) -> dict | None:
        key = {"energy": "total", "abbe": "gain", "negativity": "brtf"}[self.name]
        if not self.rows:
            return None
        pick = min if self.name == "negativity" else max
        return pick(self.rows, key=lambda r: r[key])

    def to_dict(self) -> dict:
        return {"name": self.name, "ok": self.ok, "limit": self.limit, "violations": list(self.violations),
                "worst": self.worst, "rows": self.rows}


def hemispherical(model: TwoStageModel, side: str, theta_in_deg: float, phi_in_deg: float = 0.0,
                  **kw) -> tuple[float, float]:
    """tau_dh (side 'transmission') or rho_dh of the model for front incidence; 0 for a
    side the model does not have.  Returns (value, quadrature error estimate)."""
    part = model.part(side)
    if part is None:
        return 0.0, 0.0
    if not (0.0 <= theta_in_deg < 90.0):
        raise ValueError(f"hemispherical values are for front incidence, theta_in in [0, 90), got {theta_in_deg}")
    # for front incidence the two-stage model on this side is its per-incidence model
    # with the parameters at theta_in (held in range, clipped to bounds)
    params = part.params_at(theta_in_deg, model.theta_in_range_deg)
    return model_hemispherical(part.model, params, unit_vectors_from_angles_deg(theta_in_deg, phi_in_deg), **kw)


def check_energy(model: TwoStageModel, theta_in_deg=None, limit: float = 1.0) -> CheckReport:
    """tau_dh + rho_dh <= limit at each theta_in (default 0..85 deg every 5 deg, and 89)."""
    thetas = np.asarray(theta_in_deg if theta_in_deg is not None else list(range(0, 90, 5)) + [89.0], dtype=float)
    rows, violations = [], []
    for t in thetas:
        tau, e_t = hemispherical(model, "transmission", float(t))
        rho, e_r = hemispherical(model, "reflection", float(t))
        total, err = tau + rho, e_t + e_r
        ok = total <= limit + err
        rows.append({"theta_in_deg": float(t), "tau_dh": tau, "rho_dh": rho, "total": total,
                     "quadrature_error": err, "ok": bool(ok)})
        if not ok:
            violations.append(f"theta_in = {t:g} deg: tau_dh + rho_dh = {tau:.5f} + {rho:.5f} = {total:.5f} > {limit:g}")
        if tau < -e_t or rho < -e_r:
            violations.append(f"theta_in = {t:g} deg: negative hemispherical value (tau_dh {tau:.5f}, rho_dh {rho:.5f})")
    return CheckReport("energy", rows, violations, limit)


def abbe_gain(model: TwoStageModel, side: str, theta_out_deg: float, phi_out_deg: float = 0.0, **kw) -> tuple[float, float]:
    """G(x_out) of the module docstring and its quadrature error estimate."""
    x_out = unit_vectors_from_angles_deg(theta_out_deg, phi_out_deg)
    if (side == "transmission") != (x_out[2] < 0):
        raise ValueError(f"theta_out = {theta_out_deg} deg is not on the {side} side")
    # the incident direction whose forward (or mirror) direction is x_out
    axis = -x_out if side == "transmission" else np.array([-x_out[0], -x_out[1], x_out[2]])
    return integrate_projected(lambda d: model.brtf(d, x_out), "reflection", axis=axis, **kw)


def check_abbe(model: TwoStageModel, theta_from_normal_deg=None, limit: float = 1.0) -> CheckReport:
    """G(x_out) <= limit on each modelled side, for outgoing angles from that side's normal
    (default 0..85 every 5 deg and 89).  The models are isotropic, so one azimuth suffices."""
    angles = np.asarray(theta_from_normal_deg if theta_from_normal_deg is not None
                        else list(range(0, 90, 5)) + [89.0], dtype=float)
    rows, violations = [], []
    for side in ("transmission", "reflection"):
        if model.part(side) is None:
            continue
        for a in angles:
            theta_out = 180.0 - a if side == "transmission" else float(a)
            g, err = abbe_gain(model, side, theta_out, rtol=1e-5, max_level=3)
            ok = g <= limit + err
            rows.append({"side": side, "theta_out_deg": float(theta_out), "gain": g, "quadrature_error": err,
                         "ok": bool(ok)})
            if not ok:
                violations.append(f"{side} theta_out = {theta_out:g} deg: L_out / L_in = {g:.5f} > {limit:g} "
                                  f"under a uniform front hemisphere (Abbe)")
    return CheckReport("abbe", rows, violations, limit)


def check_negativity(model: TwoStageModel, theta_in_step_deg: float = 5.0, theta_out_step_deg: float = 1.0,
                     dphi_step_deg: float = 5.0) -> CheckReport:
    """The most negative BRTF on a grid of (theta_in, theta_out, phi_out - phi_in)."""
    t_in = np.append(np.arange(0.0, 90.0, theta_in_step_deg), 89.5)
    t_out = np.concatenate([np.arange(0.5, 90.0, theta_out_step_deg), np.arange(90.5, 180.0, theta_out_step_deg)])
    dphi = np.arange(0.0, 180.0 + 1e-9, dphi_step_deg)
    rows, violations = [], []
    T, P = np.meshgrid(t_out, dphi, indexing="ij")
    x_out = unit_vectors_from_angles_deg(T.ravel(), P.ravel())
    for t in t_in:
        v = model.brtf(unit_vectors_from_angles_deg(t, 0.0), x_out)
        k = int(np.argmin(v))
        rows.append({"theta_in_deg": float(t), "theta_out_deg": float(T.ravel()[k]),
                     "dphi_deg": float(P.ravel()[k]), "brtf": float(v[k])})
        if v[k] < 0.0:
            frac = float(np.mean(v < 0.0))
            violations.append(f"theta_in = {t:g} deg: BRTF = {v[k]:.4g} 1/sr < 0 at theta_out = "
                              f"{T.ravel()[k]:g} deg, dphi = {P.ravel()[k]:g} deg ({100 * frac:.1f} % of the grid negative)")
    return CheckReport("negativity", rows, violations, 0.0)
