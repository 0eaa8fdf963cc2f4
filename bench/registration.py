"""Study 2, registration: where a sharp feature is seen when swept up and when swept
down, against sweep speed, with and without the lag compensation of the reduction.

Positions are latched at each conversion, so what is left is the delay of the value
behind its position: the amplifier stage's first-order lag tau and the ADC's mean over
the conversion period T; gonio.reduce.samples assigns each sample the position at
t - (tau_stage + T/2) with the nominal tau of the device (0x2122).  The offset up - down
is twice the registration error of one pass (REFERENCE.md 2, fig. 3.5).

Features (gonio --bus sim, 2000 samples/s, elevation sweeps through azimuth 180 deg):

  beam        the reference beam itself (empty holder, 0.95 mA, auto-ranging: stage 0 at
              the peak, its flanks on stages 1..3)
  stage 4..7  a dim Gaussian spot (bench/dim_spot.py, sigma 0.5 deg) whose peak fills that
              stage, the gain held fixed: there the time constants are 80 us .. 4 ms and
              the uncompensated offset 2 v (tau + T/2) reaches 0.17 deg at 20 deg/s

The position of a pass is the centroid of the samples above 5 % of its maximum (the
centroid of a filtered pulse moves by exactly the filter's mean delay; the reduction's
half-maximum centroid, gonio.reduce.lag, is recorded beside it).  Each speed is swept
REPEATS times up and down; the table gives the mean offset and the spread of the pairs.
What is left after compensation at the high stages is the time constants' tolerance
(the simulated stages' true tau differ from nominal by N(0, 2 %), clipped at 5 %):
2 v dtau, up to 8 mdeg at 20 deg/s for stage 7; the host has no way to calibrate tau at
those stages except a feature like this one.

    python -m bench.registration [--quick]   -> bench/results/registration.json, registration.png
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import dataclasses
import pathlib
import sys
import tempfile

import numpy as np

from bench.stamp import REPO, RESULTS, write_result

from gonio.driver.acquisition import set_shutter
from gonio.driver.axes import all_axes
from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.execute import Executor
from gonio.measure import device_metadata
from gonio.reduce.dark import dark_from_sweeps
from gonio.reduce.electronics import Electronics
from gonio.reduce.lag import peak_position_deg
from gonio.reduce.pipeline import run_scales
from gonio.reduce.samples import sweep_samples
from gonio.scan.plan import Plan, Sweep
from gonio.scan.standard import dark_plan
from gonio.storage.raw import RawRun, RawWriter

SPEEDS = (2.0, 5.0, 10.0, 20.0, 30.0)
RATE = 2000
REPEATS = 4
FEATURES = {  # name: (simulator sample, gain stage (None: auto), half-width of the sweep, deg)
    "beam": ("empty", None, 1.5),
    "stage 4": ("bench.dim_spot:Stage4", 4, 2.5),
    "stage 5": ("bench.dim_spot:Stage5", 5, 2.5),
    "stage 6": ("bench.dim_spot:Stage6", 6, 2.5),
    "stage 7": ("bench.dim_spot:Stage7", 7, 2.5),
}
THRESHOLD = 0.05


def centroid_deg(angle_deg, current_a, threshold=THRESHOLD) -> float:
    a, i = np.asarray(angle_deg, float), np.asarray(current_a, float)
    m = i >= threshold * i.max()
    w = i[m] - threshold * i.max()
    return float(np.sum(a[m] * w) / np.sum(w))


def measure_feature(name: str, speeds, repeats: int, seed: int, workdir: pathlib.Path) -> list[dict]:
    sample, stage, half = FEATURES[name]
    spec = parse_bus_uri(f"sim?sample={sample}&seed={seed}", "bench")
    path = workdir / f"registration-{name.replace(' ', '')}.h5"
    with Device(spec) as dev:
        writer = RawWriter(path, device_metadata(dev) | {"sample_name": sample, "strategy": "registration"})
        try:
            ex = Executor(dev, writer)
            for a in all_axes(dev).values():
                a.enable()
                a.home()
            ex.run(dark_plan(RATE))
            set_shutter(dev, True)
            fixed = ((1, 0.0), (2, 0.0), (3, 180.0))
            sweeps = []
            for v in speeds:
                for r in range(repeats):
                    sweeps.append(Sweep(4, -half, half, v, RATE, "calibration", fixed, gain_stage=stage,
                                        tag=f"up:{v:g}:{r}"))
                    sweeps.append(Sweep(4, half, -half, v, RATE, "calibration", fixed, gain_stage=stage,
                                        tag=f"down:{v:g}:{r}"))
            ex.run(Plan(sweeps, strategy="registration"))
        finally:
            writer.close()
    rows = []
    with RawRun(path) as run:
        el = Electronics.from_metadata(run.attr("electronics"))
        dark = dark_from_sweeps(run.sweeps("dark"))
        scales = run_scales(run)
        groups = run.sweeps("calibration")
        for k in range(0, len(groups), 2):
            up, down = groups[k], groups[k + 1]
            v = float(up.attrs["velocity"]) / scales[4]
            pos = {}
            for lag in (True, False):
                for g, d in ((up, "up"), (down, "down")):
                    s = sweep_samples(g, el, dark, scales, None, lag=lag)
                    m = s.usable
                    a, i = s.angles_deg[4][m], s.current_a[m]
                    pos[(d, lag)] = (centroid_deg(a, i), peak_position_deg(a, i), int(np.bincount(s.stage[m][i > 0.5 * i.max()]).argmax()))
            rows.append({"feature": name, "velocity_deg_s": round(v, 6),
                         "offset_deg": pos[("up", True)][0] - pos[("down", True)][0],
                         "offset_raw_deg": pos[("up", False)][0] - pos[("down", False)][0],
                         "offset_halfmax_deg": pos[("up", True)][1] - pos[("down", True)][1],
                         "offset_halfmax_raw_deg": pos[("up", False)][1] - pos[("down", False)][1],
                         "stage_at_peak": pos[("up", True)][2],
                         "nominal_delay_s": float(el.time_constant_s[pos[("up", True)][2]] + 0.5 / RATE)})
    return rows


def summarise(rows) -> list[dict]:
    out = []
    for name in dict.fromkeys(r["feature"] for r in rows):
        for v in dict.fromkeys(r["velocity_deg_s"] for r in rows if r["feature"] == name):
            sel = [r for r in rows if r["feature"] == name and r["velocity_deg_s"] == v]
            get = lambda k: np.array([r[k] for r in sel])  # noqa: E731
            out.append({"feature": name, "velocity_deg_s": v, "pairs": len(sel), "stage_at_peak": sel[0]["stage_at_peak"],
                        "offset_deg": float(get("offset_deg").mean()),
                        "offset_spread_deg": float(get("offset_deg").std(ddof=1)) if len(sel) > 1 else 0.0,
                        "offset_raw_deg": float(get("offset_raw_deg").mean()),
                        "offset_halfmax_deg": float(get("offset_halfmax_deg").mean()),
                        "expected_raw_deg": float(2 * v * sel[0]["nominal_delay_s"])})
    return out


def plot(summary, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, name in enumerate(dict.fromkeys(s["feature"] for s in summary)):
        sel = [s for s in summary if s["feature"] == name]
        v = np.array([s["velocity_deg_s"] for s in sel])
        axes[0].plot(v, [1e3 * s["offset_raw_deg"] for s in sel], "o-", color=f"C{k}", label=name)
        axes[1].errorbar(v, [1e3 * s["offset_deg"] for s in sel], yerr=[1e3 * s["offset_spread_deg"] for s in sel],
                         fmt="o-", color=f"C{k}", capsize=3, label=name)
    for ax in axes:
        ax.set_xlabel("sweep speed (deg/s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("up - down, raw positions (mdeg)")
    axes[0].set_yscale("log")
    axes[0].set_title("without lag compensation")
    axes[1].set_ylabel("up - down, compensated (mdeg)")
    axes[1].axhspan(-10, 10, color="C2", alpha=0.1, label="target |offset| <= 10 mdeg at 20 deg/s")
    axes[1].set_title("with compensation (tau_stage + T/2, nominal tau)")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="speeds 5 and 20 deg/s, 2 pairs each")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    speeds = (5.0, 20.0) if args.quick else SPEEDS
    repeats = 2 if args.quick else REPEATS
    rows = []
    with tempfile.TemporaryDirectory(prefix="gonio-bench-") as tmp:
        for name in FEATURES:
            got = measure_feature(name, speeds, repeats, args.seed, pathlib.Path(tmp))
            rows += got
            for s in summarise(got):
                print(f"{name:>8} at {s['velocity_deg_s']:4.0f} deg/s (stage {s['stage_at_peak']}): up-down raw "
                      f"{1e3 * s['offset_raw_deg']:+8.2f} mdeg (2 v delay {1e3 * s['expected_raw_deg']:+8.2f}), "
                      f"compensated {1e3 * s['offset_deg']:+6.2f} +- {1e3 * s['offset_spread_deg']:.2f} mdeg", flush=True)
    summary = summarise(rows)
    at20 = [s for s in summary if s["velocity_deg_s"] == 20.0]
    worst20 = max((abs(s["offset_deg"]) for s in at20), default=None)
    beam20 = next((abs(s["offset_deg"]) for s in at20 if s["feature"] == "beam"), None)
    png = RESULTS / "registration.png"
    RESULTS.mkdir(parents=True, exist_ok=True)
    plot(summary, png)
    out = write_result("registration", {
        "title": "Registration: bidirectional sweeps through a sharp feature",
        "target": "|up - down| <= 0.01 deg at 20 deg/s, compensated",
        "target_met": bool(worst20 is not None and worst20 <= 0.01),
        "quick": bool(args.quick), "seed": args.seed, "rate_hz": RATE, "repeats": repeats,
        "threshold_of_centroid": THRESHOLD, "summary": {"worst_offset_at_20_deg_s": worst20,
                                                        "beam_offset_at_20_deg_s": beam20},
        "table": summary, "pairs": rows, "plot": png.name})
    print(f"wrote {out.relative_to(REPO)} and {png.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
