"""`gonio raytrace PROFILE.json`: trace a profile at a list of incidences and write what a
measurement would give -- pab-opto files (gonio.export.pabopto, so `gonio integrate`, `fit`
and `export` read them like a measurement) and a JSON summary (raytrace_summary.json:
per incidence tau, rho, the absorbed fraction by metal reflection 1, 2, 3+, lost rays,
each with its one-sigma from the ray counts)."""
from __future__ import annotations

import json
import pathlib

from ..brtf import ReducedRun
from ..export.pabopto import WRITTEN_PATTERNS, write_pabopto
from ..storage.safe_write import replaced_atomically
import numpy as np

from .bins import direction_bins, incidence_brtf, spread_directions
from .cell import Cell, cell_from_dict, trace_cell
from .profile import Profile, profile_from_dict, read_json
from .tracer import incident_direction, summary, trace

SUMMARY_NAME = "raytrace_summary.json"


def read_geometry(path) -> Profile | Cell:
    """A profile (translation-invariant, period_mm) or a cell (honeycomb, depth_mm)."""
    data = read_json(path)
    if isinstance(data, dict) and "depth_mm" in data:
        return cell_from_dict(data, str(path))
    return profile_from_dict(data, str(path))


def raytrace_run(prof: Profile | Cell, theta_in_deg, phi_in_deg: float = 90.0, n_rays: int = 100000, seed: int = 0,
                 step_deg: float = 2.0, spread_deg: float = 0.0):
    """(ReducedRun of binned BRTFs, summary rows) for the incidences theta_in_deg at
    phi_in_deg (default 90: in the profile plane, lit from above); spread_deg > 0 blurs
    the exit directions (bins.spread_directions) before they are binned."""
    for t in theta_in_deg:
        if not 0 <= t < 90:
            raise ValueError(f"theta_in {t:g} deg: expected 0 <= theta_in < 90 (front incidence)")
    bins = direction_bins(step_deg)
    incs, rows = [], []
    for k, t in enumerate(theta_in_deg):
        phi = 0.0 if t == 0 else phi_in_deg
        x_in = incident_direction(t, phi)
        tracer = trace_cell if isinstance(prof, Cell) else trace
        res = tracer(prof, x_in, n_rays, seed=seed + k)
        exit_dirs = spread_directions(res.direction, spread_deg, np.random.default_rng([seed, k, 1]))
        incs.append(incidence_brtf(bins, t, phi, exit_dirs, res.weight, res.n_rays))
        rows.append({"theta_in_deg": float(t), "phi_in_deg": float(phi), **summary(res)})
    run = ReducedRun(sample_name=prof.name, incidences=incs,
                     metadata={"source": "gonio raytrace", "bin_step_deg": step_deg, "n_rays": n_rays,
                               "spread_deg": spread_deg})
    return run, rows


def run_command(args) -> dict:
    prof = read_geometry(args.profile)
    out = pathlib.Path(args.output)
    run, rows = raytrace_run(prof, args.theta_in, args.phi_in, args.rays, args.seed, args.bin_step,
                             args.spread)
    exported = write_pabopto(run, out)
    summary_path = out / SUMMARY_NAME
    with replaced_atomically(summary_path) as tmp:
        tmp.write_text(json.dumps({"format": "gonio-raytrace-summary", "profile": str(args.profile),
                                   "name": prof.name, "rays_per_incidence": args.rays, "seed": args.seed,
                                   "bin_step_deg": args.bin_step, "spread_deg": args.spread, "incidences": rows}, indent=1))
    return {"summary": str(summary_path), "files": [str(p) for p in exported.paths], "incidences": rows,
            "warnings": exported.warnings}


OUTPUT_PATTERNS = (*WRITTEN_PATTERNS, SUMMARY_NAME)
