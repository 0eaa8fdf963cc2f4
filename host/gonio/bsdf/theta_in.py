"""The one rule between measured incidences, for hemispherical values (tau_dh, rho_dh)
and any other per-incidence scalar.

    value, sigma = interpolate_theta_in(theta_deg, values, sigmas, theta_query_deg,
                                        grazing_value=None, grazing_sigma=0.0)
    parts = interpolate_theta_in_parts(...)     # .value, .sigma, .sigma_data,
                                                # .sigma_interpolation, .extrapolated

The physics it respects:

* Even in theta_in at normal incidence.  A quantity of an incidence direction is a
  function of that direction, and theta_in = +t and -t at phi_in and phi_in + 180 are
  neighbours through the normal; for an isotropic sample (and for phi_in-averaged
  values) the value is even in theta_in.  The primary interpolant is PCHIP in
  u = 1 - cos(theta_in), the incidence cosine: u is even in theta_in, so the
  interpolant is the data's even extension, its derivative in theta_in at 0 is 0
  (du/dtheta = sin theta), and a value measured at 0 is kept exactly.  In u, Fresnel
  terms and projected areas are smooth, which makes it closer to the truth between
  incidences than PCHIP on the data mirrored in theta_in (on the simulator's samples
  from 0, 30, 60 deg: aerogel -0.8 % against -3.7 % at 10 deg, clear -0.5 against -1.1
  % at 45).
* Monotone where the data are: PCHIP (Fritsch-Carlson) makes no overshoot between
  incidences and no false extremum (it is monotone on every interval where the data
  are), and u is monotone in theta_in on [0, 90].
* Its own error, estimated: the spread between the primary interpolant and two other
  admissible ones -- PCHIP on the data mirrored to negative theta_in (even, flat at 0
  in theta itself), and straight lines between the incidences in theta_in (a kink at
  0 is allowed: a honeycomb's open area falls linearly with |theta_in|) -- and a
  leave-one-out term (how far the rule misses a measured incidence it is not given,
  scaled to each interval's width) are the interpolation error estimate
  sigma_interpolation, added in quadrature to the data sigmas propagated through the
  primary interpolant (sigma_data).  Where the incidences are dense enough, they agree
  and the estimate falls with the spacing as the error does.
* Beyond the last measured incidence (and below the first when 0 was not measured) no
  interpolant knows the value: it is the nearest measured value held (or, with
  grazing_value, PCHIP to that value at 90 deg), and its sigma grows honestly with the
  distance -- to the full scale of the data at 90 deg (to half the step to the grazing
  value mid-way, when anchored) -- besides the spread of the continuations.

Evenness is physics for an isotropic sample and for values averaged over phi_in; at a
fixed phi_in it assumes the sample looks alike from phi_in + 180.  A lamella with tilted
slats seen across them does not (its tau_dh at phi_in 90 rises from 0.856 to 0.950 within
5 deg, at phi_in 270 it falls to 0.761): there the even interpolant is wrong next to the
normal, the kinked straight lines show it in the spread, and the adaptive choice
(scan/incidences.py) puts incidences at 2, 4, 6 deg until the rule is within 1 %.

values may carry trailing axes (n_incidences, ...); each trailing element is
interpolated alone.  Repeated incidences are combined by their inverse-variance mean.
Queries are taken as |theta_query| (evenness) and must lie in [0, 90] deg.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.interpolate import PchipInterpolator

GRAZING_DEG = 90.0
_SAME_DEG = 1e-6
# a smooth function's interpolation error falls like h^2 (curvature), a wrong slope's like
# h; leave-one-out rates are scaled between the two
LOO_POWER = 1.5


@dataclasses.dataclass
class ThetaInInterpolation:
    """The interpolated values at the queries and their uncertainty parts."""

    value: np.ndarray
    sigma_data: np.ndarray             # measured sigmas propagated through the interpolant
    sigma_interpolation: np.ndarray    # the interpolation / extrapolation error estimate
    extrapolated: np.ndarray           # bool, shape of the queries: outside the measured range

    @property
    def sigma(self) -> np.ndarray:
        return np.hypot(self.sigma_data, self.sigma_interpolation)


def _checked(theta_deg, values, sigmas):
    t = np.asarray(theta_deg, dtype=float).ravel()
    v = np.asarray(values, dtype=float)
    if v.ndim == 0 or v.shape[0] != t.size:
        raise ValueError(f"values must have one row per measured incidence ({t.size}), got shape {v.shape}")
    if t.size == 0:
        raise ValueError("no measured incidence to interpolate between")
    if sigmas is None:
        s = np.zeros_like(v)
    else:
        s = np.broadcast_to(np.asarray(sigmas, dtype=float), v.shape).copy()
    if not np.all(np.isfinite(t)) or np.any(np.abs(t) > GRAZING_DEG):
        raise ValueError(f"measured theta_in must be finite and within [-90, 90] deg, got {t.tolist()}")
    if not np.all(np.isfinite(v)):
        raise ValueError("measured values must be finite")
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ValueError("measured sigmas must be finite and >= 0")
    t = np.abs(t)
    order = np.argsort(t, kind="stable")
    t, v, s = t[order], v[order], s[order]
    # repeated incidences: one inverse-variance mean each (plain mean where a sigma is 0)
    groups = np.split(np.arange(t.size), np.flatnonzero(np.diff(t) > _SAME_DEG) + 1)
    tt, vv, ss = [], [], []
    for g in groups:
        tt.append(t[g].mean())
        if g.size == 1:
            vv.append(v[g[0]]), ss.append(s[g[0]])
            continue
        sg, vg = s[g], v[g]
        if np.all(sg > 0):
            w = 1.0 / sg ** 2
            vv.append(np.sum(w * vg, axis=0) / np.sum(w, axis=0))
            ss.append(1.0 / np.sqrt(np.sum(w, axis=0)))
        else:
            vv.append(vg.mean(axis=0))
            ss.append(np.sqrt(np.sum(sg ** 2, axis=0)) / g.size)
    return np.array(tt), np.array(vv), np.array(ss)


def _mirrored_pchip(t, v):
    """PCHIP on the even extension of (t, v), t >= 0 ascending, as a callable of |theta|."""
    if t.size == 1:
        return lambda q: np.broadcast_to(v[0], q.shape + v.shape[1:]).copy()
    if t[0] == 0.0:
        x = np.concatenate([-t[:0:-1], t])
        y = np.concatenate([v[:0:-1], v], axis=0)
    else:
        x = np.concatenate([-t[::-1], t])
        y = np.concatenate([v[::-1], v], axis=0)
    f = PchipInterpolator(x, y, axis=0, extrapolate=True)
    return lambda q: f(q)


def _linear(t, v, q):
    """Straight lines between the incidences; continued with the end slopes outside."""
    if t.size == 1:
        return np.broadcast_to(v[0], q.shape + v.shape[1:]).copy()
    i = np.clip(np.searchsorted(t, q, side="right") - 1, 0, t.size - 2)
    w = (q - t[i]) / (t[i + 1] - t[i])
    w = w.reshape(w.shape + (1,) * (v.ndim - 1))
    return v[i] * (1.0 - w) + v[i + 1] * w


def _pchip_in_cosine(t, v, q):
    """PCHIP in u = 1 - cos(theta_in): smooth in the direction cosine, even at 0."""
    if t.size < 2:
        return np.broadcast_to(v[0], q.shape + v.shape[1:]).copy()
    u = 1.0 - np.cos(np.radians(t))
    return PchipInterpolator(u, v, axis=0, extrapolate=True)(1.0 - np.cos(np.radians(q)))


def _leave_one_out_rates(t, v):
    """Per measured incidence k, |v_k - I_without_k(t_k)| / H_k^LOO_POWER: how badly the rule
    misses an incidence it was not given, per the span H_k it then had to bridge.

    Interior incidences are predicted by the primary interpolant without them (0 and any
    first incidence have their mirror images as the neighbour below); the last one by
    the straight continuation of the two before it, over the span 2 (t_n - t_n-1), since
    a continuation errs about as much as an interpolation across twice the step.
    """
    n = t.size
    rates = np.zeros_like(v)
    if n < 2:
        return rates
    for k in range(n - 1):
        tk, vk = np.delete(t, k), np.delete(v, k, axis=0)
        predicted = _pchip_in_cosine(tk, vk, np.array([t[k]]))[0]
        below = t[k - 1] if k > 0 else (-t[1] if t[0] == 0.0 else -t[0])
        rates[k] = np.abs(v[k] - predicted) / (t[k + 1] - below) ** LOO_POWER
    if n >= 3:
        continued = _linear(t[:-1][-2:], v[:-1][-2:], np.array([t[-1]]))[0]
        rates[-1] = np.abs(v[-1] - continued) / (2.0 * (t[-1] - t[-2])) ** LOO_POWER
    else:
        rates[-1] = rates[-2]
    return rates


def _leave_one_out_error(t, v, q):
    """The leave-one-out rates of an interval's ends, scaled to its width h as h^LOO_POWER,
    shaped 2 sqrt(w (1 - w)) across it (0 at the incidences, steep beside them, where a
    wrong slope already shows)."""
    if t.size < 2:
        return np.zeros(q.shape + v.shape[1:])
    rates = _leave_one_out_rates(t, v)
    i = np.clip(np.searchsorted(t, q, side="right") - 1, 0, t.size - 2)
    h = t[i + 1] - t[i]
    w = np.clip((q - t[i]) / h, 0.0, 1.0)
    shape = _expand(2.0 * np.sqrt(w * (1.0 - w)) * h ** LOO_POWER, v[i])
    return np.maximum(rates[i], rates[i + 1]) * shape


def combined_incidences(theta_deg, values, sigmas=None):
    """(theta, values, sigmas) sorted by |theta|, repeated incidences combined by their
    inverse-variance mean: the data the rule interpolates."""
    return _checked(theta_deg, values, sigmas)


def cosine_pchip_pieces(theta_deg, values) -> tuple[np.ndarray, np.ndarray]:
    """The primary interpolant as pieces: (breaks in u = 1 - cos(theta_in), coefficients
    (n_pieces, 4), low order first in u - breaks[i]), for a file to carry the rule itself
    (models/two_stage.py ParameterCurve).  Needs two incidences or more."""
    t, v, _ = _checked(theta_deg, values, None)
    if t.size < 2 or v.ndim != 1:
        raise ValueError(f"pieces need at least two distinct incidences of one quantity, got {t.size}")
    u = 1.0 - np.cos(np.radians(t))
    f = PchipInterpolator(u, v)
    return u, f.c[::-1].T.copy()


def _expand(a, like):
    return a.reshape(a.shape + (1,) * (like.ndim - a.ndim))


def interpolate_theta_in_parts(theta_deg, values, sigmas, theta_query_deg, *, grazing_value=None,
                               grazing_sigma: float = 0.0) -> ThetaInInterpolation:
    """The rule of the module docstring, with its uncertainty parts."""
    t, v, s = _checked(theta_deg, values, sigmas)
    q = np.abs(np.asarray(theta_query_deg, dtype=float))
    if not np.all(np.isfinite(q)) or np.any(q > GRAZING_DEG):
        raise ValueError(f"theta_query must lie within [0, 90] deg, got {np.asarray(theta_query_deg).tolist()}")
    qshape = q.shape
    q = q.ravel()

    anchored = grazing_value is not None
    if anchored:
        if t[-1] >= GRAZING_DEG - _SAME_DEG:
            raise ValueError("grazing_value anchors 90 deg, which was measured already")
        g = np.broadcast_to(np.asarray(grazing_value, dtype=float), v.shape[1:])
        ta = np.append(t, GRAZING_DEG)
        va = np.concatenate([v, g[None]], axis=0)
        sa = np.concatenate([s, np.broadcast_to(float(grazing_sigma), g.shape)[None]], axis=0)
    else:
        ta, va, sa = t, v, s

    value = _pchip_in_cosine(ta, va, q)

    # data sigmas through the primary interpolant (each incidence perturbed by its sigma)
    var = np.zeros_like(value)
    for k in range(ta.size):
        if not np.any(sa[k] > 0):
            continue
        vp = va.copy()
        vp[k] = va[k] + sa[k]
        var += (_pchip_in_cosine(ta, vp, q) - value) ** 2
    sigma_data = np.sqrt(var)

    # interpolation error inside the measured range: spread of the admissible interpolants
    spread = np.maximum(np.abs(_linear(ta, va, q) - value), np.abs(_mirrored_pchip(ta, va)(q) - value))
    spread = np.hypot(spread, _leave_one_out_error(t, v, np.clip(q, t[0], t[-1])))

    # outside the measured range: held (or anchored) value, an error growing with the distance
    lo, hi = t[0], t[-1]
    below = q < lo - _SAME_DEG
    above = q > hi + _SAME_DEG
    scale = np.max(np.abs(v), axis=0)
    extra = np.zeros_like(value)
    if np.any(below):
        f = (lo - q[below]) / lo
        held = np.broadcast_to(v[0], (f.size,) + v.shape[1:])
        value[below] = held
        extra[below] = _expand(f, held) * scale
        sigma_data[below] = np.broadcast_to(s[0], held.shape)
    if np.any(above):
        f = (q[above] - hi) / (GRAZING_DEG - hi) if hi < GRAZING_DEG else np.zeros(np.count_nonzero(above))
        f = _expand(f, value[above])
        if anchored:
            # between the last incidence and 90 deg the anchor pins the end; mid-way the
            # value may sit anywhere within half the step to it
            extra[above] = 2.0 * f * (1.0 - f) * np.abs(v[-1] - g)
        else:
            held = np.broadcast_to(v[-1], value[above].shape)
            extra[above] = np.hypot(f * scale, np.abs(_linear(t, v, q[above]) - held))
            value[above] = held
            sigma_data[above] = np.broadcast_to(s[-1], held.shape)
    sigma_interp = np.hypot(spread, extra)
    sigma_interp[~(below | above)] = spread[~(below | above)]

    shape = qshape + v.shape[1:]
    return ThetaInInterpolation(value=value.reshape(shape), sigma_data=sigma_data.reshape(shape),
                                sigma_interpolation=sigma_interp.reshape(shape),
                                extrapolated=(below | above).reshape(qshape))


def interpolate_theta_in(theta_deg, values, sigmas, theta_query_deg, *, grazing_value=None,
                         grazing_sigma: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(value, sigma) at theta_query_deg from values +- sigmas measured at theta_deg.

    sigma is the propagated data sigma and the estimated interpolation (or
    extrapolation) error added in quadrature; see the module docstring for the rule.
    """
    parts = interpolate_theta_in_parts(theta_deg, values, sigmas, theta_query_deg,
                                       grazing_value=grazing_value, grazing_sigma=grazing_sigma)
    return parts.value, parts.sigma
