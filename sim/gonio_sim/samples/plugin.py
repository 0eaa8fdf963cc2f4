"""Samples from outside: `sample=module:attr` names an object with a vectorised
brtf(x_in, x_out) (unit vectors (..., 3) in the sample frame, 1/sr) and optionally
tau_dh(x_in) and rho_dh(x_in) (x_in a 3-vector); a class is instantiated without
arguments.  Without tau_dh/rho_dh the hemispherical integrals are computed by
quadrature (base.numeric_flux, ~1e-9 for BRTFs smooth on a few-degree scale).

The object is checked when it is loaded, so a broken plug-in fails with a message that
names it rather than deep inside a simulated conversion.
"""
from __future__ import annotations

import importlib

import numpy as np

from ..geometry import direction
from .base import Sample, numeric_flux


class PluginError(ValueError):
    """A plug-in sample could not be loaded or does not behave as a BRTF."""


def _probe_directions():
    th = np.deg2rad([0.0, 20.0, 45.0, 70.0, 100.0, 135.0, 160.0, 180.0])
    ph = np.deg2rad([0.0, 30.0, 95.0, 180.0, 200.0, 270.0, 330.0, 10.0])
    return direction(th, ph)


class PluginSample(Sample):
    """Adapter from a plug-in object to the Sample interface (no front/back mirroring:
    the plug-in's brtf is taken as it is, for both sides)."""

    def __init__(self, obj, spec: str = "<object>"):
        if isinstance(obj, type):
            try:
                obj = obj()
            except Exception as e:
                raise PluginError(f"plug-in sample {spec}: instantiating {obj.__name__}() failed: {e!r}") from e
        brtf = getattr(obj, "brtf", None)
        if not callable(brtf):
            raise PluginError(f"plug-in sample {spec}: {type(obj).__name__} has no callable brtf(x_in, x_out)")
        self.obj, self.spec = obj, spec
        self.name = str(getattr(obj, "name", spec))
        x_out = _probe_directions()
        x_in = np.broadcast_to(direction(np.deg2rad(30.0), 0.0), x_out.shape)
        try:
            v = np.asarray(brtf(x_in, x_out), dtype=float)
        except Exception as e:
            raise PluginError(f"plug-in sample {spec}: brtf(x_in, x_out) raised {e!r} for arrays of shape "
                              f"{x_in.shape}; expected a vectorised function of unit vectors (..., 3)") from e
        if v.shape != x_out.shape[:-1]:
            raise PluginError(f"plug-in sample {spec}: brtf returned shape {v.shape} for inputs {x_out.shape}; "
                              f"expected {x_out.shape[:-1]} (one value per direction pair)")
        if not np.all(np.isfinite(v)) or np.any(v < 0):
            raise PluginError(f"plug-in sample {spec}: brtf returned {v.tolist()}; expected finite values >= 0 (1/sr)")

    def brtf(self, x_in, x_out):
        return np.asarray(self.obj.brtf(x_in, x_out), dtype=float)

    def smooth_brtf(self, x_in, x_out):
        return self.brtf(x_in, x_out)

    def flux(self, x_in):
        x_in = np.asarray(x_in, dtype=float)
        num = None
        out = []
        for attr, k in (("tau_dh", 0), ("rho_dh", 1)):
            fn = getattr(self.obj, attr, None)
            if callable(fn):
                v = float(fn(x_in))
                if not (np.isfinite(v) and 0.0 <= v <= 1.0 + 1e-9):
                    raise PluginError(f"plug-in sample {self.spec}: {attr}({x_in.tolist()}) = {v}; expected 0..1")
            else:
                num = num if num is not None else numeric_flux(self, x_in)
                v = num[k]
            out.append(v)
        return out[0], out[1]


def load_plugin(spec: str) -> PluginSample:
    """`module:attr` (attr may be dotted) to a sample."""
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise PluginError(f"plug-in sample {spec!r}: expected 'module:attr'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise PluginError(f"plug-in sample {spec!r}: cannot import module {module_name!r}: {e}") from e
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise PluginError(f"plug-in sample {spec!r}: module {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    return PluginSample(obj, spec)
