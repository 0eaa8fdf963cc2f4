"""Exiting rays to a BRTF on outgoing-direction bins, with sigma from the ray counts.

Bins: rings of theta_out, `step_deg` wide, over both hemispheres (90 / step_deg must be
a whole number), each ring cut into nearly square cells in phi_out (round(360
sin(theta_c) / step) of them, at least one).  The ring edges sit at half steps, so each
pole is one cap bin of radius step/2 with its point on the pole (a beam straight through
lands in a bin whose point is where it goes, and the Voronoi cell of that point, which
`gonio integrate` weights it with, is the bin); at the equator a half ring on either side
keeps the hemispheres apart.  A bin's BRTF is
its flux fraction over its projected solid angle, integral cos(theta) dOmega =
|sin^2 theta_2 - sin^2 theta_1| / 2 dphi, so the bins' BRTF integrated back with that
weight gives tau and rho exactly; a delta (a clear pane's straight beam) fills the bin it
falls in.  sigma is the standard error of the mean over rays (binomial for unit weights);
an empty bin gets the value one ray in it would give, not 0, so that a fit weights it.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..brtf import IncidenceBRTF


@dataclasses.dataclass
class DirectionBins:
    step_deg: float
    edges_deg: np.ndarray       # (rings + 1,) ring edges in theta_out
    ring_first: np.ndarray      # (rings,) index of the ring's first bin
    ring_count: np.ndarray      # (rings,) bins in the ring
    theta_c: np.ndarray         # (bins,) deg
    phi_c: np.ndarray           # (bins,) deg
    projected_sr: np.ndarray    # (bins,) integral |cos theta| dOmega
    solid_sr: np.ndarray        # (bins,) integral dOmega

    def index(self, direction: np.ndarray) -> np.ndarray:
        """The bin of each unit direction (N, 3)."""
        theta = np.degrees(np.arccos(np.clip(direction[:, 2], -1.0, 1.0)))
        phi = np.degrees(np.arctan2(direction[:, 1], direction[:, 0])) % 360.0
        ring = np.clip(np.searchsorted(self.edges_deg, theta, side="right") - 1, 0, len(self.ring_count) - 1)
        cnt = self.ring_count[ring]
        j = np.minimum((phi / 360.0 * cnt).astype(int), cnt - 1)
        return self.ring_first[ring] + j


def direction_bins(step_deg: float = 2.0) -> DirectionBins:
    if not (0 < step_deg <= 30) or abs(90.0 / step_deg - round(90.0 / step_deg)) > 1e-9:
        raise ValueError(f"bin step {step_deg:g} deg: expected 90 / step a whole number, step in (0, 30]")
    half = int(round(90.0 / step_deg))
    front = [0.0] + [(i + 0.5) * step_deg for i in range(half)] + [90.0]
    front = sorted(set(min(e, 90.0) for e in front))
    edges = np.array(front + [180.0 - e for e in reversed(front[:-1])])
    first, count, tc, pc, proj, solid = [], [], [], [], [], []
    for i in range(len(edges) - 1):
        t1, t2 = np.radians(edges[i]), np.radians(edges[i + 1])
        cap = i == 0 or i == len(edges) - 2
        c = 1 if cap else max(1, int(round(360.0 * np.sin(0.5 * (t1 + t2)) / step_deg)))
        first.append(sum(count))
        count.append(c)
        centre = (0.0 if i == 0 else 180.0) if cap else np.degrees(0.5 * (t1 + t2))
        tc.extend([centre] * c)
        pc.extend(((np.arange(c) + 0.5) * 360.0 / c).tolist() if not cap else [0.0])
        proj.extend([abs(np.sin(t2) ** 2 - np.sin(t1) ** 2) / 2.0 * 2 * np.pi / c] * c)
        solid.extend([(np.cos(t1) - np.cos(t2)) * 2 * np.pi / c] * c)
    return DirectionBins(step_deg=float(step_deg), edges_deg=edges, ring_first=np.array(first), ring_count=np.array(count),
                         theta_c=np.array(tc), phi_c=np.array(pc), projected_sr=np.array(proj),
                         solid_sr=np.array(solid))


def binned_brtf(bins: DirectionBins, direction: np.ndarray, weight: np.ndarray, n_rays: int):
    """(brtf, sigma, fraction) per bin from the exiting rays' directions and weights."""
    leaving = weight > 0
    idx = bins.index(direction[leaving])
    nb = len(bins.theta_c)
    s1 = np.bincount(idx, weights=weight[leaving], minlength=nb) / n_rays
    s2 = np.bincount(idx, weights=weight[leaving] ** 2, minlength=nb) / n_rays
    sig_frac = np.sqrt(np.maximum(s2 - s1 ** 2, 0.0) / n_rays)
    sig_frac = np.where(s1 > 0, sig_frac, 1.0 / n_rays)
    return s1 / bins.projected_sr, sig_frac / bins.projected_sr, s1


def incidence_brtf(bins: DirectionBins, theta_in_deg: float, phi_in_deg: float, direction, weight,
                   n_rays: int) -> IncidenceBRTF:
    brtf, sigma, _ = binned_brtf(bins, direction, weight, n_rays)
    return IncidenceBRTF(theta_in_deg=float(theta_in_deg), phi_in_deg=float(phi_in_deg),
                         theta_out_deg=bins.theta_c.copy(), phi_out_deg=bins.phi_c.copy(), brtf=brtf, sigma=sigma,
                         solid_angle_sr=bins.solid_sr.copy())


def spread_directions(direction: np.ndarray, spread_deg: float, rng) -> np.ndarray:
    """Each direction turned by a random small angle, a 2-D Gaussian of spread_deg (one
    sigma per axis) about it: the beam's divergence and the surfaces' slight waviness
    that a perfect profile lacks.  A ray never changes hemisphere by it (one that would
    keeps its direction), so tau and rho stay as traced."""
    if spread_deg <= 0:
        return direction
    d = np.asarray(direction, float)
    helper = np.where(np.abs(d[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(d, helper)
    e1 /= np.maximum(np.linalg.norm(e1, axis=1), 1e-300)[:, None]
    e2 = np.cross(d, e1)
    g = rng.standard_normal((len(d), 2)) * np.radians(spread_deg)
    ang = np.hypot(g[:, 0], g[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        u = (g[:, :1] * e1 + g[:, 1:] * e2) / np.where(ang > 0, ang, 1.0)[:, None]
    out = np.cos(ang)[:, None] * d + np.sin(ang)[:, None] * u
    keep = (np.sign(out[:, 2]) != np.sign(d[:, 2])) | (np.linalg.norm(d, axis=1) == 0)
    out[keep] = d[keep]
    return out
