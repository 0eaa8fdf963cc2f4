"""Samples with ground truth.

    get_sample("aerogel")                 a built-in (see BUILTIN)
    get_sample("lambert", tau=0.8)        with its parameters (Python API)
    get_sample("mypkg.mod:MySample")      a plug-in (samples/plugin.py)
    get_sample("pabopto:a.dat,b.dat")     a tabulated sample (samples/pabopto.py)
"""
from __future__ import annotations

from .aerogel import Aerogel
from .base import Band, Delta, Ring, Sample
from .honeycomb import Honeycomb
from .lamella import Lamella
from .laminate import Laminate
from .pabopto import PabOptoError, Tabulated, load_pabopto
from .plugin import PluginError, PluginSample, load_plugin
from .polymer import Polymer
from .simple import Clear, Empty, Lambert
from .slab import Slab

BUILTIN = {
    "empty": Empty,
    "lambert": Lambert,
    "aerogel": Aerogel,
    "polymer": Polymer,
    "clear": Clear,
    "honeycomb": Honeycomb,
    "lamella": Lamella,
    "laminate": Laminate,
    "slab": Slab,
}

__all__ = ["BUILTIN", "Band", "Delta", "Ring", "Sample", "get_sample", "PabOptoError", "PluginError",
           "Aerogel", "Clear", "Empty", "Honeycomb", "Lamella", "Laminate", "Lambert", "Polymer", "PluginSample", "Slab", "Tabulated"]


def get_sample(spec=None, **params) -> Sample:
    """A sample from a name, a 'module:attr' plug-in, 'pabopto:FILES', or an object with
    a brtf method; None is the empty holder."""
    if spec is None:
        spec = "empty"
    if isinstance(spec, Sample):
        if params:
            raise ValueError(f"sample parameters {sorted(params)} given with a ready Sample object")
        return spec
    if not isinstance(spec, str):
        return PluginSample(spec, repr(spec))
    name = spec.strip()
    if name in BUILTIN:
        try:
            return BUILTIN[name](**params)
        except TypeError as e:
            raise ValueError(f"sample {name!r}: {e}") from e
    if params:
        raise ValueError(f"sample parameters {sorted(params)} apply to built-in samples only")
    if name.lower().startswith("pabopto:"):
        return load_pabopto(name)
    if ":" in name:
        return load_plugin(name)
    raise ValueError(f"unknown sample {spec!r}: expected one of {sorted(BUILTIN)}, 'module:attr' (a plug-in) "
                     f"or 'pabopto:FILE[,FILE...]' (a tabulated sample)")
