"""Ray-tracer speed study (gonio.raytrace): rays per second, and the time to a 1 % BRTF.

  rays per second     trace() of 100000 rays, median of 3, per profile: mirror lamellas
                      (one segment), a clear pane (two interfaces, Fresnel roulette), a
                      prism sawtooth with a mirror arc and a slat; and trace_cell() of a
                      square honeycomb cell (aspect 10); each at theta_in 0, 30, 60
                      (phi_in 90)
  time to a 1 % BRTF  the rays (and seconds at the rate above) for the flux-weighted mean
                      relative sigma of the BRTF bins that hold flux to reach 1 %: the
                      sigma of N0 rays scaled by sqrt(N0 / N); 2-deg bins, exit directions
                      blurred by 1 deg (gonio raytrace --spread 1); also for the tau of the
                      incidence (1 % relative)

    python -m bench.raytrace [--quick]   -> bench/results/raytrace.json
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import sys
import time

import numpy as np

from bench.stamp import write_result
from gonio.raytrace.bins import binned_brtf, direction_bins, spread_directions
from gonio.raytrace.cell import cell_from_dict, trace_cell
from gonio.raytrace.profile import profile_from_dict
from gonio.raytrace.tracer import incident_direction, summary, trace

PROFILES = {
    "lamellas 12/15 mm, 0.85/0.10": {"period_mm": 12, "elements": [
        {"type": "mirror", "polyline": [[0, 0], [0, -15]], "reflectance_left": 0.85, "reflectance_right": 0.10}]},
    "clear pane n 1.5, 4 mm": {"period_mm": 10, "elements": [
        {"type": "interface", "polyline": [[0, 0], [10, 0]], "n_left": 1.0, "n_right": 1.5},
        {"type": "interface", "polyline": [[0, -4], [10, -4]], "n_left": 1.5, "n_right": 1.0}]},
    "prism sawtooth + mirror arcs": {"period_mm": 10, "elements": [
        {"type": "interface", "polyline": [[0, 0], [10, 0]], "n_left": 1.0, "n_right": 1.5},
        {"type": "interface", "polyline": [[0, -3], [2.5, -5], [5, -3], [7.5, -5], [10, -3]], "n_left": 1.5,
         "n_right": 1.0},
        {"type": "mirror", "arc": {"centre": [5, -9], "radius": 3, "from_deg": 180, "to_deg": 360},
         "reflectance": 0.9},
        {"type": "mirror", "polyline": [[0, -6], [0, -12]], "reflectance": 0.8}]},
}
CELLS = {
    "square honeycomb 3.5 x 35 mm, 0.96": {"depth_mm": 35, "elements": [
        {"type": "mirror", "polyline": [[0, 0], [3.5, 0], [3.5, 3.5], [0, 3.5], [0, 0]], "reflectance": 0.96}]},
}


def study(quick: bool) -> dict:
    n = 20000 if quick else 100000
    bins = direction_bins(2.0)
    rows = []
    cases = [(name, profile_from_dict(spec, name), trace) for name, spec in PROFILES.items()]
    cases += [(name, cell_from_dict(spec, name), trace_cell) for name, spec in CELLS.items()]
    for name, prof, tracer in cases:
        for theta in (0.0, 30.0, 60.0):
            x_in = incident_direction(theta, 90.0 if theta else 0.0)
            times = []
            for rep in range(1 if quick else 3):
                t0 = time.perf_counter()
                res = tracer(prof, x_in, n, seed=rep)
                times.append(time.perf_counter() - t0)
            rate = n / float(np.median(times))
            s = summary(res)
            brtf, sigma, frac = binned_brtf(bins, spread_directions(res.direction, 1.0, np.random.default_rng(1)),
                                            res.weight, n)
            held = frac > 0
            rel = float(np.sum(frac[held] * sigma[held] / brtf[held]) / np.sum(frac[held]))
            rays_brtf = n * (rel / 0.01) ** 2
            rel_tau = s["tau_sigma"] / s["tau"] if s["tau"] > 0 else float("inf")
            rays_tau = n * (rel_tau / 0.01) ** 2
            rows.append({"profile": name, "theta_in_deg": theta, "rays": n, "rays_per_second": rate,
                         "tau": s["tau"], "rho": s["rho"], "absorbed_1": s["absorbed_1"],
                         "absorbed_2": s["absorbed_2"], "absorbed_3plus": s["absorbed_3plus"],
                         "brtf_mean_relative_sigma": rel, "rays_to_1pct_brtf": rays_brtf,
                         "seconds_to_1pct_brtf": rays_brtf / rate, "rays_to_1pct_tau": rays_tau,
                         "seconds_to_1pct_tau": rays_tau / rate})
            print(f"{name:32s} theta_in {theta:4.0f}: {rate:9.0f} rays/s, tau {s['tau']:.4f}, 1 % BRTF after "
                  f"{rays_brtf:.3g} rays ({rays_brtf / rate:.3g} s), 1 % tau after {rays_tau:.3g} rays")
    return {"quick": quick, "bin_step_deg": 2.0, "spread_deg": 1.0, "cases": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    out = write_result("raytrace", study(args.quick))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
