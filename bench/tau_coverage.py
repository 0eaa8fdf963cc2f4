"""Study 4, uncertainty that means what it says: over many seeds per sample, the share of
runs with |tau_dh - truth| <= 2 sigma (sigma the TauBudget's total).  Target: 93-97 %.

Each run is a whole measurement on the simulated rig through the host's own code
(gonio.measure, then gonio.reduce), with a fresh seed: new noise, offsets, true gains and
time constants of the stages, lamp drift, arc jumps and flicker.  The configuration,
chosen to be cheap enough for 100 seeds per sample on two cores (~15 s per run):

  incidence   theta_in 0 (phi_in 90 for the lamella, its slats across the beam)
  run         dark, reference beam (finder, 0.1-deg raster), lag passes, the sample,
              a closing reference (0.2-deg raster), all at 2000 samples/s
  plan        the project's strategy, refine, with its defaults (--plan uniform-peak for
              bench/uniform_peak.py: uniform sweeps 10 deg apart plus a 0.1-deg raster
              over -x_in, cheaper, but blind to a honeycomb's ring and a lamella's band
              between its sweeps: an error bar cannot cover light the plan never saw)

Per sample: the coverage with its binomial sigma, the pulls z = error / sigma (their
mean and rms: an honest budget has rms ~1), which budget term dominates, and the
coverage each term alone would give.  Runs go to two worker processes.

    python bench/tau_coverage.py [--seeds 100] [--samples lambert,clear] [--quick]
        -> bench/results/coverage.json, coverage.png
    python bench/tau_coverage.py --first-seed 30 --seeds 70 --merge
        seeds 30..99 added to the runs already in coverage.json (same plan and commit
        required: a result is one state of the code), then summarised together
"""
from __future__ import annotations

import argparse
import multiprocessing
import sys
import time

import numpy as np

from stamp import REPO, RESULTS, write_result

SAMPLES = ("lambert", "aerogel", "polymer", "clear", "honeycomb", "lamella")
PHI_IN = {"lamella": 90.0}
PLANS = ("refine", "uniform-peak")
# What the runs outside the band were traced to (2026-12-14, plan refine, 30 seeds): a
# statement of the diagnosis, with the runs that show it, reported beside the figures.
DIAGNOSIS = (
    "clear, honeycomb (a delta at theta_in 0) and lamella (a delta plus a band): ~1/3 of the seeds are "
    "off by 0.7-7 % with sigma ~4e-4 -- an arc jump of the lamp during the incidence (mean interval 300 s, "
    "the run lasts ~300 s) moves the beam's direction and profile between the passes that raster the "
    "peak, and the merged passes no longer describe one beam; clear seed 26: +1.57 %, the same seed "
    "with arc jumps off (arc_jump_interval_s=1e7): +0.06 % (1.5 sigma); keeping the settling-flagged "
    "samples (+0.04 %) or nominal gains (+0.00 %) changes nothing.  The closing reference sees the power "
    "(lamp_change 1e-4) but not a pointing change; the budget has no term for it -- a jump must be "
    "detected from the reference cell and the passes after it re-measured (left for the fault-survival "
    "work).  lambert and aerogel: 100 %, the budget conservative (pull rms 0.74 lambert); aerogel's pulls "
    "centre on -0.9: refine's discretisation bias (-0.08 % in the lab too) is as large as its sigma.  "
    "polymer 90 +- 5 %: pulls +1.2 mean, the same kind of bias.")
TERMS = ("sigma_statistical", "sigma_reference", "sigma_discretisation", "sigma_missing")


MEASURING_CODE = ("host", "sim", "firmware", "protocol")


def same_measurement_code(old_commit: str) -> bool:
    """Whether the code that measures and reduces is the same now as at old_commit
    (committed and unchanged since: the result's '+dirty' may only concern other files)."""
    import subprocess
    rev = old_commit.split("+")[0]
    git = lambda *a: subprocess.run(["git", *a], cwd=REPO, capture_output=True, text=True)  # noqa: E731
    between = git("diff", "--quiet", rev, "HEAD", "--", *MEASURING_CODE)
    now = git("diff", "--quiet", "HEAD", "--", *MEASURING_CODE)
    return between.returncode == 0 and now.returncode == 0


def one_run(job) -> dict:
    sample, seed, plan = job
    from simrun import measure_and_reduce
    from uniform_peak import UniformWithPeakRaster

    from gonio.scan.refine import Refine
    strategy = Refine() if plan == "refine" else UniformWithPeakRaster()
    try:
        return measure_and_reduce(sample, 0.0, PHI_IN.get(sample, 0.0), seed, strategy)
    except Exception as e:  # a failed run is a result too: it is counted and shown
        return {"sample": sample, "seed": seed, "failed": f"{type(e).__name__}: {e}"}


def summarise(runs) -> dict:
    ok = [r for r in runs if "failed" not in r]
    if not ok:
        return {"runs": len(runs), "failed": len(runs)}
    err = np.array([r["error"] for r in ok])
    sig = np.array([r["sigma"] for r in ok])
    z = err / sig
    covered = np.abs(err) <= 2 * sig
    p = float(covered.mean())
    terms = {k: np.array([r["budget"][k] for r in ok]) for k in TERMS}
    dominant = {k: int(np.sum(np.argmax(np.stack([terms[t] for t in TERMS]), axis=0) == i))
                for i, k in enumerate(TERMS)}
    return {
        "runs": len(runs), "failed": len(runs) - len(ok), "truth": ok[0]["truth"],
        "coverage_2sigma": p, "coverage_sigma": float(np.sqrt(p * (1 - p) / len(ok))),
        "coverage_1sigma": float(np.mean(np.abs(err) <= sig)),
        "pull_mean": float(z.mean()), "pull_rms": float(np.sqrt(np.mean(z * z))),
        "error_mean": float(err.mean()), "error_rms": float(np.sqrt(np.mean(err * err))),
        "sigma_median": float(np.median(sig)),
        "term_median": {k: float(np.median(v)) for k, v in terms.items()},
        "dominant_term_runs": dominant,
        "points_median": int(np.median([r["points"] for r in ok])),
        "rig_s_median": float(np.median([r["rig_s"] for r in ok])),
        "wall_s_median": float(np.median([r["measure_wall_s"] + r["reduce_wall_s"] for r in ok])),
    }


def plot(by_sample, summary, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = [s for s in by_sample if summary[s].get("coverage_2sigma") is not None]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4))
    x = np.arange(len(names))
    cov = [100 * summary[s]["coverage_2sigma"] for s in names]
    err = [100 * summary[s]["coverage_sigma"] for s in names]
    axes[0].bar(x, cov, yerr=err, capsize=4, color="C0")
    axes[0].axhspan(93, 97, color="C2", alpha=0.25, label="target 93-97 %")
    axes[0].set_xticks(x, names, rotation=20)
    axes[0].set_ylabel("runs with |tau - truth| <= 2 sigma (%)")
    axes[0].set_ylim(0, 105)
    axes[0].legend(fontsize=8, loc="lower left")
    axes[0].set_title("coverage of the 2-sigma interval")
    bins = np.linspace(-5, 5, 41)
    for k, s in enumerate(names):
        z = [r["error"] / r["sigma"] for r in by_sample[s] if "failed" not in r]
        axes[1].hist(np.clip(z, -5, 5), bins=bins, histtype="step", lw=1.5, color=f"C{k}", label=s)
    g = np.linspace(-5, 5, 200)
    n = max(len(v) for v in by_sample.values())
    axes[1].plot(g, n * (bins[1] - bins[0]) * np.exp(-g * g / 2) / np.sqrt(2 * np.pi), "k--", label="N(0, 1)")
    axes[1].set_xlabel("pull (tau - truth) / sigma, clipped at +-5")
    axes[1].set_ylabel("runs")
    axes[1].legend(fontsize=7)
    axes[1].set_title("pulls")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--samples", default=",".join(SAMPLES))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="10 seeds per sample")
    ap.add_argument("--plan", choices=PLANS, default="refine")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--merge", action="store_true",
                    help="add these runs to those in bench/results/coverage.json (same plan and code)")
    args = ap.parse_args(argv)
    seeds = 10 if args.quick else args.seeds
    samples = [s for s in args.samples.split(",") if s]
    by_sample = {s: [] for s in samples}
    wall_before = 0.0
    if args.merge:
        import json
        old = json.loads((RESULTS / "coverage.json").read_text())
        if old["plan"] != args.plan or old["quick"] or not same_measurement_code(old["commit"]):
            raise SystemExit(f"--merge: coverage.json is plan {old['plan']!r} at {old['commit']} "
                             f"(quick {old['quick']}); this is plan {args.plan!r} and the code that measures "
                             f"and reduces (host/, sim/, firmware/, protocol/) must be the same: run them all again")
        for s in samples:
            by_sample[s] = list(old["runs"].get(s, []))
        wall_before = float(old["wall_s"])
    have = {(s, r["seed"]) for s, v in by_sample.items() for r in v}
    jobs = [(s, k, args.plan) for s in samples for k in range(args.first_seed, args.first_seed + seeds)
            if (s, k) not in have]
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(args.workers) as pool:
        for i, r in enumerate(pool.imap_unordered(one_run, jobs)):
            by_sample[r["sample"]].append(r)
            if "failed" in r:
                print(f"[{i + 1}/{len(jobs)}] {r['sample']} seed {r['seed']}: FAILED {r['failed']}", flush=True)
            else:
                b = r["budget"]
                print(f"[{i + 1}/{len(jobs)}] {r['sample']:>9} seed {r['seed']:3d}: error {r['error']:+.2e} sigma "
                      f"{r['sigma']:.2e} (z {r['error'] / r['sigma']:+6.2f}; stat {b['sigma_statistical']:.0e} ref "
                      f"{b['sigma_reference']:.0e} disc {b['sigma_discretisation']:.0e} miss {b['sigma_missing']:.0e})",
                      flush=True)
    for s in by_sample:
        by_sample[s].sort(key=lambda r: r["seed"])
    summary = {s: summarise(v) for s, v in by_sample.items()}
    for s, v in summary.items():
        if v.get("coverage_2sigma") is not None:
            print(f"{s:>10}: coverage {100 * v['coverage_2sigma']:.0f} +- {100 * v['coverage_sigma']:.0f} % over "
                  f"{v['runs'] - v['failed']} runs; pulls mean {v['pull_mean']:+.2f} rms {v['pull_rms']:.2f}; "
                  f"error rms {v['error_rms']:.1e}, median sigma {v['sigma_median']:.1e}")
    png = RESULTS / "coverage.png"
    RESULTS.mkdir(parents=True, exist_ok=True)
    plot(by_sample, summary, png)
    in_band = {s: 0.93 <= v.get("coverage_2sigma", -1) <= 0.97 for s, v in summary.items()}
    out = write_result("coverage", {
        "title": "Uncertainty that means what it says: coverage of tau_dh +- 2 sigma",
        "target": "93-97 % of runs with |tau_dh - truth| <= 2 sigma, per sample",
        "target_met": bool(all(in_band.values())), "target_met_per_sample": in_band,
        "quick": bool(args.quick), "seeds": min(len(v) for v in by_sample.values()),
        "wall_s": wall_before + time.perf_counter() - t0,
        "configuration": "theta_in 0 (lamella phi_in 90); dark, reference, lag passes, closing reference at "
                         "2000 samples/s; plan " + ("refine (defaults)" if args.plan == "refine" else
                         "uniform 10 deg at 30 deg/s, 200 samples/s + 0.1-deg raster of +-1.5 deg over -x_in "
                         "at 5 deg/s, 2000 samples/s (bench/uniform_peak.py)"), "plan": args.plan,
        "cause": DIAGNOSIS if args.plan == "refine" and not args.quick else "",
        "summary": summary, "runs": by_sample, "plot": png.name})
    print(f"wrote {out.relative_to(REPO)} and {png.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
