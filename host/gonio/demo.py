"""`make demo`: the main job on the simulated rig, end to end.

Measures aerogel and honeycomb at theta_in 0, 30 and 60 deg, each a whole measurement:
both hemispheres (transmission and reflection) of both faces, the simulator's operator
turning the sample over between them (the two runs in parallel, one per core).  Both by
the default `features` strategy: it follows the honeycomb's thin ring of directions, and
it finds and blocks the aerogel's glass-cover specular reflection, which a uniform grid
never samples (uniform at 8 deg read the aerogel's rho_dh 22-36 % low with a sigma of
1e-4: docs/measuring.md).  Then it reduces them, integrates tau_dh and
rho_dh +- sigma per face and incidence (gonio integrate), checks reciprocity on the data
(gonio reduce), writes per sample the four-matrix Klems BSDF and the tensor tree from the
measured data themselves (klems-data, ttree-data: peaks and transmittance kept), fits the
aerogel with the two-stage cosgauss model for the model-based files, draws the plots, and
writes demo-output/summary.md with each value beside the simulator's truth.  The truth
comes from `gonio-sim truth --json`: the host never imports the simulator.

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
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

SAMPLES = {  # sample -> (strategy, extra arguments, incidences): aerogel is smooth, honeycomb a sharp ring
    "aerogel": ("features", [], "0,30,60"),
    "honeycomb": ("features", [], "0,30,60"),
}
# a whole measurement: both hemispheres of both faces, so the BSDF files hold all four
# matrices from the data themselves (Tf, Rf, Tb, Rb)
WHOLE = ["--sides", "both", "--faces", "both"]


def gonio(*args, capture=True) -> dict | None:
    cmd = [sys.executable, "-m", "gonio.cli", *args]
    if capture:
        out = subprocess.run(cmd + ["--json"], check=True, capture_output=True, text=True)
        return json.loads(out.stdout)
    subprocess.run(cmd, check=True)
    return None


def truth(sample: str, theta_in: float, face: str = "front") -> dict:
    gs = shutil.which("gonio-sim", path=str(Path(sys.executable).parent)) or "gonio-sim"
    out = subprocess.run([gs, "truth", "--sample", sample, "--theta-in", str(theta_in), "--face", face, "--json"],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def run_logged(cmd: list[str], log: Path) -> None:
    with open(log, "a") as f:
        rc = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode
    if rc != 0:
        print(log.read_text()[-3000:])
        raise SystemExit(f"{' '.join(cmd[2:4])} failed (exit {rc}); see {log}")


def pipeline(out: Path, k: int, sample: str, thetas: str) -> dict:
    """One sample from measurement to files: measure, reduce, integrate, plot, export (and
    for aerogel fit and the simulation files).  The two samples' pipelines run side by
    side, so the aerogel's fit and exports overlap the honeycomb's longer measurement."""
    strategy, extra, _ = SAMPLES[sample]
    log, raw, red = out / f"{sample}.log", out / f"{sample}_raw.h5", out / f"{sample}.h5"
    stages = {}
    t = time.monotonic()
    run_logged([sys.executable, "-m", "gonio.cli", "measure", "--sample", sample, "--theta-in", thetas,
                "--strategy", strategy, "--seed", str(k + 1), "-o", str(raw), *WHOLE, *extra], log)
    stages["measure"] = time.monotonic() - t
    with __import__("h5py").File(raw, "r") as f:
        rig_s = float(f.attrs["rig_time_s"])
    print(f"   {sample}: measured, {rig_s:.0f} s of rig time ({strategy} strategy) in {stages['measure']:.0f} s wall")
    t = time.monotonic()
    points = {(inc.get("face", "front"), inc["theta_in_deg"]): inc["points"]
              for inc in gonio("reduce", str(raw), "-o", str(red))["incidences"]}
    stages["reduce"] = time.monotonic() - t
    t = time.monotonic()
    integrated = gonio("integrate", str(red))["incidences"]
    stages["integrate"] = time.monotonic() - t
    t = time.monotonic()
    gonio("plot", str(red), "-o", str(out / "plots" / sample), capture=False)
    gonio("export", str(red), "--format", "csv", "-o", str(out / "exports" / f"{sample}.csv"))
    gonio("export", str(red), "--format", "pabopto", "-o", str(out / "exports" / f"{sample}_pabopto"))
    exports = {}
    # the complete BSDF from the measured data: all four matrices, peaks kept (docs/exports.md)
    exports[f"{sample} klems-data"] = gonio("export", str(red), "--format", "klems-data",
                                            "-o", str(out / "exports" / f"{sample}_klems_data.xml"))
    exports[f"{sample} ttree-data"] = gonio("export", str(red), "--format", "ttree-data",
                                            "-o", str(out / "exports" / f"{sample}_ttree_data.xml"))
    stages["plot and export"] = time.monotonic() - t
    if sample == "aerogel":
        # the aerogel's model and the files simulation programs read
        t = time.monotonic()
        fit = out / "aerogel_fit.json"
        gonio("fit", str(red), "--model", "cosgauss", "-o", str(fit))
        gonio("plot", str(red), "--fit", str(fit), "-o", str(out / "plots" / "aerogel_fit"), capture=False)
        for fmt, name in (("radiance-cal", "aerogel.cal"), ("klems-xml", "aerogel_klems.xml"),
                          ("tensor-tree", "aerogel_ttree.xml"), ("directions", "aerogel_directions.txt")):
            more = ["--theta-in", "30"] if fmt == "directions" else []
            exports[f"aerogel {fmt}"] = gonio("export", "--format", fmt, "--fit", str(fit),
                                              "-o", str(out / "exports" / name), *more)
        stages["fit and simulation files"] = time.monotonic() - t
    rows = []
    for inc in integrated:
        face = inc.get("face", "front")
        tr = truth(sample, inc["theta_in_deg"], face)
        for quantity, value, sigma, true in (("tau_dh", inc["tau_dh"], inc["sigma"], tr["tau_dh"]),
                                             ("rho_dh", inc.get("rho_dh"), inc.get("rho_sigma"), tr["rho_dh"])):
            if value is None:
                continue
            z = (value - true) / sigma if sigma > 0 else float("inf")
            rows.append({"sample": sample, "face": face, "quantity": quantity, "theta_in_deg": inc["theta_in_deg"],
                         "points": points[(face, inc["theta_in_deg"])], "value": value, "sigma": sigma,
                         "truth": true, "error": value - true, "z": z,
                         "budget": inc["budget" if quantity == "tau_dh" else "rho_budget"]})
    return {"rows": rows, "rig_time_s": rig_s, "stages_wall_s": stages, "exports": exports}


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
    plan = {s: (th.split(",")[0] if args.quick else th) for s, (_, _, th) in SAMPLES.items()}
    print("== SIMULATED RIG (gonio_sim): measuring " + ", ".join(f"{s} at theta_in {plan[s]} deg" for s in SAMPLES)
          + ", in parallel")
    with ThreadPoolExecutor(max_workers=len(SAMPLES)) as pool:
        futures = {s: pool.submit(pipeline, out, k, s, plan[s]) for k, s in enumerate(SAMPLES)}
        done = {s: f.result() for s, f in futures.items()}
    rows = [r for d in done.values() for r in d["rows"]]
    measured = {s: d["rig_time_s"] for s, d in done.items()}
    exports = {k: v for d in done.values() for k, v in d["exports"].items()}
    stages = {s: d["stages_wall_s"] for s, d in done.items()}

    lines = ["# gonio demo: measured on the SIMULATED rig, beside the simulator's truth", "",
             f"Wall time {time.monotonic() - t0:.0f} s.  Both faces, both hemispheres.  tau_dh is the "
             "direct-hemispherical transmittance, rho_dh the reflectance; sigma the total one-sigma uncertainty "
             "(statistical, reference beam, discretisation, missing band and the shadow about the lamp).",
             "", "| sample | face | theta_in | points | quantity | value | sigma | truth | error | error/sigma |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['sample']} | {r['face']} | {r['theta_in_deg']:g} | {r['points']} | {r['quantity']} "
                     f"| {r['value']:.5f} | {r['sigma']:.5f} | {r['truth']:.5f} | {r['error']:+.5f} | {r['z']:+.2f} |")
    lines += ["", "Rig time: " + ", ".join(f"{s} {t:.0f} s" for s, t in measured.items()) + ".", "",
              "Wall time by stage (the two samples side by side): " + "; ".join(
                  f"{s}: " + ", ".join(f"{k} {v:.0f} s" for k, v in st.items()) for s, st in stages.items()) + ".",
              "",
              "Files: raw (`*_raw.h5`) and reduced (`*.h5`) data, `aerogel_fit.json`, exports in `exports/`: "
              "per sample a four-matrix Klems BSDF and a tensor tree written from the measured data "
              "(`*_klems_data.xml`, `*_ttree_data.xml`), pab-opto files and CSV; for the aerogel also the "
              "model-based Radiance function file, Klems and tensor-tree files and a direction list; "
              "plots in `plots/`."]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    (out / "summary.json").write_text(json.dumps({"rows": rows, "rig_time_s": measured, "exports": exports,
                                                  "stages_wall_s": stages, "wall_s": time.monotonic() - t0},
                                                 indent=1, default=str))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
