"""Gain ratios of the amplifier stages, calibrated on the run itself.

The stages' true transimpedances differ from the nominal decades (0x2121) by a few
0.1 %: a BRTF point measured at stage k against a reference beam integrated at stage
0 would be off by that much, and a curve crossing stages would show a step at every
switch.  Only ratios matter (eq. 3.3 divides by Sigma, measured on the same amplifier),
so every stage is calibrated relative to stage 0.

Every auto-ranging switch on a smooth signal is a comparison: the last settled samples
before the switch and the first settled samples after it see the same, slowly
changing current through two stages.  Per switch, the currents (nominal gains, lag-
compensated angles) on both sides are fitted by one cubic in the angle along the
sweep, of I or of log I, with a relative step on the higher stage's side,

    I_i = p(x_i) (1 + delta [stage_i = hi]),

(linear least squares, refined once for the step's own effect).  The step's sigma is
the residual scatter's plus the change of the step from a quadratic p, plus what the
time constants' tolerance does on the slope, so a switch on a steep flank, where the
polynomial does not hold, weighs little; the second-order effect of the lag on a
slope is taken off.  (A quadratic p takes part of the flank's cubic term for a step:
+5..+30 ppm per pair on the reference beam's flanks, with the same sign at every
switch, so it does not average down.)  The steps of one pair of stages are combined by their weighted
mean with outliers clipped, the spread beyond their sigmas inflating the result; the
log-ratios of all pairs are then solved for log(g_k / g_0) by weighted least squares
over the graph of observed pairs.  A stage without an observed path to stage 0 keeps
its nominal gain and is reported as uncalibrated.
"""
from __future__ import annotations

import dataclasses

import numpy as np

N_STAGES = 8
SIDE_MIN = 6          # settled samples needed on each side of a switch
SIDE_MAX = 48         # at most this many per side
MAX_GAP_PERIODS = 400  # a switch whose settled samples lie farther apart is not used
CLIP_SIGMA = 4.0
UNCALIBRATED_REL_SIGMA = 5e-3   # a stage no switch links to stage 0: nominal gain, 0.5 % assumed
TAU_REL_TOLERANCE = 0.05  # time constants known to this (datasheet-class) tolerance
MAX_CHANGE = 3.0      # largest ratio of the currents within one switch's window


@dataclasses.dataclass(frozen=True)
class GainCalibration:
    """Stage gains relative to stage 0, as a correction of the nominal values."""

    correction: np.ndarray       # (8,) true gain / nominal gain, relative to stage 0's ratio (stage 0: 1)
    sigma_rel: np.ndarray        # (8,) one-sigma relative uncertainty of the correction (0 for stage 0)
    calibrated: np.ndarray       # (8,) bool: linked to stage 0 by observed switches
    pairs: dict                  # "a-b" -> {"log_ratio", "sigma", "switches", "used"}

    @classmethod
    def nominal(cls) -> "GainCalibration":
        return cls(np.ones(N_STAGES), np.where(np.arange(N_STAGES) == 0, 0.0, UNCALIBRATED_REL_SIGMA),
                   np.arange(N_STAGES) == 0, {})

    def to_dict(self) -> dict:
        return {"correction": self.correction.tolist(), "sigma_rel": self.sigma_rel.tolist(),
                "calibrated": self.calibrated.tolist(), "pairs": self.pairs}


def _side(idx_usable, pos, stage, want, forward):
    """Indices (into the usable list) of the settled run of `want` next to position pos."""
    out = []
    k = pos
    while 0 <= k < len(idx_usable) and stage[k] == want and len(out) < SIDE_MAX:
        out.append(k)
        k = k + 1 if forward else k - 1
    return out


def switch_steps(samples, tau_s) -> list[tuple[int, int, float, float]]:
    """(lo stage, hi stage, log(measured hi / measured lo), sigma) of every usable switch
    in the SweepSamples given (currents in nominal amperes); tau_s: (8,) nominal time
    constants of the stages (s)."""
    out = []
    for s in samples:
        m = np.flatnonzero(s.usable)
        if len(m) < 2 * SIDE_MIN:
            continue
        st = s.stage[m]
        x = s.angles_deg[s.sweep_axis][m]
        cur = s.current_a[m]
        t = s.t_s[m]
        period = np.median(np.diff(s.t_s)) if len(s.t_s) > 1 else 0.0
        for k in np.flatnonzero(st[1:] != st[:-1]):
            a, b = int(st[k]), int(st[k + 1])
            # every raw sample between the two settled ones must be at stage a or b
            raw = s.stage[m[k]:m[k + 1] + 1]
            if not np.all((raw == a) | (raw == b)):
                continue
            if period > 0 and t[k + 1] - t[k] > MAX_GAP_PERIODS * period:
                continue
            # as many samples per side as the gap is long: the quadratic spans ~3 gaps
            n_side = SIDE_MIN if period <= 0 else int(np.clip(round((t[k + 1] - t[k]) / period), SIDE_MIN, SIDE_MAX))
            left = _side(m, k, st, a, forward=False)[:n_side]
            right = _side(m, k + 1, st, b, forward=True)[:n_side]
            if len(left) < SIDE_MIN or len(right) < SIDE_MIN:
                continue
            sel = np.array(sorted(left + right))
            xs, y = x[sel], cur[sel]
            hi_stage = max(a, b)
            hi = st[sel] == hi_stage
            step = _fit_step(xs, y, hi)
            if step is None:
                continue
            lo_stage = min(a, b)
            # The lag compensation shifts each sample back by its stage's tau; a first-order
            # stage passes an exponential e^(s t) with the gain 1 / (1 + s tau), not e^(-s tau),
            # so on a slope s = dlnI/dt the compensated value is high by (s tau)^2 / 2
            # (30 ppm at stage 4 on the reference beam's flank): taken off the step.
            rate = step[2] * s.velocity_deg_s
            bias = 0.5 * rate * rate * (tau_s[hi_stage] ** 2 - tau_s[lo_stage] ** 2)
            # the nominal time constants may be off by TAU_REL_TOLERANCE each: the two sides
            # are then shifted by v dtau, seen as slope * v * dtau
            dtau = TAU_REL_TOLERANCE * np.hypot(tau_s[a], tau_s[b])
            sig_lag = abs(rate * dtau)
            out.append((lo_stage, hi_stage, step[0] - bias, float(np.hypot(step[1], sig_lag))))
    return out


def _fit_step(x, y, hi) -> tuple[float, float, float] | None:
    """log(1 + delta), its sigma and the log-slope at the switch for I = p(x) (1 + delta
    [hi]), p a cubic in x either of I (signals going smoothly to zero, e.g. toward
    grazing) or of log I (exponential flanks); the form whose relative residuals are
    smaller is taken.  The sigma adds to the statistical one the change of the step
    from a quadratic p: where the signal is not smooth on the scale of the window, the
    step depends on the model and the switch weighs little."""
    span = x.max() - x.min()
    if span <= 0 or np.any(y <= 0):
        return None
    if y.max() > MAX_CHANGE * y.min():
        return None   # a steep flank: the two sides see different signals
    u = (x - x.mean()) / span
    best = None
    for form in (_fit_linear, _fit_log):
        q = form(u, y, hi, 2)
        c = form(u, y, hi, 3)
        if q is None or c is None:
            continue
        sig = float(np.hypot(c[2], q[1] - c[1]))
        if best is None or c[0] < best[0]:
            best = (c[0], c[1], sig)
    if best is None:
        return None
    # log-slope of the signal at the switch (between the two sides), per unit of x
    lo_x, hi_x = x[~hi], x[hi]
    edge = 0.5 * ((lo_x.max() if lo_x.mean() < hi_x.mean() else lo_x.min()) +
                  (hi_x.min() if lo_x.mean() < hi_x.mean() else hi_x.max()))
    near = np.argsort(np.abs(x - edge))[:max(4, len(x) // 3)]
    ly = np.log(np.where(hi, y / np.exp(best[1]), y))[near]
    slope = float(np.polyfit(x[near], ly, 1)[0]) if np.ptp(x[near]) > 0 else 0.0
    return best[1], best[2], slope


def _solve(A, b):
    coef, _, rank, _ = np.linalg.lstsq(A, b, rcond=None)
    if rank < A.shape[1]:
        return None
    r = b - A @ coef
    dof = len(b) - A.shape[1]
    if dof <= 0:
        return None
    s2 = float(r @ r) / dof
    try:
        cov = np.linalg.inv(A.T @ A) * s2
    except np.linalg.LinAlgError:
        return None
    return coef, r, cov


def _poly(u, degree):
    return [u ** k for k in range(degree + 1)]


def _fit_linear(u, y, hi, degree):
    yn = y / np.max(y)
    total = 0.0
    for _ in range(2):
        yc = np.where(hi, yn / np.exp(total), yn)
        A = np.column_stack(_poly(u, degree) + [np.where(hi, yc, 0.0)])
        out = _solve(A, yc)
        if out is None:
            return None
        coef, r, cov = out
        if not -0.5 < coef[-1] < 0.5:
            return None
        total += np.log1p(coef[-1])
    model = A[:, :-1] @ coef[:-1]
    if np.any(model <= 0):
        return None
    rel = float(np.sqrt(np.mean((r / model) ** 2)))
    sig = float(np.sqrt(cov[-1, -1]))
    return (rel, float(total), sig) if np.isfinite(sig) and sig > 0 else None


def _fit_log(u, y, hi, degree):
    A = np.column_stack(_poly(u, degree) + [hi.astype(float)])
    out = _solve(A, np.log(y))
    if out is None:
        return None
    coef, r, cov = out
    sig = float(np.sqrt(cov[-1, -1]))
    rel = float(np.sqrt(np.mean(r ** 2)))
    return (rel, float(coef[-1]), sig) if np.isfinite(sig) and sig > 0 and abs(coef[-1]) < 0.5 else None


def _combine(values: np.ndarray, sigmas: np.ndarray) -> tuple[float, float, int]:
    """Weighted mean with clipping; sigma inflated by the excess scatter."""
    use = np.ones(len(values), bool)
    for _ in range(5):
        w = 1.0 / sigmas[use] ** 2
        mean = float(np.sum(w * values[use]) / w.sum())
        med = float(np.median(values[use]))
        mad = 1.4826 * float(np.median(np.abs(values[use] - med)))
        # clip against the event's own sigma and the robust spread of all events
        lim = CLIP_SIGMA * np.maximum(sigmas, mad)
        new = np.abs(values - mean) <= lim
        if new.sum() < 1 or np.array_equal(new, use):
            break
        use = new
    w = 1.0 / sigmas[use] ** 2
    mean = float(np.sum(w * values[use]) / w.sum())
    n = int(use.sum())
    sig = float(1.0 / np.sqrt(w.sum()))
    if n > 1:
        chi2 = float(np.sum(w * (values[use] - mean) ** 2)) / (n - 1)
        sig *= np.sqrt(max(chi2, 1.0))
    return mean, sig, n


def calibrate_gains(samples, tau_s) -> GainCalibration:
    """Stage gains relative to stage 0 from the switches in the SweepSamples given
    (computed with the nominal gains); tau_s: (8,) nominal stage time constants (s)."""
    steps = switch_steps(samples, tau_s)
    by_pair: dict[tuple[int, int], list] = {}
    for a, b, d, s in steps:
        by_pair.setdefault((a, b), []).append((d, s))
    pairs, rows = {}, []
    for (a, b), v in sorted(by_pair.items()):
        vals = np.array([p[0] for p in v])
        sig = np.array([p[1] for p in v])
        mean, s, n = _combine(vals, sig)
        pairs[f"{a}-{b}"] = {"log_ratio": mean, "sigma": s, "switches": len(v), "used": n}
        rows.append((a, b, mean, s))
    # connected to stage 0
    linked = {0}
    grew = True
    while grew:
        grew = False
        for a, b, _, _ in rows:
            if (a in linked) != (b in linked):
                linked |= {a, b}
                grew = True
    unknowns = sorted(linked - {0})
    x = np.zeros(N_STAGES)
    sig = np.zeros(N_STAGES)
    if unknowns:
        col = {k: j for j, k in enumerate(unknowns)}
        A, rhs, w = [], [], []
        for a, b, d, s in rows:
            if a not in linked or b not in linked:
                continue
            row = np.zeros(len(unknowns))
            if b in col:
                row[col[b]] += 1.0
            if a in col:
                row[col[a]] -= 1.0
            A.append(row / s)
            rhs.append(d / s)
        A, rhs = np.array(A), np.array(rhs)
        sol, *_ = np.linalg.lstsq(A, rhs, rcond=None)
        cov = np.linalg.pinv(A.T @ A)
        for k, j in col.items():
            x[k] = sol[j]
            sig[k] = float(np.sqrt(max(cov[j, j], 0.0)))
    calibrated = np.array([k in linked for k in range(N_STAGES)])
    sig[~calibrated] = UNCALIBRATED_REL_SIGMA
    return GainCalibration(np.exp(x), sig, calibrated, pairs)
