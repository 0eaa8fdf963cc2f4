"""Slab solver study: how well gonio.models.slab agrees with two established solvers, and
what one evaluation costs (the figure a fit of the slab model multiplies).

  agreement with pythonicdisort   BRTF at the 16-stream quadrature angles, matched index
                                  (DISORT has no Fresnel faces), theta_in 30, 3 azimuths
  agreement with iadpython        total reflectance and transmittance at theta_in 0 with
                                  index mismatch and glass panes ("unpolarised" pane rule,
                                  as iadpython); 16 and 32 streams against 32 quad points
  energy                          albedo 1: R + T - 1, matched and mismatched index
  evaluation time                 one evaluation = solve at theta_in 0, 30, 60 and the BRTF
                                  on 2000 exit directions each, 16 streams, cold cache
  fit time                        gonio.fit.slab_fit on 3 x 3000 directions of the simulator's
                                  slab truth (gonio_sim, pythonicdisort-based) with 1 % noise:
                                  seconds, evaluations, parameters against the truth in sigmas

Target: a fit of a three-incidence measurement under 60 s; an evaluation at 3 incidences under 1 s (median; the machine is shared, so the
stamp's load average says how much of it was ours), agreement with DISORT
to 1e-8 at the nodes, with adding-doubling to 0.2 % at 32 streams.

    python -m bench.slab_solver [--quick]   -> bench/results/slab_solver.json
"""
from __future__ import annotations

from bench import one_blas_thread  # noqa: F401  (before numpy)

import argparse
import sys
import time

import numpy as np

from bench.stamp import write_result
from gonio.models.slab import SlabSpec
from gonio.models.slab.phase import AerogelMixture, HenyeyGreenstein, Isotropic
from gonio.models.slab.solver import SlabSolution

DISORT_CASES = [
    ("isotropic omega 0.9 T 1", 0.9, 1.0, Isotropic(), False),
    ("HG g 0.9 delta-M, omega 0.9 T 2", 0.9, 2.0, HenyeyGreenstein(0.9), True),
    ("HG g 0.5, omega 0.9999 T 5", 0.9999, 5.0, HenyeyGreenstein(0.5), True),
    ("HG g 0.7, omega 0.99 T 50", 0.99, 50.0, HenyeyGreenstein(0.7), True),
]
IAD_CASES = [
    ("n 1.4, HG 0.5, omega 0.9 T 2", 0.9, 2.0, 0.5, 1.4, None),
    ("n 1.4 + glass, HG 0.5, omega 0.9 T 2", 0.9, 2.0, 0.5, 1.4, 1.5),
    ("n 1.33, HG 0.9, omega 0.9999 T 5", 0.9999, 5.0, 0.9, 1.33, None),
    ("n 1.388 + glass, HG 0.7, omega 0.99 T 50", 0.99, 50.0, 0.7, 1.388, 1.5),
    ("n 1 + glass, isotropic, omega 0.9 T 1", 0.9, 1.0, 0.0, 1.0, 1.5),
]


def _timed(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, float(np.median(times))


def disort_rows(repeats):
    from PythonicDISORT import pydisort
    rows = []
    for name, omega, tau, phase, dm in DISORT_CASES:
        n_streams, mu0, phis = 16, np.cos(np.radians(30.0)), np.array([0.0, 1.0, 2.5])
        chi = phase.moments(n_streams + 8)
        (mu, _, _, _, u), t_ref = _timed(lambda: pydisort(tau, omega, n_streams, chi[None, :], mu0, 1.0, 0.0,
                                                          NLeg=n_streams, f_arr=chi[n_streams] if dm else 0.0),
                                         repeats)
        sol, t_mine = _timed(lambda: SlabSolution(SlabSpec(1.0, omega, tau, phase, None, n_streams, dm), 30.0),
                             repeats)
        h = n_streams // 2
        top = np.array([sol.brtf(mu[:h], p) * mu0 for p in phis]).T
        bottom = np.array([sol.brtf(mu[h:], p) * mu0 for p in phis]).T
        ref_top, ref_bottom = u(0.0, phis)[:h], u(tau, phis)[h:]
        rel = max(np.max(np.abs(top - ref_top)) / np.max(ref_top),
                  np.max(np.abs(bottom - ref_bottom)) / np.max(ref_bottom))
        rows.append({"case": name, "max_rel_diff_at_nodes": float(rel),
                     "solve_ms_gonio": 1e3 * t_mine, "solve_ms_pythonicdisort": 1e3 * t_ref})
    return rows


def iad_rows():
    import iadpython
    rows = []
    for name, omega, tau, g, n, pane in IAD_CASES:
        glass = pane or 1.0
        ur1, ut1, _, _ = iadpython.Sample(a=omega, b=tau, g=g, d=1, n=n, n_above=glass, n_below=glass,
                                          quad_pts=32).rt()
        row = {"case": name, "R_iad": float(ur1), "T_iad": float(ut1)}
        for streams in (16, 32):
            sol = SlabSolution(SlabSpec(n, omega, tau, HenyeyGreenstein(g), pane, streams, True, "unpolarised"), 0.0)
            row[f"R_rel_diff_{streams}"] = float(sol.total_reflectance / ur1 - 1.0)
            row[f"T_rel_diff_{streams}"] = float(sol.total_transmittance / ut1 - 1.0)
        rows.append(row)
    return rows


def energy_rows():
    rows = []
    for n, pane in ((1.0, None), (1.0, 1.5), (1.388, None), (1.388, 1.5)):
        row = {"case": f"n {n}" + (" + glass" if pane else "") + ", HG 0.7, T 2, theta_in 30"}
        for streams in (16, 32):
            sol = SlabSolution(SlabSpec(n, 1.0, 2.0, HenyeyGreenstein(0.7), pane, streams), 30.0)
            row[f"R_plus_T_minus_1_{streams}"] = float(sol.total_reflectance + sol.total_transmittance - 1.0)
        rows.append(row)
    return rows


def evaluation_time(repeats):
    """One fit evaluation: a fresh parameter vector (no cache) at 3 incidences."""
    rng = np.random.default_rng(1)
    theta = np.radians(rng.uniform(0.5, 89.5, 2000))
    mu_out = np.where(rng.random(2000) < 0.5, 1.0, -1.0) * np.cos(theta)
    dphi = rng.uniform(0.0, 2 * np.pi, 2000)
    times = []
    for i in range(repeats):
        spec = SlabSpec(1.388, 0.889 + 1e-4 * i, 3.94, AerogelMixture(1.388, 0.9 + 1e-4 * i), 1.5, 16)
        t0 = time.perf_counter()
        for theta_in in (0.0, 30.0, 60.0):
            SlabSolution(spec, theta_in).brtf(mu_out, dphi)
        times.append(time.perf_counter() - t0)
    return {"median_s": float(np.median(times)), "max_s": float(np.max(times)), "repeats": repeats,
            "streams": 16, "exit_directions_per_incidence": 2000, "phase": "aerogel mixture", "panes": 1.5}


def fit_time():
    """A whole fit on simulated-truth data (as many directions as a binned run has)."""
    from gonio.fit.slab_fit import SlabData, fit_slab
    from gonio_sim.samples import get_sample
    truth = {"omega": 0.9, "tau": 2.0, "g": 0.6}
    sample = get_sample("slab", **truth)
    rng = np.random.default_rng(5)
    data = []
    for theta_in in (0.0, 30.0, 60.0):
        theta = np.radians(rng.uniform(1.0, 88.0, 3000))
        phi = rng.uniform(0.0, 2 * np.pi, 3000)
        z = np.where(rng.random(3000) < 0.5, 1.0, -1.0) * np.cos(theta)
        x_out = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), z], -1)
        t = np.radians(theta_in)
        x_in = np.array([np.sin(t), 0.0, np.cos(t)])
        value = sample.brtf(np.broadcast_to(x_in, x_out.shape), x_out)
        sigma = 0.01 * value + 1e-4
        data.append(SlabData(theta_in, 0.0, z, phi - np.pi, value + sigma * rng.standard_normal(value.size), sigma))
    t0 = time.perf_counter()
    fit = fit_slab(data, "slab:hg,n=1")
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "evaluations": fit.n_evaluations, "points": 9000, "chi2_per_dof": fit.chi2_per_dof,
            "pulls": {k: (fit.values[k] - v) / fit.sigma[k] if fit.sigma[k] else None for k, v in truth.items()},
            "params": {k: fit.values[k] for k in truth}, "sigma": {k: fit.sigma[k] for k in truth}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer timing repeats")
    args = ap.parse_args(argv)
    repeats = 3 if args.quick else 15
    disort, iad, energy = disort_rows(repeats), iad_rows(), energy_rows()
    timing = evaluation_time(repeats)
    fit = fit_time()
    worst_disort = max(r["max_rel_diff_at_nodes"] for r in disort)
    worst_iad = max(max(abs(r["R_rel_diff_32"]), abs(r["T_rel_diff_32"])) for r in iad)
    met = timing["median_s"] < 1.0 and worst_disort < 1e-8 and worst_iad < 2e-3 and fit["seconds"] < 60.0
    out = write_result("slab_solver", {
        "title": "Slab solver: agreement with DISORT and adding-doubling, evaluation time",
        "target": "fit of 3 incidences < 60 s; evaluation at 3 incidences < 1 s; DISORT 1e-8 at the nodes; iadpython 0.2 % at 32 streams",
        "target_met": bool(met), "quick": bool(args.quick),
        "summary": {"fit_3_incidences_s": fit["seconds"], "evaluation_3_incidences_s": timing["median_s"], "worst_rel_diff_disort": worst_disort,
                    "worst_rel_diff_iad_32": worst_iad},
        "disort": disort, "iad": iad, "energy": energy, "evaluation": timing, "fit": fit})
    print(f"slab solver: DISORT worst {worst_disort:.1e}, iad worst (32 streams) {worst_iad:.1e}, "
          f"evaluation at 3 incidences {timing['median_s']:.3f} s, fit {fit['seconds']:.1f} s "
          f"({fit['evaluations']} evaluations, pulls {fit['pulls']}) -> {out}")
    for r in iad:
        print(f"  {r['case']:<42} R {r['R_rel_diff_16']:+.1e} / {r['R_rel_diff_32']:+.1e}   "
              f"T {r['T_rel_diff_16']:+.1e} / {r['T_rel_diff_32']:+.1e}")
    for r in energy:
        print(f"  {r['case']:<42} R+T-1 {r['R_plus_T_minus_1_16']:+.1e} / {r['R_plus_T_minus_1_32']:+.1e}")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
