"""Export a two-stage model as a Radiance tensor tree (TensorTree3, isotropic) by running
Radiance's own bsdf2ttree on the exported function file:

    bsdf2ttree -t3 -g DEPTH -t PCTCULL -f model.cal +forward -backward gonio_bsdf

+forward -backward: light arriving from the outside, Radiance's back side, which is the
measured side (export/radiance_cal.py), giving "Transmission Front" and "Reflection
Front" in WINDOW's terms.  DEPTH defaults to what the adaptive discretisation of the
model needs (models/adaptive.py, tensor_tree_depth) at the incidences fitted.
"""
from __future__ import annotations

import dataclasses
import pathlib
import tempfile

import numpy as np

from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.adaptive import TENSOR_TREE_MAX_DEPTH, adapt, tensor_tree_depth, tensor_tree_depth_needed
from ..models.directions import forward_direction
from ..models.two_stage import TwoStageModel
from ..storage.safe_write import write_text
from .radiance_cal import write_radiance_cal
from .radiance_tools import RadianceToolError, run_tool


@dataclasses.dataclass
class TensorTreeExport:
    path: pathlib.Path
    depth: int
    depth_from: str                   # "given" or the adaptive discretisation's summary
    command: list[str]
    warnings: list[str] = dataclasses.field(default_factory=list)


def depth_for(model: TwoStageModel, tolerance: float = 0.02, theta_in_deg=None, warnings: list | None = None
              ) -> tuple[int, str]:
    """Tensor-tree depth from the adaptive discretisation of the transmission at each theta_in,
    capped at TENSOR_TREE_MAX_DEPTH; where the discretisation needs more, a warning is
    appended to `warnings` (and the summary says so)."""
    thetas = theta_in_deg if theta_in_deg is not None else sorted({model.theta_in_range_deg[0],
                                                                  0.5 * sum(model.theta_in_range_deg),
                                                                  model.theta_in_range_deg[1]})
    depths, notes = [], []
    for t in thetas:
        x_in = unit_vectors_from_angles_deg(float(t), 0.0)
        side = "transmission" if model.transmission is not None else "reflection"
        disc = adapt(lambda d: np.maximum(model.brtf(x_in, d), 0.0), side, tolerance,
                     peak_directions=forward_direction(x_in, side), max_level=8)
        depths.append(tensor_tree_depth(disc))
        needed = tensor_tree_depth_needed(disc)
        notes.append(f"theta_in {t:g}: {disc.n_directions} directions, finest edge {disc.finest_edge_deg():.2f} deg"
                     + (f" (needs depth {needed}, capped at {TENSOR_TREE_MAX_DEPTH})"
                        if needed > TENSOR_TREE_MAX_DEPTH else ""))
        if needed > TENSOR_TREE_MAX_DEPTH and warnings is not None:
            warnings.append(f"theta_in {t:g} deg: the adaptive discretisation to {tolerance:g} of the maximum has "
                            f"edges of {disc.finest_edge_deg():.2f} deg, which need tensor-tree depth {needed}; "
                            f"the tree is built at the cap {TENSOR_TREE_MAX_DEPTH} (cells ~"
                            f"{np.degrees(2.0 / 2 ** TENSOR_TREE_MAX_DEPTH):.2f} deg), so finer features are "
                            f"averaged over a cell")
    return max(depths), f"adaptive discretisation to {tolerance:g} of the maximum: " + "; ".join(notes)


def write_tensor_tree(model: TwoStageModel, path, *, depth: int | None = None, cull_percent: float = 90.0,
                      tolerance: float = 0.02, source: str = "") -> TensorTreeExport:
    """Write a TensorTree3 BSDF XML for `model` with bsdf2ttree (see the module docstring)."""
    warnings: list[str] = []
    if depth is None:
        depth, why = depth_for(model, tolerance, warnings=warnings)
    else:
        why = "given"
    if not (2 <= int(depth) <= 9):
        raise ValueError(f"tensor-tree depth must be in 2..9, got {depth}")
    path = pathlib.Path(path)
    with tempfile.TemporaryDirectory(prefix="gonio-ttree-") as tmp:
        cal = write_radiance_cal(model, pathlib.Path(tmp) / "model.cal", source=source)
        args = ["-p", "-t3", "-g", str(int(depth)), "-t", f"{cull_percent:g}", "-f", str(cal),
                "+forward", "-backward", "gonio_bsdf"]
        proc = run_tool("bsdf2ttree", args, cwd=tmp)
    if "<WindowElement" not in proc.stdout:
        raise RadianceToolError(f"bsdf2ttree wrote no BSDF XML: {proc.stderr.strip()}")
    write_text(path, proc.stdout)
    return TensorTreeExport(path=path, depth=int(depth), depth_from=why, command=["bsdf2ttree", *args],
                            warnings=warnings)
