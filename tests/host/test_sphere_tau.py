"""tau_dh of one incidence against analytic truth: both rules, their convergence, the
error budget (statistical sigma checked by Monte Carlo), the unmeasured grazing band,
repeated directions, noise-floor values and bad input."""
import dataclasses

import numpy as np
import pytest

from . import sphere_patterns as pat
from gonio import sphere
from gonio.brtf import IncidenceBRTF, TauBudget


def _tau(t, p, f, s=None, **kw):
    return sphere.hemisphere_integral(t, p, f, np.zeros_like(f) if s is None else s, "transmission", **kw)


def _slope(n, err):
    return np.polyfit(np.log(n), np.log(np.abs(err)), 1)[0]


@pytest.mark.parametrize("pattern", ["ring", "rig", "fibonacci"])
def test_lambertian_tau_is_1_exactly_by_trapezoid_and_to_O_1_over_N_by_voronoi(pattern):
    ns, errs = [], []
    for h in (5.0, 2.5, 1.25):
        t, p = {"ring": lambda: pat.ring_grid(h), "rig": lambda: pat.rig_sweeps(h, h),
                "fibonacci": lambda: pat.fibonacci_hemisphere(int(2 * np.pi / np.radians(h) ** 2))}[pattern]()
        f = np.full(len(t), 1 / np.pi)
        res = _tau(t, p, f, np.full(len(t), 0.01))
        b = res.budget
        if pattern != "fibonacci":  # the rig and ring patterns reach the equator
            assert abs(b.coverage - 1.0) < 1e-14 and b.missing_estimate == 0.0
        assert abs(b.value - 1.0) < 1e-12
        assert abs(b.value - 1.0) <= b.sigma
        ns.append(res.n_points - res.n_merged_away)
        errs.append(b.value_voronoi - 1.0)
    assert -1.25 < _slope(ns, errs) < -0.8
    assert abs(errs[-1]) < 2e-4


@pytest.mark.parametrize("n_cos", [1, 4, 20])
def test_cos_power_lobes_integrate_to_1_and_both_rules_converge_at_order_1_over_N(n_cos):
    ns, et, ev = [], [], []
    for h in (4.0, 2.0, 1.0):
        t, p = pat.ring_grid(h)
        res = _tau(t, p, pat.cos_lobe(t, n_cos))
        ns.append(len(t))
        et.append(res.budget.value_trapezoid - 1.0)
        ev.append(res.budget.value_voronoi - 1.0)
        # the reported discretisation error |V - T| is of the size of the actual error; both
        # rules err the same way on a lobe narrow for the grid (cos^20 on 4 deg: 3.3x)
        assert abs(res.budget.value - 1.0) <= 4.0 * res.budget.sigma_discretisation
    assert -1.3 < _slope(ns, et) < -0.8
    assert -1.3 < _slope(ns, ev) < -0.8
    assert abs(et[-1]) < {1: 1e-4, 4: 5e-4, 20: 5e-3}[n_cos]


def test_narrow_peak_needs_the_fine_cap_5_deg_grid_is_off_by_tens_of_percent():
    # REFERENCE.md 7: a 1.3 deg peak on a 5 deg grid is off by 3.5 %, with a 0.5 deg cap by
    # 1e-5.  Measured here (von Mises-Fisher peak, sigma 1.3 deg, off the grid nodes): the
    # 5 deg grid misses by ~10..60 % depending on where the peak falls (3.5 % needs a
    # peak of sigma ~2.3 deg); a 0.5 deg cap of 10 sigma radius brings the Voronoi rule to
    # ~1e-4 and the trapezoid to ~1e-2 (linear interpolation, O(h^2)) with |V - T| as its
    # reported discretisation error -- from 20x fewer points than a 0.5 deg uniform grid.
    w = 1.3
    rng = np.random.default_rng(7)
    t0, p0 = pat.ring_grid(5.0)
    coarse, vor_fine, trap_fine = [], [], []
    for _ in range(4):
        tc, pc = 180.0 - rng.uniform(12, 48), rng.uniform(0, 360)
        truth = pat.vmf_tau(tc, w)
        b = _tau(t0, p0, pat.vmf_peak(t0, p0, tc, pc, w)).budget
        coarse.append(abs(b.value - truth) / truth)
        tcap, pcap = pat.cap_around(tc, pc, 10 * w, 0.5)
        t, p = np.concatenate([t0, tcap]), np.concatenate([p0, pcap])
        bf = _tau(t, p, pat.vmf_peak(t, p, tc, pc, w)).budget
        vor_fine.append(abs(bf.value_voronoi - truth) / truth)
        trap_fine.append(abs(bf.value - truth) / truth)
        assert abs(bf.value - truth) <= 3.0 * bf.sigma_discretisation  # |V - T| underestimates ~2x here
        assert len(t) < len(pat.ring_grid(0.5)[0]) / 20
    assert np.sqrt(np.mean(np.square(coarse))) > 0.1
    assert max(vor_fine) < 2e-3
    assert max(trap_fine) < 2e-2
    assert max(vor_fine) < np.sqrt(np.mean(np.square(coarse))) / 100


def test_data_to_85_deg_lambertian_band_is_detected_and_corrected_within_its_sigma():
    t, p = pat.ring_grid(1.0, 85.0)
    f = np.full(len(t), 1 / np.pi)
    res = _tau(t, p, f, np.full(len(t), 0.001))
    b = res.budget
    # without the band: -cos^2(85 deg) = -0.76 %; cells stretched to the equator: +0.76 % on this 1 deg grid (REFERENCE: +0.7 %)
    assert abs(b.value_trapezoid - (1 - np.cos(np.radians(85)) ** 2)) < 1e-5
    loc = res.hemisphere.vectors
    stretched = np.sum(f[0] * loc[:, 2] * sphere.hemisphere_solid_angles_sr(loc))
    assert 0.0070 < stretched - 1.0 < 0.0080
    assert res.missing.detected and res.missing.surrounds_pole
    assert 84.9 < res.missing.edge_alpha_min_deg <= res.missing.edge_alpha_max_deg < 85.0 + 1e-9
    assert abs(b.coverage - np.sin(np.radians(85)) ** 2) < 1e-5
    assert abs(b.missing_estimate - np.cos(np.radians(85)) ** 2) < 1e-5
    assert abs(b.value - 1.0) < 1e-12 and abs(b.value - 1.0) <= b.sigma


@pytest.mark.parametrize("n_cos, alpha_max", [(1, 85.0), (1, 70.0), (2, 80.0), (4, 75.0)])
def test_missing_band_of_cos_lobes_is_covered_by_its_stated_sigma(n_cos, alpha_max):
    t, p = pat.ring_grid(1.0, alpha_max)
    b = _tau(t, p, pat.cos_lobe(t, n_cos)).budget
    truth_missing = np.cos(np.radians(alpha_max)) ** (n_cos + 2)
    assert abs(b.value_trapezoid + truth_missing - 1.0) < 5e-4  # the measured part is right
    assert abs(b.value - 1.0) <= 1.5 * b.sigma
    assert b.sigma_missing > 0.1 * truth_missing


@pytest.mark.parametrize("alpha_max", [90.0, 85.0])
def test_grazing_lobe_of_theta_in_85_is_integrated_within_its_budget(alpha_max):
    # forward lobe of theta_in = 85 deg: transmitted direction 85 deg from the normal,
    # a part of it beyond the equator; reference by 2-D Gauss-Legendre quadrature.
    tc, pc, w = 95.0, 30.0, 8.0
    ref = pat.reference_tau(lambda T, P: pat.vmf_peak(T, P, tc, pc, w))
    t, p = pat.ring_grid(0.5, alpha_max)
    b = _tau(t, p, pat.vmf_peak(t, p, tc, pc, w)).budget
    # the discretisation term estimates the trapezoid's error (here to 7 %), it does not bound it
    assert abs(b.value - ref) <= 2.0 * b.sigma
    assert abs(b.value - ref) / ref < (2e-4 if alpha_max == 90 else 5e-3)


def test_repeated_and_nearly_repeated_directions_are_merged_before_integration():
    t, p = pat.ring_grid(2.5)
    f = pat.cos_lobe(t, 2)
    s = 0.01 * f + 1e-4
    single = _tau(t, p, f, s)
    # every direction measured twice more: once exactly, once 1e-7 rad (2e-6 deg) off
    t3 = np.concatenate([t, t, np.clip(t + 2e-6 * np.where(t < 180, 1, -1), 0, 180)])
    p3 = np.concatenate([p, p, p])
    triple = _tau(t3, p3, np.tile(f, 3), np.tile(s, 3))
    assert triple.n_merged_away == 2 * len(t)
    # merged directions move by ~3e-8 rad (the mean of v, v and v + 1e-7): tau by ~2e-8
    assert abs(triple.budget.value - single.budget.value) < 1e-7
    np.testing.assert_allclose(triple.budget.sigma_statistical, single.budget.sigma_statistical / np.sqrt(3),
                               rtol=1e-6)


def _with_values(hemi, values):
    """The prepared hemisphere (no repeated directions) with other values at its points."""
    assert hemi.merged.n_merged_away == 0
    order = np.argsort(hemi.merged.inverse)
    return dataclasses.replace(hemi, merged=dataclasses.replace(hemi.merged, values=values[order]))


def test_statistical_sigma_matches_the_monte_carlo_spread_of_tau():
    rng = np.random.default_rng(11)
    t, p = pat.ring_grid(7.5, 82.5)           # includes the band estimate's weights
    f = pat.cos_lobe(t, 3)
    s = 0.02 * f + 0.01                       # relative part + noise floor
    reported = _tau(t, p, f, s)
    hemi = reported.hemisphere
    values, vor = [], []
    for _ in range(300):
        r = sphere.integrate_hemisphere(_with_values(hemi, f + s * rng.normal(size=len(f)))).budget
        values.append(r.value)
        vor.append(r.value_voronoi)
    assert reported.missing.detected
    assert abs(np.std(values, ddof=1) / reported.budget.sigma_statistical - 1) < 0.15
    assert abs(np.std(vor, ddof=1) / reported.sigma_statistical_voronoi - 1) < 0.15
    assert abs(np.mean(values) - reported.budget.value) < 4 * reported.budget.sigma_statistical / np.sqrt(300)


def test_negative_values_near_the_noise_floor_keep_tau_unbiased():
    # dark-subtracted BRTF of a nearly opaque sample: truth 1e-4/pi, noise 10x that,
    # about half of the values negative.  No clipping: the mean of tau is the truth.
    rng = np.random.default_rng(5)
    t, p = pat.ring_grid(7.5)
    level = 1e-4 / np.pi
    s = np.full(len(t), 10 * level)
    ref = _tau(t, p, np.full(len(t), level), s)
    taus, clipped = [], []
    for _ in range(200):
        noisy = level + s * rng.normal(size=len(t))
        taus.append(sphere.integrate_hemisphere(_with_values(ref.hemisphere, noisy)).budget.value)
        clipped.append(sphere.integrate_hemisphere(_with_values(ref.hemisphere, np.clip(noisy, 0, None))).budget.value)
    sig = ref.budget.sigma_statistical
    assert np.mean(noisy < 0) > 0.3
    assert abs(np.mean(taus) - 1e-4) < 4 * sig / np.sqrt(200)
    assert np.mean(clipped) - 1e-4 > 20 * sig / np.sqrt(200)  # what clipping would have done


def test_budget_carries_the_correlated_reference_terms_separately():
    t, p = pat.ring_grid(5.0)
    f = pat.cos_lobe(t, 1)
    b = _tau(t, p, f, 0.01 * f, rel_sigma_reference_beam=0.003, rel_sigma_lamp_reference=0.004).budget
    assert isinstance(b, TauBudget)
    assert abs(b.sigma_reference - b.value * 0.005) < 1e-15
    assert b.sigma == pytest.approx(np.sqrt(b.sigma_statistical ** 2 + b.sigma_reference ** 2
                                            + b.sigma_discretisation ** 2 + b.sigma_missing ** 2))
    assert b.sigma_discretisation == pytest.approx(abs(b.value_quadratic - b.value_trapezoid), rel=1e-12)
    # without a peak block the value is the P2 rule (the trapezoid corrected by Q - T)
    assert b.value == pytest.approx(b.value_quadratic + b.missing_estimate, rel=1e-14)


def test_rho_dh_integrates_the_reflection_hemisphere():
    t, p = pat.ring_grid(2.0, side="reflection")
    b = sphere.rho_dh(t, p, 0.3 * pat.cos_lobe(t, 2, side="reflection"), np.zeros(len(t)))
    assert abs(b.value - 0.3) < 1e-3 and abs(b.value - 0.3) < 2 * b.sigma


def test_integrate_incidence_fills_tau_rho_and_cells_of_both_hemispheres():
    tt, pt = pat.ring_grid(5.0)                        # transmission, equator ring included
    tr, pr = pat.ring_grid(10.0, 80.0, side="reflection")
    t, p = np.concatenate([tt, tr]), np.concatenate([pt, pr])
    f = np.full(len(t), 0.5 / np.pi)
    inc = IncidenceBRTF(0.0, 0.0, t, p, f, 0.01 * f)
    out = sphere.integrate_incidence(inc, rel_sigma_reference_beam=0.002)
    # the equator ring belongs to both hemispheres: the reflection data reach the equator too
    assert abs(out.tau.value - 0.5) < 1e-12 and abs(out.rho.value - 0.5) < 1e-12
    assert abs(out.tau.coverage - 1.0) < 1e-14 and abs(out.rho.coverage - 1.0) < 1e-14
    assert abs(out.tau.sigma_reference - 0.001) < 1e-12
    # each hemisphere's cells tile it; an equator point gets both halves of its cell
    assert abs(out.solid_angle_sr.sum() - 4 * np.pi) < 1e-11
    assert inc.tau is None  # the input is not changed
    only_t = IncidenceBRTF(0.0, 0.0, tt[tt > 90], pt[tt > 90], np.full(np.sum(tt > 90), 0.1),
                           np.full(np.sum(tt > 90), 0.01))
    assert sphere.integrate_incidence(only_t).rho is None


def test_bad_input_is_refused_naming_what_was_wrong():
    t, p = pat.ring_grid(10.0)
    f = np.ones(len(t))
    with pytest.raises(ValueError, match=r"values\[3\] = nan is not finite"):
        sphere.tau_dh(t, p, np.where(np.arange(len(t)) == 3, np.nan, f), f)
    with pytest.raises(ValueError, match="negative"):
        sphere.tau_dh(t, p, f, -f)
    with pytest.raises(ValueError, match="no direction in the reflection hemisphere"):
        sphere.rho_dh(t[t > 91], p[t > 91], f[t > 91], f[t > 91])
    with pytest.raises(ValueError, match=r"phi_out_deg has shape"):
        sphere.tau_dh(t, p[:-1], f, f)
    with pytest.raises(ValueError, match="rel_sigma_reference_beam"):
        sphere.tau_dh(t, p, f, f, rel_sigma_reference_beam=-0.1)
    a = np.arange(0.0, 90.01, 1.0)                # a single meridian sweep spans no area
    with pytest.raises(sphere.DegenerateDirectionsError, match="one great circle"):
        sphere.tau_dh(180 - a, np.full(len(a), 20.0), np.ones(len(a)), np.ones(len(a)))


def test_repeated_points_share_their_merged_cell_in_the_incidence():
    t, p = pat.ring_grid(10.0)
    t2, p2 = np.concatenate([t, t[:5]]), np.concatenate([p, p[:5]])
    f = np.full(len(t2), 0.3)
    out = sphere.integrate_incidence(IncidenceBRTF(0.0, 0.0, t2, p2, f, 0.01 * f), sides=("transmission",))
    single = sphere.integrate_incidence(IncidenceBRTF(0.0, 0.0, t, p, f[:len(t)], 0.01 * f[:len(t)]),
                                        sides=("transmission",))
    np.testing.assert_allclose(out.solid_angle_sr[:5], 0.5 * single.solid_angle_sr[:5], rtol=1e-12)
    np.testing.assert_allclose(out.solid_angle_sr[len(t):], out.solid_angle_sr[:5], rtol=1e-12)
    assert abs(out.solid_angle_sr.sum() - 2 * np.pi) < 1e-12
