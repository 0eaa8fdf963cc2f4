"""One entry point per export format, for `gonio export ... --format F -o OUT`.

    format         needs      writes
    radiance-cal   model      Radiance function file (.cal)               radiance_cal.py
    klems-xml      model      LBNL/WINDOW BSDF XML, Klems full basis      klems_xml.py
    klems-data     run        the same, written from the measured data    gonio/bsdf/klems.py
                              (no model; all four matrices the run gives)
    tensor-tree    model      Radiance TensorTree3 BSDF XML (bsdf2ttree)  tensor_tree.py
    ttree-data     run        variable-resolution tensor tree (rank 3,    gonio/bsdf/tensor_tree.py
                              or 4 where phi_in was measured at several
                              values) from the measured data, no model
    pabopto        run        directory of pab-opto .dat files            pabopto.py
    csv            run        reduced points, one row each                csv_points.py
    directions     model      adaptive direction list (.txt)              direction_list.py

`model` is a TwoStageModel or the path of a fit.json (or of a bare two-stage model JSON);
`run` is a ReducedRun.  Each call returns a JSON-able summary of what was written.
"""
from __future__ import annotations

import pathlib

import numpy as np

from ..geometry.directions import unit_vectors_from_angles_deg
from ..models.adaptive import (TENSOR_TREE_MAX_DEPTH, achieved_error, adapt, error_curve, tensor_tree_depth,
                               tensor_tree_depth_needed)
from ..models.directions import forward_direction
from ..models.two_stage import TwoStageModel

FORMATS = ("radiance-cal", "klems-xml", "klems-data", "tensor-tree", "ttree-data", "pabopto", "csv", "directions")
NEEDS_MODEL = {"radiance-cal", "klems-xml", "tensor-tree", "directions"}
CURVE_TOLERANCES = (0.1, 0.05, 0.02, 0.01)


def _model(model) -> tuple[TwoStageModel, str]:
    if isinstance(model, TwoStageModel):
        return model, ""
    if isinstance(model, (str, pathlib.Path)):
        from ..fit.run_fit import read_fit_json
        two, _, _ = read_fit_json(model)
        return two, str(model)
    raise ValueError(f"expected a TwoStageModel or the path of a fit.json, got {type(model).__name__}")


def write_export(fmt: str, out, *, model=None, run=None, **options) -> dict:
    """Write format `fmt` to `out` (see the module docstring for what each needs)."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown export format {fmt!r}; known: {', '.join(FORMATS)}")
    out = pathlib.Path(out)
    if fmt in NEEDS_MODEL:
        if model is None:
            raise ValueError(f"format {fmt} is written from a fitted model: give model= (a fit.json)")
        from .slab_klems import is_slab_fit_file, write_slab_klems_xml
        if isinstance(model, (str, pathlib.Path)) and is_slab_fit_file(model):
            if fmt != "klems-xml":
                raise ValueError(f"{model} is a slab fit (gonio fit --model slab): it exports as klems-xml; "
                                 f"format {fmt} is written from a two-stage fit.json")
            res = write_slab_klems_xml(model, out, source=str(model))
            return {"format": fmt, **res.to_dict()}
        two, source = _model(model)
    elif run is None:
        raise ValueError(f"format {fmt} is written from reduced data: give run= (a ReducedRun)")

    if fmt == "radiance-cal":
        from .radiance_cal import write_radiance_cal
        path = write_radiance_cal(two, out, source=source or options.get("source", ""))
        return {"format": fmt, "path": str(path), "functions": ["gonio_brtf", "gonio_bsdf", "gonio_brtd"]}
    if fmt == "klems-xml":
        from .klems_xml import write_klems_xml
        res = write_klems_xml(two, out, source=source, **options)
        return {"format": fmt, **res.to_dict()}
    if fmt == "klems-data":
        from ..bsdf.klems import write_klems_data_xml
        res = write_klems_data_xml(run, out, assume_symmetric=bool(options.get("assume_symmetric", False)),
                                   source=options.get("source", ""))
        return {"format": fmt, **res.to_dict()}
    if fmt == "ttree-data":
        from ..bsdf.tensor_tree import DEFAULT_TOLERANCE, write_run_tensor_tree
        res = write_run_tensor_tree(run, out, depth=options.get("depth"),
                                    tolerance=float(options.get("tolerance", DEFAULT_TOLERANCE)),
                                    source=options.get("source", ""))
        return {"format": fmt, **res.to_dict()}
    if fmt == "tensor-tree":
        from .tensor_tree import write_tensor_tree
        res = write_tensor_tree(two, out, source=source, **options)
        return {"format": fmt, "path": str(res.path), "depth": res.depth, "depth_from": res.depth_from,
                "command": res.command, "warnings": res.warnings}
    if fmt == "pabopto":
        from .pabopto import write_pabopto
        res = write_pabopto(run, out, **options)
        return {"format": fmt, "paths": [str(p) for p in res.paths], "warnings": res.warnings}
    if fmt == "csv":
        from .csv_points import write_csv
        return {"format": fmt, "path": str(write_csv(run, out))}
    # directions
    from .direction_list import write_direction_list
    theta_in = float(options.get("theta_in_deg", 0.0))
    phi_in = float(options.get("phi_in_deg", 0.0))
    side = options.get("side", "transmission")
    tolerance = float(options.get("tolerance", 0.02))
    x_in = unit_vectors_from_angles_deg(theta_in, phi_in)
    func = lambda d: np.maximum(two.brtf(x_in, d), 0.0)
    disc = adapt(func, side, tolerance, peak_directions=forward_direction(x_in, side),
                 max_level=int(options.get("max_level", 9)))
    peak = forward_direction(x_in, side)
    err = achieved_error(disc, func, extra_test=peak)
    curve = None
    if options.get("curve", True):
        # number of directions against achieved error: the same model at the other tolerances
        others = tuple(t for t in CURVE_TOLERANCES if not np.isclose(t, tolerance))
        curve = error_curve(func, side, tolerances=others, peak_directions=peak, uniform_levels=(),
                            max_level=int(options.get("max_level", 9)))["adaptive"]
        curve.append({"tolerance": tolerance, "n_directions": disc.n_directions, "max_rel": err["max_rel"],
                      "rms_rel": err["rms_rel"], "tensor_tree_depth": tensor_tree_depth(disc),
                      "tensor_tree_depth_needed": tensor_tree_depth_needed(disc)})
        curve.sort(key=lambda r: -r["tolerance"])
    warnings = []
    needed = tensor_tree_depth_needed(disc)
    if needed > TENSOR_TREE_MAX_DEPTH:
        warnings.append(f"these directions' finest edge ({disc.finest_edge_deg():.2f} deg) needs tensor-tree "
                        f"depth {needed}; `--format tensor-tree` caps it at {TENSOR_TREE_MAX_DEPTH}")
    path = write_direction_list(disc, out, achieved=err, theta_in_deg=theta_in, phi_in_deg=phi_in, curve=curve,
                                warnings=warnings)
    return {"format": fmt, "path": str(path), **err, "curve": curve, "warnings": warnings}
