"""Reduced points as CSV, one row per measured point, units in the column names:

    theta_in_deg,phi_in_deg,theta_out_deg,phi_out_deg,side,brtf_per_sr,sigma_per_sr,solid_angle_sr

side is 'transmission' (theta_out > 90) or 'reflection'; solid_angle_sr is empty where
the reduction gave no Voronoi cell.  Sample frame of DESIGN.md 3.
"""
from __future__ import annotations

import csv
import pathlib

import numpy as np

from gonio.brtf import ReducedRun

from ..storage.safe_write import replaced_atomically

COLUMNS = ("theta_in_deg", "phi_in_deg", "theta_out_deg", "phi_out_deg", "side", "brtf_per_sr",
           "sigma_per_sr", "solid_angle_sr")


def write_csv(run: ReducedRun, path) -> pathlib.Path:
    """Write every point of every incidence of `run`; returns the path."""
    path = pathlib.Path(path)
    with replaced_atomically(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for inc in run.incidences:
            sa = inc.solid_angle_sr
            for k in range(inc.brtf.size):
                t = inc.theta_out_deg[k]
                side = "transmission" if t > 90.0 else "reflection"
                values = (inc.theta_in_deg, inc.phi_in_deg, t, inc.phi_out_deg[k])
                nums = (inc.brtf[k], inc.sigma[k])
                if not all(np.isfinite(v) for v in values + nums):
                    raise ValueError(f"incidence theta_in={inc.theta_in_deg:g}, point {k}: non-finite value")
                w.writerow([f"{v:.6f}" for v in values] + [side] + [f"{v:.9g}" for v in nums]
                           + ["" if sa is None or not np.isfinite(sa[k]) else f"{sa[k]:.9g}"])
    return path
