"""Direct-hemispherical transmittance tau_dh (and reflectance rho_dh) of one incidence
with its error budget, eq. 2.59: integral over the hemisphere of BRTF cos(alpha) dOmega.

Two rules over the measured region, the spherical convex hull of the data:

* Voronoi midpoint rule (eq. 3.6): sum BRTF_i cos(alpha_i) Psi_i, Psi_i the Voronoi
  cell of point i clipped to the measured region.
* Trapezoid rule: the integral of the linear interpolant over the spherical
  Delaunay triangles, cosine weight integrated per triangle (trapezoid.py).

value = trapezoid + (quadratic - trapezoid) + the estimated contribution of the
unmeasured part (missing_band.py): the trapezoid rule corrected by its own error as the
quadratic (P2) rule through the same values estimates it (quadratic.py), outside an
evenly rastered region (the peak block) whose trapezoid rule is left as it is.  On the
simulated rig's aerogel (refine, 50 seeds) the corrected value's error is 4.7 times
smaller than the trapezoid's (rms 9.3e-5 against 4.4e-4, which was -|Q - T| every
time).  The corrected value's own error comes from the same rule on every other line
when the caller has lines (the reduction: reduce/line_halves.py, halving_sigma); without
them the size of the correction, |Q - T|, stands in: a bound, ~4x the error on the
simulated aerogel.  The budget
(gonio.brtf.TauBudget, one sigma, absolute):

* sigma_statistical: sqrt(sum (w_i sigma_i)^2) with w_i the weights of the linear
  estimator that gives `value` (trapezoid, its P2 correction -- linear in the values,
  quadratic.quadratic_correction_weights -- and band estimate): eq. 3.7 for that rule.
  The eq. 3.7 sum with Voronoi weights is reported alongside.
* sigma_reference: |value| * sqrt(r_Sigma^2 + r_R0^2), the relative sigmas of the
  reference-beam integral Sigma and the lamp reference R0 given by the caller; they
  scale every point alike (fully correlated), so they do not average down.
* sigma_discretisation: given the values from each half of the lines (halves) and
  if their trapezoid rules moved by at least half of what the correction predicts
  (halving_reach), max |half - value| / (2^2 - 1), the P2 value's own error
  (halving_sigma); given halves that did not, the larger of max |half - value| and
  |quadratic - trapezoid|; without halves
  |quadratic - trapezoid|, the quadratic (P2) rule through the same vertex values with
  gradients estimated from the data (quadratic.py): the curvature the trapezoid rule
  ignores, the size of the correction made with it (in the peak block's raster: the
  raster's own halves instead, added in quadrature).  (|Voronoi - trapezoid| is O(h) on sweep
  patterns and misjudges the trapezoid's O(h^2) error by orders of magnitude either
  way; the Voronoi value is still reported.)
* sigma_missing: model uncertainty of the unmeasured part: the grazing band's
  (missing_band.py) and, where the caller names a hole inside the measured region (the
  detector's shadow about the lamp), the hole's (missing_hole.py), in quadrature.  The
  hole's estimate is the interpolation across it that the rules above already hold;
  missing_estimate names it with the band's, and coverage leaves the hole out.

Negative BRTF values (dark-subtracted noise) enter as they are: clipping them would
bias tau upward.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..brtf import IncidenceBRTF, TauBudget
from ..geometry.directions import REFLECTION, SIDES, TRANSMISSION
from .checks import as_nonnegative_scalar
from .directions import DEFAULT_EQUATOR_TOL_RAD, to_hemisphere_frame
from .hemisphere import EmptyHemisphereError, Hemisphere, prepare_hemisphere
from .triangulation import DegenerateDirectionsError
from .merge import DEFAULT_MERGE_TOL_RAD
from .missing_band import MissingBand, estimate_missing_band
from .missing_hole import MissingHole, estimate_missing_hole
from .quadratic import quadratic_correction, quadratic_correction_weights
from .trapezoid import trapezoid_cos_weights_sr
from .voronoi import voronoi_solid_angles_sr


@dataclasses.dataclass(frozen=True, eq=False)
class HemisphereIntegral:
    """tau_dh or rho_dh of one hemisphere: the budget and what it was computed from."""

    budget: TauBudget
    side: str
    n_points: int                       # input points in the hemisphere (equator included)
    n_merged_away: int                  # of those, folded into a repeated direction
    sigma_statistical_voronoi: float    # eq. 3.7 with the Voronoi weights cos(alpha_i) Psi_i
    missing: MissingBand
    max_edge_deg: float                 # longest triangle edge: the widest gap interpolated across
    voronoi_cells_sr: np.ndarray        # (M,) Psi_i clipped to the measured region, per merged point
    trapezoid_weights_sr: np.ndarray    # (M,) cos-weighted trapezoid weights, per merged point
    hemisphere: Hemisphere
    hole: MissingHole | None = None     # the unmeasured cap inside the region, if the caller named one


def hemisphere_value(hemi: Hemisphere, raster_region=None) -> float:
    """tau_dh's (or rho_dh's) value alone -- trapezoid, its P2 correction (outside
    raster_region, (M,) bool per merged point, as in integrate_hemisphere) and the
    missing-band estimate -- without the Voronoi half of the budget, which costs most of
    integrate_hemisphere's time: the same number as its budget.value."""
    return hemisphere_values(hemi, raster_region)[0]


def hemisphere_values(hemi: Hemisphere, raster_region=None) -> tuple[float, float]:
    """(hemisphere_value, the trapezoid rule plus the same missing-band estimate): a
    half's two rules, for halving_sigma and its check."""
    tri = hemi.require_triangulation()
    f = hemi.merged.values
    w_trap = trapezoid_cos_weights_sr(tri)
    band = estimate_missing_band(tri, f, float(w_trap.sum()))
    trapezoid = float(w_trap @ f) + band.estimate
    return trapezoid + float(quadratic_correction_weights(tri, exclude=raster_region) @ f), trapezoid


# The P2 rule's error falls as h^2 on the rig's line patterns (its gradients come from
# the data, to O(h) across anisotropic triangles: cos^n lobes on meridian lines 10, 6, 3,
# 1.5 deg apart give errors -1.8e-4, -5.8e-5, -1.3e-5, -3.7e-6 for n = 1), so the value
# from every other line (twice the spacing) is off by ~2^2 times as much and
# |Q(2h) - Q(h)| / (2^2 - 1) estimates Q(h)'s own error: 1.0..3.1x the actual error for
# cos^1, cos^2 and cos^20 lobes on lines 10, 6 and 3 deg apart (7.5x for cos^8 at 6 deg;
# tests/host/test_line_halves.py).  Assuming h^3 (/7) understated it up to 2.3x.
HALVING_ORDER = 2


# The halving's factor 1 / (2^2 - 1) holds where the rules are in their asymptotic range.
# The check: at twice the spacing the trapezoid rule's error is 2^2 times its error at
# h, so |T(2h) - T(h)| should be about 3 |Q - T|.  Where the halves' trapezoid moved less
# than half of that, the order is not verified -- the halves kept the curving lines in
# both (a lamella's refinement strips, kept whole by line_halves' span rule), or the P2
# correction swings with the spacing near a band's edge -- and the budget takes, as
# Roache's grid convergence index does for an unverified order, a factor of safety of 3
# on the halving estimate (the halves' full spread), and |Q - T| if that is larger.
# (Simulated lamella, 100 seeds, runs in one lamp state outside 2 sigma of the truth at
# their true incidence with |Q - T| alone: 12 of 39, reach 0.00-0.26 in all; seeds 9,
# 16, 17: the trapezoid 1.2e-4 low, the P2 value 3.1e-5 low, the halves within 3e-6.)
MIN_HALVING_REACH = 0.5
UNVERIFIED_ORDER_SAFETY = 3.0


def halving_reach(value: float, trapezoid: float, halves) -> float:
    """max |T(half) - T| / ((2^p - 1) |Q - T|): the share of the trapezoid's error, as the
    P2 correction estimates it, that the halves' own trapezoid rules show (~1 when the
    halving probes where the integrand curves; inf without a correction to probe)."""
    seen = max(abs(float(h[1]) - trapezoid) for h in halves)
    expected = (2.0**HALVING_ORDER - 1.0) * abs(value - trapezoid)
    return float("inf") if expected == 0.0 else seen / expected


def halving_sigma(value: float, halves) -> float:
    """The discretisation sigma of `value` from the values of the same rule on the two
    halves of its lines (every other line each): max |half - value| / (2^p - 1).
    halves: two (value, trapezoid) pairs, or two values."""
    vals = [float(h[0]) if isinstance(h, (tuple, list)) else float(h) for h in halves]
    return max(abs(v - value) for v in vals) / (2.0**HALVING_ORDER - 1.0)


def integrate_hemisphere(hemi: Hemisphere, *, rel_sigma_reference_beam: float = 0.0,
                         rel_sigma_lamp_reference: float = 0.0, raster_region=None,
                         sigma_raster_region: float = 0.0, halves=None, hole=None) -> HemisphereIntegral:
    """tau_dh (transmission) or rho_dh (reflection) of a prepared hemisphere, with its budget.

    rel_sigma_reference_beam, rel_sigma_lamp_reference: relative one-sigma of the
    reference-beam integral Sigma and of the lamp reference R0 (e.g. 0.002 for 0.2 %).
    raster_region: (M,) bool per merged point, the points of an evenly spaced raster
    (the peak block) whose discretisation error is sigma_raster_region (absolute, from
    the raster's own halves) instead of |quadratic - trapezoid|; the two add in quadrature.
    halves: (value, trapezoid) pairs (hemisphere_values, same raster_region) of the same
    hemisphere from each half of the incidence's lines (every other line, the reduction's
    line_halves): the discretisation sigma outside the raster is then halving_sigma, the
    P2 value's own error -- if the halves reach the curvature (halving_reach >=
    MIN_HALVING_REACH; else 3 times that, at least |quadratic - trapezoid|) -- instead
    of |quadratic - trapezoid|, the size of the correction made (a bound,
    ~4x the error on the simulated aerogel).
    hole: (center, radius_deg), a cap (hemisphere-frame unit vector of its centre) whose
    directions were not measured though the region surrounds them: its share of the
    value is reported as missing, with its own sigma (missing_hole.py).
    """
    r_sig = as_nonnegative_scalar(rel_sigma_reference_beam, "rel_sigma_reference_beam")
    r_r0 = as_nonnegative_scalar(rel_sigma_lamp_reference, "rel_sigma_lamp_reference")
    tri = hemi.require_triangulation()
    f = hemi.merged.values
    sig = hemi.merged.sigmas
    z = tri.vertices[:, 2]
    w_trap = trapezoid_cos_weights_sr(tri)
    psi = voronoi_solid_angles_sr(tri, "measured")
    w_vor = psi * z
    value_trap = float(w_trap @ f)
    value_vor = float(w_vor @ f)
    w_corr = quadratic_correction_weights(tri, exclude=raster_region)
    correction = float(w_corr @ f)
    measured_sr = float(w_trap.sum())
    band = estimate_missing_band(tri, f, measured_sr)
    value = value_trap + correction + band.estimate
    gap = None if hole is None else estimate_missing_hole(tri, f, hole[0], float(hole[1]))
    reach = None
    if halves is not None:
        try:
            halves = tuple(tuple(float(x) for x in h) for h in halves)
        except TypeError:
            raise ValueError(f"halves is {halves!r}, expected two (value, trapezoid) pairs, one per half of "
                             f"the lines (sphere.incidence_values of each half)") from None
        if len(halves) != 2 or any(len(h) != 2 for h in halves) or not np.all(np.isfinite(halves)):
            raise ValueError(f"halves is {halves}, expected two finite (value, trapezoid) pairs, one per half "
                             f"of the lines")
        # the trapezoid here as the halves have it: with the band, without the block's exclusion
        reach = halving_reach(value, value - correction, halves)
    if halves is None:
        sigma_disc = abs(correction)
    elif reach >= MIN_HALVING_REACH:
        sigma_disc = halving_sigma(value, halves)
    else:
        sigma_disc = max(UNVERIFIED_ORDER_SAFETY * halving_sigma(value, halves), abs(correction))
    if raster_region is not None:
        value_quad = value_trap + quadratic_correction(tri, f)    # the rule over the whole region, as reported
        sigma_disc = float(np.hypot(sigma_disc, as_nonnegative_scalar(sigma_raster_region, "sigma_raster_region")))
    else:
        value_quad = value_trap + correction
    sigma_stat = float(np.sqrt(np.sum(((w_trap + w_corr + band.weights_sr) * sig) ** 2)))
    sigma_stat_vor = float(np.sqrt(np.sum((w_vor * sig) ** 2)))
    corners = tri.vertices[tri.triangles]                      # (M, 3 corners, 3)
    edge_cos = np.einsum("mkj,mkj->mk", corners, corners[:, [1, 2, 0]])
    budget = TauBudget(
        value=value,
        sigma_statistical=sigma_stat,
        sigma_reference=abs(value) * float(np.hypot(r_sig, r_r0)),
        sigma_discretisation=sigma_disc,
        sigma_missing=band.sigma if gap is None else float(np.hypot(band.sigma, gap.sigma)),
        value_voronoi=value_vor,
        value_trapezoid=value_trap,
        value_quadratic=value_quad,
        missing_estimate=band.estimate + (0.0 if gap is None else gap.estimate),
        coverage=min((measured_sr - (0.0 if gap is None else gap.covered * gap.projected_solid_angle_sr)) / np.pi,
                     1.0),
        value_half_a=None if halves is None else halves[0][0],
        value_half_b=None if halves is None else halves[1][0],
        halving_reach=reach,
    )
    return HemisphereIntegral(
        budget=budget, side=hemi.side, n_points=len(hemi.source_index),
        n_merged_away=hemi.merged.n_merged_away, sigma_statistical_voronoi=sigma_stat_vor,
        missing=band, max_edge_deg=float(np.degrees(np.arccos(np.clip(edge_cos.min(), -1.0, 1.0)))),
        voronoi_cells_sr=psi, trapezoid_weights_sr=w_trap, hemisphere=hemi, hole=gap)


def hemisphere_integral(theta_out_deg, phi_out_deg, brtf, sigma, side: str, *,
                        rel_sigma_reference_beam: float = 0.0, rel_sigma_lamp_reference: float = 0.0,
                        merge_tol_rad: float = DEFAULT_MERGE_TOL_RAD,
                        equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> HemisphereIntegral:
    """Prepare the `side` hemisphere of (N,) measured points and integrate it (see integrate_hemisphere)."""
    hemi = prepare_hemisphere(theta_out_deg, phi_out_deg, brtf, sigma, side,
                              merge_tol_rad=merge_tol_rad, equator_tol_rad=equator_tol_rad)
    return integrate_hemisphere(hemi, rel_sigma_reference_beam=rel_sigma_reference_beam,
                                rel_sigma_lamp_reference=rel_sigma_lamp_reference)


def tau_dh(theta_out_deg, phi_out_deg, brtf, sigma, *, rel_sigma_reference_beam: float = 0.0,
           rel_sigma_lamp_reference: float = 0.0, merge_tol_rad: float = DEFAULT_MERGE_TOL_RAD,
           equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> TauBudget:
    """Direct-hemispherical transmittance of one incidence (the points with theta_out >= 90 deg)."""
    return hemisphere_integral(theta_out_deg, phi_out_deg, brtf, sigma, TRANSMISSION,
                               rel_sigma_reference_beam=rel_sigma_reference_beam,
                               rel_sigma_lamp_reference=rel_sigma_lamp_reference,
                               merge_tol_rad=merge_tol_rad, equator_tol_rad=equator_tol_rad).budget


def rho_dh(theta_out_deg, phi_out_deg, brtf, sigma, *, rel_sigma_reference_beam: float = 0.0,
           rel_sigma_lamp_reference: float = 0.0, merge_tol_rad: float = DEFAULT_MERGE_TOL_RAD,
           equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> TauBudget:
    """Direct-hemispherical reflectance of one incidence (the points with theta_out <= 90 deg)."""
    return hemisphere_integral(theta_out_deg, phi_out_deg, brtf, sigma, REFLECTION,
                               rel_sigma_reference_beam=rel_sigma_reference_beam,
                               rel_sigma_lamp_reference=rel_sigma_lamp_reference,
                               merge_tol_rad=merge_tol_rad, equator_tol_rad=equator_tol_rad).budget


def integrate_incidence(inc: IncidenceBRTF, *, rel_sigma_reference_beam: float = 0.0,
                        rel_sigma_lamp_reference: float = 0.0, sides=SIDES,
                        merge_tol_rad: float = DEFAULT_MERGE_TOL_RAD,
                        equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD,
                        raster_region=None, sigma_raster_region=0.0,
                        halves: dict | None = None, holes: dict | None = None) -> IncidenceBRTF:
    """A copy of `inc` with tau and rho (TauBudget) and solid_angle_sr filled.

    raster_region: (N,) bool per point of `inc`, an evenly spaced raster with its own
    discretisation sigma_raster_region (absolute, in tau) -- see integrate_hemisphere; it
    goes to the hemisphere that holds the raster's points.
    halves: {side: ((value, trapezoid) from one half of the lines, from the other)}
    (incidence_values of each half): the side's discretisation sigma is then the P2
    value's own error by halving (integrate_hemisphere); a side missing or None keeps
    |quadratic - trapezoid|.
    sigma_raster_region may also be {side: sigma}, for rasters in both hemispheres.
    holes: {side: (x_center (3,) in the sample frame, radius_deg)}, an unmeasured cap
    inside that side's region (integrate_hemisphere's hole).

    A side in `sides` with no measured point gets None; a side not in `sides` keeps
    what `inc` had.  solid_angle_sr is each point's Voronoi cell in its hemisphere
    (hemisphere Voronoi, summing to 2 pi per hemisphere); repeated directions share
    their merged cell equally, and a point on the equator gets both of its halves.
    """
    for side in sides:
        if side not in SIDES:
            raise ValueError(f"sides contains {side!r}, expected a subset of {SIDES}")
    out = {}
    cells = np.zeros(len(inc.brtf))
    have_cells = False
    for side in sides:
        try:
            hemi = prepare_hemisphere(inc.theta_out_deg, inc.phi_out_deg, inc.brtf, inc.sigma, side,
                                      merge_tol_rad=merge_tol_rad, equator_tol_rad=equator_tol_rad)
        except EmptyHemisphereError:
            out["tau" if side == TRANSMISSION else "rho"] = None
            continue
        region = _merged_region(hemi, raster_region, len(inc.brtf))
        sigma_side = (sigma_raster_region.get(side, 0.0) if isinstance(sigma_raster_region, dict)
                      else sigma_raster_region)
        sigma_region = sigma_side if region is not None and region.any() else 0.0
        hole = (holes or {}).get(side)
        if hole is not None:
            center = to_hemisphere_frame(np.asarray(hole[0], dtype=float)[None, :], side, equator_tol_rad)[0]
            hole = (center, float(hole[1]))
        res = integrate_hemisphere(hemi, rel_sigma_reference_beam=rel_sigma_reference_beam,
                                   rel_sigma_lamp_reference=rel_sigma_lamp_reference,
                                   raster_region=region, sigma_raster_region=sigma_region,
                                   halves=(halves or {}).get(side), hole=hole)
        out["tau" if side == TRANSMISSION else "rho"] = res.budget
        psi = voronoi_solid_angles_sr(hemi.require_triangulation(), "hemisphere")
        share = psi / hemi.merged.counts
        np.add.at(cells, hemi.source_index, share[hemi.merged.inverse])
        have_cells = True
    return dataclasses.replace(inc, solid_angle_sr=cells if have_cells else inc.solid_angle_sr, **out)


def _merged_region(hemi: Hemisphere, raster_region, n_points: int):
    """(M,) bool per merged point of `hemi` from (N,) flags per point of the incidence."""
    if raster_region is None:
        return None
    flags = np.asarray(raster_region, dtype=bool)
    if flags.shape != (n_points,):
        raise ValueError(f"raster_region has shape {flags.shape}, expected ({n_points},)")
    region = np.zeros(len(hemi.merged.values), dtype=bool)
    np.logical_or.at(region, hemi.merged.inverse, flags[hemi.source_index])
    return region


def incidence_values(inc: IncidenceBRTF, *, raster_region=None, sides=SIDES,
                     merge_tol_rad: float = DEFAULT_MERGE_TOL_RAD,
                     equator_tol_rad: float = DEFAULT_EQUATOR_TOL_RAD) -> dict:
    """{side: (the value integrate_incidence would give, its trapezoid part: hemisphere_values), or None where
    the side has no points or they span no area}: the cheap half of the budget, for the
    values of a subset of the lines (the halving estimate of the discretisation)."""
    out = {}
    for side in sides:
        try:
            hemi = prepare_hemisphere(inc.theta_out_deg, inc.phi_out_deg, inc.brtf, inc.sigma, side,
                                      merge_tol_rad=merge_tol_rad, equator_tol_rad=equator_tol_rad)
            out[side] = hemisphere_values(hemi, _merged_region(hemi, raster_region, len(inc.brtf)))
        except (EmptyHemisphereError, DegenerateDirectionsError):
            out[side] = None
    return out
