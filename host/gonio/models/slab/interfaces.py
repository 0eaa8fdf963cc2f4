"""The slab's faces: Fresnel reflection between the slab (index n relative to the air
outside) and the air, optionally through a glass cover pane (index 1.5 by default) on
each face, as in aerogel glazing.  The faces are plane and parallel, so a ray keeps its
azimuth and Snell's law between air and slab holds whatever panes lie between; a pane
only changes how much is reflected.  Reflectances are unpolarised (mean of s and p), the
pane's internal reflections add incoherently, the pane does not absorb.  A ray meets the
same reflectance from either side, so everything is a function of the direction cosine
mu inside the slab.  pane_rule 'unpolarised' stacks the unpolarised reflectances of the
two interfaces instead (as iadpython's glass(), used to cross-check against it)."""
from __future__ import annotations

import numpy as np


def _fresnel_sp(n1: float, c1: np.ndarray, n2: float, c2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R_s, R_p) of one interface given the direction cosines on both sides."""
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = (n1 * c1 - n2 * c2) / (n1 * c1 + n2 * c2)
        rp = (n2 * c1 - n1 * c2) / (n2 * c1 + n1 * c2)
    return np.nan_to_num(rs * rs, nan=1.0), np.nan_to_num(rp * rp, nan=1.0)


def _cos_in(n_ratio_sin: np.ndarray) -> np.ndarray:
    """cos of the refracted angle from its sine; -1 marks total internal reflection."""
    s2 = n_ratio_sin * n_ratio_sin
    return np.where(s2 < 1.0, np.sqrt(np.clip(1.0 - s2, 0.0, None)), -1.0)


def _stack(ra: np.ndarray, rb: np.ndarray) -> np.ndarray:
    """Reflectance of two interfaces with incoherent multiple reflections between them."""
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (ra + rb - 2.0 * ra * rb) / (1.0 - ra * rb)
    return np.where((ra >= 1.0) | (rb >= 1.0), 1.0, r)


PANE_RULES = ("per_polarisation", "unpolarised")


def face_reflectance(mu_slab, n_slab: float, n_pane: float | None = None,
                     pane_rule: str = "per_polarisation") -> np.ndarray:
    """Reflectance (0..1) of a face for a ray inside the slab with direction cosine |mu_slab|."""
    if pane_rule not in PANE_RULES:
        raise ValueError(f"pane_rule must be one of {PANE_RULES}, got {pane_rule!r}")
    c_slab = np.abs(np.asarray(mu_slab, dtype=float))
    sin_slab = np.sqrt(np.clip(1.0 - c_slab * c_slab, 0.0, None))
    c_air = _cos_in(n_slab * sin_slab)
    tir = c_air < 0.0
    if n_pane is None:
        rs, rp = _fresnel_sp(n_slab, c_slab, 1.0, np.abs(c_air))
        r = 0.5 * (rs + rp)
    else:
        c_pane = _cos_in(n_slab * sin_slab / n_pane)
        tir |= c_pane < 0.0
        c_pane = np.abs(c_pane)
        rs_a, rp_a = _fresnel_sp(1.0, np.abs(c_air), n_pane, c_pane)
        rs_b, rp_b = _fresnel_sp(n_pane, c_pane, n_slab, c_slab)
        if pane_rule == "unpolarised":
            r = _stack(0.5 * (rs_a + rp_a), 0.5 * (rs_b + rp_b))
        else:
            r = 0.5 * (_stack(rs_a, rs_b) + _stack(rp_a, rp_b))
    return np.where(tir, 1.0, np.clip(r, 0.0, 1.0))


def mu_inside(mu_air, n_slab: float) -> np.ndarray:
    """Direction cosine inside the slab of a ray with |mu_air| outside (Snell)."""
    c = np.abs(np.asarray(mu_air, dtype=float))
    return np.sqrt(1.0 - (1.0 - c * c) / (n_slab * n_slab))


def mu_outside(mu_slab, n_slab: float) -> np.ndarray:
    """Direction cosine in air of a ray leaving with |mu_slab| (nan where totally reflected)."""
    c = np.abs(np.asarray(mu_slab, dtype=float))
    s2 = (1.0 - c * c) * n_slab * n_slab
    return np.where(s2 <= 1.0, np.sqrt(np.clip(1.0 - s2, 0.0, None)), np.nan)


def critical_mu(n_slab: float) -> float:
    """Direction cosine inside the slab below which a ray is totally reflected (0 if n <= 1)."""
    return float(np.sqrt(1.0 - 1.0 / (n_slab * n_slab))) if n_slab > 1.0 else 0.0
