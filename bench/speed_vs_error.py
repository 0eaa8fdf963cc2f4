"""Study 3, speed against error: for each built-in sample and each strategy, rig time,
points, |tau_dh error| against the exact truth, BRTF error against the instrument-averaged
truth (RMS of log ratio where the truth is above 1 % of its maximum; bench/scoring.py)
and host CPU time; error against rig time, log-log, one curve per strategy.

Two rigs:
  lab    every (sample, strategy) pair on the strategy lab (bench/strategy_lab.py): the
         strategy's own plans, costed in rig time by gonio.scan.plan.estimate_cost (within
         3 % of the simulated rig, tests/host/test_plan_cost.py), measured on the
         simulator's instrument-averaged truth with the rig's noise, scored by the
         reduction's own integration.  The refine strategy's curve is its state after
         every pass (what it would have given had it stopped there).
  rig    a subset measured end to end on the simulated rig (gonio.measure through the
         firmware, dark, reference, lamp drift, gain switching, lag; gonio.reduce): the
         check that the lab's ranking holds on the real code path.  Its rig time is the
         incidence's sweeps only, as the lab's (the run's dark and reference add the same
         ~100 s to every strategy).

Targets:
  T1 on honeycomb and clear, refine reaches |tau_dh error| <= 1 % in at most a fifth of
     the rig time uniform scanning needs for the same error;
  T2 on lambert and aerogel refine is never more than 10 % slower than uniform at equal
     error;
  T3 aerogel at theta_in 30 reaches |tau_dh error| <= 0.5 % in at most 60 s of rig time.

    python -m bench.speed_vs_error [--quick] [--no-rig]
        -> bench/results/speed_vs_error.json, speed_vs_error.png
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import math
import sys
import time

from bench.scoring import score_look
from bench.stamp import RESULTS, write_result
from bench.strategy_lab import make, run_strategy

from gonio.scan.strategy import Look

CASES = [("lambert", 0.0), ("aerogel", 0.0), ("aerogel", 30.0), ("aerogel", 60.0), ("polymer", 0.0),
         ("clear", 0.0), ("honeycomb", 30.0), ("lamella", 30.0)]
# the 1995 scheme with one level of fine strips: its second level (fine-fine, 4 strips per gap
# again) spends 10,800 s of rig time and 5e6 points on a broad aerogel lobe
STRATEGIES = [
    ("uniform 10", "uniform", {"spacing_deg": 10.0}),
    ("uniform 5", "uniform", {"spacing_deg": 5.0}),
    ("uniform 2", "uniform", {"spacing_deg": 2.0}),
    ("adaptive 5 %", "adaptive", {"threshold": 0.05, "depth": 1, "rate_hz": 500}),
    ("adaptive 1 %", "adaptive", {"threshold": 0.01, "depth": 1, "rate_hz": 500}),
    ("refine", "refine", {}),
    ("features", "features", {}),
]
# where uniform at 2 deg is still far from 1 %, finer grids find the rig time it needs
FINE_UNIFORM = {"clear": [1.0, 0.5], "honeycomb": [1.0, 0.5]}
# T3 asks for speed on a smooth lobe: the coarsest grid uniform allows, swept at the axes' top speed
FAST_UNIFORM = {("aerogel", 30.0): [("uniform 30 fast", "uniform", {"spacing_deg": 30.0, "velocity_deg_s": 30.0})]}
RIG_SUBSET = [("clear", 0.0, "refine"), ("clear", 0.0, "uniform 5"), ("aerogel", 30.0, "refine"),
              ("aerogel", 30.0, "uniform 10"), ("lambert", 0.0, "refine"), ("lambert", 0.0, "uniform 10")]


def partial_look(look: Look, n_sweeps: int) -> Look:
    m = look.sweep < n_sweeps
    return Look(look.azimuth_deg[m], look.elevation_deg[m], look.x_out[m], look.brtf[m], look.sigma[m], look.sweep[m])


def lab_row(sample, theta_in, label, name, params, brtf=True) -> dict:
    strategy = make(name, dict(params))
    t0 = time.process_time()
    run = run_strategy(strategy, sample, theta_in)
    t_plans = time.process_time() - t0
    t1 = time.process_time()
    sc = score_look(run.look, sample, theta_in, brtf=False)
    t_reduce = time.process_time() - t1     # merging and both integrations of the points
    if brtf:
        sc = score_look(run.look, sample, theta_in, brtf=True)
    trace = []
    # the strategy's own estimate of tau's error after each plan (refine keeps them: history[k]
    # is what it concluded from the data of plans 0..k)
    history = strategy.history[-1] if getattr(strategy, "history", None) else []
    if len(run.plans) > 1:
        done = 0
        for k, plan in enumerate(run.plans):
            done += len(plan.sweeps)
            s = score_look(partial_look(run.look, done), sample, theta_in, brtf=False)
            point = {"rig_s": float(sum(run.rig_time_s[:k + 1])), "tau_error_rel": s.tau_rel_error}
            if k < len(history):
                point["tau_error_estimate"] = float(history[k]["err_tau"])
            trace.append(point)
    return {"rig": "lab", "sample": sample, "theta_in_deg": theta_in, "strategy": label, "name": name,
            "params": params, "rig_s": run.total_rig_time_s, "acquiring_s": run.acquiring_s,
            "points": int(len(run.look.brtf)),
            "plans": len(run.plans), "tau": sc.tau, "tau_true": sc.tau_true, "tau_error_rel": sc.tau_rel_error,
            "sigma_rel": (sc.budget.sigma / sc.tau_true) if sc.budget is not None else None,
            "brtf_log_rms": sc.brtf_log_rms, "brtf_unscored_share": sc.brtf_unscored_share,
            "cpu_s": run.strategy_cpu_s + t_reduce, "strategy_cpu_s": run.strategy_cpu_s,
            "lab_cpu_s": t_plans, "trace": trace}


def rig_row(sample, theta_in, label, name, params) -> dict:
    from bench.simrun import measure_and_reduce
    strategy = make(name, dict(params))
    t0 = time.process_time()
    r = measure_and_reduce(sample, theta_in, 0.0, 1, strategy)
    return {"rig": "rig", "sample": sample, "theta_in_deg": theta_in, "strategy": label, "name": name,
            "params": params, "rig_s": r["incidence_rig_s"], "run_rig_s": r["rig_s"], "points": r["points"],
            "tau": r["tau"], "tau_true": r["truth"], "tau_error_rel": r["error"] / r["truth"],
            "sigma_rel": r["sigma"] / r["truth"], "brtf_log_rms": None,
            "cpu_s": time.process_time() - t0, "wall_s": r["measure_wall_s"] + r["reduce_wall_s"]}


def rig_time_to(rows, error: float) -> tuple[float | None, float]:
    """The least rig time among rows with |tau error| <= error (None if none), and the
    largest rig time tried (the lower bound when none reached it)."""
    ok = [r["rig_s"] for r in rows if abs(r["tau_error_rel"]) <= error]
    return (min(ok) if ok else None), max(r["rig_s"] for r in rows)


def first_reached(row, error: float) -> float | None:
    """Refine's rig time when its error first fell to `error` and stayed there."""
    pts = row["trace"] or [{"rig_s": row["rig_s"], "tau_error_rel": row["tau_error_rel"]}]
    t = None
    for p in pts:
        if abs(p["tau_error_rel"]) <= error:
            t = p["rig_s"] if t is None else t
        else:
            t = None
    return t


def targets(rows) -> dict:
    lab = [r for r in rows if r["rig"] == "lab"]

    def pick(sample, theta, strategy_prefix):
        return [r for r in lab if r["sample"] == sample and r["theta_in_deg"] == theta
                and r["strategy"].startswith(strategy_prefix)]

    out = {}
    # T1
    parts, met = [], True
    for sample, theta in (("clear", 0.0), ("honeycomb", 30.0)):
        ref = pick(sample, theta, "refine")
        uni = pick(sample, theta, "uniform")
        if not ref or not uni:
            continue
        t_r = ref[0]["rig_s"] if abs(ref[0]["tau_error_rel"]) <= 0.01 else None
        t_u, t_max = rig_time_to(uni, 0.01)
        if t_r is None:
            met = False
            parts.append(f"{sample}: refine ends at {100 * abs(ref[0]['tau_error_rel']):.2f} % (> 1 %)")
        else:
            first = first_reached(ref[0], 0.01)
            when = f" (within 1 % from {first:.0f} s on)" if first is not None and first < t_r else ""
            if t_u is None:
                parts.append(f"{sample}: refine {t_r:.0f} s{when}; uniform not within 1 % up to {t_max:.0f} s "
                             f"(ratio < {t_r / t_max:.2f})")
                met &= t_r <= 0.2 * t_max
            else:
                parts.append(f"{sample}: refine {t_r:.0f} s{when}, uniform {t_u:.0f} s (ratio {t_r / t_u:.2f})")
                met &= t_r <= 0.2 * t_u
    out["T1 refine <= 1/5 of uniform's rig time to 1 % on clear and honeycomb"] = {
        "met": bool(met and parts), "measured": "; ".join(parts),
        "cause": "" if met else _t1_cause(pick("honeycomb", 30.0, "refine"), pick("honeycomb", 30.0, "uniform"))}
    # T2
    parts, met = [], True
    for sample, theta in (("lambert", 0.0), ("aerogel", 0.0), ("aerogel", 30.0), ("aerogel", 60.0)):
        ref, uni = pick(sample, theta, "refine"), pick(sample, theta, "uniform")
        if not ref or not uni:
            continue
        e = abs(ref[0]["tau_error_rel"])
        t_u, t_max = rig_time_to(uni, e)
        t_r = ref[0]["rig_s"]
        if t_u is None:
            parts.append(f"{sample} {theta:g}: refine {t_r:.0f} s at {100 * e:.3f} %, uniform not as good "
                         f"up to {t_max:.0f} s")
            met &= t_r <= 1.1 * t_max
        else:
            parts.append(f"{sample} {theta:g}: refine {t_r:.0f} s at {100 * e:.3f} %, uniform {t_u:.0f} s "
                         f"(ratio {t_r / t_u:.2f})")
            met &= t_r <= 1.1 * t_u
    firsts = []
    for sample, theta in (("aerogel", 0.0), ("aerogel", 30.0), ("aerogel", 60.0)):
        ref = pick(sample, theta, "refine")
        if ref and ref[0].get("trace"):
            t0 = ref[0]["trace"][0]
            firsts.append(f"{sample} {theta:g} {t0['rig_s']:.0f} s at {100 * abs(t0['tau_error_rel']):.3f} %")
    out["T2 refine at most 10 % slower than uniform at equal error on lambert and aerogel"] = {
        "met": bool(met and parts), "measured": "; ".join(parts), "cause": "" if met else (
            "refine's stopping rule: its error model (second differences across neighbouring lines) is the "
            "trapezoid's, while tau's value is the trapezoid corrected by the P2 rule, "
            "which makes a 10-deg uniform grid good to ~0.005 % on aerogel; refine's first pass is already close ("
            + "; ".join(firsts) + ") and it refines on to its 0.3 % model target.  A stopping rule on what the "
            "P2 correction leaves (the change of curvature across a gap; branch refine-p2-stop, "
            "notes/README-p2-stop.md) stops it after one or two passes (lab: aerogel 0 144 s at 0.068 %, "
            "30 177 s at 0.049 %, 60 194 s at 0.027 %, ratios 0.70, 0.80, 0.21: T2 met), but on the rig "
            "polymer's tau then comes out 0.05 % high in 3 of 4 seeds against discretisation sigmas |Q - T| of "
            "2e-5..6e-5 (z up to +16): the rule may only trust the P2 value where the reduction estimates that "
            "value's own error (the same rule on every other line, reduce/line_halves.py), and it must land "
            "with the coverage study measured again (a --keep-raw run, ~2.5 h on two cores)")}
    # T3
    ref = pick("aerogel", 30.0, "refine")
    any_ok = [r for r in lab if r["sample"] == "aerogel" and r["theta_in_deg"] == 30.0
              and abs(r["tau_error_rel"]) <= 0.005]
    if ref:
        r = ref[0]
        best = min(any_ok, key=lambda x: x["rig_s"], default=None)
        met = abs(r["tau_error_rel"]) <= 0.005 and r["rig_s"] <= 60.0
        measured = f"refine {r['rig_s']:.0f} s at {100 * abs(r['tau_error_rel']):.2f} %"
        if best is not None:
            measured += (f"; fastest within 0.5 %: {best['strategy']} {best['rig_s']:.0f} s at "
                         f"{100 * abs(best['tau_error_rel']):.3f} %")
        out["T3 aerogel theta_in 30 within 0.5 % in <= 60 s of rig time"] = {
            "met": bool(met), "measured": measured, "cause": "" if met else _t3_cause(r, best)}
    return out


def _t1_cause(refine_rows, uniform_rows) -> str:
    """Why refine spends more than it needs on a thin ring: its estimate against its error, pass by pass."""
    text = ("refine's stopping rule: its error model (second differences across neighbouring lines) "
            "overstates the error of a thin ring, so it refines on to its 0.3 % target long after the ring is "
            "integrated")
    row = refine_rows[0] if refine_rows else {}
    pts = [p for p in row.get("trace", []) if "tau_error_estimate" in p]
    settled = first_reached(row, 0.01) if row else None
    if pts and settled is not None:
        at = next(p for p in pts if p["rig_s"] == settled)
        last = pts[-1]
        t_u, _ = rig_time_to(uniform_rows, 0.01) if uniform_rows else (None, None)
        text += (f" (honeycomb 30: from {settled:.0f} s on, where it stays within 1 %, its estimate was "
                 f"{100 * at['tau_error_estimate']:.2f} % against an error of {100 * abs(at['tau_error_rel']):.2f} %; "
                 f"after its last pass, at {last['rig_s']:.0f} s, {100 * last['tau_error_estimate']:.2f} % against "
                 f"{100 * abs(last['tau_error_rel']):.3f} %)")
        if t_u:
            text += (f"; stopped at {settled:.0f} s it would take {settled / t_u:.2f} of uniform's time: even a "
                     f"perfect stopping rule would miss a fifth, because its early passes find the ring piece by "
                     f"piece (errors of up to {100 * max(abs(p['tau_error_rel']) for p in pts):.0f} % on the way)")
    return text


def _t3_cause(refine, best) -> str:
    """Why no plan is within 0.5 % in 60 s: the rig time of the fastest one that is within, taken apart."""
    from gonio.driver.kinematics import eds_kinematics
    az = eds_kinematics()[3]
    seam = az.move_time_s(330.0, az.profile_velocity_deg_s)
    first = refine["trace"][0]["rig_s"] if refine.get("trace") else refine["rig_s"]
    text = (f"refine's first pass (the 15-deg pre-scan and the plane-of-incidence line) takes {first:.0f} s, and it "
            "refines on (see T2).  ")
    if best is not None and best.get("acquiring_s"):
        moving = best["rig_s"] - best["acquiring_s"]
        no_seam = best["rig_s"] - seam + az.move_time_s(best["params"].get("spacing_deg", 30.0))
        text += (f"Accuracy is not what limits a fast plan: with tau's P2 correction the coarsest grid uniform "
                 f"allows is good to {100 * abs(best['tau_error_rel']):.3f} % ({best['strategy']}: "
                 f"{best['params']}); its {best['rig_s']:.0f} s are {best['acquiring_s']:.0f} s of sweeping and "
                 f"{moving:.0f} s of moving (every axis positions at once, at its top speed: 0x6081 = 0x607F), of "
                 f"which {seam:.0f} s cross the detector's azimuth seam once (about 330 deg at "
                 f"{az.profile_velocity_deg_s:.0f} deg/s: axis 3's limits of +-185 deg put the seam at the "
                 f"straight-through direction, inside every transmission hemisphere) and the rest are the steps "
                 f"between sweeps, the sample's turn to its incidence, the run-outs and each sweep's set-up.  "
                 f"With the seam out of the hemisphere (limits 0..360 deg: the seam at the lamp, where the "
                 f"detector cannot look anyway) the crossing would be a plain step ({no_seam:.0f} s in all).  Not "
                 f"done here: it changes the axis limits in the EDS, the simulator's limit switches and the host's "
                 f"detector-space convention (scan/detector_space.py), and every raw file of the coverage study "
                 f"would have to be measured again")
    return text


def plot(rows, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    cases = list(dict.fromkeys((r["sample"], r["theta_in_deg"]) for r in rows if r["rig"] == "lab"))
    ncol = 4
    nrow = math.ceil(len(cases) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.4 * nrow), squeeze=False)
    floor = 1e-5
    for ax, (sample, theta) in zip(axes.ravel(), cases):
        sel = [r for r in rows if r["sample"] == sample and r["theta_in_deg"] == theta]
        for fam, color, marker in (("uniform", "C0", "o"), ("adaptive", "C1", "s"), ("refine", "C2", "^")):
            pts = sorted((r for r in sel if r["rig"] == "lab" and r["name"] == fam), key=lambda r: r["rig_s"])
            if fam == "refine" and pts and pts[0]["trace"]:
                tr = pts[0]["trace"]
                ax.plot([p["rig_s"] for p in tr], [max(abs(p["tau_error_rel"]), floor) for p in tr], "-",
                        color=color, alpha=0.4, lw=1)
            if pts:
                ax.plot([r["rig_s"] for r in pts], [max(abs(r["tau_error_rel"]), floor) for r in pts],
                        marker=marker, color=color, label=fam)
            real = [r for r in sel if r["rig"] == "rig" and r["name"] == fam]
            if real:
                ax.plot([r["rig_s"] for r in real], [max(abs(r["tau_error_rel"]), floor) for r in real],
                        marker=marker, color=color, mfc="none", ms=11, ls="none")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.axhline(0.01, color="grey", lw=0.6, ls=":")
        ax.set_title(f"{sample}, theta_in {theta:g}", fontsize=9)
        ax.set_xlabel("rig time (s)", fontsize=8)
        ax.set_ylabel("|tau_dh error| (relative)", fontsize=8)
        ax.tick_params(labelsize=7)
    axes.ravel()[0].legend(fontsize=7, title="filled: lab, open: rig", title_fontsize=7)
    for ax in axes.ravel()[len(cases):]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two samples, no BRTF score, one rig run")
    ap.add_argument("--no-rig", action="store_true", help="lab only")
    ap.add_argument("--rig-only", action="store_true",
                    help="keep the lab rows of bench/results/speed_vs_error.json, measure the rig subset again")
    ap.add_argument("--from-json", action="store_true",
                    help="recompute the targets and the plot from bench/results/speed_vs_error.json")
    args = ap.parse_args(argv)
    if args.from_json:
        import json
        old = json.loads((RESULTS / "speed_vs_error.json").read_text())
        tg = targets(old["rows"])
        plot(old["rows"], RESULTS / "speed_vs_error.png")
        keep = {k: v for k, v in old.items() if k not in ("study", "date", "commit", "machine")}
        write_result("speed_vs_error", keep | {"targets": tg, "target_met": all(v["met"] for v in tg.values())})
        for k, v in tg.items():
            print(f"{'MET' if v['met'] else 'NOT MET'}: {k}: {v['measured']}")
        return 0
    cases = [("aerogel", 30.0), ("clear", 0.0)] if args.quick else CASES
    rows = []
    if args.rig_only:
        import json
        rows = [r for r in json.loads((RESULTS / "speed_vs_error.json").read_text())["rows"] if r["rig"] == "lab"]
        cases = []
    for sample, theta in cases:
        plans = list(STRATEGIES) + [(f"uniform {s:g}", "uniform", {"spacing_deg": s})
                                    for s in ([] if args.quick else FINE_UNIFORM.get(sample, []))]
        plans += FAST_UNIFORM.get((sample, theta), [])
        for label, name, params in plans:
            r = lab_row(sample, theta, label, name, params, brtf=not args.quick)
            rows.append(r)
            b = f", BRTF log-RMS {r['brtf_log_rms']:.3f}" if r["brtf_log_rms"] is not None else ""
            print(f"lab {sample:>9} {theta:4g}  {label:<13} rig {r['rig_s']:7.1f} s {r['points']:8d} pts  "
                  f"tau error {100 * r['tau_error_rel']:+8.3f} %{b}  cpu {r['cpu_s']:.1f} s", flush=True)
    if not args.no_rig:
        subset = RIG_SUBSET[:1] if args.quick else RIG_SUBSET
        by_label = {label: (name, params) for label, name, params in STRATEGIES}
        for sample, theta, label in subset:
            name, params = by_label[label]
            r = rig_row(sample, theta, label, name, params)
            rows.append(r)
            print(f"rig {sample:>9} {theta:4g}  {label:<13} rig {r['rig_s']:7.1f} s {r['points']:8d} pts  "
                  f"tau error {100 * r['tau_error_rel']:+8.3f} % (sigma {100 * r['sigma_rel']:.3f} %)  "
                  f"wall {r['wall_s']:.0f} s", flush=True)
    tg = targets(rows)
    for k, v in tg.items():
        print(f"{'MET' if v['met'] else 'NOT MET'}: {k}: {v['measured']}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    plot(rows, RESULTS / "speed_vs_error.png")
    out = write_result("speed_vs_error", {
        "title": "Speed against error: rig time, points and tau_dh / BRTF error per sample and strategy",
        "target": "; ".join(tg), "target_met": bool(tg) and all(v["met"] for v in tg.values()),
        "targets": tg, "quick": args.quick, "rows": rows,
        "notes": "lab rows: the strategy lab (instrument truth + noise, rig time by estimate_cost); rig rows: "
                 "end to end on the simulated rig, rig time of the incidence's sweeps"})
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
