"""What a scan strategy is: a maker of plans for one incidence.

A strategy yields plans; after each is executed it receives what was measured so far
for the incidence (a quick-look BRTF estimate at the measured directions) and may yield
another, refining where it sees fit, or stop.  Strategies never touch the device, so
they can be run against recorded or synthetic data and costed without a rig.
"""
from __future__ import annotations

import abc
import dataclasses
from typing import Generator

import numpy as np

from ..geometry import axes_for_incidence
from .plan import Plan


@dataclasses.dataclass
class Incidence:
    index: int
    theta_in_deg: float
    phi_in_deg: float
    rotation_deg: float   # sample axes that set it
    swivel_deg: float


@dataclasses.dataclass
class Look:
    """What has been measured so far for one incidence, quickly reduced."""

    azimuth_deg: np.ndarray      # detector axes of each sample (nominal)
    elevation_deg: np.ndarray
    x_out: np.ndarray            # (N, 3) sample-frame directions
    brtf: np.ndarray             # estimated BRTF, 1/sr
    sigma: np.ndarray            # its noise estimate, 1/sr
    sweep: np.ndarray            # index of the sweep each sample came from


class Strategy(abc.ABC):
    name: str = "strategy"

    @abc.abstractmethod
    def plans(self, incidence: Incidence) -> Generator[Plan, Look, None]:
        """Yields plans; each yield receives the Look after that plan ran."""


def first_plans(strategy: Strategy, incidences: list[tuple[float, float]]) -> list[Plan]:
    """Each incidence's first plan, (theta_in, phi_in) in degrees, as known before
    anything is measured: an adaptive strategy refines from the data, so only its first
    stage is known.  Each incidence asks a generator of its own from `strategy`."""
    plans = []
    for k, (theta, phi) in enumerate(incidences):
        rotation, swivel = axes_for_incidence(theta, phi)
        plans.append(next(strategy.plans(Incidence(k, theta, phi, rotation, swivel))))
    return plans


def first_stage_plan(strategy: Strategy, incidences: list[tuple[float, float]]) -> Plan:
    """One plan holding every incidence's first plan (first_plans), in incidence order:
    what `gonio plan -o` saves and a run records before it starts."""
    firsts = first_plans(strategy, incidences)
    return Plan([s for p in firsts for s in p.sweeps], list(incidences), strategy.name,
                firsts[0].parameters if firsts else {})


SIDE_CHOICES = {"transmission": ("transmission",), "reflection": ("reflection",),
                "both": ("transmission", "reflection")}


def sides_of(choice) -> tuple[str, ...]:
    """The hemispheres a strategy scans, from a user's choice: "transmission" (the
    default), "reflection", "both", or a sequence of side names."""
    if isinstance(choice, str):
        if choice not in SIDE_CHOICES:
            raise ValueError(f"sides {choice!r}: expected one of {', '.join(SIDE_CHOICES)}")
        return SIDE_CHOICES[choice]
    out = tuple(dict.fromkeys(str(c) for c in choice))
    if not out or any(c not in SIDE_CHOICES["both"] for c in out):
        raise ValueError(f"sides {choice!r}: expected 'transmission', 'reflection' or both")
    return tuple(c for c in SIDE_CHOICES["both"] if c in out)


def sides_name(sides: tuple[str, ...]) -> str:
    """The user's word for a tuple of sides (sides_of's inverse)."""
    return next(k for k, v in SIDE_CHOICES.items() if v == tuple(sides))


def scanned_sides(strategy) -> tuple[str, ...]:
    """The hemispheres a strategy scans: its own `sides`, or, for a replayed plan, the
    `sides` its parameters record (a plan without them scanned transmission)."""
    sides = getattr(strategy, "sides", None)
    if sides is None:
        plan = getattr(strategy, "plan", None)
        sides = (getattr(plan, "parameters", None) or {}).get("sides", "transmission")
    return sides_of(sides)


def retro_exclusion_of(strategy) -> float:
    """The shadow radius about the lamp a strategy planned around (retro_shadow.py),
    its own or a replayed plan's parameter, else the default."""
    from .retro_shadow import RETRO_EXCLUSION_DEG
    r = getattr(strategy, "retro_exclusion_deg", None)
    if r is None:
        plan = getattr(strategy, "plan", None)
        r = (getattr(plan, "parameters", None) or {}).get("retro_exclusion_deg", RETRO_EXCLUSION_DEG)
    return float(r)


def side_look(look: Look, frame) -> Look:
    """The samples of a Look in the hemisphere of `frame` (detector_space.Frame): what a
    strategy refines that side on."""
    m = frame.contains(look.azimuth_deg, look.elevation_deg)
    if m.all():
        return look
    return Look(look.azimuth_deg[m], look.elevation_deg[m], look.x_out[m], look.brtf[m], look.sigma[m],
                look.sweep[m])


def hemisphere_u_deg(spacing_deg: float, margin_deg: float = 0.0) -> np.ndarray:
    """u (detector_space.py) of elevation lines evenly spaced across a hemisphere,
    |u| < 90 - margin, each at the middle of its strip."""
    lo, hi = -90.0 + margin_deg, 90.0 - margin_deg
    n = int(np.floor((hi - lo) / spacing_deg))
    return lo + spacing_deg / 2 + spacing_deg * np.arange(n)


def transmission_azimuths_deg(swivel_deg: float, spacing_deg: float, margin_deg: float = 0.0) -> np.ndarray:
    """Detector azimuths whose elevation sweeps cover the transmission hemisphere of a sample
    swivelled by swivel_deg: the lab half-space behind the sample, azimuth in
    (swivel + 90, swivel + 270), normalised into (-180, 180]."""
    lo, hi = swivel_deg + 90.0 + margin_deg, swivel_deg + 270.0 - margin_deg
    n = int(np.floor((hi - lo) / spacing_deg))
    az = lo + spacing_deg / 2 + spacing_deg * np.arange(n)
    return (az + 180.0) % 360.0 - 180.0
