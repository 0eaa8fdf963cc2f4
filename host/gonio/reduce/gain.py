"""Gain ratios of the amplifier stages, calibrated on the run itself.

The stages' true transimpedances differ from the nominal decades (GAIN_TRANSIMPEDANCE)
by a few 0.1 %: a BRTF point measured at stage k against a reference beam integrated
at stage 0 would be off by that much, and a curve crossing stages would show a step at
every switch.  Only ratios matter (eq. 3.3 divides by Sigma, measured on the same amplifier),
so every stage is calibrated relative to stage 0.

Every auto-ranging switch on a smooth signal is a comparison: the last settled samples
before the switch and the first settled samples after it see the same, slowly
changing current through two stages.  Per switch, the currents (nominal gains, lag-
compensated angles) on both sides are fitted by one cubic in the angle along the
sweep, of I or of log I, with a relative step on the higher stage's side,

    I_i = p(x_i) (1 + delta [stage_i = hi]),

(linear least squares, refined once for the step's own effect).  The step's sigma is
the residual scatter's plus the change of the step from a quadratic p, so a switch on a
steep flank, where the polynomial does not hold, weighs little; the second-order effect
of the lag on a slope is taken off.  (A quadratic p takes part of the flank's cubic term
for a step: +5..+30 ppm per pair on the reference beam's flanks, with the same sign at
every switch, so it does not average down.)

The lag compensation shifts each sample back by its stage's nominal time constant; the
true ones differ by a tolerance, so on a signal changing at the rate r = dlnI/dt the
measured step is off by r e, with e = tau_hi dtau_hi - tau_lo dtau_lo the same for every
switch of the pair.  The steps of one pair are therefore fitted jointly,

    d_i = delta + r_i e,   e ~ N(0, (TAU_REL_SIGMA hypot(tau_lo, tau_hi))^2) a priori,

by weighted least squares with the prior as one more observation and outliers clipped,
the spread beyond the sigmas inflating the result: switches on rising and on falling
signals measure e and take it off, and where all rates have one sign the prior's
r e stays in delta's sigma.  What the switches alone say of each pair's e (delta
marginalised out, without the prior) also gives the stages' own time constants: the
dtau_k of all stages jointly, each with its tolerance as prior once (stage_lag_errors),
and the reduction compensates the lag with them (stage 7, 4 ms: a nominal value 4 % off
left a 0.1-0.26 % step at the 6<->7 switches on the simulated aerogel's grazing flank,
of one sign where the signal rose and of the other where it fell).  (Charging r e to
each switch as independent noise makes every stage's sigma ~1.8 times its error against
the simulator's true gains, and weights the switches by a noise they do not have.)  The
log-ratios of all pairs are then solved for log(g_k / g_0) by weighted least squares
over the graph of observed pairs, with their covariance: the stages are linked
through a chain of the same pairs, so their errors are correlated.  A stage without
an observed path to stage 0 keeps its nominal gain and is reported as uncalibrated.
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
# a tolerance is a bound; as a standard uncertainty, a rectangular distribution over it
# (GUM 4.3.7): a / sqrt 3
TAU_REL_SIGMA = TAU_REL_TOLERANCE / np.sqrt(3.0)
MAX_CHANGE = 3.0      # largest ratio of the currents within one switch's window


@dataclasses.dataclass(frozen=True)
class GainCalibration:
    """Stage gains relative to stage 0, as a correction of the nominal values."""

    correction: np.ndarray       # (8,) true gain / nominal gain, relative to stage 0's ratio (stage 0: 1)
    sigma_rel: np.ndarray        # (8,) one-sigma relative uncertainty of the correction (0 for stage 0)
    calibrated: np.ndarray       # (8,) bool: linked to stage 0 by observed switches
    pairs: dict                  # "a-b" -> {"log_ratio", "sigma", "switches", "used", "lag_error_s",
    #                                          "lag_error_data_s", "lag_error_data_sigma_s"}
    cov_log: np.ndarray | None = None   # (8, 8) covariance of log(correction); None: diag(sigma_rel^2)
    # (8,) true minus nominal time constant per stage (s), and its sigma (stage_lag_errors)
    lag_correction_s: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(N_STAGES))
    lag_sigma_s: np.ndarray | None = None

    @classmethod
    def nominal(cls) -> "GainCalibration":
        return cls(np.ones(N_STAGES), np.where(np.arange(N_STAGES) == 0, 0.0, UNCALIBRATED_REL_SIGMA),
                   np.arange(N_STAGES) == 0, {})

    def covariance(self) -> np.ndarray:
        return np.diag(self.sigma_rel ** 2) if self.cov_log is None else self.cov_log

    def rel_uncertainty_of_mix(self, shares) -> float:
        """Relative uncertainty of a sum of currents measured at the stages in these
        shares (summing to 1): sqrt(w^T C w), the stages' errors correlated as the chain
        of pairs that calibrated them makes them."""
        w = np.asarray(shares, dtype=float)
        return float(np.sqrt(max(float(w @ self.covariance() @ w), 0.0)))

    def to_dict(self) -> dict:
        return {"correction": self.correction.tolist(), "sigma_rel": self.sigma_rel.tolist(),
                "calibrated": self.calibrated.tolist(), "pairs": self.pairs,
                "cov_log": self.covariance().tolist(), "lag_correction_s": np.asarray(self.lag_correction_s).tolist(),
                "lag_sigma_s": None if self.lag_sigma_s is None else np.asarray(self.lag_sigma_s).tolist()}


def _side(idx_usable, pos, stage, want, forward):
    """Indices (into the usable list) of the settled run of `want` next to position pos."""
    out = []
    k = pos
    while 0 <= k < len(idx_usable) and stage[k] == want and len(out) < SIDE_MAX:
        out.append(k)
        k = k + 1 if forward else k - 1
    return out


def switch_steps(samples, tau_s) -> list[tuple[int, int, float, float, float]]:
    """(lo stage, hi stage, log(measured hi / measured lo), its sigma, the signal's rate
    d ln I / dt there in 1/s) of every usable switch in the SweepSamples given (currents
    in nominal amperes); tau_s: (8,) nominal time constants of the stages (s)."""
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
        direction = 1.0 if x[-1] >= x[0] else -1.0     # the velocity attribute is a speed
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
            rate = step[2] * s.velocity_deg_s * direction     # d ln I / dt at the switch (1/s)
            bias = 0.5 * rate * rate * (tau_s[hi_stage] ** 2 - tau_s[lo_stage] ** 2)
            out.append((lo_stage, hi_stage, step[0] - bias, step[1], float(rate)))
    return out


def _fit_step(x, y, hi) -> tuple[float, float, float] | None:
    """log(1 + delta), its sigma and the log-slope at the switch for I = p(x) (1 + delta
    [hi]), p a cubic in x either of I (signals going smoothly to zero, e.g. toward
    grazing) or of log I (exponential flanks); the form whose relative residuals are
    smaller is taken.  The sigma adds to the statistical one the change of the step
    from a quadratic p beyond what the noise alone makes of it: where the signal is not smooth on the scale of the window, the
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
        # the two fits share the data: their difference has the noise variance c^2 - q^2
        # (nested least squares), so only what exceeds it is the model's
        model_sq = max((q[1] - c[1]) ** 2 - max(c[2] ** 2 - q[2] ** 2, 0.0), 0.0)
        sig = float(np.sqrt(c[2] ** 2 + model_sq))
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


def combine_pair(steps: np.ndarray, sigmas: np.ndarray, rates: np.ndarray,
                 sigma_e: float) -> tuple[float, float, int, float, tuple[float, float]]:
    """The log-ratio of one pair of stages from its switches' steps d_i (sigmas s_i, at
    signal rates r_i in 1/s): the weighted least-squares fit of d_i = delta + r_i e with
    the prior e ~ N(0, sigma_e^2) (e: the pair's lag error in s), outliers clipped at
    CLIP_SIGMA against a switch's own sigma or the robust spread of all of them, the
    sigma inflated by the scatter beyond the sigmas.  Returns (delta, sigma, switches
    used, e, (e from the switches alone, its sigma: inf where they do not observe it))."""
    d, s, r = (np.asarray(v, dtype=float) for v in (steps, sigmas, rates))
    use = np.ones(len(d), bool)

    def fit(use):
        w = 1.0 / s[use] ** 2
        # normal equations of [delta, e] with the prior on e as one more observation
        A = np.array([[w.sum(), (w * r[use]).sum()],
                      [(w * r[use]).sum(), (w * r[use] ** 2).sum() + (1.0 / sigma_e ** 2 if sigma_e > 0 else 0.0)]])
        b = np.array([(w * d[use]).sum(), (w * r[use] * d[use]).sum()])
        if sigma_e <= 0:          # no lag freedom: a weighted mean
            A, b = A[:1, :1], b[:1]
        cov = np.linalg.pinv(A)
        x = cov @ b
        delta, e = float(x[0]), float(x[1]) if len(x) > 1 else 0.0
        return delta, e, cov

    for _ in range(5):
        delta, e, cov = fit(use)
        res = d - delta - r * e
        mad = 1.4826 * float(np.median(np.abs(res[use] - np.median(res[use]))))
        new = np.abs(res) <= CLIP_SIGMA * np.maximum(s, mad)
        if new.sum() < 1 or np.array_equal(new, use):
            break
        use = new
    delta, e, cov = fit(use)
    n = int(use.sum())
    sig = float(np.sqrt(max(cov[0, 0], 0.0)))
    chi2 = 1.0
    if n > 1:
        # n observations and the prior, two parameters: n - 1 degrees of freedom
        res = (d[use] - delta - r[use] * e) / s[use]
        chi2 = (float(res @ res) + (e / sigma_e) ** 2 if sigma_e > 0 else float(res @ res)) / (n - 1)
        sig *= np.sqrt(max(chi2, 1.0))
    # what the switches alone say of e, delta marginalised out and without the prior: the
    # stages' time constants are solved from all pairs jointly, each stage with its own
    # prior once (stage_lag_errors), not once per pair it belongs to
    w = 1.0 / s[use] ** 2
    a00, a01, a11 = w.sum(), (w * r[use]).sum(), (w * r[use] ** 2).sum()
    info = a11 - a01 * a01 / a00
    if info > 1e-12 * a11 and info > 0:
        e_data = float(((w * r[use] * d[use]).sum() - a01 * (w * d[use]).sum() / a00) / info)
        e_data_sigma = float(np.sqrt(max(chi2, 1.0) / info))
    else:                         # every switch at one rate: e is not observed
        e_data, e_data_sigma = 0.0, float("inf")
    return delta, sig, n, e, (e_data, e_data_sigma)


def calibrate_gains(samples, tau_s) -> GainCalibration:
    """Stage gains relative to stage 0 from the switches in the SweepSamples given
    (computed with the nominal gains); tau_s: (8,) nominal stage time constants (s)."""
    tau_s = np.asarray(tau_s, dtype=float)
    steps = switch_steps(samples, tau_s)
    by_pair: dict[tuple[int, int], list] = {}
    for a, b, d, s, r in steps:
        by_pair.setdefault((a, b), []).append((d, s, r))
    pairs, rows, lag_rows = {}, [], []
    for (a, b), v in sorted(by_pair.items()):
        vals, sig, rates = (np.array([p[k] for p in v]) for k in range(3))
        sigma_e = TAU_REL_SIGMA * float(np.hypot(tau_s[a], tau_s[b]))
        mean, s, n, e, (e_data, e_data_sigma) = combine_pair(vals, sig, rates, sigma_e)
        # None where the switches do not observe the lag error (all at one rate): the summary
        # goes into the reduced file, which carries finite numbers only
        pairs[f"{a}-{b}"] = {"log_ratio": mean, "sigma": s, "switches": len(v), "used": n, "lag_error_s": e,
                             "lag_error_data_s": e_data,
                             "lag_error_data_sigma_s": e_data_sigma if np.isfinite(e_data_sigma) else None}
        rows.append((a, b, mean, s))
        lag_rows.append((a, b, e_data, e_data_sigma))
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
    cov_full = np.zeros((N_STAGES, N_STAGES))
    if unknowns:
        col = {k: j for j, k in enumerate(unknowns)}
        A, rhs = [], []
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
        idx = np.array([k for k in col])
        x[idx] = sol[[col[k] for k in idx]]
        cov_full[np.ix_(idx, idx)] = cov[np.ix_([col[k] for k in idx], [col[k] for k in idx])]
    calibrated = np.array([k in linked for k in range(N_STAGES)])
    for k in np.flatnonzero(~calibrated):
        cov_full[k, :] = cov_full[:, k] = 0.0
        cov_full[k, k] = UNCALIBRATED_REL_SIGMA ** 2
    sig = np.sqrt(np.clip(np.diag(cov_full), 0.0, None))
    lag, lag_sigma = stage_lag_errors(lag_rows, tau_s)
    return GainCalibration(np.exp(x), sig, calibrated, pairs, cov_full, lag, lag_sigma)


def stage_lag_errors(lag_rows, tau_s) -> tuple[np.ndarray, np.ndarray]:
    """Each stage's time constant less its nominal value (s), and its sigma, from the
    pairs' lag errors e_ab = dtau_a - dtau_b as their switches alone measured them
    (lag_rows: (a, b, e, sigma of e)), each stage's dtau ~ N(0, (TAU_REL_SIGMA tau_k)^2)
    a priori: the joint Gaussian estimate.  A stage no switch observes keeps 0 and its
    prior's sigma.  (The sign: a stage slower than its nominal time constant is
    compensated too little, so it reads low on a rising signal, and the pair's step
    d = delta + r (dtau_lo - dtau_hi).)"""
    tau_s = np.asarray(tau_s, dtype=float)
    prior = TAU_REL_SIGMA * tau_s
    normal = np.diag(1.0 / prior ** 2)
    rhs = np.zeros(N_STAGES)
    for a, b, e, sigma in lag_rows:
        if not np.isfinite(sigma) or sigma <= 0:
            continue
        row = np.zeros(N_STAGES)
        row[a], row[b] = 1.0, -1.0
        normal += np.outer(row, row) / sigma ** 2
        rhs += row * e / sigma ** 2
    cov = np.linalg.inv(normal)
    return cov @ rhs, np.sqrt(np.clip(np.diag(cov), 0.0, None))
