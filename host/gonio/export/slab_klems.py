"""The fitted slab model (gonio fit --model slab, fit/slab_fit.py) as a Klems full-basis
BSDF file: Transmission Front and Reflection Front, the diffuse part patch-averaged like
the other models' (klems_xml.klems_matrix: Gauss nodes in every outgoing and incident
patch), and the slab's two collimated parts -- the beam transmitted unscattered
(direct_transmittance, with delta-M's forward peak) and the mirror reflection of the
faces (specular_reflectance) -- each put whole into the diagonal patch that holds the
straight-through or mirror direction (klems_basis: both sit on the diagonal), averaged
over the incident patch's theta nodes like the diffuse part.  So every column sums to
the slab's total transmittance or reflectance averaged over its incident patch (tested
against SlabSolution's own hemispherical fractions; the 75-90 deg ring's average is
8.7 % above the value at its nominal 82.5 deg for a slab of tau 2).

The slab is isotropic about its normal: its BRTF depends on theta_in, the exit cosine
and the azimuth from the beam's travel only, and the same for both faces (a
homogeneous slab with equal panes is the same seen from either side), so the back
components equal the front ones and are not written; Radiance answers light from the
other side from these by reciprocity.
"""
from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np

from ..models.slab.parameterisation import parse_slab_model
from ..models.slab.solver import SlabSpec, solve_slab
from ..storage.safe_write import write_text
from . import klems_basis as kb
from .klems_xml import hemispherical_sums, klems_document, klems_matrix

SLAB_FIT_FORMAT = "gonio-slab-fit"
COMPONENTS = ("Transmission Front", "Reflection Front")


class SlabFitFileError(ValueError):
    """A file given as a slab fit is not one (or not a usable one)."""


def is_slab_fit_file(path) -> bool:
    """True for a JSON file whose "format" is gonio-slab-fit (what gonio fit --model slab writes)."""
    p = pathlib.Path(path)
    if p.suffix.lower() != ".json" or not p.is_file():
        return False
    try:
        with open(p, encoding="utf-8") as f:
            return json.load(f).get("format") == SLAB_FIT_FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def read_slab_fit(path) -> tuple[SlabSpec, dict]:
    """(the fitted slab, the fit.json's contents) of a slab fit file."""
    try:
        with open(path, encoding="utf-8") as f:
            d = json.load(f)
    except (OSError, ValueError) as e:
        raise SlabFitFileError(f"{path}: cannot be read as a slab fit ({e})") from None
    if d.get("format") != SLAB_FIT_FORMAT:
        raise SlabFitFileError(f"{path}: format {d.get('format')!r}, expected {SLAB_FIT_FORMAT!r} "
                               f"(gonio fit --model slab)")
    try:
        param = parse_slab_model(d["model"])
        x = [float(d["params"][p]) for p in param.free]
    except (KeyError, TypeError, ValueError) as e:
        raise SlabFitFileError(f"{path}: the slab fit's model or parameters are incomplete ({e})") from None
    if d.get("undetermined"):
        names = ", ".join(u.get("name", "?") if isinstance(u, dict) else str(u) for u in d["undetermined"])
        d.setdefault("_warnings", []).append(f"the fit left {names} undetermined: the file holds the values "
                                              f"it stopped at, which the data did not fix")
    return param.spec(x), d


class SlabBSDF:
    """The slab's diffuse BRTF for pairs of sample-frame directions (the interface
    klems_xml.klems_matrix evaluates): x_in toward the source (z > 0), x_out leaving."""

    def __init__(self, spec: SlabSpec, sample_name: str = "slab"):
        self.spec = spec
        self.sample_name = sample_name
        self.transmission = self.reflection = True      # klems_xml asks which sides exist

    def brtf(self, x_in, x_out) -> np.ndarray:
        x_in, x_out = np.broadcast_arrays(np.asarray(x_in, float), np.asarray(x_out, float))
        shape = x_in.shape[:-1]
        xi, xo = x_in.reshape(-1, 3), x_out.reshape(-1, 3)
        theta = np.round(np.degrees(np.arccos(np.clip(xi[:, 2], -1.0, 1.0))), 9)
        if np.any(theta >= 90.0):
            raise ValueError("incident directions must lie above the sample (z > 0)")
        travel = np.arctan2(-xi[:, 1], -xi[:, 0])          # the beam's horizontal direction
        dphi = np.arctan2(xo[:, 1], xo[:, 0]) - travel
        mu = np.clip(xo[:, 2], -1.0, 1.0)
        out = np.zeros(len(xi))
        ok = mu != 0.0
        for t in np.unique(theta):
            sel = ok & (theta == t)
            out[sel] = solve_slab(self.spec, float(t)).brtf(mu[sel], dphi[sel])
        return out.reshape(shape)


@dataclasses.dataclass
class SlabKlemsExport:
    path: pathlib.Path | None
    matrices: dict[str, np.ndarray]
    hemispherical: dict[str, np.ndarray]
    collimated: dict[str, list[float]]
    warnings: list[str]

    def to_dict(self) -> dict:
        return {"path": str(self.path) if self.path else None, "basis": kb.BASIS_NAME, "model": "slab",
                "components": list(self.matrices),
                "hemispherical": {k: [float(x) for x in v] for k, v in self.hemispherical.items()},
                "collimated_per_ring": self.collimated, "warnings": self.warnings}


def incident_thetas(ring: int, n_incident: int) -> tuple[np.ndarray, np.ndarray]:
    """(theta_in (K,), weights (K,) summing to 1) over which klems_matrix averages the
    incident patches of a ring (its Gauss nodes; the nominal theta for n_incident 1): the
    collimated parts are averaged alike, so a column sums to the patch's average."""
    if n_incident == 1:
        return np.array([kb.RING_THETA_DEG[ring]]), np.ones(1)
    idx, vec, w = kb.patch_nodes(n_incident)
    first = int(np.flatnonzero(kb.patches()["ring"] == ring)[0])
    sel = idx == first
    theta = np.round(np.degrees(np.arccos(np.clip(vec[sel, 2], -1.0, 1.0))), 9)
    t_u, inv = np.unique(theta, return_inverse=True)
    return t_u, np.bincount(inv, weights=w[sel])


def slab_klems_matrices(spec: SlabSpec, *, n_sub: int = 8, n_incident: int = 3
                        ) -> tuple[dict[str, np.ndarray], dict[str, list[float]]]:
    """{component: (145, 145) 1/sr} with the collimated parts on the diagonal, and the
    collimated fraction per ring of incident patches."""
    bsdf = SlabBSDF(spec)
    lam = kb.patches()["projected_solid_angle"]
    ring = kb.patches()["ring"]
    matrices, collimated = {}, {}
    for comp in COMPONENTS:
        m, _ = klems_matrix(bsdf, comp, n_sub=n_sub, n_incident=n_incident)
        per_ring = []
        for r in range(len(kb.RING_THETA_DEG)):
            thetas, weights = incident_thetas(r, n_incident)
            sols = [solve_slab(spec, float(t)) for t in thetas]
            parts = [s.direct_transmittance if comp.startswith("Transmission") else s.specular_reflectance
                     for s in sols]
            f = float(np.dot(weights, parts))
            idx = np.flatnonzero(ring == r)
            m[idx, idx] += f / lam[idx]
            per_ring.append(float(f))
        matrices[comp] = m
        collimated[comp] = per_ring
    return matrices, collimated


def write_slab_klems_xml(fit_path, path, *, n_sub: int = 8, n_incident: int = 3, source: str = "") -> SlabKlemsExport:
    """Write the Klems BSDF XML of the slab fitted in `fit_path` to `path` (None: compute only)."""
    spec, d = read_slab_fit(fit_path)
    matrices, collimated = slab_klems_matrices(spec, n_sub=n_sub, n_incident=n_incident)
    name = str(d.get("sample_name") or d.get("sample") or "slab")
    params = ", ".join(f"{k}={v:.6g}" for k, v in d["params"].items())
    comment = (f"gonio slab model ({d['model']}: {params}); diffuse part patch-averaged, the collimated "
               f"transmission and mirror reflection in the diagonal patches" + (f"; from {source}" if source else ""))
    path = pathlib.Path(path) if path is not None else None
    if path is not None:
        write_text(path, klems_document(name, matrices, comment))
    return SlabKlemsExport(path, matrices, {c: hemispherical_sums(m) for c, m in matrices.items()}, collimated,
                           list(d.get("_warnings", [])))
