"""`make demo`: the main job on the simulated rig, end to end.

Measures aerogel at theta_in 0, 30 and 60 deg and honeycomb at 0 and 30 deg (the two
runs in parallel, one per core).  Honeycomb at 60 deg is left out: its ring of directions
at theta_out 60 is long and thin, and refine resolves it to its 3e-3 target in about
7,300 s of rig time (strategy lab, 2026-12-18), more than the whole demo may take; the
ring at 30 deg takes about 2,100 s.  Then it reduces them, integrates tau_dh +- sigma,
fits the aerogel with the
two-stage cosgauss model, writes every export, draws the plots, and writes
demo-output/summary.md with each tau_dh beside the simulator's truth.  The truth comes
from `gonio-sim truth --json`: the host never imports the simulator.

    python -m gonio.demo [--out demo-output] [--quick]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

SAMPLES = {  # sample -> (strategy, extra arguments, incidences): aerogel is smooth, honeycomb a sharp ring
    "aerogel": ("uniform", ["--spacing", "8"], "0,30,60"),
    "honeycomb": ("refine", [], "0,30"),
}


def gonio(*args, capture=True) -> dict | None:
    cmd = [sys.executable, "-m", "gonio.cli", *args]
    if capture:
        out = subprocess.run(cmd + ["--json"], check=True, capture_output=True, text=True)
        return json.loads(out.stdout)
    subprocess.run(cmd, check=True)
    return None


def truth(sample: str, theta_in: float) -> dict:
    gs = shutil.which("gonio-sim", path=str(Path(sys.executable).parent)) or "gonio-sim"
    out = subprocess.run([gs, "truth", "--sample", sample, "--theta-in", str(theta_in), "--json"],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="demo-output")
    ap.add_argument("--quick", action="store_true", help="one incidence each (a smoke test)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    t0 = time.monotonic()
    plan = {s: ("30" if args.quick else th) for s, (_, _, th) in SAMPLES.items()}
    print("== SIMULATED RIG (gonio_sim): measuring " + ", ".join(f"{s} at theta_in {plan[s]} deg" for s in SAMPLES)
          + ", in parallel")
    procs = {}
    for k, (sample, (strategy, extra, _)) in enumerate(SAMPLES.items()):
        thetas = plan[sample]
        log = open(out / f"{sample}_measure.log", "w")
        cmd = [sys.executable, "-m", "gonio.cli", "measure", "--sample", sample, "--theta-in", thetas,
               "--strategy", strategy, "--seed", str(k + 1), "-o", str(out / f"{sample}_raw.h5"), *extra]
        procs[sample] = (subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT), log)
    measured = {}
    for sample, (p, log) in procs.items():
        rc = p.wait()
        log.close()
        if rc != 0:
            print((out / f"{sample}_measure.log").read_text()[-3000:])
            raise SystemExit(f"measuring {sample} failed (exit {rc}); see {out / f'{sample}_measure.log'}")
        with __import__("h5py").File(out / f"{sample}_raw.h5", "r") as f:
            measured[sample] = float(f.attrs["rig_time_s"])
        print(f"   {sample}: {measured[sample]:.0f} s of rig time ({SAMPLES[sample][0]} strategy)")
    print(f"   measured in {time.monotonic() - t0:.0f} s wall")

    rows = []
    for sample in SAMPLES:
        red = out / f"{sample}.h5"
        t = time.monotonic()
        res = gonio("reduce", str(out / f"{sample}_raw.h5"), "-o", str(red))
        cpu = time.monotonic() - t
        for inc in res["incidences"]:
            tr = truth(sample, inc["theta_in_deg"])
            z = (inc["tau_dh"] - tr["tau_dh"]) / inc["sigma"] if inc["sigma"] > 0 else float("inf")
            rows.append({"sample": sample, "theta_in_deg": inc["theta_in_deg"], "points": inc["points"],
                         "tau_dh": inc["tau_dh"], "sigma": inc["sigma"], "truth": tr["tau_dh"],
                         "error": inc["tau_dh"] - tr["tau_dh"], "z": z,
                         "budget": inc["budget"], "reduce_wall_s": cpu})
        cal = res["calibration"]
        rows[-1]["calibration"] = cal
        gonio("plot", str(red), "-o", str(out / "plots" / sample), capture=False)
        gonio("export", str(red), "--format", "csv", "-o", str(out / "exports" / f"{sample}.csv"))
        gonio("export", str(red), "--format", "pabopto", "-o", str(out / "exports" / f"{sample}_pabopto"))

    # the aerogel's model and the files simulation programs read
    fit = out / "aerogel_fit.json"
    gonio("fit", str(out / "aerogel.h5"), "--model", "cosgauss", "-o", str(fit))
    gonio("plot", str(out / "aerogel.h5"), "--fit", str(fit), "-o", str(out / "plots" / "aerogel_fit"), capture=False)
    exports = {}
    for fmt, name in (("radiance-cal", "aerogel.cal"), ("klems-xml", "aerogel_klems.xml"),
                      ("tensor-tree", "aerogel_ttree.xml"), ("directions", "aerogel_directions.txt")):
        extra = ["--theta-in", "30"] if fmt == "directions" else []
        exports[fmt] = gonio("export", "--format", fmt, "--fit", str(fit), "-o", str(out / "exports" / name),
                             *extra)

    lines = ["# gonio demo: measured on the SIMULATED rig, beside the simulator's truth", "",
             f"Wall time {time.monotonic() - t0:.0f} s.  tau_dh is the direct-hemispherical transmittance; "
             "sigma the total one-sigma uncertainty (statistical, reference beam, discretisation, missing band).",
             "", "| sample | theta_in | points | tau_dh | sigma | truth | error | error/sigma |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['sample']} | {r['theta_in_deg']:g} | {r['points']} | {r['tau_dh']:.5f} | {r['sigma']:.5f} "
                     f"| {r['truth']:.5f} | {r['error']:+.5f} | {r['z']:+.2f} |")
    lines += ["", "Rig time: " + ", ".join(f"{s} {t:.0f} s" for s, t in measured.items()) + ".", "",
              "Files: raw (`*_raw.h5`) and reduced (`*.h5`) data, `aerogel_fit.json`, exports in `exports/` "
              "(Radiance function file, Klems and tensor-tree BSDF XML, pab-opto files, CSV, a direction list), "
              "plots in `plots/`."]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    (out / "summary.json").write_text(json.dumps({"rows": rows, "rig_time_s": measured, "exports": exports},
                                                 indent=1, default=str))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
