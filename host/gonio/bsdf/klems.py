"""A Klems full-basis BSDF XML written from the measured data themselves (MeasuredBSDF),
with all four WINDOW matrices the run can give, in the layout of export/klems_xml.py
(klems_document, the one writer shared with the model-based files).

Each element is the average over its outgoing patch of the measured BRTF:

    B[o, i] = sum of the fluxes of incidence i (FluxPoints) in outgoing patch o / Lambda_o,

Lambda_o the patch's projected solid angle (klems_basis), a delta in its patch with its
whole flux, so the column sum sum_o Lambda_o B[o, i] is the incidence's hemispherical
value: at a measured incidence (one on a patch centre: 0, 10, 20, ... 82.5 deg) the
measured tau_dh or rho_dh.  Column i is the incidence at the centre of incident patch i
(MeasuredBSDF's rule between measured incidences: docs/exports.md, "Data-driven Klems").
Elements below zero (noise in a patch with no light) are written as 0 and their share
reported.

"Transmission Back" without back-face data comes from reciprocity.  The BSDF is
reciprocal, f(x_in, x_out) = f(x_out, x_in) for both vectors pointing away from the
sample; with the Radiance basis maps of klems_basis (Tf: x_in = M_fi b_i, x_out = M_fo b_o;
Tb: x_in = M_bi b_i, x_out = M_bo b_o, sample frame):

    Tb[o, i] = f(M_bi b_i, M_bo b_o) = f(M_bo b_o, M_bi b_i) = Tf[r(i), r(o)],
    r(k) = the patch of M_fi M_bo b_k = the patch of M_fo M_bi b_k (phi + 180 deg),

a transpose with the patches turned half a turn (in the BSDF's own units; the flux
fractions Lambda_o B[o, i] transpose as F_b[o, i] = F_f[r(i), r(o)] Lambda_o / Lambda_i).
Radiance's library reading the file checks it (tests/host/test_export_klems_data.py).
"Reflection Back" needs back-face data, or assume_symmetric (the summary says which).
"""
from __future__ import annotations

import dataclasses
import datetime
import pathlib

import numpy as np

import gonio

from ..brtf import ReducedRun
from ..export import klems_basis as kb
from ..export.klems_xml import klems_document
from ..storage.safe_write import write_text
from .measured import BACK_TO_FRONT, MeasuredBSDF, split_component

_ANGLES_DEG = 1e-6


@dataclasses.dataclass
class DataKlemsExport:
    """The matrices written from the data and what they reproduce."""

    path: pathlib.Path | None
    matrices: dict[str, np.ndarray]        # component -> (145 outgoing, 145 incident), 1/sr
    hemispherical: dict[str, np.ndarray]   # component -> (145,) sum_o Lambda_o B[o, i]
    components: dict[str, str]             # component -> how it was obtained
    measured: dict[str, list]              # component -> per measured incidence: its patch, column sum, value
    clipped_fraction: dict[str, float]     # share of the column fluxes in negative elements set to 0
    notes: list[str]

    def to_dict(self) -> dict:
        return {"path": str(self.path) if self.path else None, "basis": kb.BASIS_NAME, "written_from": "run",
                "components": self.components, "measured_incidences": self.measured,
                "hemispherical": {k: [float(x) for x in v] for k, v in self.hemispherical.items()},
                "clipped_fraction": self.clipped_fraction, "notes": self.notes}


def incidence_of_patch(component: str, i: int) -> tuple[float, float]:
    """(theta_in, phi_in) in degrees, in the lit face's frame, of incident patch i's centre."""
    side, face = split_component(component)
    inc_map, _ = kb.component_maps(component)
    x = kb.centre_vectors()[i] * inc_map
    if face == "back":
        x = x * BACK_TO_FRONT
    theta = float(np.degrees(np.arctan2(np.hypot(x[0], x[1]), x[2])))
    phi = float(np.degrees(np.arctan2(x[1], x[0])) % 360.0) if theta > _ANGLES_DEG else 0.0
    return round(theta, 9), round(phi, 9)


def outgoing_patches(component: str, x_out) -> np.ndarray:
    """Outgoing patch (N,) of lit-face-frame directions x_out (N, 3)."""
    _, face = split_component(component)
    _, out_map = kb.component_maps(component)
    x = np.atleast_2d(np.asarray(x_out, float))
    if face == "back":
        x = x * BACK_TO_FRONT
    return kb.patch_index(x * out_map)


# A point's flux is spread over a disc of its cell's solid angle (sunflower sub-points)
# where that disc crosses a patch boundary: binning whole cells by their centres put a
# Lambertian's patches 10 % off on a 1.5-deg scan (the cells straddle the boundaries).
_DISC_SUB = 16


def _disc_offsets(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    r = np.sqrt(k / n)
    a = k * np.pi * (3.0 - np.sqrt(5.0))
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def _disc_points(x, radius, offsets):
    """(N, K, 3) points on discs of angular radius (N,) about x (N, 3) at unit-disc offsets (K, 2)."""
    helper = np.where(np.abs(x[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(x, helper)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(x, e1)
    t = radius[:, None, None] * offsets[None, :, :]           # (N, K, 2) small angles
    ang = np.linalg.norm(t, axis=2)
    d = (e1[:, None, :] * t[..., :1] + e2[:, None, :] * t[..., 1:]) / np.maximum(ang, 1e-300)[..., None]
    return np.cos(ang)[..., None] * x[:, None, :] + np.sin(ang)[..., None] * d


def _basis_vectors(component: str, x_out) -> np.ndarray:
    _, face = split_component(component)
    _, out_map = kb.component_maps(component)
    x = np.atleast_2d(np.asarray(x_out, float))
    return (x * BACK_TO_FRONT if face == "back" else x) * out_map


def _boundary_distance(b: np.ndarray) -> np.ndarray:
    """Angular distance (rad, a lower bound to first order) of basis vectors (N, 3) from
    the nearest patch boundary: the ring edges in theta, the azimuth divisions."""
    theta = np.degrees(np.arctan2(np.hypot(b[:, 0], b[:, 1]), np.abs(b[:, 2])))
    edges = np.concatenate([kb.RING_LOWER_DEG[1:]])
    d_theta = np.min(np.abs(theta[:, None] - edges[None, :]), axis=1)
    ring = np.minimum(np.searchsorted(kb.RING_UPPER_DEG, theta, side="right"), kb.RING_NPHI.size - 1)
    n = kb.RING_NPHI[ring]
    phi = np.degrees(np.arctan2(b[:, 1], b[:, 0])) % 360.0
    width = 360.0 / n
    frac = (phi / width + 0.5) % 1.0                       # 0 and 1 are the patch's azimuth edges
    d_phi = np.minimum(frac, 1.0 - frac) * width * np.sin(np.radians(theta))
    d_phi = np.where(n == 1, np.inf, d_phi)
    return np.radians(np.minimum(d_theta, d_phi))


def _patch_and_boundary_distance(b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(kb.patch_index(b), _boundary_distance(b)) from one evaluation of the angles: the
    same operations as those two, so the same values, at half the cost per point."""
    theta = np.degrees(np.arctan2(np.hypot(b[:, 0], b[:, 1]), np.abs(b[:, 2])))
    ring = np.minimum(np.searchsorted(kb.RING_UPPER_DEG, theta, side="right"), kb.RING_NPHI.size - 1)
    n = kb.RING_NPHI[ring]
    phi = np.degrees(np.arctan2(b[:, 1], b[:, 0])) % 360.0
    k = np.floor(phi * n / 360.0 + 0.5).astype(int) % n
    starts = np.concatenate([[0], np.cumsum(kb.RING_NPHI)[:-1]])
    # the nearest ring edge is one of the two about theta: min |theta - edge| over them
    edges = kb.RING_LOWER_DEG[1:]
    j = np.clip(np.searchsorted(edges, theta), 1, len(edges) - 1)
    d_theta = np.minimum(np.abs(theta - edges[j - 1]), np.abs(theta - edges[j]))
    width = 360.0 / n
    frac = (phi / width + 0.5) % 1.0
    d_phi = np.minimum(frac, 1.0 - frac) * width * np.sin(np.radians(theta))
    d_phi = np.where(n == 1, np.inf, d_phi)
    return starts[ring] + k, np.radians(np.minimum(d_theta, d_phi))


def bin_fluxes(component: str, fp) -> np.ndarray:
    """(145,) the FluxPoints' fluxes per outgoing patch: each point's flux over the disc of
    its cell, each delta whole in its patch."""
    x, flux = fp.x_out, fp.flux
    radius = np.arccos(np.clip(1.0 - fp.cell_sr / (2 * np.pi), -1.0, 1.0))
    b = _basis_vectors(component, x)
    centre, dist = _patch_and_boundary_distance(b)
    straddles = dist < 1.05 * radius
    out = np.bincount(centre[~straddles], weights=flux[~straddles], minlength=kb.N_PATCHES)
    idx = np.flatnonzero(straddles)
    offsets = _disc_offsets(_DISC_SUB)
    for k0 in range(0, len(idx), 20000):
        j = idx[k0:k0 + 20000]
        sub = outgoing_patches(component, _disc_points(x[j], radius[j], offsets).reshape(-1, 3))
        out += np.bincount(sub, weights=np.repeat(flux[j] / _DISC_SUB, _DISC_SUB), minlength=kb.N_PATCHES)
    for d, f in fp.deltas:
        out[outgoing_patches(component, d[None])[0]] += f
    return out


def column(bsdf: MeasuredBSDF, component: str, i: int) -> np.ndarray:
    """(145,) fluxes per outgoing patch of incident patch i (deltas in their patches)."""
    theta, phi = incidence_of_patch(component, i)
    return bin_fluxes(component, bsdf.flux_points(component, theta, phi))


def reciprocal_patches() -> tuple[np.ndarray, np.ndarray]:
    """(r_in, r_out) of the transpose rule Tb[o, i] = Tf[r_in(i), r_out(o)] (module docstring)."""
    fi, fo = kb.component_maps("Transmission Front")
    bi, bo = kb.component_maps("Transmission Back")
    b = kb.centre_vectors()
    return kb.patch_index(b * fo * bi), kb.patch_index(b * fi * bo)


def transmission_back_by_reciprocity(tf: np.ndarray) -> np.ndarray:
    """Tb (145, 145) [outgoing, incident] from Tf by reciprocity: Tb[o, i] = Tf[r_in(i), r_out(o)]."""
    r_in, r_out = reciprocal_patches()
    return tf[np.ix_(r_in, r_out)].T


def klems_matrices(bsdf: MeasuredBSDF) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """{component: (145, 145) 1/sr} for every component the MeasuredBSDF has, and the
    clipped share of each."""
    lam = kb.patches()["projected_solid_angle"]
    matrices, clipped = {}, {}
    for comp, how in bsdf.components.items():
        if comp == "Transmission Back" and how.startswith("reciprocity"):
            continue
        flux = np.stack([column(bsdf, comp, i) for i in range(kb.N_PATCHES)], axis=1)   # [o, i]
        neg = float(-flux[flux < 0].sum())
        tot = float(np.abs(flux).sum())
        matrices[comp] = np.maximum(flux, 0.0) / lam[:, None]
        clipped[comp] = neg / tot if tot > 0 else 0.0
    if bsdf.components.get("Transmission Back", "").startswith("reciprocity"):
        matrices["Transmission Back"] = transmission_back_by_reciprocity(matrices["Transmission Front"])
        clipped["Transmission Back"] = clipped["Transmission Front"]
    return {c: matrices[c] for c in bsdf.components}, {c: clipped[c] for c in bsdf.components}


def hemispherical_sums(matrix: np.ndarray) -> np.ndarray:
    """sum_o Lambda_o B[o, i] for each incident patch i."""
    return kb.patches()["projected_solid_angle"] @ matrix


def _measured_rows(bsdf: MeasuredBSDF, comp: str, sums: np.ndarray) -> list[dict]:
    rows = []
    for t, p, v, s in bsdf.measured_incidences(comp):
        best, dist = None, np.inf
        for i in range(kb.N_PATCHES):
            ti, pi = incidence_of_patch(comp, i)
            d = abs(ti - t) + (0.0 if t < _ANGLES_DEG else min(abs(pi - p) % 360.0, 360.0 - abs(pi - p) % 360.0))
            if d < dist:
                best, dist = i, d
        rows.append({"theta_in_deg": t, "phi_in_deg": p, "measured": v, "sigma": s, "patch": int(best),
                     "on_patch_centre": bool(dist < 1e-6), "column_sum": float(sums[best]),
                     "relative_difference": float(sums[best] / v - 1.0) if v else None})
    return rows


def write_klems_data_xml(data, path, *, assume_symmetric: bool = False, source: str = "") -> DataKlemsExport:
    """Write the data-driven Klems BSDF XML of `data` (a ReducedRun or a MeasuredBSDF) to
    `path` (None: compute only); see the module docstring."""
    if isinstance(data, ReducedRun):
        bsdf = MeasuredBSDF.from_run(data, assume_symmetric=assume_symmetric)
    elif isinstance(data, MeasuredBSDF):
        bsdf = data
    else:
        raise ValueError(f"expected a ReducedRun or a MeasuredBSDF, got {type(data).__name__}")
    if "Transmission Front" not in bsdf.components and "Reflection Front" not in bsdf.components:
        raise ValueError("the run has no front-face incidence with a tau or rho budget: nothing to write")
    matrices, clipped = klems_matrices(bsdf)
    hemi = {c: hemispherical_sums(m) for c, m in matrices.items()}
    measured = {c: _measured_rows(bsdf, c, hemi[c]) for c in matrices if bsdf.components[c] == "measured"
                or bsdf.components[c].startswith("assumed")}
    notes = list(bsdf.notes)
    if "Reflection Back" not in bsdf.components:
        notes.append("Reflection Back absent: the run has no back-face incidence (measure the back face, or "
                     "pass --assume-symmetric to take the back face for the front)")
    path = pathlib.Path(path) if path is not None else None
    if path is not None:
        now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        how = "; ".join(f"{c}: {h}" for c, h in bsdf.components.items())
        comment = (f"Generated by gonio {gonio.__version__} (gonio.bsdf.klems) from the measured data"
                   f"{' of ' + source if source else ''}, {now}, no model. BTDF in 1/sr, rows outgoing, columns "
                   f"incident; measured front face = WINDOW front = outside. {how}. "
                   + " ".join(notes))
        write_text(path, klems_document(bsdf.sample_name or "gonio sample", matrices, comment))
    return DataKlemsExport(path=path, matrices=matrices, hemispherical=hemi, components=dict(bsdf.components),
                           measured=measured, clipped_fraction=clipped, notes=notes)
