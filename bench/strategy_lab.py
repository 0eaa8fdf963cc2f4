"""Strategy lab: a scan strategy run in seconds against a virtual measurement.

The virtual rig samples the simulator's instrument-averaged truth
(gonio_sim.truth.instrument_brtf: what eq. 3.3 gives on an ideal, aligned rig) at the
planned sample positions, mapped to sample-frame directions by the simulator's own
geometry (gonio_sim.geometry), with a noise model of the size the simulated rig shows
(sigma^2 = (floor / |cos theta_out|)^2 + (c_rel BRTF)^2).  It hands the strategy a Look
after every plan, exactly what gonio.measure does with quick_look, and costs every plan
with gonio.scan.plan.estimate_cost (rig time), carrying the axis positions from plan to
plan as the executor does.  What it does not model: lamp drift, gain errors, amplifier
lag, samples lost while the amplifier settles after a gain switch -- the real runs of
bench/speed_vs_error.py have all of them.

    python -m bench.strategy_lab --sample clear --theta-in 0 --strategy refine
    python -m bench.strategy_lab --sample aerogel --theta-in 30 --strategy uniform --param spacing_deg=4

Instrument truth is costly for smooth samples (343 kernel nodes per point), so the
smooth part is evaluated every <= 0.1 deg along a sweep and interpolated linearly in
between (its relative error is below 2e-4 for the 3-deg polymer lobe, the sharpest
smooth part of the built-in samples); deltas, rings and bands are evaluated at every
sample.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from gonio.driver.kinematics import eds_kinematics
from gonio.geometry import axes_for_incidence
from gonio.reduce.pipeline import GRAZING_COS  # the reduction's cut, so the lab keeps what it keeps
from gonio.scan.plan import Plan, Sweep, estimate_cost, validate
from gonio.scan.standard import lag_calibration_plan
from gonio.scan.strategies import _STRATEGIES
from gonio.scan.strategy import Incidence, Look, Strategy
from gonio_sim import instrument
from gonio_sim.beam import Beam
from gonio_sim.geometry import detector_direction_lab, pose_for_incidence, sample_to_lab
from gonio_sim.samples import Sample, get_sample

SMOOTH_STEP_DEG = 0.1         # spacing of the smooth-part evaluations along a sweep


@dataclasses.dataclass(frozen=True)
class NoiseModel:
    """Per-sample noise of the virtual measurement, BRTF units (1/sr)."""

    floor_sr: float = 3e-6       # dark noise times |cos theta_out| (the simulated rig: ~3e-6)
    relative: float = 2e-3       # proportional noise (the simulated rig: ~1e-4; 1995: < 5e-3)


def start_positions_deg(kinematics) -> dict[int, float]:
    """Where gonio.measure leaves the axes before the first incidence: the lag
    calibration's last sweep (down through the beam at azimuth 180, elevation 0) runs
    out below it; the sample axes are at zero."""
    last = lag_calibration_plan(180.0, 0.0).sweeps[-1]
    k = kinematics[last.axis]
    return {1: 0.0, 2: 0.0, 3: 180.0, 4: last.end_deg - k.run_up_deg(last.velocity_deg_s)}


def sweep_positions_deg(s: Sweep) -> np.ndarray:
    """Angle of the swept axis at each sample: the firmware samples at rate_hz while the
    axis crosses the window at constant velocity; sample k at the middle of its period."""
    n = s.samples
    sign = 1.0 if s.end_deg > s.start_deg else -1.0
    return s.start_deg + sign * s.velocity_deg_s * (np.arange(n) + 0.5) / s.rate_hz


class VirtualRig:
    """One incidence of one sample measured plan by plan; accumulates the Look."""

    def __init__(self, sample: str | Sample, inc: Incidence, noise: NoiseModel = NoiseModel(), seed: int = 0,
                 beam: Beam | None = None):
        self.sample = sample if isinstance(sample, Sample) else get_sample(sample)
        self.inc = inc
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.beam = beam or Beam(diameter_m=10e-3)
        self.parts: list[dict] = []
        self.n_sweeps = 0
        rot, swv = pose_for_incidence(math.radians(inc.theta_in_deg), math.radians(inc.phi_in_deg))
        self.lab_from_sample = sample_to_lab(rot, swv)

    def directions(self, az_deg, el_deg) -> np.ndarray:
        """Sample-frame unit vectors toward the detector at nominal axis angles."""
        d_lab = detector_direction_lab(np.radians(az_deg), np.radians(el_deg))
        return d_lab @ self.lab_from_sample

    def truth_brtf(self, x_out: np.ndarray, smooth_index: np.ndarray | None = None) -> np.ndarray:
        """instrument_brtf at x_out (N, 3); the smooth part at x_out[smooth_index] only,
        interpolated linearly over the sample index in between (one sweep at a time)."""
        th_in, ph_in = math.radians(self.inc.theta_in_deg), math.radians(self.inc.phi_in_deg)
        x_in, eb, ab = instrument.canonical_frames(th_in, ph_in, x_out)
        sig = instrument.singular_signal(self.sample, x_in, x_out, self.beam, eb)
        if self.sample.has_smooth:
            idx = np.arange(len(x_out)) if smooth_index is None else smooth_index
            j = len(idx)
            sm = instrument.smooth_signal(self.sample, np.broadcast_to(x_in, (j, 3)), x_out[idx], self.beam,
                                          np.broadcast_to(eb, (j, 2, 3)), ab[idx])
            sig = sig + np.interp(np.arange(len(x_out)), idx, sm)
        return sig / np.abs(x_out[:, 2])

    def measure_sweep(self, s: Sweep) -> dict:
        pos = sweep_positions_deg(s)
        fixed = s.fixed
        az = pos if s.axis == 3 else np.full(len(pos), fixed[3])
        el = pos if s.axis == 4 else np.full(len(pos), fixed[4])
        x = self.directions(az, el)
        keep = np.abs(x[:, 2]) > GRAZING_COS
        az, el, x = az[keep], el[keep], x[keep]
        if len(x) == 0:
            return {"az": az, "el": el, "x": x, "b": np.zeros(0), "s": np.zeros(0)}
        step = max(1, int(SMOOTH_STEP_DEG / (s.velocity_deg_s / s.rate_hz)))
        idx = np.unique(np.r_[np.arange(0, len(x), step), len(x) - 1])
        f = self.truth_brtf(x, idx)
        c = np.abs(x[:, 2])
        sigma = np.hypot(self.noise.floor_sr / c, self.noise.relative * f)
        b = f + sigma * self.rng.standard_normal(len(f))
        return {"az": az, "el": el, "x": x, "b": b, "s": sigma}

    def measure(self, plan: Plan) -> Look:
        for s in plan.sweeps:
            part = self.measure_sweep(s)
            part["k"] = np.full(len(part["b"]), self.n_sweeps)
            self.n_sweeps += 1
            self.parts.append(part)
        return self.look()

    def look(self) -> Look:
        cat = lambda key: np.concatenate([p[key] for p in self.parts])  # noqa: E731
        return Look(cat("az"), cat("el"), np.concatenate([p["x"] for p in self.parts]).reshape(-1, 3), cat("b"),
                    cat("s"), cat("k").astype(np.int64))


@dataclasses.dataclass
class LabRun:
    """A strategy's run on the virtual rig: its plans, their rig time and what they measured."""

    plans: list[Plan]
    rig_time_s: list[float]       # per plan (estimate_cost, with the positions carried over)
    points: list[int]             # samples measured after each plan
    strategy_cpu_s: float         # host CPU time the strategy spent deciding (plans after the first)
    look: Look
    inc: Incidence
    acquiring_s: float = 0.0      # of the rig time, the sweeps' own windows (the rest is moving)

    @property
    def total_rig_time_s(self) -> float:
        return float(sum(self.rig_time_s))


def incidence(theta_in_deg: float, phi_in_deg: float = 0.0) -> Incidence:
    rot, swv = axes_for_incidence(theta_in_deg, phi_in_deg)
    return Incidence(0, theta_in_deg, phi_in_deg, rot, swv)


def run_strategy(strategy: Strategy, sample, theta_in_deg: float, phi_in_deg: float = 0.0, seed: int = 0,
                 noise: NoiseModel = NoiseModel(), max_plans: int = 100, kinematics=None) -> LabRun:
    """Runs a strategy's plans on the virtual rig until it stops (or max_plans)."""
    kin = kinematics or eds_kinematics()
    inc = incidence(theta_in_deg, phi_in_deg)
    rig = VirtualRig(sample, inc, noise, seed)
    pos = start_positions_deg(kin)
    plans, times, points = [], [], []
    cpu = acquiring = 0.0
    gen = strategy.plans(inc)
    plan = next(gen)
    while plan is not None:
        validate(plan, kin)
        cost = estimate_cost(plan, kin, pos)
        times.append(cost.total_s)
        acquiring += cost.acquiring_s
        for s in plan.sweeps:
            pos.update(s.fixed)
            pos[s.axis] = s.end_deg + math.copysign(kin[s.axis].run_up_deg(s.velocity_deg_s),
                                                    s.end_deg - s.start_deg)
        plans.append(plan)
        look = rig.measure(plan)
        points.append(len(look.brtf))
        if len(plans) >= max_plans:
            break
        t0 = time.process_time()
        try:
            plan = gen.send(look)
        except StopIteration:
            plan = None
        cpu += time.process_time() - t0
    return LabRun(plans, times, points, cpu, rig.look(), inc, acquiring)


def make(name: str, params: dict) -> Strategy:
    if name not in _STRATEGIES:
        raise SystemExit(f"unknown strategy {name!r}; expected one of {sorted(_STRATEGIES)}")
    return _STRATEGIES[name](**params)


def _value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def main(argv=None) -> int:
    from bench.scoring import score_look

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sample", default="clear")
    p.add_argument("--theta-in", type=float, default=0.0)
    p.add_argument("--phi-in", type=float, default=0.0)
    p.add_argument("--strategy", default="refine")
    p.add_argument("--param", action="append", default=[], help="strategy parameter NAME=VALUE")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-brtf", action="store_true", help="skip the BRTF error (the test set's truth is slow once)")
    p.add_argument("--verbose", "-v", action="store_true", help="print every plan")
    p.add_argument("--trace", action="store_true", help="tau_dh after every plan (and the strategy's estimates)")
    a = p.parse_args(argv)
    params = dict(kv.split("=", 1) for kv in a.param)
    strategy = make(a.strategy, {k: _value(v) for k, v in params.items()})
    t0 = time.process_time()
    run = run_strategy(strategy, a.sample, a.theta_in, a.phi_in, a.seed)
    t_run = time.process_time() - t0
    history = getattr(strategy, "history", [[]])[-1] if getattr(strategy, "history", None) else []
    look = run.look
    for k, (plan, t, n) in enumerate(zip(run.plans, run.rig_time_s, run.points)):
        tags = sorted({s.tag.split(":", 1)[0] for s in plan.sweeps})
        extra = ""
        if a.trace:
            m = look.sweep < sum(len(p.sweeps) for p in run.plans[:k + 1])
            part = Look(look.azimuth_deg[m], look.elevation_deg[m], look.x_out[m], look.brtf[m], look.sigma[m],
                        look.sweep[m])
            sc = score_look(part, a.sample, a.theta_in, a.phi_in, brtf=False)
            extra = f"  cum {sum(run.rig_time_s[:k + 1]):7.1f} s  tau error {100 * sc.tau_rel_error:+8.3f} %"
            if k < len(history):
                h = history[k]
                extra += f"  (estimate: tau {100 * h['err_tau']:.3f} %, brtf {100 * h['err_brtf']:.2f} %)"
        print(f"plan {k}: {len(plan.sweeps):3d} sweeps, {t:7.1f} s rig, {n:7d} points so far  {' '.join(tags)}{extra}")
        if a.verbose:
            print(plan.describe())
    sc = score_look(run.look, a.sample, a.theta_in, a.phi_in, brtf=not a.no_brtf)
    print(f"{a.strategy} on {a.sample} at theta_in {a.theta_in:g}: rig {run.total_rig_time_s:.1f} s, "
          f"{len(run.look.brtf)} points, tau {sc.tau:.5f} (truth {sc.tau_true:.5f}, error {100 * sc.tau_rel_error:+.3f} %)"
          + (f", BRTF log-RMS {sc.brtf_log_rms:.4f}" if sc.brtf_log_rms is not None else "")
          + f"; lab CPU {t_run:.1f} s (strategy {run.strategy_cpu_s:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
