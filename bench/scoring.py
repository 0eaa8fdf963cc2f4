"""Scores of a measured incidence against the simulator's truth: |tau_dh error| and the
BRTF error, the same for the strategy lab and for real runs on the simulated rig.

tau: the measured points go through the reduction's own integration (merge repeated
directions, then gonio.sphere.integrate_incidence, as gonio.reduce.pipeline does),
compared with the sample's exact tau_dh (gonio_sim.truth.tau_dh).

BRTF error: RMS over solid angle of ln(measured / truth) where the instrument-averaged
truth (what eq. 3.3 gives on an ideal rig) is above 1 % of its maximum.  "Measured" is
the linear interpolant on the spherical Delaunay triangles of the measured points
(gonio.sphere.interpolate, what the trapezoid rule integrates) at a fixed test set of
directions, so a strategy is scored on how well its data represent the BRTF everywhere,
not only where it happened to measure.  The test set is a spherical Fibonacci set over
the transmission hemisphere (40,000 points, 0.72 deg apart); where the truth is above
1e-3 of its maximum and changes by more than 10 % to a neighbour, a point is replaced
by a 7 x 7 grid over its cell (0.10 deg apart), so narrow peaks, rings and band edges
are sampled finely; every test point carries its cell's solid angle as its weight.
Test points outside the measured region (the grazing band a plan leaves out) are not
scored; the share of the weight they hold is reported.  Measured values below 1e-6 of
the maximum (noise around zero) count as that floor.

The truth of a test set is cached in bench/.cache (a few seconds per sample and
incidence to build).
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from gonio import sphere
from gonio.brtf import IncidenceBRTF, TauBudget
from gonio.geometry import angles_deg_from_unit_vectors
from gonio.sphere.directions import to_hemisphere_frame
from gonio_sim import truth

CACHE = Path(__file__).resolve().parent / ".cache"
N_COARSE = 40_000
CHILDREN = 7
FEATURE_FLOOR = 1e-3     # refine test cells above this fraction of the maximum ...
FEATURE_CHANGE = 0.10    # ... that change by more than this (relative) to a neighbour
SCORE_FRACTION = 0.01    # score where the truth is above 1 % of its maximum
VALUE_FLOOR = 1e-6       # measured values below this fraction of the maximum count as it


@dataclasses.dataclass(frozen=True)
class TestSet:
    x: np.ndarray          # (N, 3) sample-frame directions, transmission hemisphere
    weight_sr: np.ndarray  # (N,) solid angle of each test point's cell
    truth: np.ndarray      # (N,) instrument-averaged BRTF, 1/sr


@dataclasses.dataclass
class Score:
    tau: float
    tau_true: float
    budget: TauBudget | None
    brtf_log_rms: float | None
    brtf_unscored_share: float | None   # weight of scored test points outside the measured region
    points: int                         # measured directions after merging

    @property
    def tau_rel_error(self) -> float:
        return (self.tau - self.tau_true) / self.tau_true

    def to_dict(self) -> dict:
        return {"tau_dh": self.tau, "tau_dh_true": self.tau_true, "tau_rel_error": self.tau_rel_error,
                "brtf_log_rms": self.brtf_log_rms, "brtf_unscored_share": self.brtf_unscored_share,
                "merged_points": self.points,
                "budget": dataclasses.asdict(self.budget) if self.budget else None}


def fibonacci_transmission(n: int) -> np.ndarray:
    """n directions spread evenly over the transmission hemisphere (z < 0)."""
    k = np.arange(n)
    z = -(k + 0.5) / n
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def _children(x: np.ndarray, side_rad: float, m: int) -> np.ndarray:
    """m x m grid over the square cell of side side_rad around each direction (K, 3)."""
    helper = np.where(np.abs(x[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    e1 = np.cross(x, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(x, e1)
    o = ((np.arange(m) + 0.5) / m - 0.5) * side_rad
    u, v = np.meshgrid(o, o, indexing="ij")
    c = x[:, None, :] + u.ravel()[None, :, None] * e1[:, None, :] + v.ravel()[None, :, None] * e2[:, None, :]
    c = c.reshape(-1, 3)
    return c / np.linalg.norm(c, axis=1, keepdims=True)


def _truth(sample, theta_in, phi_in, x) -> np.ndarray:
    t, p = angles_deg_from_unit_vectors(x)
    return truth.instrument_brtf(sample, theta_in, phi_in, t, p)


def test_set(sample: str, theta_in_deg: float, phi_in_deg: float = 0.0) -> TestSet:
    """The cached test set of one sample and incidence (built on first use)."""
    CACHE.mkdir(exist_ok=True)
    path = CACHE / f"testset_{sample}_{theta_in_deg:g}_{phi_in_deg:g}_{N_COARSE}.npz"
    if path.exists():
        d = np.load(path)
        return TestSet(d["x"], d["w"], d["f"])
    x = fibonacci_transmission(N_COARSE)
    x = x[x[:, 2] < -1e-3]
    w = np.full(len(x), 2.0 * math.pi / N_COARSE)
    f = _truth(sample, theta_in_deg, phi_in_deg, x)
    _, nb = cKDTree(x).query(x, k=7)
    top = f.max()
    lf = np.log(np.maximum(f, FEATURE_FLOOR * 1e-3 * top))
    change = np.max(np.abs(lf[nb[:, 1:]] - lf[:, None]), axis=1)
    refine = (np.max(f[nb], axis=1) > FEATURE_FLOOR * top) & (change > math.log1p(FEATURE_CHANGE))
    side = math.sqrt(2.0 * math.pi / N_COARSE)
    xc = _children(x[refine], side, CHILDREN)
    xc = xc[xc[:, 2] < -1e-3]
    fc = _truth(sample, theta_in_deg, phi_in_deg, xc)
    keep = ~refine
    out = TestSet(np.concatenate([x[keep], xc]),
                  np.concatenate([w[keep], np.full(len(xc), w[0] / CHILDREN**2)]),
                  np.concatenate([f[keep], fc]))
    np.savez_compressed(path, x=out.x, w=out.weight_sr, f=out.truth)
    return out


def tau_of_points(x_out, brtf, sigma, theta_in_deg: float, phi_in_deg: float) -> tuple[TauBudget, IncidenceBRTF]:
    """tau_dh of measured points by the reduction's own steps (pipeline.reduce_incidence)."""
    merged = sphere.merge_directions(np.asarray(x_out, float), np.asarray(brtf, float), np.asarray(sigma, float))
    theta, phi = angles_deg_from_unit_vectors(merged.vectors)
    inc = IncidenceBRTF(theta_in_deg, phi_in_deg, theta, phi, merged.values, merged.sigmas)
    inc = sphere.integrate_incidence(inc, sides=(sphere.TRANSMISSION,))
    return inc.tau, inc


def tau_value_of_points(x_out, brtf, sigma) -> tuple[float, sphere.Hemisphere]:
    """The reduction's tau_dh value (sphere.hemisphere_value: trapezoid, its P2 correction
    and the missing-band estimate) without the Voronoi half of its budget, which costs
    most of its CPU time; same merge, same triangulation, same number as TauBudget.value."""
    merged = sphere.merge_directions(np.asarray(x_out, float), np.asarray(brtf, float), np.asarray(sigma, float))
    theta, phi = angles_deg_from_unit_vectors(merged.vectors)
    hemi = sphere.prepare_hemisphere(theta, phi, merged.values, merged.sigmas, sphere.TRANSMISSION)
    return sphere.hemisphere_value(hemi), hemi


def brtf_error(hemi: sphere.Hemisphere, ts: TestSet) -> tuple[float, float]:
    """(RMS over solid angle of ln(interpolated / truth) where truth > 1 % of its max,
    share of that region's weight outside the measured region) for a prepared
    transmission hemisphere of measured points."""
    top = float(ts.truth.max())
    scored = ts.truth > SCORE_FRACTION * top
    q = to_hemisphere_frame(ts.x[scored], sphere.TRANSMISSION)
    got = sphere.interpolate(hemi.require_triangulation(), hemi.merged.values, q)
    ok = ~np.ma.getmaskarray(got)
    w = ts.weight_sr[scored]
    lr = np.log(np.maximum(np.ma.getdata(got)[ok], VALUE_FLOOR * top) / ts.truth[scored][ok])
    rms = float(np.sqrt(np.sum(w[ok] * lr**2) / np.sum(w[ok]))) if ok.any() else float("nan")
    return rms, float(w[~ok].sum() / w.sum())


def score_incidence(inc: IncidenceBRTF, sample: str, with_brtf: bool = True) -> Score:
    """Score a reduced incidence (read from a file `gonio reduce` wrote)."""
    tau_true = truth.tau_dh(sample, inc.theta_in_deg, inc.phi_in_deg)
    rms = share = None
    if with_brtf:
        hemi = sphere.prepare_hemisphere(inc.theta_out_deg, inc.phi_out_deg, inc.brtf, inc.sigma,
                                         sphere.TRANSMISSION)
        rms, share = brtf_error(hemi, test_set(sample, inc.theta_in_deg, inc.phi_in_deg))
    return Score(inc.tau.value, tau_true, inc.tau, rms, share, len(inc.brtf))


def score_look(look, sample: str, theta_in_deg: float, phi_in_deg: float = 0.0, brtf: bool = True) -> Score:
    """Score a Look (the strategy lab's measurement) with the fast tau path."""
    tau, hemi = tau_value_of_points(look.x_out, look.brtf, look.sigma)
    tau_true = truth.tau_dh(sample, theta_in_deg, phi_in_deg)
    rms = share = None
    if brtf:
        rms, share = brtf_error(hemi, test_set(sample, theta_in_deg, phi_in_deg))
    return Score(tau, tau_true, None, rms, share, len(hemi.merged.values))
