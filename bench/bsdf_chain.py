"""Study 7, BSDF files against Radiance's own chain: for every built-in sample at theta_in
0, 30 and 60 deg, the tau_dh error and the peak displacement of

  ttree-data dG   our tensor tree from the measured data (gonio.bsdf.tensor_tree), depth
                  G = 4, 5, 6 (file size against error); Transmission Front only
  klems-data      our Klems matrix from the measured data (gonio.bsdf.klems), every
                  component the run gives
  klems-model     our Klems matrix of a cosgauss two-stage fit (export/klems_xml.py), the
                  points weighted by the simulated rig's noise model (with_rig_noise)
  ttree-model     our bsdf2ttree tensor tree (depth 6) of the same fit (export/tensor_tree.py)
  radiance-klems  pabopto2bsdf -t on our pab-opto export of the same data, then bsdf2klems
                  -n 128
  radiance-ttree  the same SIR through bsdf2ttree -g 6

each file read by Radiance: tau_dh by Radiance's BSDF library (SDdirectHemi, the file's
own hemispherical value at the incidence) and by the box room of
gonio.export.radiance_room (rtrace), the peak as the room's brightest transmitted
direction against the simulator's: its largest delta, else the maximum of its finite
BRTF; for a ring without a delta (the honeycomb off normal) the displacement of the
polar angle from the ring's.  The runs are made from the simulator's truth on scan-like
point sets (tests/host/truth_runs.py: 1.5-deg scan, fine scans of deltas and rings, a
missing band past 86 deg), the same data for every route.

    python -m bench.bsdf_chain [--quick] [--samples aerogel,clear]
        -> bench/results/bsdf_chain.json, bsdf_chain.png
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import math
import pathlib
import sys
import tempfile
import time
import traceback

import numpy as np

from bench.stamp import REPO, write_result

SAMPLES = ("aerogel", "clear", "polymer", "lamella", "lambert", "honeycomb")
THETAS = (0.0, 30.0, 60.0)
DEPTHS = (4, 5, 6)
DEFAULT_DEPTH = 6
FLAT_TOP = 0.9            # a smooth peak's top: where the truth is within 10 % of its maximum
KLEMS_SAMPLES = 128        # bsdf2klems -n: samples per patch (1024 by default; 128 as test_export_pabopto.py)
TITLE = "BSDF files from measured data against Radiance's chain: tau_dh and peaks"
TARGET = ("our data-driven files (ttree-data at depth 6, klems-data): tau_dh within 1 % of the truth at every "
          "built-in sample and incidence, the peak within one Klems patch or tree leaf of the truth's (a broad "
          "lobe's: or where the truth is within 10 % of its maximum)")


def truth_peak(sample, theta):
    """("delta" | "ring" | "smooth" | "flat", direction (3,) or ring polar angle in deg)."""
    from gonio_sim.samples import get_sample
    from gonio_sim.samples.base import incidence
    s = get_sample(sample)
    x_in = incidence(theta, 0.0)
    deltas = [d for d in s.deltas(x_in) if d.weight > 0 and d.direction[2] < 0]
    if deltas:
        return "delta", np.asarray(max(deltas, key=lambda d: d.weight).direction, float)
    rings = [r for r in s.rings(x_in) if r.theta_rad > math.pi / 2]
    if rings:
        return "ring", math.degrees(rings[0].theta_rad)
    # the finite BRTF's maximum: a 1-deg grid, then 0.05 deg about its best point
    t, p = np.meshgrid(np.arange(90.5, 180.0, 1.0), np.arange(0.0, 360.0, 1.0), indexing="ij")
    dirs = _unit(t.ravel(), p.ravel())
    f = s.brtf(np.broadcast_to(x_in, dirs.shape), dirs)
    if f.max() <= 1.05 * np.median(f):
        return "flat", None
    best = dirs[int(np.argmax(f))]
    tb, pb = math.degrees(math.acos(best[2])), math.degrees(math.atan2(best[1], best[0]))
    t, p = np.meshgrid(np.arange(tb - 1.5, tb + 1.5, 0.05), np.arange(pb - 3.0, pb + 3.0, 0.05), indexing="ij")
    keep = t.ravel() > 90.0
    dirs = _unit(t.ravel()[keep], p.ravel()[keep])
    f = s.brtf(np.broadcast_to(x_in, dirs.shape), dirs)
    return "smooth", dirs[int(np.argmax(f))]


def _unit(theta_deg, phi_deg):
    t, p = np.radians(theta_deg), np.radians(phi_deg)
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)


def _angle(a, b) -> float:
    return math.degrees(math.acos(float(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))))


def file_figures(path, sample, peaks) -> list[dict]:
    """Per theta_in: tau by Radiance's library and by the room, the peak displacement."""
    from gonio.export.radiance_room import room_transmission
    from gonio.export.radiance_tools import direct_hemispherical
    from gonio_sim import truth
    lib = direct_hemispherical(path, [(180.0 - t, 0.0) for t in THETAS], "transmission")
    rows = []
    for theta, tau_lib in zip(THETAS, lib):
        r = room_transmission(path, theta, 0.0, n_grid=128)
        tau = truth.tau_dh(sample, theta)
        kind, where = peaks[theta]
        ratio = None
        if kind in ("delta", "smooth"):
            peak = _angle(r.peak_sample, where)
            if kind == "smooth":
                # a broad lobe's top may be flat over more than a cell: how bright the truth is
                # at the file's peak, against its maximum
                from gonio_sim.samples import get_sample
                from gonio_sim.samples.base import incidence
                s = get_sample(sample)
                x_in = incidence(theta, 0.0)
                both = np.stack([r.peak_sample, where])
                f = s.brtf(np.broadcast_to(x_in, both.shape), both)
                ratio = float(f[0] / f[1])
        elif kind == "ring":
            peak = abs(math.degrees(math.acos(float(np.clip(r.peak_sample[2], -1, 1)))) - where)
        else:
            peak = None
        rows.append({"theta_in_deg": theta, "tau_truth": tau, "tau_file": tau_lib, "tau_room": r.tau,
                     "tau_error": r.tau / tau - 1.0, "tau_file_error": tau_lib / tau - 1.0,
                     "peak_kind": kind, "peak_deg": peak, "peak_truth_ratio": ratio,
                     "peak_direction": [round(float(v), 5) for v in r.peak_sample]})
    return rows


def with_rig_noise(run):
    """The run with the simulated rig's per-point sigmas (bench/strategy_lab.py's noise
    model: sqrt((floor / |cos theta_out|)^2 + (relative BRTF)^2)) added in quadrature: runs
    made from the truth carry sigma 0 where the BRTF is 0, and a weighted fit needs every
    sigma positive.  The values are untouched."""
    import dataclasses
    from bench.strategy_lab import NoiseModel
    noise = NoiseModel()
    incs = []
    for inc in run.incidences:
        c = np.abs(np.cos(np.radians(inc.theta_out_deg)))
        extra = np.hypot(noise.floor_sr / np.maximum(c, 1e-3), noise.relative * np.abs(inc.brtf))
        incs.append(dataclasses.replace(inc, sigma=np.hypot(inc.sigma, extra)))
    return dataclasses.replace(run, incidences=incs)


def methods(run, bsdf, workdir: pathlib.Path, depths, model_routes: bool, radiance_routes: bool,
            data_routes: bool = True):
    """(method name, callable writing the file and returning its path) for one sample."""
    from gonio.bsdf import tensor_tree as tt
    from gonio.bsdf.klems import write_klems_data_xml
    out = []
    for d in depths if data_routes else ():
        out.append((f"ttree-data d{d}", lambda d=d: tt.write_data_tensor_tree(
            bsdf, workdir / f"ttd{d}.xml", measured=tt.measured_incidences(run), depth=d,
            components=["Transmission Front"], name=run.sample_name).path))
    if data_routes:
        out.append(("klems-data", lambda: (write_klems_data_xml(bsdf, workdir / "kd.xml"), workdir / "kd.xml")[1]))
    if model_routes:
        fitted = {}

        def model():
            if "m" not in fitted:
                from gonio.fit.run_fit import fit_run
                fitted["m"] = fit_run(with_rig_noise(run), "cosgauss").model
            return fitted["m"]

        def klems_model():
            from gonio.export.klems_xml import write_klems_xml
            return write_klems_xml(model(), workdir / "km.xml").path

        def ttree_model():
            from gonio.export.tensor_tree import write_tensor_tree
            return write_tensor_tree(model(), workdir / "tm.xml", depth=DEFAULT_DEPTH).path
        out += [("klems-model", klems_model), ("ttree-model", ttree_model)]
    if radiance_routes:
        sir = {}

        def sir_file():
            if "p" not in sir:
                from gonio.export.pabopto import write_pabopto
                from gonio.export.radiance_tools import run_tool
                res = write_pabopto(run, workdir / "pab", sides=("transmission",))
                data = run_tool("pabopto2bsdf", ["-t", *map(str, res.paths)], binary_output=True).stdout
                (workdir / "s.sir").write_bytes(data)
                sir["p"] = workdir / "s.sir"
            return sir["p"]

        def radiance_klems():
            from gonio.export.radiance_tools import run_tool
            (workdir / "rk.xml").write_text(run_tool("bsdf2klems", ["-n", str(KLEMS_SAMPLES), str(sir_file())]).stdout)
            return workdir / "rk.xml"

        def radiance_ttree():
            from gonio.export.radiance_tools import run_tool
            (workdir / "rt.xml").write_text(run_tool("bsdf2ttree", ["-g", str(DEFAULT_DEPTH), str(sir_file())]).stdout)
            return workdir / "rt.xml"
        out += [("radiance-klems", radiance_klems), ("radiance-ttree", radiance_ttree)]
    return out


def run_sample(sample, depths, model_routes=True, radiance_routes=True, data_routes=True
               ) -> tuple[list[dict], list[str]]:
    sys.path.insert(0, str(REPO))
    from gonio.bsdf.measured import MeasuredBSDF
    from tests.host.truth_runs import truth_run
    rows, errors = [], []
    t0 = time.time()
    run = truth_run(sample, THETAS)
    bsdf = MeasuredBSDF.from_run(run)
    print(f"[{sample}] run from the truth in {time.time() - t0:.0f} s", flush=True)
    peaks = {t: truth_peak(sample, t) for t in THETAS}
    with tempfile.TemporaryDirectory(prefix="bsdf-chain-") as tmp:
        work = pathlib.Path(tmp)
        for name, write in methods(run, bsdf, work, depths, model_routes, radiance_routes, data_routes):
            t0 = time.time()
            try:
                path = pathlib.Path(write())
                seconds = time.time() - t0
                figs = file_figures(path, sample, peaks)
            except Exception as exc:                 # a route that fails is a result too
                errors.append(f"{sample} {name}: {type(exc).__name__}: {str(exc).splitlines()[0][:300]}")
                print(f"[{sample}] {name} FAILED: {errors[-1]}", flush=True)
                traceback.print_exc()
                continue
            size = path.stat().st_size
            for f in figs:
                rows.append({"sample": sample, "method": name, "bytes": size, "write_s": round(seconds, 1), **f})
            print(f"[{sample}] {name}: {size / 1024:.0f} kB in {seconds:.0f} s; tau error "
                  + ", ".join(f"{100 * f['tau_error']:+.2f} %" for f in figs) + "; peak "
                  + ", ".join("-" if f["peak_deg"] is None else f"{f['peak_deg']:.1f}" for f in figs) + " deg",
                  flush=True)
    return rows, errors


def summarise(rows) -> list[dict]:
    """Per method: the largest |tau error| and peak displacement over samples and incidences."""
    out = []
    for m in dict.fromkeys(r["method"] for r in rows):
        rs = [r for r in rows if r["method"] == m]
        peaks = [r["peak_deg"] for r in rs if r["peak_deg"] is not None]
        out.append({"method": m, "files": len({r["sample"] for r in rs}),
                    "max_abs_tau_error": max(abs(r["tau_error"]) for r in rs),
                    "median_abs_tau_error": float(np.median([abs(r["tau_error"]) for r in rs])),
                    "max_peak_deg": max(peaks) if peaks else None,
                    "median_kB": float(np.median([r["bytes"] for r in rs])) / 1024.0})
    return out


def size_against_error(rows) -> list[dict]:
    out = []
    for s in dict.fromkeys(r["sample"] for r in rows):
        for m in dict.fromkeys(r["method"] for r in rows if r["sample"] == s):
            rs = [r for r in rows if r["sample"] == s and r["method"] == m]
            peaks = [r["peak_deg"] for r in rs if r["peak_deg"] is not None]
            out.append({"sample": s, "method": m, "kB": rs[0]["bytes"] / 1024.0,
                        "max_abs_tau_error": max(abs(r["tau_error"]) for r in rs),
                        "max_peak_deg": max(peaks) if peaks else None})
    return out


def leaf_deg(depth, theta_out_from_normal_deg) -> float:
    """A tree leaf's radial angular size: 2/n across in the disk, 2/n / cos(theta) in angle."""
    return math.degrees(2.0 / (1 << depth) / max(math.cos(math.radians(theta_out_from_normal_deg)), 0.2))


def klems_patch_deg(theta_out_from_normal_deg) -> float:
    from gonio.export import klems_basis as kb
    ring = int(np.searchsorted(kb.RING_UPPER_DEG, theta_out_from_normal_deg, side="right"))
    ring = min(ring, len(kb.RING_UPPER_DEG) - 1)
    width = kb.RING_UPPER_DEG[ring] - kb.RING_LOWER_DEG[ring]
    return float(max(width, 360.0 / kb.RING_NPHI[ring] * math.sin(math.radians(theta_out_from_normal_deg))))


def verdict(rows) -> tuple[bool, str, dict]:
    per = {}
    notes = []
    for s in dict.fromkeys(r["sample"] for r in rows):
        ok = True
        for m in (f"ttree-data d{DEFAULT_DEPTH}", "klems-data"):
            rs = [r for r in rows if r["sample"] == s and r["method"] == m]
            if not rs:
                ok = False
                notes.append(f"{s} {m}: no file")
                continue
            for r in rs:
                if abs(r["tau_error"]) > 0.01:
                    ok = False
                    notes.append(f"{s} {m} theta_in {r['theta_in_deg']:g}: tau {100 * r['tau_error']:+.2f} %")
                if r["peak_deg"] is None:
                    continue
                theta_out = r["theta_in_deg"] if r["peak_kind"] != "ring" else 180.0 - r["theta_in_deg"]
                allowed = leaf_deg(DEFAULT_DEPTH, theta_out) if m.startswith("ttree") else klems_patch_deg(theta_out)
                if r["peak_deg"] > allowed and not (r.get("peak_truth_ratio") or 0.0) >= FLAT_TOP:
                    ok = False
                    notes.append(f"{s} {m} theta_in {r['theta_in_deg']:g}: peak {r['peak_deg']:.1f} deg off "
                                 f"(a cell is {allowed:.1f} deg)")
        per[s] = ok
    return all(per.values()) and bool(per), "; ".join(notes), per


def _plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    methods_ = list(dict.fromkeys(r["method"] for r in rows))
    samples = list(dict.fromkeys(r["sample"] for r in rows))
    ax = axes[0]
    width = 0.8 / max(1, len(methods_))
    for k, m in enumerate(methods_):
        vals = [max([abs(r["tau_error"]) for r in rows if r["sample"] == s and r["method"] == m] or [np.nan])
                for s in samples]
        ax.bar(np.arange(len(samples)) + k * width, 100 * np.array(vals), width, label=m)
    ax.set_xticks(np.arange(len(samples)) + 0.4 - width / 2, samples)
    ax.set_yscale("log")
    ax.set_ylabel("largest |tau_dh error| over 0, 30, 60 deg (%)")
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.legend(fontsize=7)
    ax = axes[1]
    for s in samples:
        rs = [r for r in size_against_error(rows) if r["sample"] == s and r["method"].startswith("ttree-data")]
        if rs:
            ax.plot([r["kB"] for r in rs], [100 * r["max_abs_tau_error"] + 1e-4 for r in rs], "o-", label=s)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("ttree-data file size (kB), depths " + ", ".join(str(d) for d in DEPTHS))
    ax.set_ylabel("largest |tau_dh error| (%)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="aerogel and clear, depth 5 only (a smoke run)")
    ap.add_argument("--samples", help="comma-separated subset of " + ",".join(SAMPLES))
    ap.add_argument("--no-model", action="store_true", help="leave out the model-based routes")
    ap.add_argument("--no-radiance-chain", action="store_true", help="leave out pabopto2bsdf + bsdf2klems/bsdf2ttree")
    ap.add_argument("--no-data", action="store_true", help="leave out our data-driven routes")
    ap.add_argument("--name", default="bsdf_chain", help="results name (bench/results/NAME.json)")
    ap.add_argument("--merge", nargs="+", metavar="NAME",
                    help="only merge the rows of these results files (routes run apart) into --name")
    args = ap.parse_args(argv)
    if args.merge:
        import json
        rows, errors, samples, wall = [], [], [], 0.0
        for name in args.merge:
            d = json.loads((REPO / "bench" / "results" / f"{name}.json").read_text())
            wall += float(d.get("wall_s", 0.0))
            rows += d["rows"]
            errors += d.get("errors", [])
            samples += [s for s in d["samples"] if s not in samples]
        # a route that failed in one run and was run again apart counts by its rows
        done = {f"{r['sample']} {r['method']}:" for r in rows}
        errors = [e for e in errors if not any(e.startswith(d) for d in done)]
        write(rows, errors, samples, DEPTHS, False, time.time() - wall, args.name)   # wall: the parts' sum
        return 0
    samples = args.samples.split(",") if args.samples else (("aerogel", "clear") if args.quick else SAMPLES)
    depths = (5,) if args.quick else DEPTHS
    t_all = time.time()
    rows, errors = [], []
    for k, s in enumerate(samples):
        r, e = run_sample(s, depths, not args.no_model, not args.no_radiance_chain, not args.no_data)
        rows += r
        errors += e
        # the results so far, so that a long study that is stopped still says what it found
        write(rows, errors, samples[: k + 1], depths, args.quick, t_all, args.name)
    return 0


def write(rows, errors, samples, depths, quick, t_all, name="bsdf_chain"):
    met, cause, per = verdict(rows) if not quick else (None, "", {})
    result = {"title": TITLE, "target": TARGET, "target_met": met, "target_met_per_sample": per,
              "quick": bool(quick), "samples": list(samples), "theta_in_deg": list(THETAS),
              "depths": list(depths), "summary": summarise(rows), "size_against_error": size_against_error(rows),
              "rows": rows, "errors": errors, "wall_s": round(time.time() - t_all, 1)}
    if cause:
        result["cause"] = cause
    if errors:
        result["measured"] = f"{len(errors)} route(s) failed: " + "; ".join(errors)
    result["plot"] = f"{name}.png"
    _plot(rows, REPO / "bench" / "results" / f"{name}.png")
    path = write_result(name, result)
    print(f"wrote {path} ({len(samples)} samples) after {time.time() - t_all:.0f} s", flush=True)


if __name__ == "__main__":
    sys.exit(main())
