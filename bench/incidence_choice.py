"""Study 8, incidences chosen adaptively: how many incidences each built-in sample needs
before the rule between incidences (gonio.bsdf.theta_in) is within 1 % of the
simulator's exact tau_dh at the incidences that were not measured, and whether its
estimated error says so honestly.

Per sample (lambert, aerogel, polymer, clear, honeycomb, lamella; the lamella at phi_in
90 deg, its slats across the plane of incidence, as in study 4):

  rule        start from 0, 40, 70 deg (scan/incidences.py), add the theta_in
              suggest_incidences asks for until its estimated interpolation error is
              below 1 % everywhere in [0, 80] deg (at most 25 incidences), each
              incidence's tau_dh the simulator's truth plus Gaussian noise of a
              realistic measured sigma (sqrt(2.5e-4^2 + (3e-4 tau)^2): study 4's medians)
  check       the rule's tau_dh at 5, 10, 20, 45, 70 and 80 deg against the truth, and
              the same from 0, 30, 60 deg alone (the demo's incidences); |error| <= 2
              sigma says whether the estimate is honest; the worst error over 1..80 deg
  model       for aerogel (the sample a cosgauss two-stage model describes; no model of
              the library represents a honeycomb's ring or a lamella's bands): the
              two-stage model fitted to truth-sampled scan-like point sets at the chosen
              incidences, its tau_dh at the check incidences and its BRTF's relative rms
              error over the transmission hemisphere there
  simulated   one real simulated run of aerogel: gonio measure --theta-in auto
              --incidence-tolerance 0.01 (uniform, 30-deg spacing, at most 12
              incidences), gonio reduce, the rule on the reduced tau_dh and the
              two-stage fit, against the truth

    python -m bench.incidence_choice [--quick] [--no-simulated-run]
        -> bench/results/incidence_choice.json, incidence_choice.png
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

from bench.stamp import REPO, write_result

SAMPLES = ("lambert", "aerogel", "polymer", "clear", "honeycomb", "lamella")
PHI_IN = {"lamella": 90.0}
CHECK_DEG = (5.0, 10.0, 20.0, 45.0, 70.0, 80.0)
DEMO_DEG = (0.0, 30.0, 60.0)
TOLERANCE = 0.01
THETA_MAX_DEG = 80.0
MAX_INCIDENCES = 25
SIM_MAX_INCIDENCES = 12
SIGMA_ABS, SIGMA_REL = 2.5e-4, 3e-4
FLOOR = 0.1
TITLE = "Incidences chosen adaptively: tau_dh between the measured incidences"
TARGET = ("tau_dh within 1 % of the truth (of the larger of the truth and a tenth of the sample's largest tau_dh) "
          "at 5, 10, 20, 45, 70 and 80 deg from the incidences the rule chose; the number of incidences, and the "
          "share of 1..80 deg where the error is within 2 estimated sigma, reported per sample")


def _truth(sample, phi):
    return lambda t: float(sample.tau_dh(float(t), phi))


def _sigma(v):
    return np.sqrt(SIGMA_ABS ** 2 + (SIGMA_REL * np.asarray(v)) ** 2)


def measured(truth, thetas, rng):
    v = np.array([truth(t) for t in thetas])
    s = _sigma(v)
    return v + s * rng.standard_normal(v.size), s


def adaptive(truth, rng, max_incidences=MAX_INCIDENCES):
    from gonio.scan.incidences import start_incidences, suggest_incidences
    thetas = start_incidences(THETA_MAX_DEG)
    values, sigmas = measured(truth, thetas, rng)
    while len(thetas) < max_incidences:
        nxt = suggest_incidences(thetas, values, sigmas, TOLERANCE, THETA_MAX_DEG)
        if nxt is None:
            return thetas, values, sigmas, True
        v, s = measured(truth, [nxt], rng)
        thetas, values, sigmas = thetas + [nxt], np.append(values, v), np.append(sigmas, s)
    met = suggest_incidences(thetas, values, sigmas, TOLERANCE, THETA_MAX_DEG) is None
    return thetas, values, sigmas, met


def check(truth, thetas, values, sigmas) -> dict:
    from gonio.bsdf.theta_in import interpolate_theta_in
    q = np.array(CHECK_DEG)
    val, sig = interpolate_theta_in(thetas, values, sigmas, q)
    tr = np.array([truth(t) for t in q])
    dense = np.arange(1.0, THETA_MAX_DEG + 0.5, 1.0)
    dval, dsig = interpolate_theta_in(thetas, values, sigmas, dense)
    dtr = np.array([truth(t) for t in dense])
    # relative to the truth, but not below a tenth of the sample's largest tau_dh: near
    # grazing incidence a lamella's 0.006 is smaller than a measurement's sigma (as the rule does)
    floor = FLOOR * max(float(dtr.max()), float(tr.max()))
    rel = (val - tr) / np.maximum(tr, floor)
    drel = np.abs(dval - dtr) / np.maximum(dtr, floor)
    interior = q <= max(thetas)
    return {"rel_error": {f"{t:g}": float(e) for t, e in zip(q, rel)},
            "max_abs_rel_error": float(np.max(np.abs(rel))),
            "max_abs_rel_error_inside": float(np.max(np.abs(rel[interior]))) if np.any(interior) else None,
            "within_2_sigma": int(np.sum(np.abs(val - tr) <= 2 * sig)), "checked": int(q.size),
            "worst_rel_error_1_to_80": float(drel.max()), "worst_at_deg": float(dense[np.argmax(drel)]),
            "dense_within_2_sigma": float(np.mean(np.abs(dval - dtr) <= 2 * dsig))}


def _synthetic_fit(sample, thetas, seed):
    from gonio.fit.run_fit import fit_run
    from gonio.fit.synthetic import synthetic_run
    run = synthetic_run(lambda xi, xo: sample.brtf(np.broadcast_to(xi, xo.shape), xo), sorted(thetas), rng=seed,
                        azimuth_step_deg=10.0, sample_name=sample.name)
    return fit_run(run, "cosgauss", run_checks=False).model


def model_check(sample, model) -> dict:
    from gonio.fit.conservation import hemispherical
    from gonio.geometry import unit_vectors_from_angles_deg
    to, po = np.meshgrid(np.linspace(91.0, 179.0, 45), np.arange(0.0, 360.0, 10.0))
    x_out = unit_vectors_from_angles_deg(to.ravel(), po.ravel())
    tau, brtf = {}, {}
    for t in CHECK_DEG:
        tau[f"{t:g}"] = float(hemispherical(model, "transmission", t)[0] / sample.tau_dh(t) - 1.0)
        x_in = unit_vectors_from_angles_deg(t, 0.0)
        truth = sample.brtf(np.broadcast_to(x_in, x_out.shape), x_out)
        got = model.brtf(x_in, x_out)
        brtf[f"{t:g}"] = float(np.sqrt(np.mean((got - truth) ** 2)) / np.mean(truth))
    return {"tau_rel_error": tau, "max_abs_tau_rel_error": float(max(abs(v) for v in tau.values())),
            "brtf_rel_rms": brtf, "max_brtf_rel_rms": float(max(brtf.values()))}


def _gonio(*args, cwd):
    cmd = [sys.executable, "-m", "gonio.cli", *args]
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(args[:2])} failed: {r.stderr[-2000:]}")
    return r


def simulated_run(quick: bool) -> dict:
    """One real simulated run of aerogel with --theta-in auto, reduced, checked."""
    from gonio.fit.run_fit import fit_run
    from gonio.storage.reduced import read_reduced
    from gonio_sim.samples import get_sample
    sample = get_sample("aerogel")
    max_inc = 5 if quick else SIM_MAX_INCIDENCES
    with tempfile.TemporaryDirectory() as d:
        t0 = time.time()
        m = _gonio("measure", "--sample", "aerogel", "--theta-in", "auto", "--incidence-tolerance", f"{TOLERANCE:g}",
                   "--theta-max", f"{THETA_MAX_DEG:g}", "--max-incidences", str(max_inc), "--strategy", "uniform",
                   "--spacing", "30", "--seed", "0", "-o", "raw.h5", cwd=d)
        t_measure = time.time() - t0
        _gonio("reduce", "raw.h5", "-o", "run.h5", cwd=d)
        t_reduce = time.time() - t0 - t_measure
        run = read_reduced(pathlib.Path(d) / "run.h5")
        thetas = [float(i.theta_in_deg) for i in run.incidences]
        values = np.array([i.tau.value for i in run.incidences])
        sigmas = np.array([i.tau.sigma for i in run.incidences])
        rule = check(_truth(sample, 0.0), thetas, values, sigmas)
        measured_err = [float(v / sample.tau_dh(t) - 1.0) for t, v in zip(thetas, values)]
        model = fit_run(run, "cosgauss", run_checks=False).model
        mc = model_check(sample, model)
        stopped = "interpolation within" in (m.stdout + m.stderr)
    return {"incidences": len(thetas), "theta_in_deg": thetas, "tolerance_met": stopped,
            "tau_measured_rel_error_max": float(max(abs(e) for e in measured_err)),
            "rule": rule, "model": mc, "measure_wall_s": round(t_measure, 1), "reduce_wall_s": round(t_reduce, 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a smoke run: the simulated run stops at 5 incidences")
    ap.add_argument("--no-simulated-run", action="store_true", help="leave out the real simulated aerogel run")
    ap.add_argument("--seed", type=int, default=8)
    args = ap.parse_args(argv)
    from gonio_sim.samples import get_sample
    rng = np.random.default_rng(args.seed)
    rows, per_sample = [], {}
    for name in SAMPLES:
        sample, phi = get_sample(name), PHI_IN.get(name, 0.0)
        truth = _truth(sample, phi)
        thetas, values, sigmas, met = adaptive(truth, rng)
        chosen = check(truth, thetas, values, sigmas)
        dv, ds = measured(truth, DEMO_DEG, rng)
        demo = check(truth, list(DEMO_DEG), dv, ds)
        row = {"sample": name, "phi_in_deg": phi, "incidences": len(thetas), "rule_met": met,
               "theta_in_deg": [float(t) for t in sorted(thetas)],
               "max_abs_rel_error": chosen["max_abs_rel_error"], "within_2_sigma": chosen["within_2_sigma"],
               "worst_rel_error_1_to_80": chosen["worst_rel_error_1_to_80"], "worst_at_deg": chosen["worst_at_deg"],
               "dense_within_2_sigma": chosen["dense_within_2_sigma"],
               "demo_max_abs_rel_error_inside": demo["max_abs_rel_error_inside"],
               "demo_max_abs_rel_error": demo["max_abs_rel_error"], "demo_within_2_sigma": demo["within_2_sigma"],
               "chosen": chosen, "demo_0_30_60": demo}
        if name == "aerogel":
            t0 = time.time()
            row["model_chosen"] = model_check(sample, _synthetic_fit(sample, thetas, args.seed))
            row["model_demo_0_30_60"] = model_check(sample, _synthetic_fit(sample, DEMO_DEG, args.seed))
            row["model_wall_s"] = round(time.time() - t0, 1)
            row["model_max_abs_tau_rel_error"] = row["model_chosen"]["max_abs_tau_rel_error"]
            row["model_max_brtf_rel_rms"] = row["model_chosen"]["max_brtf_rel_rms"]
            row["model_demo_max_abs_tau_rel_error"] = row["model_demo_0_30_60"]["max_abs_tau_rel_error"]
        rows.append(row)
        per_sample[name] = bool(chosen["max_abs_rel_error"] < 0.01)
        print(f"{name:10s} {len(thetas):2d} incidences (rule {'met' if met else 'not met'}): max |error| at the "
              f"checks {100 * chosen['max_abs_rel_error']:.3f} %, {chosen['within_2_sigma']}/{chosen['checked']} "
              f"within 2 sigma ({100 * chosen['dense_within_2_sigma']:.0f} % of 1..80 deg); from 0/30/60: "
              f"{100 * demo['max_abs_rel_error_inside']:.2f} % up to 60 deg, {100 * demo['max_abs_rel_error']:.1f} % "
              f"with 70 and 80", flush=True)
    result = {"study": "incidence_choice", "title": TITLE, "target": TARGET, "quick": args.quick,
              "configuration": (f"tolerance {TOLERANCE:g}, theta_max {THETA_MAX_DEG:g} deg, start "
                                f"0/40/70 deg, at most {MAX_INCIDENCES} incidences, per-incidence tau_dh the "
                                f"truth + N(0, sqrt({SIGMA_ABS:g}^2 + ({SIGMA_REL:g} tau)^2)), seed {args.seed}"),
              "rows": rows, "target_met_per_sample": per_sample}
    aerogel = next(r for r in rows if r["sample"] == "aerogel")
    result["summary"] = {
        "aerogel_model_tau_rel_error_chosen": aerogel["model_chosen"]["tau_rel_error"],
        "aerogel_model_tau_rel_error_0_30_60": aerogel["model_demo_0_30_60"]["tau_rel_error"],
        "aerogel_model_brtf_rel_rms_chosen": aerogel["model_chosen"]["brtf_rel_rms"]}
    if not args.no_simulated_run:
        result["simulated_aerogel"] = sim = simulated_run(args.quick)
        result["summary"]["simulated_aerogel"] = {
            "incidences": sim["incidences"], "theta_in_deg": ", ".join(f"{t:g}" for t in sim["theta_in_deg"]),
            "tolerance_met": sim["tolerance_met"], "rule_max_abs_rel_error": sim["rule"]["max_abs_rel_error"],
            "rule_rel_error": sim["rule"]["rel_error"], "model_tau_rel_error": sim["model"]["tau_rel_error"],
            "model_max_brtf_rel_rms": sim["model"]["max_brtf_rel_rms"],
            "measure_wall_s": sim["measure_wall_s"], "reduce_wall_s": sim["reduce_wall_s"]}
        print(f"simulated aerogel: {sim['incidences']} incidences {sim['theta_in_deg']}, rule max |error| "
              f"{100 * sim['rule']['max_abs_rel_error']:.3f} %, model {100 * sim['model']['max_abs_tau_rel_error']:.3f} %",
              flush=True)
    met = all(per_sample.values())
    result["target_met"] = met
    failing = [n for n, ok in per_sample.items() if not ok]
    result["measured"] = ("incidences needed: " + ", ".join(f"{r['sample']} {r['incidences']}" for r in rows)
                          + "; max |tau_dh error| at the checks: "
                          + ", ".join(f"{r['sample']} {100 * r['max_abs_rel_error']:.2g} %" for r in rows))
    if not met:
        result["cause"] = ("not within 1 % at the checks: " + ", ".join(failing)
                           + "; see each row's worst error and where it lies")
    result["plot"] = "incidence_choice.png"
    _plot(rows, REPO / "bench" / "results" / "incidence_choice.png")
    path = write_result("incidence_choice", result)
    print(f"wrote {path}")
    return 0


def _plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from gonio.bsdf.theta_in import interpolate_theta_in
    from gonio_sim.samples import get_sample
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True)
    q = np.linspace(0.0, THETA_MAX_DEG, 161)
    for ax, r in zip(axes.ravel(), rows):
        truth = _truth(get_sample(r["sample"]), r["phi_in_deg"])
        tr = np.array([truth(t) for t in q])
        t = np.array(r["theta_in_deg"])
        v = np.array([truth(x) for x in t])
        val, sig = interpolate_theta_in(t, v, _sigma(v), q)
        ax.fill_between(q, 100 * (val - 2 * sig - tr) / tr, 100 * (val + 2 * sig - tr) / tr, alpha=0.3,
                        label="rule +- 2 sigma")
        ax.plot(q, 100 * (val - tr) / tr, label="rule - truth")
        ax.plot(t, np.zeros_like(t), "k|", ms=12, label="incidences")
        ax.set_ylim(-3, 3)
        ax.axhline(1, color="grey", lw=0.5), ax.axhline(-1, color="grey", lw=0.5)
        ax.set_title(f"{r['sample']} ({r['incidences']} incidences)")
    for ax in axes[-1]:
        ax.set_xlabel("theta_in (deg)")
    for ax in axes[:, 0]:
        ax.set_ylabel("tau_dh error (%)")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
