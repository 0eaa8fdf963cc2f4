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

Per sample: the coverage with its binomial sigma, the two-sided binomial p of the count
if the sigmas were calibrated (95.45 % coverage: with 100 runs a count outside 93-97
happens to an honest budget about one time in four, so p says which misses mean
something), the pulls z = error / sigma (their
mean and rms: an honest budget has rms ~1), which budget term dominates, and the
coverage each term alone would give.  Runs go to two worker processes.

    python -m bench.tau_coverage [--seeds 100] [--samples lambert,clear] [--quick]
        -> bench/results/coverage.json, coverage.png
    python -m bench.tau_coverage --keep-raw DIR --measure-only   then   --from-raw DIR
        measure once and keep the raw files (an interrupted run resumes where it
        stopped), then reduce them, again after every change of the reduction alone
    python -m bench.tau_coverage --first-seed 30 --seeds 70 --merge
        seeds 30..99 added to the runs already in coverage.json (same plan and commit
        required: a result is one state of the code), then summarised together
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import json
import multiprocessing
import pathlib
import subprocess
import sys
import time

import numpy as np
from scipy.stats import binomtest

from bench.stamp import REPO, RESULTS, write_result

SAMPLES = ("lambert", "aerogel", "polymer", "clear", "honeycomb", "lamella")
PHI_IN = {"lamella": 90.0}
PLANS = ("refine", "uniform-peak")
# What the runs outside the band were traced to (plan refine, 100 seeds): a statement of
# the diagnosis, with the runs that show it, reported beside the figures.  The result's
# date and commits (raw_files_commit, commit) say which runs and which code it is about.
DIAGNOSIS = (
    "100 seeds.  The discretisation sigma is the P2 value's own error from the same rule on every other line "
    "(reduce/line_halves.py, sphere.halving_sigma: max |half - whole| / 3, the error falling as h^2), where "
    "the halves' trapezoid rules moved by at least half of the 3 |Q - T| the correction predicts "
    "(halving_reach; runs: lambert 84, aerogel 100, polymer 99, clear 28, honeycomb 28, lamella 28), else the "
    "larger of the halves' full spread and |Q - T| (an unverified order, a factor of safety of 3 as in "
    "Roache's GCI).  Against |Q - T| everywhere (lambert 99, aerogel 100, polymer 99, clear 98, honeycomb 80, "
    "lamella 69 %): aerogel's median discretisation sigma 4.1e-4 -> 7.7e-5 (pull rms 0.22 -> 0.65), "
    "polymer's 2.4e-4 -> 2.2e-4, lamella's 1.3e-5 -> 1.2e-4 (pull rms 16 -> 2.8); reduction time +2 % "
    "(median 8.5 s a run).  "
    "Coverage: lambert 99, aerogel 99, polymer 100, clear 98, honeycomb 80, lamella 86 %; binomial p at 95.45 %: "
    "0.09, 0.09, 0.015, 0.33, 2e-8, 2e-4: lambert's, aerogel's and clear's misses of the band are within what "
    "100 honest runs give; polymer over-covers (its halves differ by up to 1e-3: a lobe not yet in the "
    "asymptotic range at refine's spacing, conservatively taken); the rule for an unverified order was chosen "
    "after looking at these lamella runs, so fresh seeds (100-199, a new --keep-raw run) are its honest check.  "
    "What is left: honeycomb and lamella under-cover for the lamp's pointing.  An arc jump tilts the beam "
    "(0.01 deg rms per axis per jump), the sample is lit off the nominal incidence, and their tau_dh changes "
    "fast with theta_in (honeycomb: a cusp at normal incidence, -0.0084 per deg; lamella +0.0189 per deg).  "
    "Checked against the simulator's true incidence (at_true_incidence, the lamp state the incidence was "
    "measured in): honeycomb's runs in one lamp state are 37 of 50 within 2 sigma of the nominal truth and 50 "
    "of 50 of the truth at the tilt the lamp gave (95 % overall), lamella's 35 and 37 of 39 (89 % overall); "
    "the misses left are runs whose incidence spans an arc jump (honeycomb 7: 2e-4..1e-3 against sigmas "
    "~2.1e-4; lamella 10: 2.6e-4..8.5e-4 against ~2.3e-4), measured in two beams.  The host cannot see the "
    "tilt: the reference raster's beam centre moves with it and with the parallax of the beam's lateral "
    "shift (0.3 mm per jump at 1 m: 0.017 deg) alike, so taking the detector's zero from the rig and turning "
    "the sample by the rest of the beam centre would trade the tilt for the parallax.  The budget carries "
    "sigma_pointing = |d tau / d theta_in| x the rig's pointing spread (reduce/pointing.py) where a run has "
    "neighbouring incidences; this configuration has one incidence, so the term is None here.  The fix that "
    "removes it: a beam-angle monitor on the reference branch (a lens and a quadrant diode in its focal "
    "plane: it sees the tilt and not the shift; docs/hardware.md).  Lambert's -3e-5 bias of tau (pull mean "
    "-0.38; +12 ppm mean gain error over seeds 0-19) is unexplained.  "
    "Which term makes the smooth samples over-covered (seeds 200-205, measured after these and reduced "
    "with the same rule fed the simulator's exact instrument BRTF at each run's own directions): the "
    "discretisation term.  Aerogel's P2 value is 1.2e-5..1.3e-5 off where sigma_discretisation says 7.7e-5 "
    "(6x), polymer's 7e-5..1e-4 against 2.2e-4..4e-4 (2-5x): between h and 2h the P2 value's error falls "
    "nearer h^4 than h^2 at refine's spacings, so max |half - whole| / 3 overstates it; in the runs whose "
    "rasters agree, where it dominates, aerogel's pulls have rms 0.35 and polymer's 0.42.  The lamp term "
    "is about right (runs whose rasters disagree: pull rms lambert 0.75, aerogel 0.81, polymer 0.72, clear "
    "1.18).  A third level of lines (4h) did not give a sound order on refine's uneven lines (aerogel seed "
    "200: D2/D1 2.1 and 8.0), so the term is unchanged.  The pointing is not observable from the opening "
    "and closing rasters: over 400 seeds of the simulated lamp the best linear estimate of the tilt from "
    "the beam centre leaves 0.85 of its rms (0.0102 of 0.0119 deg per axis; of a change between two "
    "rasters 0.86), the lateral shift's parallax being as large and independent; the angle monitor is "
    "not built")
NOMINAL_2SIGMA = 0.9545   # P(|z| <= 2) of a normal pull
TERMS = ("sigma_statistical", "sigma_reference", "sigma_discretisation", "sigma_missing")


MEASURING_CODE = ("host", "sim", "firmware", "protocol")
# what makes a raw file (the reduction, host/gonio/reduce and sphere, may differ from it).
# The strategies also look at the data while they measure (reduce.pipeline.quick_look,
# the live calibration, reduce.reference's beam centre and extent): a change there that
# alters what they see needs a new --keep-raw run too; this list cannot tell, so say so
# in the commit that changes them.
ACQUIRING_CODE = ("host/gonio/measure.py", "host/gonio/scan", "host/gonio/execute", "host/gonio/driver",
                  "host/gonio/storage/raw.py", "sim", "firmware", "protocol")


def _git(*a):
    return subprocess.run(["git", *a], cwd=REPO, capture_output=True, text=True)


def commit_now() -> str:
    rev = _git("rev-parse", "--short=12", "HEAD").stdout.strip()
    return rev + ("+dirty" if _git("diff", "--quiet", "HEAD").returncode else "")


def same_measurement_code(old_commit: str, paths=MEASURING_CODE) -> bool:
    """Whether the code under `paths` is the same now as at old_commit (committed and
    unchanged since: the result's '+dirty' may only concern other files)."""
    rev = old_commit.split("+")[0]
    between = _git("diff", "--quiet", rev, "HEAD", "--", *paths)
    now = _git("diff", "--quiet", "HEAD", "--", *paths)
    return between.returncode == 0 and now.returncode == 0


def raw_path(raw_dir, sample: str, seed: int):
    return None if raw_dir is None else str(pathlib.Path(raw_dir) / f"{sample}-{seed:03d}.h5")


def true_incidence(path, sample: str, seed: int) -> dict:
    """What the simulator knows and the host cannot: the lamp states (arc-jump epochs)
    during the incidence's sweeps, the true incidence the first of them gives (an arc
    jump tilts the beam, lamp.py), and the truth there.  A diagnosis of the budget, not
    part of it: the beam centre the host sees is that tilt plus the parallax of the
    beam's lateral shift (0.3 mm per jump at 1 m: 0.017 deg), which one detector
    distance cannot tell apart.  The coverage runs are at theta_in 0 with the sample
    axes at zero and the simulator's default lamp, where the sample frame's x and y are
    the beam's cross-section axes (lab Y, Z) and the tilt (o_Y, o_Z) rad puts the
    source at theta atan |o|, phi atan2(o_Z, o_Y)."""
    import math
    from gonio.storage.raw import RawRun
    from gonio_sim import truth
    from gonio_sim.lamp import Lamp
    with RawRun(path) as run:
        group = run.incidences()[0]
        if float(run.f[group].attrs["theta_in_deg"]) != 0.0:
            raise ValueError(f"{path}: true_incidence is written for theta_in 0 (the coverage configuration)")
        times = [json.loads(g.attrs["rig_time_s"]) for g in run.sweeps(group)]
    lamp = Lamp(seed)
    first, last = lamp.epoch(int(min(t[0] for t in times) * 1e6)), lamp.epoch(int(max(t[1] for t in times) * 1e6))
    o = lamp.state(first).source_offset_rad
    theta, phi = math.degrees(math.atan(math.hypot(*o))), math.degrees(math.atan2(o[1], o[0])) % 360.0
    return {"lamp_states": last - first + 1, "theta_in_deg": theta, "phi_in_deg": phi,
            "truth": truth.tau_dh(sample, theta, phi)}


def one_run(job) -> dict:
    sample, seed, plan, raw_dir, from_raw, measure_only = job
    from bench.simrun import measure_and_reduce, reduce_and_score
    from bench.uniform_peak import UniformWithPeakRaster

    from gonio.scan.refine import Refine
    strategy = Refine() if plan == "refine" else UniformWithPeakRaster()
    try:
        path = raw_path(raw_dir, sample, seed)
        if from_raw:
            r = reduce_and_score(path, json.loads(pathlib.Path(path + ".json").read_text()))
            return r | {"true_incidence": true_incidence(path, sample, seed)}
        if path is not None:
            side = pathlib.Path(path + ".json")
            if side.exists():           # kept by an earlier, interrupted --keep-raw run
                return json.loads(side.read_text()) | {"measured_only": True}
            pathlib.Path(path).unlink(missing_ok=True)      # a run cut off while it measured
        return measure_and_reduce(sample, 0.0, PHI_IN.get(sample, 0.0), seed, strategy, keep=path,
                                  reduce=not measure_only)
    except Exception as e:  # a failed run is a result too: it is counted and shown
        return {"sample": sample, "seed": seed, "failed": f"{type(e).__name__}: {e}"}


def summarise(runs) -> dict:
    from gonio.sphere.integrate import MIN_HALVING_REACH   # the halves' spread is used from this reach on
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
        # how often calibrated sigmas (2-sigma coverage 95.45 %) would give a count this far off
        "binomial_p": float(binomtest(int(covered.sum()), len(ok), NOMINAL_2SIGMA).pvalue),
        "pull_mean": float(z.mean()), "pull_rms": float(np.sqrt(np.mean(z * z))),
        "error_mean": float(err.mean()), "error_rms": float(np.sqrt(np.mean(err * err))),
        "sigma_median": float(np.median(sig)),
        "term_median": {k: float(np.median(v)) for k, v in terms.items()},
        "dominant_term_runs": dominant,
        **_at_true_incidence(ok),
        # how many runs' discretisation sigma came from the halves (gonio.reduce.line_halves)
        "halving_used_runs": int(sum((r["budget"].get("halving_reach") or 0.0) >= MIN_HALVING_REACH for r in ok)),
        "points_median": int(np.median([r["points"] for r in ok])),
        "rig_s_median": float(np.median([r["rig_s"] for r in ok])),
        "wall_s_median": float(np.median([r["measure_wall_s"] + r["reduce_wall_s"] for r in ok])),
    }


def _at_true_incidence(ok) -> dict:
    """Coverage against the truth at the incidence the lamp's tilt gave (true_incidence),
    for all runs and for those measured in one lamp state; {} where not known."""
    known = [r for r in ok if r.get("true_incidence")]
    if len(known) < len(ok):
        return {}
    def covered(rs, truth_of):
        return int(sum(abs(r["tau"] - truth_of(r)) <= 2 * r["sigma"] for r in rs))
    one = [r for r in known if r["true_incidence"]["lamp_states"] == 1]
    at_true = lambda r: r["true_incidence"]["truth"]  # noqa: E731
    return {"at_true_incidence": {
        "coverage_2sigma": covered(known, at_true) / len(known),
        "one_lamp_state_runs": len(one),
        "one_lamp_state_covered_nominal": covered(one, lambda r: r["truth"]),
        "one_lamp_state_covered_true": covered(one, at_true),
        "tilt_deg_median": float(np.median([r["true_incidence"]["theta_in_deg"] for r in known]))}}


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


CHECKPOINT = 60


def write(args, by_sample: dict, wall_s: float, partial: bool):
    """Summarises the runs so far and writes coverage.json and its plot."""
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
        "quick": bool(args.quick), "raw_files_commit": args.raw_commit, "seeds": min(len(v) for v in by_sample.values()),
        "wall_s": wall_s, "partial": partial,
        "configuration": "theta_in 0 (lamella phi_in 90); dark, reference, lag passes, closing reference at "
                         "2000 samples/s; plan " + ("refine (defaults)" if args.plan == "refine" else
                         "uniform 10 deg at 30 deg/s, 200 samples/s + 0.1-deg raster of +-1.5 deg over -x_in "
                         "at 5 deg/s, 2000 samples/s (bench/uniform_peak.py)"), "plan": args.plan,
        "cause": DIAGNOSIS if args.plan == "refine" and not args.quick else "",
        "summary": summary, "runs": by_sample, "plot": png.name})
    return out, png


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
    ap.add_argument("--keep-raw", metavar="DIR",
                    help="keep every run's raw file in DIR (with MANIFEST.json: the commit that measured them)")
    ap.add_argument("--measure-only", action="store_true",
                    help="with --keep-raw: only measure (reduce later with --from-raw); no result is written")
    ap.add_argument("--from-raw", metavar="DIR",
                    help="no measuring: reduce again the raw files a --keep-raw run left in DIR, with the "
                         "reduction of this commit (refused if what measures -- host/gonio/{measure,scan,"
                         "execute,driver}, sim/, firmware/, protocol/ -- changed since)")
    ap.add_argument("--rediagnose", action="store_true",
                    help="only replace the cause in bench/results/coverage.json by this script's DIAGNOSIS "
                         "(written after looking at runs already made) and summarise its runs again; the runs, "
                         "date and commit are kept (with --from-raw DIR: also the simulator's true incidence of "
                         "runs that lack it, from their raw files)")
    args = ap.parse_args(argv)
    if args.rediagnose:
        path = RESULTS / "coverage.json"
        old = json.loads(path.read_text())
        if old["plan"] != "refine" or old["quick"]:
            raise SystemExit(f"--rediagnose: {path} is plan {old['plan']!r}, quick {old['quick']}; "
                             f"DIAGNOSIS is about the full refine study")
        old["cause"] = DIAGNOSIS
        if args.from_raw:       # the simulator's true incidence of runs reduced before it was recorded
            for sample, runs in old["runs"].items():
                for r in runs:
                    if "failed" not in r and not r.get("true_incidence"):
                        r["true_incidence"] = true_incidence(raw_path(args.from_raw, sample, r["seed"]), sample,
                                                             r["seed"])
        old["summary"] = {k: summarise(v) for k, v in old["runs"].items()}   # figures from the same runs
        path.write_text(json.dumps(old, indent=2, allow_nan=False) + "\n")
        print(f"rewrote the cause in {path}")
        return 0
    if args.keep_raw and args.from_raw:
        raise SystemExit("--keep-raw and --from-raw: one run either measures or reduces again, not both")
    raw_dir = args.keep_raw or args.from_raw
    args.raw_commit = None
    if args.measure_only and not args.keep_raw:
        raise SystemExit("--measure-only needs --keep-raw DIR: the raw files are the result")
    if args.keep_raw:
        pathlib.Path(args.keep_raw).mkdir(parents=True, exist_ok=True)
        manifest = pathlib.Path(args.keep_raw) / "MANIFEST.json"
        if manifest.exists():      # resuming: only if what acquires is the same as then
            old = json.loads(manifest.read_text())
            if old["plan"] != args.plan or not same_measurement_code(old["commit"], ACQUIRING_CODE):
                raise SystemExit(f"--keep-raw {args.keep_raw}: its runs were measured with plan {old['plan']!r} "
                                 f"at {old['commit']}, and what acquires changed since (or the plan differs): "
                                 f"give another directory")
        else:
            manifest.write_text(json.dumps({"commit": commit_now(), "plan": args.plan}))
    if args.from_raw:
        manifest = json.loads((pathlib.Path(args.from_raw) / "MANIFEST.json").read_text())
        if manifest["plan"] != args.plan or not same_measurement_code(manifest["commit"], ACQUIRING_CODE):
            raise SystemExit(f"--from-raw: {args.from_raw} was measured with plan {manifest['plan']!r} at "
                             f"{manifest['commit']}; the code that measures ({', '.join(ACQUIRING_CODE)}) "
                             f"changed since, or the plan differs: measure again with --keep-raw")
        args.raw_commit = manifest["commit"]
    seeds = 10 if args.quick else args.seeds
    samples = [s for s in args.samples.split(",") if s]
    by_sample = {s: [] for s in samples}
    wall_before = 0.0
    if args.merge:
        old = json.loads((RESULTS / "coverage.json").read_text())
        if old["plan"] != args.plan or old["quick"] or not same_measurement_code(old["commit"]):
            raise SystemExit(f"--merge: coverage.json is plan {old['plan']!r} at {old['commit']} "
                             f"(quick {old['quick']}); this is plan {args.plan!r} and the code that measures "
                             f"and reduces (host/, sim/, firmware/, protocol/) must be the same: run them all again")
        for s in samples:
            by_sample[s] = list(old["runs"].get(s, []))
        wall_before = float(old["wall_s"])
    have = {(s, r["seed"]) for s, v in by_sample.items() for r in v}
    # seed by seed across the samples, so that a result written part-way (every CHECKPOINT
    # runs, to the same file) has every sample at nearly the same number of seeds
    jobs = [(s, k, args.plan, raw_dir, bool(args.from_raw), bool(args.measure_only)) for k in range(args.first_seed, args.first_seed + seeds) for s in samples
            if (s, k) not in have]
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(args.workers) as pool:
        for i, r in enumerate(pool.imap_unordered(one_run, jobs)):
            if args.measure_only:
                print(f"[{i + 1}/{len(jobs)}] {r['sample']:>9} seed {r['seed']:3d}: "
                      + (f"FAILED {r['failed']}" if "failed" in r else f"raw file kept, {r['rig_s']:.0f} s of rig time"),
                      flush=True)
                continue
            by_sample[r["sample"]].append(r)
            if (i + 1) % CHECKPOINT == 0 and i + 1 < len(jobs):
                write(args, by_sample, wall_before + time.perf_counter() - t0, partial=True)
            if "failed" in r:
                print(f"[{i + 1}/{len(jobs)}] {r['sample']} seed {r['seed']}: FAILED {r['failed']}", flush=True)
            else:
                b = r["budget"]
                print(f"[{i + 1}/{len(jobs)}] {r['sample']:>9} seed {r['seed']:3d}: error {r['error']:+.2e} sigma "
                      f"{r['sigma']:.2e} (z {r['error'] / r['sigma']:+6.2f}; stat {b['sigma_statistical']:.0e} ref "
                      f"{b['sigma_reference']:.0e} disc {b['sigma_discretisation']:.0e} miss {b['sigma_missing']:.0e})",
                      flush=True)
    if args.measure_only:
        print(f"raw files in {args.keep_raw}; reduce them with --from-raw {args.keep_raw}")
        return 0
    out, png = write(args, by_sample, wall_before + time.perf_counter() - t0, partial=False)
    print(f"wrote {out.relative_to(REPO)} and {png.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
