"""The reduced HDF5 file (docs/formats.md, format gonio-reduced/1).

    /                     attrs: format, sample_name, raw_file, calibration (JSON), metadata (JSON)
    /incidence_KK         attrs: theta_in_deg, phi_in_deg, tau (JSON TauBudget), rho (JSON or "null")
        theta_out_deg, phi_out_deg, brtf (1/sr), sigma (1/sr), solid_angle_sr     (N,) each
        grid/theta_deg (T,), grid/phi_deg (P,), grid/brtf (T, P), grid/support (T, P) bool
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import h5py

from ..reduced import IncidenceBRTF, ReducedRun, TauBudget

FORMAT = "gonio-reduced/1"


class ReducedFileError(ValueError):
    """Not a reduced gonio file."""


def _budget(t: TauBudget | None) -> str:
    return "null" if t is None else json.dumps(dataclasses.asdict(t))


def write_reduced(path, run: ReducedRun, calibration: dict | None = None, grids: dict | None = None) -> None:
    """grids: incidence index -> (theta_deg, phi_deg, values (T, P), support (T, P))."""
    with h5py.File(Path(path), "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["sample_name"] = run.sample_name
        f.attrs["metadata"] = json.dumps(run.metadata, default=str)
        f.attrs["calibration"] = json.dumps(calibration or {}, default=float)
        for k, inc in enumerate(run.incidences):
            g = f.create_group(f"incidence_{k:02d}")
            g.attrs["theta_in_deg"], g.attrs["phi_in_deg"] = inc.theta_in_deg, inc.phi_in_deg
            g.attrs["tau"], g.attrs["rho"] = _budget(inc.tau), _budget(inc.rho)
            for name in ("theta_out_deg", "phi_out_deg", "brtf", "sigma"):
                g.create_dataset(name, data=getattr(inc, name), compression="gzip", shuffle=True)
            if inc.solid_angle_sr is not None:
                g.create_dataset("solid_angle_sr", data=inc.solid_angle_sr, compression="gzip", shuffle=True)
            if grids and k in grids:
                th, ph, vals, sup = grids[k]
                gg = g.create_group("grid")
                gg.create_dataset("theta_deg", data=th)
                gg.create_dataset("phi_deg", data=ph)
                gg.create_dataset("brtf", data=vals, compression="gzip")
                gg.create_dataset("support", data=sup)


def read_reduced(path) -> ReducedRun:
    try:
        f = h5py.File(Path(path), "r")
    except OSError as e:
        raise ReducedFileError(f"{path} is not an HDF5 file: {e}") from e
    with f:
        if f.attrs.get("format") != FORMAT:
            raise ReducedFileError(f"{path} has format {f.attrs.get('format')!r}, expected {FORMAT!r} "
                                   f"(a raw file? reduce it first: gonio reduce {path} -o brtf.h5)")
        incs = []
        for name in sorted(k for k in f if k.startswith("incidence_")):
            g = f[name]
            budget = lambda s: None if s == "null" else TauBudget(**json.loads(s))  # noqa: E731
            inc = IncidenceBRTF(float(g.attrs["theta_in_deg"]), float(g.attrs["phi_in_deg"]), g["theta_out_deg"][()],
                                g["phi_out_deg"][()], g["brtf"][()], g["sigma"][()],
                                g["solid_angle_sr"][()] if "solid_angle_sr" in g else None,
                                budget(g.attrs["tau"]), budget(g.attrs["rho"]))
            incs.append(inc)
        meta = json.loads(f.attrs["metadata"])
        meta["calibration"] = json.loads(f.attrs["calibration"])
        return ReducedRun(str(f.attrs["sample_name"]), incs, meta)


def is_reduced_file(path) -> bool:
    try:
        with h5py.File(Path(path), "r") as f:
            return f.attrs.get("format") == FORMAT
    except OSError:
        return False
