"""Variable-resolution tensor trees (Radiance's TensorTree3 / TensorTree4 BSDF XML) written
from the measured data themselves, no model.

    export = write_data_tensor_tree(bsdf, "sample_tt.xml", depth=6, tolerance=0.02,
                                    measured={"front": [(0, 0), (30, 0), (60, 0)]})

How the file is made:

1. A full-resolution grid of 2^(depth * rank) BSDF values in the order Radiance's
   rttree_reduce reads it (src/util/rttree_reduce.c), in the Shirley-Chiu square
   parametrisation Radiance's reader looks values up in (src/common/bsdf_t.c,
   SDqueryTre; the square-to-disk map of src/common/disk2square.c, copied here exactly):
     - outgoing (ox, oy): the cell of disk2square(out_x, out_y) of the exiting vector in
       Radiance's BSDF frame.  The map is equal-area from the square to the disk, and
       the disk's area is projected solid angle, so every cell has projected solid
       angle pi / 4^depth;
     - incident, rank 4: (ix, iy), the cell of disk2square(-in_x, -in_y);
     - incident, rank 3 (isotropic): ix < 2^(depth-1) only, the cell of
       0.5 - 0.5 sin(theta_in), with the outgoing vector turned about z so that the
       incident vector lies at Radiance azimuth 180 deg; the other half of the ix range
       is not read by Radiance and is written as zeros (as bsdf2ttree does).
   An incident cell is evaluated at the measured incidence that falls inside it (so a
   file looked up at a measured incidence gives that incidence's data; one on a cell
   edge, such as 30 deg at every depth, goes to both cells), else at the cell's centre,
   where the MeasuredBSDF's rule between incidences applies.  At exactly normal
   incidence Radiance's rank-3 lookup turns the exit by an azimuth it takes from the
   signs of zeros: data that are not symmetric about the normal there (an isotropic
   sample's are) cannot be placed reliably.
2. Every outgoing cell holds the flux of its solid angle divided by its projected solid
   angle: the interpolated BRTF of the MeasuredBSDF averaged over the cell by
   stratified sub-samples, finer than the measured points wherever they are dense (a
   peak that a scan refined is resolved by its cells' sub-samples), each delta's flux
   put into the cell of its direction, and the smooth part scaled so that the cells'
   flux equals the points' (flux_points), i.e. the file's hemispherical sums are the
   measured ones.
3. rttree_reduce merges cells where the values are flat, and keeps them where the data
   are peaked.  The culling percentile is the largest (fewest leaves; a bisection) whose
   tree moves no more than `tolerance` of any incidence's flux away from where the full
   grid had it (sum |tree - grid| / sum grid, the tree read back here exactly as Radiance reads
   it) and changes no incidence's hemispherical sum by more than a quarter of
   `tolerance`; merging outgoing cells by their mean never changes the flux of the
   merged region, merging across neighbouring incidences does.
4. wrapBSDF wraps the trees into one WINDOW BSDF XML.

Frames.  Directions of the MeasuredBSDF are in the lit face's sample frame
(gonio.brtf).  The measured front faces the outside, WINDOW's front and Radiance's back
side (z < 0 of the BSDF frame, export/radiance_cal.py): a front-frame vector is
(-x, y, -z) of the Radiance vector.  The back face's own frame is the front frame turned
180 deg about y, which is Radiance's frame itself.  So

    component            lit face   Radiance incident side   wrapBSDF flag
    Transmission Front   front      z < 0                    -tf
    Reflection Front     front      z < 0                    -rf
    Transmission Back    back       z > 0                    -tb
    Reflection Back      back       z > 0                    -rb

as bsdf2ttree writes them (its -tf is input_orient -1, output_orient +1) and as
Radiance's reader maps WINDOW's names (bsdf_t.c, load_bsdf_data).
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import re
import tempfile

import numpy as np

from ..export.radiance_tools import RadianceToolError, run_tool
from ..storage.safe_write import write_text
from .disk_square import disk_to_square, square_to_disk

COMPONENT_FLAGS = {"Transmission Front": "-tf", "Reflection Front": "-rf",
                   "Transmission Back": "-tb", "Reflection Back": "-rb"}
FRONT_LIT = ("Transmission Front", "Reflection Front")
DEFAULT_DEPTH = 6
MAX_DEPTH = {3: 8, 4: 6}          # rank 4 at depth 6 is 2^24 values per component already
DEFAULT_TOLERANCE = 0.02
# the share of the tolerance an incidence's hemispherical sum may change by in the reduction
HEMISPHERICAL_SHARE = 0.25
CULL_MAX = 99.0                   # rttree_reduce's culling percentile is searched in [0, CULL_MAX]
CULL_BISECTIONS = 7
_FTINY = 1e-6                     # Radiance's FTINY (common/fvect.h), in its rank-3 lookup
_EDGE = 4e-6                      # grid positions this close to a cell edge count for both cells
_FRONT_MAP = np.array([-1.0, 1.0, -1.0])


class TensorTreeDataError(ValueError):
    """The measured data cannot be made into a tensor tree as asked."""


# --- frames ----------------------------------------------------------------------------------------------
def check_component(component: str) -> str:
    if component not in COMPONENT_FLAGS:
        raise TensorTreeDataError(f"unknown BSDF component {component!r}: expected one of {', '.join(COMPONENT_FLAGS)}")
    return component


def lit_face(component: str) -> str:
    return "front" if check_component(component) in FRONT_LIT else "back"


def radiance_from_lit(component: str, v) -> np.ndarray:
    """Radiance BSDF-frame vectors of lit-face sample-frame vectors (see the module docstring)."""
    v = np.asarray(v, dtype=float)
    return v * _FRONT_MAP if lit_face(component) == "front" else v.copy()


lit_from_radiance = radiance_from_lit      # both maps are their own inverse


def incident_sign(component: str) -> float:
    """z sign of the incident vector in Radiance's BSDF frame."""
    return -1.0 if lit_face(component) == "front" else 1.0


def exiting_sign(component: str) -> float:
    return -incident_sign(component) if component.startswith("Transmission") else incident_sign(component)


def _angles_deg(v) -> tuple[float, float]:
    v = np.asarray(v, dtype=float)
    theta = math.degrees(math.acos(max(-1.0, min(1.0, float(v[2])))))
    phi = math.degrees(math.atan2(float(v[1]), float(v[0]))) % 360.0
    return theta, phi


def _unit(theta_deg: float, phi_deg: float) -> np.ndarray:
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])


def _spin_z(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    out = np.array(v, dtype=float, copy=True)
    out[..., 0] = c * v[..., 0] - s * v[..., 1]
    out[..., 1] = s * v[..., 0] + c * v[..., 1]
    return out


# --- the incident cells ----------------------------------------------------------------------------------
@dataclasses.dataclass
class IncidentCell:
    index: tuple                 # (ix,) for rank 3, (ix, iy) for rank 4
    theta_in_deg: float          # lit-frame incidence at which the cell is evaluated
    phi_in_deg: float
    measured: bool               # a measured incidence lies in the cell and is used


def incident_cells(component: str, depth: int, rank: int, measured=(), phi_ref_deg: float = 0.0) -> list[IncidentCell]:
    """The incident cells of the grid with the lit-frame incidence each is evaluated at.
    `measured`: (theta_in, phi_in) pairs of the lit face's measured incidences."""
    n = 1 << depth
    measured = [(float(t), float(p) % 360.0) for t, p in measured]
    cells = []
    # a measured incidence on a cell boundary goes to the cells on both sides: which one
    # Radiance looks it up in depends on the last bit of the query's vector
    if rank == 3:
        where = {}
        for t, p in measured:            # the cell Radiance looks a measured incidence up in (SDqueryTre)
            s = math.sin(math.radians(t))
            for e in (-_EDGE, 0.0, _EDGE):
                ix = int(n * ((0.5 - _FTINY) - 0.5 * s + e))
                where.setdefault(min(max(ix, 0), n // 2 - 1), set()).add((t, p))
        for ix in range(n // 2):
            centre = 1.0 - 2.0 * (ix + 0.5) / n
            if ix in where:
                t, p = min(where[ix], key=lambda tp: abs(math.sin(math.radians(tp[0])) - centre))
                cells.append(IncidentCell((ix,), t, p, True))
            else:
                cells.append(IncidentCell((ix,), math.degrees(math.asin(centre)), phi_ref_deg % 360.0, False))
        return cells
    if rank != 4:
        raise TensorTreeDataError(f"tensor-tree rank must be 3 or 4, got {rank}")
    # rank 4: which measured incidences fall into which cell (Radiance's lookup of -in_x, -in_y)
    where = {}
    for t, p in measured:
        v = radiance_from_lit(component, _unit(t, p))
        sx, sy = disk_to_square(-v[0], -v[1])
        for ex in (-_EDGE, 0.0, _EDGE):
            for ey in (-_EDGE, 0.0, _EDGE):
                key = (min(max(int(n * (float(sx) + ex)), 0), n - 1), min(max(int(n * (float(sy) + ey)), 0), n - 1))
                where.setdefault(key, set()).add((t, p))
    ix, iy = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    dx, dy = square_to_disk((ix + 0.5) / n, (iy + 0.5) / n)
    for i in range(n):
        for j in range(n):
            if (i, j) in where:
                t, p = min(where[(i, j)], key=lambda tp: float(np.linalg.norm(
                    radiance_from_lit(component, _unit(*tp))[:2] + np.array([dx[i, j], dy[i, j]]))))
                cells.append(IncidentCell((i, j), t, p, True))
                continue
            vx, vy = -float(dx[i, j]), -float(dy[i, j])
            vz = incident_sign(component) * math.sqrt(max(0.0, 1.0 - vx * vx - vy * vy))
            t, p = _angles_deg(lit_from_radiance(component, np.array([vx, vy, vz])))
            cells.append(IncidentCell((i, j), t, p, False))
    return cells


# --- one incidence's outgoing cells ----------------------------------------------------------------------
def _cell_of(v_rad: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    sx, sy = disk_to_square(v_rad[..., 0], v_rad[..., 1])
    return (np.clip((sx * n).astype(int), 0, n - 1), np.clip((sy * n).astype(int), 0, n - 1))


def _subsample_counts(n_points_in_cell: np.ndarray, s_min: int = 2, s_max: int = 12) -> np.ndarray:
    """Sub-samples per cell edge: finer than the measured points wherever they are dense."""
    return np.clip(np.ceil(2.0 * np.sqrt(n_points_in_cell)).astype(int), s_min, s_max)


def outgoing_cells(bsdf, component: str, cell: IncidentCell, depth: int, rank: int) -> tuple[np.ndarray, dict]:
    """(n, n) BSDF values (1/sr) of the outgoing cells for one incident cell, and a summary
    (flux of the points and deltas, the smooth part's scale)."""
    n = 1 << depth
    cell_psa = math.pi / (n * n)
    x_in = _unit(cell.theta_in_deg, cell.phi_in_deg)
    in_rad = radiance_from_lit(component, x_in)
    if rank == 3:
        # Radiance turns the outgoing vector by -atan2(-in_y, -in_x) before the lookup; at
        # normal incidence take the azimuth the incidence was measured at
        ref = in_rad if math.hypot(in_rad[0], in_rad[1]) > 1e-9 else \
            radiance_from_lit(component, _unit(1e-3, cell.phi_in_deg))
        spin = -math.atan2(-ref[1], -ref[0])
    else:
        spin = 0.0
    fp = bsdf.flux_points(component, cell.theta_in_deg, cell.phi_in_deg)
    x_out = np.asarray(fp.x_out, dtype=float).reshape(-1, 3)
    flux = np.asarray(fp.flux, dtype=float).reshape(-1)
    out_rad = _spin_z(radiance_from_lit(component, x_out), spin) if len(x_out) else x_out
    ox, oy = _cell_of(out_rad, n) if len(x_out) else (np.zeros(0, int), np.zeros(0, int))
    counts = np.zeros((n, n))
    np.add.at(counts, (ox, oy), 1.0)
    subs = _subsample_counts(counts)
    values = np.zeros((n, n))
    z_sign = exiting_sign(component)
    for s in np.unique(subs):
        cx, cy = np.nonzero(subs == s)
        u = (np.arange(s) + 0.5) / s
        su = (cx[:, None, None] + u[None, :, None]) / n
        sv = (cy[:, None, None] + u[None, None, :]) / n
        su, sv = np.broadcast_arrays(su, sv)
        dx, dy = square_to_disk(su, sv)
        dz = z_sign * np.sqrt(np.clip(1.0 - dx * dx - dy * dy, 0.0, 1.0))
        v_rad = np.stack([dx, dy, dz], axis=-1).reshape(-1, 3)
        v_lit = lit_from_radiance(component, _spin_z(v_rad, -spin))
        f = np.asarray(bsdf.brtf(component, cell.theta_in_deg, cell.phi_in_deg, v_lit, lookup=True), dtype=float)
        f = np.where(np.isfinite(f), np.maximum(f, 0.0), 0.0)
        values[cx, cy] = f.reshape(len(cx), s * s).mean(axis=1)
    target = float(flux.sum())
    smooth = float(values.sum()) * cell_psa
    if smooth > 0.0:
        scale = target / smooth
        values *= scale
    elif target > 0.0:
        # no interpolated BRTF where the points carry flux: each point's flux in its cell
        scale = float("nan")
        np.add.at(values, (ox, oy), flux / cell_psa)
    else:
        scale = 1.0
    delta_flux = 0.0
    for direction, w in fp.deltas:
        d = _spin_z(radiance_from_lit(component, np.asarray(direction, dtype=float)), spin)
        if float(d[2]) * z_sign <= 0.0:
            raise TensorTreeDataError(f"{component} at theta_in {cell.theta_in_deg:g}: a delta at "
                                      f"{np.round(direction, 4).tolist()} lies outside the component's hemisphere")
        i, j = _cell_of(d[None, :], n)
        values[int(i[0]), int(j[0])] += float(w) / cell_psa
        delta_flux += float(w)
    return values, {"theta_in_deg": cell.theta_in_deg, "phi_in_deg": cell.phi_in_deg, "measured": cell.measured,
                    "points_flux": target, "delta_flux": delta_flux, "smooth_scale": scale}


def component_grid(bsdf, component: str, depth: int, rank: int, measured=(), phi_ref_deg: float = 0.0
                   ) -> tuple[np.ndarray, list[dict]]:
    """The full-resolution grid of one component, shaped (n/2, n, n) for rank 3 (the half
    Radiance reads) or (n, n, n, n) for rank 4, and the per-incident-cell summaries."""
    n = 1 << depth
    cells = incident_cells(component, depth, rank, measured, phi_ref_deg)
    grid = np.zeros((n // 2, n, n) if rank == 3 else (n, n, n, n), dtype=np.float32)
    notes = []
    for c in cells:
        vals, note = outgoing_cells(bsdf, component, c, depth, rank)
        grid[c.index] = vals
        notes.append(note)
    return grid, notes


# --- rttree_reduce and reading its trees back -----------------------------------------------------------
def reduce_grid(grid: np.ndarray, rank: int, depth: int, cull_percent: float) -> str:
    """rttree_reduce's tree text (no header) for a grid from component_grid."""
    with tempfile.TemporaryDirectory(prefix="gonio-ttd-") as tmp:
        path = pathlib.Path(tmp) / "grid.f32"
        np.ascontiguousarray(grid, dtype="<f4").tofile(path)
        proc = run_tool("rttree_reduce", ["-h", "-ff", "-r", str(rank), "-t", f"{cull_percent:g}",
                                          "-g", str(depth), str(path)], timeout=600)
    if "{" not in proc.stdout:
        raise RadianceToolError(f"rttree_reduce wrote no tree: {proc.stderr.strip()}")
    return proc.stdout


_TOKEN = re.compile(r"[{}]|[^\s{},]+")


def read_tree(text: str, rank: int, depth: int) -> np.ndarray:
    """The full grid a tree text stands for, as Radiance's reader sees it (bsdf_t.c,
    load_tree_data / SDlookupTre): a branch's child k has bit i of k for dimension i; a
    leaf grid of 2^(rank L) values runs with the last dimension fastest."""
    n = 1 << depth
    full = np.zeros((n,) * rank, dtype=np.float64)
    tokens = _TOKEN.findall(text)
    pos = 0

    def node(bmin, size):
        nonlocal pos
        if tokens[pos] != "{":
            raise TensorTreeDataError(f"tensor tree: expected '{{' at token {pos}, found {tokens[pos]!r}")
        pos += 1
        if tokens[pos] == "{":
            half = size // 2
            for k in range(1 << rank):
                node(tuple(bmin[i] + ((k >> i) & 1) * half for i in range(rank)), half)
        else:
            start = pos
            while tokens[pos] != "}":
                pos += 1
            vals = np.array(tokens[start:pos], dtype=float)
            if vals.size == 1:
                full[tuple(slice(b, b + size) for b in bmin)] = vals[0]
            else:
                m = round(vals.size ** (1.0 / rank))
                if m ** rank != vals.size or size % m:
                    raise TensorTreeDataError(f"tensor tree: a leaf of {vals.size} values in a node of edge {size}")
                rep = size // m
                block = vals.reshape((m,) * rank)
                for ax in range(rank):
                    block = np.repeat(block, rep, axis=ax)
                full[tuple(slice(b, b + size) for b in bmin)] = block
        if tokens[pos] != "}":
            raise TensorTreeDataError(f"tensor tree: expected '}}' at token {pos}, found {tokens[pos]!r}")
        pos += 1

    node((0,) * rank, n)
    return full


def reduction_errors(tree_full: np.ndarray, grid: np.ndarray, rank: int) -> tuple[float, float]:
    """(moved, hemispherical): over the incident cells, the largest fraction of one
    incidence's flux the tree moves from where the grid had it (sum |tree - grid| /
    sum grid), and the largest relative change of an incidence's hemispherical sum (cells
    merged across neighbouring incidences change it; merged outgoing cells do not)."""
    g = grid.astype(np.float64)
    t = tree_full[: g.shape[0]] if rank == 3 else tree_full
    axes = (-2, -1)
    total = g.sum(axis=axes)
    ok = total > 1e-9 * max(float(total.max()), 1e-30)
    if not np.any(ok):
        return 0.0, 0.0
    moved = np.abs(t - g).sum(axis=axes)[ok] / total[ok]
    hemi = np.abs(t.sum(axis=axes) - total)[ok] / total[ok]
    return float(moved.max()), float(hemi.max())


def reduce_to_tolerance(grid: np.ndarray, rank: int, depth: int, tolerance: float
                        ) -> tuple[str, float, float, float]:
    """(tree text, culling percentile, flux moved, hemispherical change) with the most
    culling (bisection over rttree_reduce's percentile) that moves <= tolerance of any
    incidence's flux and changes no incidence's hemispherical sum by more than
    HEMISPHERICAL_SHARE of tolerance."""
    def attempt(pct):
        text = reduce_grid(grid, rank, depth, pct)
        moved, hemi = reduction_errors(read_tree(text, rank, depth), grid, rank)
        return text, pct, moved, hemi, (moved <= tolerance and hemi <= HEMISPHERICAL_SHARE * tolerance)

    first = attempt(CULL_MAX)
    if first[4]:
        return first[:4]
    best = attempt(0.0)                   # no culling: only the values' printed precision differs
    lo, hi = 0.0, CULL_MAX
    for _ in range(CULL_BISECTIONS):
        mid = 0.5 * (lo + hi)
        res = attempt(mid)
        if res[4]:
            best, lo = res, mid
        else:
            hi = mid
    return best[:4]


# --- the file --------------------------------------------------------------------------------------------
@dataclasses.dataclass
class DataTensorTreeExport:
    path: pathlib.Path
    rank: int
    depth: int
    tolerance: float
    components: dict              # name -> {"cull_percent", "moved_flux", "leaves", "incidences": [...]}
    command: list[str]
    warnings: list[str] = dataclasses.field(default_factory=list)

    def to_dict(self) -> dict:
        return {"path": str(self.path), "rank": self.rank, "depth": self.depth, "tolerance": self.tolerance,
                "components": self.components, "command": self.command, "warnings": self.warnings}


def measured_incidences(run) -> dict[str, list[tuple[float, float]]]:
    """face -> the (theta_in, phi_in) pairs of a ReducedRun."""
    out: dict[str, list[tuple[float, float]]] = {}
    for inc in run.incidences:
        out.setdefault(inc.face, []).append((float(inc.theta_in_deg), float(inc.phi_in_deg) % 360.0))
    return out


def rank_for(measured: dict) -> int:
    """4 where some face was measured at more than one phi_in (away from normal incidence,
    where phi_in means nothing), else 3 (the sample is taken as isotropic)."""
    for pairs in measured.values():
        phis = {round(p, 6) for t, p in pairs if t > 1e-6}
        if len(phis) > 1:
            return 4
    return 3


def _leaf_count(text: str) -> int:
    return len(_TOKEN.findall(text)) - text.count("{") - text.count("}")


def write_data_tensor_tree(bsdf, path, *, measured: dict | None = None, depth: int | None = None,
                           tolerance: float = DEFAULT_TOLERANCE, rank: int | None = None, components=None,
                           name: str = "gonio", source: str = "") -> DataTensorTreeExport:
    """Write a tensor-tree BSDF XML of every component `bsdf` (a MeasuredBSDF) provides
    but those it has by reciprocity (or of `components`).  `measured`: face -> measured (theta_in, phi_in) pairs
    (measured_incidences(run)); it decides the rank when `rank` is None and which
    incident cells are evaluated at measured incidences."""
    measured = measured or {}
    rank = rank_for(measured) if rank is None else int(rank)
    if rank not in (3, 4):
        raise TensorTreeDataError(f"tensor-tree rank must be 3 or 4, got {rank}")
    depth = (DEFAULT_DEPTH if rank == 3 else 5) if depth is None else int(depth)
    if not (2 <= depth <= MAX_DEPTH[rank]):
        raise TensorTreeDataError(f"tensor-tree depth for rank {rank} must be in 2..{MAX_DEPTH[rank]}, got {depth}")
    if not (0.0 < tolerance < 1.0):
        raise TensorTreeDataError(f"tolerance is a fraction of the flux in (0, 1), got {tolerance}")
    available = list(bsdf.components)
    # a transmission obtained by reciprocity is not written: Radiance's reader answers both
    # directions through the sample from the one transmission tree (bsdf_t.c, SDqueryTre
    # swaps the vectors), which is that reciprocity
    names = ([c for c in available if not str(bsdf.components[c]).startswith("reciprocity")]
             if components is None else list(components))
    for c in names:
        check_component(c)
        if c not in available:
            raise TensorTreeDataError(f"component {c!r} is not in the measured data (they give {available})")
    if not names:
        raise TensorTreeDataError("the measured data give no BSDF component to write")
    path = pathlib.Path(path)
    summary: dict = {}
    warnings: list[str] = []
    with tempfile.TemporaryDirectory(prefix="gonio-ttd-") as tmp:
        args = ["-a", "t3" if rank == 3 else "t4", "-f", f"m=gonio;n={name}",
                "-C", f"Tensor tree (rank {rank}, depth {depth}) from measured data{' ' + source if source else ''}; "
                      f"gonio.bsdf.tensor_tree, culled to move <= {tolerance:g} of any incidence's flux"]
        for c in names:
            face = lit_face(c)
            pairs = measured.get(face, [])
            phi_ref = pairs[0][1] if pairs else 0.0
            grid, notes = component_grid(bsdf, c, depth, rank, pairs, phi_ref)
            text, pct, err, hemi = reduce_to_tolerance(grid, rank, depth, tolerance)
            fname = pathlib.Path(tmp) / f"{COMPONENT_FLAGS[c][1:]}.tre"
            fname.write_text(text)
            args += ["-s", "CIE-Y", COMPONENT_FLAGS[c], str(fname)]
            scales = [x["smooth_scale"] for x in notes if np.isfinite(x["smooth_scale"]) and x["points_flux"] > 1e-6]
            summary[c] = {"cull_percent": pct, "moved_flux": err, "hemispherical_change": hemi,
                          "leaves": _leaf_count(text),
                          "smooth_scale_range": [min(scales), max(scales)] if scales else None,
                          "incidences": [x for x in notes if x["measured"]]}
            if scales and (min(scales) < 0.9 or max(scales) > 1.1):
                warnings.append(f"{c}: the interpolated BRTF integrates to {1 / max(scales):.3f}..{1 / min(scales):.3f} "
                                f"of the points' flux; the cells were scaled to the points' flux")
        proc = run_tool("wrapBSDF", args, cwd=tmp)
    if "<WindowElement" not in proc.stdout:
        raise RadianceToolError(f"wrapBSDF wrote no BSDF XML: {proc.stderr.strip()}")
    write_text(path, proc.stdout)
    return DataTensorTreeExport(path=path, rank=rank, depth=depth, tolerance=tolerance, components=summary,
                                command=["wrapBSDF", *args], warnings=warnings)


def write_run_tensor_tree(run, path, **options) -> DataTensorTreeExport:
    """write_data_tensor_tree of MeasuredBSDF.from_run(run) (gonio.bsdf.measured)."""
    from .measured import MeasuredBSDF
    return write_data_tensor_tree(MeasuredBSDF.from_run(run), path, measured=measured_incidences(run),
                                  name=run.sample_name or "gonio", **options)
