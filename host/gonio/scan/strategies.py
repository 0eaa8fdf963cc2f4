"""Scan strategies by name (the --strategy of gonio plan/measure)."""
from __future__ import annotations

from .adaptive1995 import Adaptive1995
from .features import Features
from .refine import Refine
from .uniform import Uniform

_STRATEGIES = {"uniform": Uniform, "adaptive": Adaptive1995, "refine": Refine, "features": Features}


def register(name: str, cls) -> None:
    _STRATEGIES[name] = cls


def make_strategy(name: str, rate_hz: int | None = None, spacing_deg: float | None = None,
                  sides: str | None = None, retro_exclusion_deg: float | None = None):
    """A strategy with its own defaults, unless rate, spacing, the hemispheres it scans
    (sides: transmission, reflection or both) or the shadow radius about the lamp
    (retro_exclusion_deg, scan/retro_shadow.py) are given."""
    if name not in _STRATEGIES:
        raise ValueError(f"unknown strategy {name!r}; expected one of {', '.join(sorted(_STRATEGIES))}")
    cls = _STRATEGIES[name]
    kw = {}
    if rate_hz is not None:
        kw["rate_hz"] = rate_hz
    if spacing_deg is not None:
        kw["spacing_deg"] = spacing_deg
    if sides is not None:
        kw["sides"] = sides
    if retro_exclusion_deg is not None:
        kw["retro_exclusion_deg"] = retro_exclusion_deg
    return cls(**kw)
