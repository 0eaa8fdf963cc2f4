"""Which slab parameters a fit frees and which it fixes, from a model string:

    slab                          HG phase function; n, omega, tau, g free
    slab:PHASE[,KEY=VALUE...]     PHASE one of hg, isotropic, rayleigh, twoterm, aerogel
        n=1.0                     fix the index (any KEY=VALUE of a parameter fixes it)
        panes=glass|none          glass cover panes of n = 1.5 on both faces (default none)
        streams=16                discrete-ordinate streams (even, 4..64)

e.g. `slab:aerogel,panes=glass` (n, omega, tau, n_particle, f_g free) or `slab:hg,n=1`.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .phase import AerogelMixture, HenyeyGreenstein, Isotropic, PhaseFunction, Rayleigh, TwoTermHG
from .solver import GLASS_INDEX, SlabSpec

# name: (lower, upper, start, meaning)
_BOUNDS = {
    "n": (1.0, 2.5, 1.2, "index of the slab relative to air"),
    "omega": (0.0, 1.0, 0.9, "single-scattering albedo"),
    "tau": (1e-3, 500.0, 2.0, "optical thickness"),
    "g": (-0.95, 0.97, 0.5, "Henyey-Greenstein asymmetry"),
    "f": (0.0, 1.0, 0.8, "two-term HG: weight of the forward lobe"),
    "g1": (0.0, 0.97, 0.7, "two-term HG: forward asymmetry"),
    "g2": (-0.95, 0.0, -0.3, "two-term HG: backward asymmetry"),
    "n_particle": (1.01, 2.5, 1.4, "aerogel mixture: index of the particles (geometric-optics lobe)"),
    "f_g": (0.0, 1.5, 0.8, "aerogel mixture: weight of the geometric-optics lobe (1 - f_g Rayleigh)"),
}
PHASE_PARAMETERS = {"hg": ("g",), "isotropic": (), "rayleigh": (), "twoterm": ("f", "g1", "g2"),
                    "aerogel": ("n_particle", "f_g")}


def _phase(kind: str, v: dict) -> PhaseFunction:
    if kind == "hg":
        return HenyeyGreenstein(v["g"])
    if kind == "isotropic":
        return Isotropic()
    if kind == "rayleigh":
        return Rayleigh()
    if kind == "twoterm":
        return TwoTermHG(v["f"], v["g1"], v["g2"])
    return AerogelMixture(v["n_particle"], v["f_g"])


@dataclasses.dataclass(frozen=True)
class SlabParameterisation:
    """The slab as a function of a parameter vector (the free parameters, in `free` order)."""

    phase: str
    fixed: tuple[tuple[str, float], ...]
    n_pane: float | None
    n_streams: int

    @property
    def all_names(self) -> tuple[str, ...]:
        return ("n", "omega", "tau") + PHASE_PARAMETERS[self.phase]

    @property
    def free(self) -> tuple[str, ...]:
        fixed = dict(self.fixed)
        return tuple(p for p in self.all_names if p not in fixed)

    @property
    def lower(self) -> np.ndarray:
        return np.array([_BOUNDS[p][0] for p in self.free])

    @property
    def upper(self) -> np.ndarray:
        return np.array([_BOUNDS[p][1] for p in self.free])

    @property
    def start(self) -> np.ndarray:
        return np.array([_BOUNDS[p][2] for p in self.free])

    def meaning(self, name: str) -> str:
        return _BOUNDS[name][3]

    def values(self, x) -> dict[str, float]:
        return {**dict(self.fixed), **{p: float(v) for p, v in zip(self.free, x)}}

    def spec(self, x) -> SlabSpec:
        v = self.values(x)
        return SlabSpec(v["n"], v["omega"], v["tau"], _phase(self.phase, v), self.n_pane, self.n_streams)

    def describe(self) -> str:
        fixed = ", ".join(f"{k}={v:g}" for k, v in self.fixed)
        return (f"slab:{self.phase} free {', '.join(self.free)}" + (f"; fixed {fixed}" if fixed else "")
                + f"; panes {'glass n=%g' % self.n_pane if self.n_pane else 'none'}; {self.n_streams} streams")


def parse_slab_model(text: str) -> SlabParameterisation:
    """The parameterisation of a model string (module docstring); ValueError says what is wrong."""
    head, *opts = [t.strip() for t in text.split(",")]
    if head == "slab":
        kind = "hg"
    elif head.startswith("slab:"):
        kind = head[5:]
    else:
        raise ValueError(f"slab model {text!r}: expected 'slab' or 'slab:PHASE[,KEY=VALUE...]'")
    if kind not in PHASE_PARAMETERS:
        raise ValueError(f"slab model {text!r}: phase function {kind!r} unknown; expected one of "
                         f"{', '.join(PHASE_PARAMETERS)}")
    names = ("n", "omega", "tau") + PHASE_PARAMETERS[kind]
    fixed, n_pane, streams = [], None, 16
    for opt in opts:
        key, sep, value = opt.partition("=")
        key = key.strip()
        if not sep:
            raise ValueError(f"slab model {text!r}: option {opt!r} is not KEY=VALUE")
        if key == "panes":
            if value not in ("glass", "none"):
                raise ValueError(f"slab model {text!r}: panes={value!r}, expected glass or none")
            n_pane = GLASS_INDEX if value == "glass" else None
        elif key == "streams":
            if not value.isdigit() or int(value) % 2 or not 4 <= int(value) <= 64:
                raise ValueError(f"slab model {text!r}: streams={value!r}, expected an even number 4..64")
            streams = int(value)
        elif key in names:
            try:
                v = float(value)
            except ValueError:
                raise ValueError(f"slab model {text!r}: {key}={value!r} is not a number") from None
            lo, hi = _BOUNDS[key][:2]
            if not lo <= v <= hi:
                raise ValueError(f"slab model {text!r}: {key}={v:g} outside [{lo:g}, {hi:g}]")
            fixed.append((key, v))
        else:
            raise ValueError(f"slab model {text!r}: unknown option {key!r}; expected panes, streams or one "
                             f"of the parameters {', '.join(names)}")
    return SlabParameterisation(kind, tuple(fixed), n_pane, streams)
