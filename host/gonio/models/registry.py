"""Model names and how a specification string becomes a model.

A specification is one term or several joined by '+':

    cosgauss                    the 1995 cosgauss model, its diffuse part kept >= 0 (cosgauss.py)
    cosgauss1995                the 1995 function file verbatim (negative near grazing if a1 < 0)
    trans                       Radiance 'trans' as a BRTF (radiance_trans.py); alias radiance_trans
    lambert                     constant BRTF r_hh / pi
    gauss                       Gaussian lobe about the tilted forward direction
    cospowN[_scatter]           sum of cosine powers 0..N (N = 0..12)
    cospowreal[_scatter]        two cosine powers with real exponents
    polyN[_scatter]             polynomial of degree N in the angle (N = 1..12)
    polyflatN[_scatter]         the same without the linear term (f'(0) = 0)

'_scatter' writes the block in the angle to the forward direction instead of the angle
to the outgoing hemisphere's normal.  Examples: "lambert+gauss", "cospow2+gauss".
"""
from __future__ import annotations

import re

from ..geometry.directions import check_side
from .base import Model
from .cosgauss import CosGauss
from .cosine_power import CosinePowerPair, CosinePowerSum
from .gaussian_lobe import GaussianLobe
from .lambert import Lambert
from .polynomial import PolynomialSum
from .radiance_trans import RadianceTrans
from .sum import SumModel

MODEL_NAMES = ("cosgauss", "cosgauss1995", "trans", "lambert", "gauss", "cospowN", "cospowreal", "polyN", "polyflatN")

_TERM = re.compile(r"^(?P<name>cosgauss|trans|radiance_trans|lambert|gauss|cospowreal|cospow|polyflat|poly)"
                   r"(?P<order>\d*)(?P<scatter>_scatter)?$")


def _make_term(term: str, side: str) -> Model:
    m = _TERM.match(term)
    if not m:
        raise ValueError(f"unknown model term {term!r}; known: {', '.join(MODEL_NAMES)} "
                         f"(N an order, optional suffix _scatter for cospow/poly)")
    name, order, scatter = m.group("name"), m.group("order"), bool(m.group("scatter"))
    variable = "scatter" if scatter else "normal"
    if name == "cosgauss" and order == "1995" and not scatter:
        return CosGauss(side, clip_diffuse=False)
    takes_order = name in ("cospow", "poly", "polyflat")
    if takes_order and not order:
        raise ValueError(f"model term {term!r} needs an order, e.g. {name}2")
    if not takes_order and order:
        raise ValueError(f"model term {term!r}: {name} takes no order")
    if scatter and name not in ("cospow", "cospowreal", "poly", "polyflat"):
        raise ValueError(f"model term {term!r}: only cospow/cospowreal/poly/polyflat take _scatter")
    if name == "cosgauss":
        return CosGauss(side)
    if name in ("trans", "radiance_trans"):
        return RadianceTrans(side)
    if name == "lambert":
        return Lambert(side)
    if name == "gauss":
        return GaussianLobe(side)
    if name == "cospow":
        return CosinePowerSum(int(order), variable, side)
    if name == "cospowreal":
        return CosinePowerPair(variable, side)
    return PolynomialSum(int(order), variable, flat=(name == "polyflat"), side=side)


def make_model(spec: str, side: str = "transmission") -> Model:
    """The model for a specification string (see the module docstring) on one side."""
    check_side(side)
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"model specification must be a non-empty string, got {spec!r}")
    terms = [t.strip() for t in spec.split("+")]
    if any(not t for t in terms):
        raise ValueError(f"model specification {spec!r} has an empty term")
    parts = [_make_term(t, side) for t in terms]
    return parts[0] if len(parts) == 1 else SumModel(parts)
