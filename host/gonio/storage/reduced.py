"""The reduced HDF5 file (docs/formats.md, format gonio-reduced/2).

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
import numpy as np

from ..brtf import IncidenceBRTF, ReducedRun, TauBudget
from .hdf5_open import open_hdf5
from .safe_write import replaced_atomically

FORMAT = "gonio-reduced/2"
# /1 had no face per incidence: every incidence was on the front face
FORMATS_READ = ("gonio-reduced/1", FORMAT)


class ReducedFileError(ValueError):
    """Not a reduced gonio file."""


def _finite(name: str, values) -> None:
    a = np.asarray(values, dtype=float)
    bad = np.flatnonzero(~np.isfinite(a.ravel()))
    if bad.size:
        raise ValueError(f"{name} holds {bad.size} non-finite values (first at {bad[0]}: {a.ravel()[bad[0]]}); "
                         f"a reduced file carries finite numbers only")


# None where not estimated: not halved, no neighbouring incidence
OPTIONAL_BUDGET_FIELDS = ("value_half_a", "value_half_b", "halving_reach", "sigma_pointing")


def _budget(t: TauBudget | None, where: str) -> str:
    if t is None:
        return "null"
    d = dataclasses.asdict(t)
    for k, v in d.items():
        if v is not None or k not in OPTIONAL_BUDGET_FIELDS:
            _finite(f"{where}: {k}", [v])
    return json.dumps(d, allow_nan=False)


def _json(obj, what: str) -> str:
    try:
        return json.dumps(obj, default=float, allow_nan=False)
    except ValueError as e:
        raise ValueError(f"the {what} holds a non-finite number ({e}); a reduced file carries finite numbers only") from e


def write_reduced(path, run: ReducedRun, calibration: dict | None = None, grids: dict | None = None) -> None:
    """grids: incidence index -> (theta_deg, phi_deg, values (T, P), support (T, P)).

    Every number must be finite (a NaN or an overflow is refused with where it was,
    before the file is opened); a grid's unsupported cells are marked by `support`."""
    calib = _json(calibration or {}, "calibration summary")
    budgets = []
    for k, inc in enumerate(run.incidences):
        where = f"incidence {k} (theta_in {inc.theta_in_deg:g} deg)"
        for name in ("theta_out_deg", "phi_out_deg", "brtf", "sigma"):
            _finite(f"{where}: {name}", getattr(inc, name))
        if inc.solid_angle_sr is not None:
            _finite(f"{where}: solid_angle_sr", inc.solid_angle_sr)
        _finite(f"{where}: theta_in_deg, phi_in_deg", [inc.theta_in_deg, inc.phi_in_deg])
        budgets.append((_budget(inc.tau, f"{where}: tau"), _budget(inc.rho, f"{where}: rho")))
        if grids and k in grids:
            th, ph, vals, sup = grids[k]
            _finite(f"{where}: grid axes", np.concatenate([np.ravel(th), np.ravel(ph)]))
            _finite(f"{where}: grid/brtf", np.asarray(vals)[np.asarray(sup, bool)])
    with replaced_atomically(Path(path)) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["sample_name"] = run.sample_name
        f.attrs["metadata"] = json.dumps(run.metadata, default=str)
        f.attrs["calibration"] = calib
        for k, inc in enumerate(run.incidences):
            g = f.create_group(f"incidence_{k:02d}")
            g.attrs["theta_in_deg"], g.attrs["phi_in_deg"] = inc.theta_in_deg, inc.phi_in_deg
            g.attrs["face"] = inc.face
            g.attrs["tau"], g.attrs["rho"] = budgets[k]
            for name in ("theta_out_deg", "phi_out_deg", "brtf", "sigma"):
                g.create_dataset(name, data=getattr(inc, name), compression="gzip", shuffle=True)
            if inc.solid_angle_sr is not None:
                g.create_dataset("solid_angle_sr", data=inc.solid_angle_sr, compression="gzip", shuffle=True)
            if grids and k in grids:
                th, ph, vals, sup = grids[k]
                gg = g.create_group("grid")
                gg.create_dataset("theta_deg", data=th)
                gg.create_dataset("phi_deg", data=ph)
                sup = np.asarray(sup, bool)
                gg.create_dataset("brtf", data=np.where(sup, vals, 0.0), compression="gzip")  # 0 where unsupported
                gg.create_dataset("support", data=sup)


def read_reduced(path) -> ReducedRun:
    with open_hdf5(path, f"a reduced file ({FORMAT})", ReducedFileError) as f:
        if f.attrs.get("format") not in FORMATS_READ:
            raise ReducedFileError(f"{path} has format {f.attrs.get('format')!r}, expected one of "
                                   f"{', '.join(FORMATS_READ)} "
                                   f"(a raw file? reduce it first: gonio reduce {path} -o brtf.h5)")
        incs = []
        for name in sorted(k for k in f if k.startswith("incidence_")):
            g = f[name]
            budget = lambda s: None if s == "null" else TauBudget(**json.loads(s))  # noqa: E731
            inc = IncidenceBRTF(float(g.attrs["theta_in_deg"]), float(g.attrs["phi_in_deg"]), g["theta_out_deg"][()],
                                g["phi_out_deg"][()], g["brtf"][()], g["sigma"][()],
                                g["solid_angle_sr"][()] if "solid_angle_sr" in g else None,
                                budget(g.attrs["tau"]), budget(g.attrs["rho"]), str(g.attrs.get("face", "front")))
            incs.append(inc)
        meta = json.loads(f.attrs["metadata"])
        meta["calibration"] = json.loads(f.attrs["calibration"])
        return ReducedRun(str(f.attrs["sample_name"]), incs, meta)
