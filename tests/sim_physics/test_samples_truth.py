"""Every built-in sample's exact tau_dh and rho_dh against an independent closed form,
quadrature or ray trace; energy conservation; the aerogel model against its Radiance
function file."""
import math

import numpy as np
import pytest

from gonio_sim.geometry import direction, normalize
from gonio_sim.samples import BUILTIN, Aerogel, Clear, Honeycomb, Lamella, Lambert, Polymer, get_sample
from gonio_sim.samples import aerogel as aerogel_module
from gonio_sim.samples.base import incidence, numeric_flux

DEG = math.pi / 180
THETAS = [0.0, 5.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0, 89.0]


# -- Lambert and clear glass: closed forms -----------------------------------------------------
@pytest.mark.parametrize("theta", THETAS)
def test_lambert_tau_is_its_tau_hh_for_every_incidence(theta):
    s = Lambert(tau=0.63, rho=0.21)
    assert s.tau_dh(theta) == 0.63 and s.rho_dh(theta) == 0.21
    t, r = numeric_flux(s, incidence(theta, 17.0), 64, 64)
    assert t == pytest.approx(0.63, rel=1e-12) and r == pytest.approx(0.21, rel=1e-12)


def slab_fresnel(theta_deg, n=1.52):
    """Stokes' slab formulas from the sine/tangent forms of Fresnel's equations."""
    i = math.radians(theta_deg)
    if i == 0:
        r = ((n - 1) / (n + 1)) ** 2
        return 2 * r / (1 + r), (1 - r) / (1 + r)
    t = math.asin(math.sin(i) / n)
    rs = (math.sin(i - t) / math.sin(i + t)) ** 2
    rp = (math.tan(i - t) / math.tan(i + t)) ** 2
    refl = 0.5 * (2 * rs / (1 + rs) + 2 * rp / (1 + rp))
    trans = 0.5 * ((1 - rs) / (1 + rs) + (1 - rp) / (1 + rp))
    return refl, trans


@pytest.mark.parametrize("theta", THETAS)
def test_clear_glass_is_fresnel_weighted_with_two_surfaces(theta):
    s = Clear()
    refl, trans = slab_fresnel(theta)
    assert s.tau_dh(theta, 33.0) == pytest.approx(trans, abs=1e-14)
    assert s.rho_dh(theta, 33.0) == pytest.approx(refl, abs=1e-14)
    assert s.tau_dh(theta) + s.rho_dh(theta) == pytest.approx(1.0, abs=1e-14)


def test_clear_glass_at_normal_incidence_transmits_2n_over_n2_plus_1():
    assert Clear().tau_dh(0.0) == pytest.approx(2 * 1.52 / (1.52**2 + 1), abs=1e-15)


def test_clear_glass_deltas_go_straight_on_and_mirrored():
    x = incidence(40.0, 70.0)
    d = Clear().deltas(x)
    assert np.allclose(d[0].direction, -x) and np.allclose(d[1].direction, [-x[0], -x[1], x[2]])


# -- aerogel: the function file of appendix B.2 --------------------------------------------
def function_file_cosgauss(params, theta_in_deg, x_out):
    """Literal translation of the Radiance function file (appendix B.2): light direction
    l = (sin th, 0, cos th), D = -x_out, N = (0, 0, -1), Rdot = |cos theta_out|."""
    a1, a2, a3, a4, a5, a6 = params
    lx, ly, lz = math.sin(math.radians(theta_in_deg)), 0.0, math.cos(math.radians(theta_in_deg))
    a6r = a6 * math.pi / 18.0
    lsx = math.sin(math.acos(lz) + a6r) * math.cos(math.atan2(ly, lx))
    lsy = math.sin(math.acos(lz) + a6r) * math.sin(math.atan2(ly, lx))
    lsz = math.cos(math.acos(lz) + a6r)
    out = []
    for v in x_out:
        dx, dy, dz = -v
        rdot = -dz * -1.0 if dz > 0 else 0.0          # Rdot = D.N with N = (0, 0, -1)
        t3 = math.acos(max(-1.0, min(1.0, lsx * dx + lsy * dy + lsz * dz))) / (0.5 * math.pi)
        m1 = a1 + a2 * math.exp(a3 * math.log(rdot)) if rdot > 0 else a1
        m3 = a4 * math.exp(-t3 * t3 * a5 * 10.0) if 1.0 - t3 > 0 else 0.0
        out.append((m1, m3))
    return np.array(out)


@pytest.mark.parametrize("theta_in,fit", [(0.0, aerogel_module.FIT_0), (30.0, aerogel_module.FIT_30)])
def test_aerogel_transmission_is_the_function_file_with_its_diffuse_part_clipped_at_zero(theta_in, fit):
    rng = np.random.default_rng(5)
    v = normalize(rng.normal(size=(400, 3)))
    v[:, 2] = -np.abs(v[:, 2])                                    # transmission side
    ours = Aerogel().brtf(np.broadcast_to(incidence(theta_in, 0.0), v.shape), v)
    m = function_file_cosgauss(fit, theta_in, v)
    expected = np.maximum(m[:, 0], 0.0) + m[:, 1]
    assert np.allclose(ours, expected, rtol=1e-12, atol=1e-15)
    assert np.any(m[:, 0] < 0)                                    # the clip is exercised
    assert np.any((m[:, 0] > 0) & (m[:, 1] > 1e-3))


def test_aerogel_parameters_reproduce_both_fits_and_turn_a6_negative_at_large_incidence():
    p0 = aerogel_module.parameters(1.0)
    p30 = aerogel_module.parameters(math.cos(30 * DEG))
    assert np.allclose(p0[:6], aerogel_module.FIT_0, rtol=1e-12)
    assert np.allclose(p30[:6], aerogel_module.FIT_30, rtol=1e-12)
    assert p0[6] == pytest.approx(1.0, abs=1e-15) and p30[6] == pytest.approx(1.0, abs=1e-12)
    assert aerogel_module.parameters(math.cos(60 * DEG))[5] == pytest.approx(-0.3, abs=1e-12)
    for th in np.arange(0.0, 90.0, 1.0):
        p = aerogel_module.parameters(math.cos(th * DEG))
        assert p[1] > 0 and p[2] > 0 and p[3] > 0 and p[4] > 0 and 0 < p[6] <= 1.0 + 1e-3


@pytest.mark.parametrize("theta", THETAS)
def test_aerogel_exact_flux_matches_an_independent_quadrature(theta):
    s = Aerogel()
    x = incidence(theta, 0.0)
    tau, rho = s.flux(x)
    t_num, r_num = numeric_flux(s, x, 800, 1024)
    assert tau == pytest.approx(t_num, abs=3e-7)
    assert rho == pytest.approx(r_num, abs=1e-12)


def _panel_gauss(edges, per: int, n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    pts, wts = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        e = np.linspace(lo, hi, per + 1)
        h = 0.5 * np.diff(e)[:, None]
        pts.append((h * (x + 1) + e[:-1, None]).ravel())
        wts.append((h * w).ravel())
    return np.concatenate(pts), np.concatenate(wts)


def aerogel_tau_by_adaptive_quadrature(theta_in_deg: float) -> tuple[float, float]:
    """tau_dh of Aerogel().brtf() (phi_in = 0) over the transmission hemisphere, split
    where the BRTF is not smooth: in the polar angle alpha from -z at the diffuse part's
    zero crossing and where the forward term's cut (beta = 90 deg from the tilted forward
    direction) first reaches the ring; in azimuth at the cut.  Rings by Gauss-Legendre on
    panels, the polar angle by scipy's adaptive quad (QAGS, which takes the square-root
    behaviour where the cut touches).  Returns (tau, quad's error estimate)."""
    from scipy import integrate
    s = Aerogel()
    x_in = incidence(theta_in_deg, 0.0)
    a1, a2, a3, a4, a5, a6, g = (float(v) for v in aerogel_module.parameters(math.cos(theta_in_deg * DEG)))
    tilt = theta_in_deg * DEG + a6 * math.pi / 18
    breaks = [math.acos((-a1 / a2) ** (1 / a3)) if a1 < 0 else None, 0.5 * math.pi - abs(tilt)]

    def ring(alpha):
        sa, ca = math.sin(alpha), math.cos(alpha)
        edges = [0.0, math.pi]
        if sa > 0 and abs(tilt) > 1e-15 and abs(ca / (sa * math.tan(tilt))) < 1:
            edges = [0.0, math.acos(ca / (sa * math.tan(tilt))), math.pi]
        phi, w = _panel_gauss(edges, 4, 32)
        x_out = np.stack([sa * np.cos(phi), sa * np.sin(phi), -ca * np.ones_like(phi)], -1)
        f = s.brtf(np.broadcast_to(x_in, x_out.shape), x_out)
        return 2.0 * float(np.sum(f * w)) * ca * sa          # both halves (symmetric about phi = 0)
    points = sorted(b for b in breaks if b is not None and 0 < b < 0.5 * math.pi)
    return integrate.quad(ring, 0.0, 0.5 * math.pi, points=points, epsabs=0.0, epsrel=1e-11, limit=400)


@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 75.0, 85.0, 89.0])
def test_aerogel_tau_to_1e_9_relative_against_an_adaptive_quadrature_split_at_its_kinks(theta):
    """The 800 x 1024 quadrature above is limited by the kinks (3e-7 absolute, 7.5e-5
    relative at 89 deg); split at them, the integral of brtf() agrees with the closed form
    to ~1e-15 (measured), well inside the 1e-5 relative asked of the truth."""
    s = Aerogel()
    assert s.singular_flux(incidence(theta, 0.0))[0] == 0.0    # nothing transmitted outside brtf()
    tau, err = aerogel_tau_by_adaptive_quadrature(theta)
    assert err < 1e-10 * tau
    assert s.tau_dh(theta) == pytest.approx(tau, rel=1e-9)


def test_aerogel_transmittance_falls_with_incidence_and_stays_physical():
    s = Aerogel()
    taus = [s.tau_dh(t) for t in np.arange(0.0, 90.0, 2.5)]
    assert taus[0] == pytest.approx(0.438944, abs=1e-6)
    assert all(a > b for a, b in zip(taus, taus[1:]))
    assert all(0.0 <= t < 1.0 for t in taus)


# -- polymer -------------------------------------------------------------------------------
@pytest.mark.parametrize("theta", THETAS)
def test_polymer_exact_flux_matches_an_independent_quadrature(theta):
    s = Polymer()
    x = incidence(theta, 123.0)
    tau, rho = s.flux(x)
    t_num, r_num = numeric_flux(s, x, 600, 768)
    assert tau == pytest.approx(t_num, rel=1e-10)
    assert rho == pytest.approx(r_num, rel=1e-12)


def test_polymer_lobe_is_strong_and_forward():
    s = Polymer()
    x = incidence(0.0)
    on = s.brtf(x, -x)
    off = s.brtf(x, direction(170 * DEG, 0.0))
    assert on > 50 * off > 0


# -- honeycomb: an independent 2-D ray trace in a circular tube ----------------------------
def trace_capillary(q, rho_w, n=700):
    """Rays entering a unit-radius circle on a grid, travelling a projected length 2q
    along +x, reflecting specularly off the circle; returns (mean rho_w^N, P(N = 0))."""
    g = (np.arange(n) + 0.5) / n * 2 - 1
    x, y = np.meshgrid(g, g)
    inside = x**2 + y**2 < 1
    px, py = x[inside], y[inside]
    dx, dy = np.ones_like(px), np.zeros_like(px)
    left = np.full(px.shape, 2.0 * q)
    hits = np.zeros(px.shape)
    active = np.ones(px.shape, bool)
    for _ in range(2000):
        if not active.any():
            break
        # distance to the circle along (dx, dy): t^2 + 2 (p.d) t + |p|^2 - 1 = 0
        b = px * dx + py * dy
        c = px**2 + py**2 - 1
        t = -b + np.sqrt(np.maximum(b * b - c, 0.0))
        go = active & (t < left)
        active = go
        left = np.where(go, left - t, left)
        px = np.where(go, px + t * dx, px)
        py = np.where(go, py + t * dy, py)
        nx, ny = px, py                       # outward normal at the hit
        dot = dx * nx + dy * ny
        dx = np.where(go, dx - 2 * dot * nx, dx)
        dy = np.where(go, dy - 2 * dot * ny, dy)
        hits = hits + go
        # nudge inward to avoid re-hitting the same point
        px = np.where(go, px * (1 - 1e-12), px)
        py = np.where(go, py * (1 - 1e-12), py)
    return float(np.mean(rho_w**hits)), float(np.mean(hits == 0))


@pytest.mark.parametrize("theta", [2.0, 5.0, 10.0, 20.0, 35.0])
def test_honeycomb_transmittance_matches_a_ray_trace_of_the_capillary(theta):
    s = Honeycomb()
    q = s.aspect * math.tan(theta * DEG)
    mean, straight = trace_capillary(q, s.rho_w)
    assert s.tau_dh(theta) == pytest.approx(s.f_open * mean, rel=2e-3)
    assert s.deltas(incidence(theta))[0].weight == pytest.approx(s.f_open * straight, abs=2e-3)
    assert s.rho_dh(theta) == pytest.approx((1 - s.f_open) * s.rho_top, abs=1e-15)


@pytest.mark.parametrize("theta", [0.5, 3.0, 12.0, 12.37, 40.0, 70.0])
def test_honeycomb_ring_density_and_straight_beam_carry_exactly_tau(theta):
    s = Honeycomb()
    x = incidence(theta, 250.0)
    straight = s.deltas(x)[0].weight
    m = 20000
    density_flux = float(s.ring_density(math.cos(theta * DEG), m).sum()) * 2 * math.pi / m
    assert straight + density_flux == pytest.approx(s.tau_dh(theta, 250.0), rel=1e-6)
    rings = s.rings(x)
    ring_flux = float(sum(r.weights.sum() for r in rings))
    assert straight + ring_flux == pytest.approx(s.tau_dh(theta, 250.0), rel=1e-12)
    for r in rings:   # the ring keeps the polar angle: theta_out = 180 - theta_in
        assert np.allclose(np.degrees(np.arccos(r.directions[:, 2])), 180.0 - theta, atol=1e-9)


def test_honeycomb_unobstructed_fraction_is_the_two_circle_lens():
    s = Honeycomb(aspect=4.0)
    q = 4.0 * math.tan(5 * DEG)
    lens = (2 * math.acos(q) - q * math.sqrt(4 - 4 * q * q) / 1.0) / math.pi   # overlap area / pi, unit circles 2q apart
    assert s.unobstructed_fraction(math.cos(5 * DEG)) == pytest.approx(lens, rel=1e-12)


# -- lamella: an independent trace in the profile -------------------------------------------
def trace_channel(beta_rel, ratio, r_top, r_bot, n=200000):
    """Rays entering a channel of unit width between two slat lines at angle beta_rel to
    them, reflecting until they have run the slat depth (ratio = depth / width); returns
    the (straight, even >= 2, odd) flux fractions."""
    y = (np.arange(n) + 0.5) / n          # entry height across the channel
    slope = math.tan(abs(beta_rel))
    run = np.full(n, ratio)
    refl = np.ones(n)
    count = np.zeros(n, int)
    down = np.full(n, beta_rel >= 0)
    active = np.ones(n, bool)
    while slope > 0 and active.any():
        dist = np.where(down, y, 1.0 - y) / slope           # run along the slat to the next wall
        hit = active & (dist < run)
        run = np.where(hit, run - dist, run)
        refl = np.where(hit, refl * np.where(down, r_top, r_bot), refl)
        y = np.where(hit, np.where(down, 0.0, 1.0), y)
        down = np.where(hit, ~down, down)
        count = count + hit
        active = hit
    straight = float(np.mean(count == 0))
    even = float(np.mean(np.where((count > 0) & (count % 2 == 0), refl, 0.0)))
    odd = float(np.mean(np.where(count % 2 == 1, refl, 0.0)))
    return straight, even, odd


@pytest.mark.parametrize("theta,phi", [(0.0, 0.0), (30.0, 90.0), (45.0, 80.0), (60.0, 100.0), (30.0, 270.0),
                                       (70.0, 60.0), (50.0, 130.0)])
def test_lamella_fractions_match_a_trace_of_the_slat_channel(theta, phi):
    s = Lamella()
    x = incidence(theta, phi)
    st, ev, od, beta_in, _ = (float(v) for v in s.fractions(x))
    t_st, t_ev, t_od = trace_channel(beta_in - s.gamma, s.ratio, s.rho_top, s.rho_bot)
    assert st == pytest.approx(s.f_open * t_st, abs=2e-5)
    assert ev == pytest.approx(s.f_open * t_ev, abs=2e-5)
    assert od == pytest.approx(s.f_open * t_od, abs=2e-5)
    assert s.tau_dh(theta, phi) == pytest.approx(st + ev + od, rel=1e-12)


@pytest.mark.parametrize("theta,phi", [(30.0, 90.0), (45.0, 80.0), (60.0, 100.0)])
def test_lamella_band_flux_is_the_integral_of_its_brtf(theta, phi):
    s = Lamella()
    x = incidence(theta, phi)
    for band in s.bands(x):
        (e1, e2), (b1, b2) = band.eta_rad, band.beta_rad
        xe, we = np.polynomial.legendre.leggauss(40)
        eta = 0.5 * (e2 - e1) * (xe + 1) + e1
        beta = 0.5 * (b2 - b1) * (xe + 1) + b1
        ee, bb = np.meshgrid(eta, beta, indexing="ij")
        v = np.stack([np.sin(ee), np.cos(ee) * np.sin(bb), -np.cos(ee) * np.cos(bb)], -1)
        f = s.brtf(np.broadcast_to(x, v.shape), v * (1 - 1e-13))
        integrand = f * np.cos(ee) ** 2 * np.cos(bb)
        val = 0.25 * (e2 - e1) * (b2 - b1) * float(we @ integrand @ we)
        assert val == pytest.approx(band.flux, rel=1e-9)


# -- every built-in -------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_energy_is_conserved_for_every_incidence(name):
    s = get_sample(name)
    for theta in np.arange(0.0, 90.0, 1.0):
        for phi in (0.0, 47.0, 90.0, 201.0):
            tau, rho = s.flux(incidence(theta, phi))
            assert tau >= 0.0 and rho >= 0.0
            assert tau + rho <= 1.0 + 1e-12, (name, theta, phi, tau, rho)


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_brtf_is_finite_non_negative_and_front_back_symmetric(name):
    s = get_sample(name)
    rng = np.random.default_rng(11)
    x_in = normalize(rng.normal(size=(300, 3)))
    x_in[:, 2] = np.abs(x_in[:, 2]) + 0.05
    x_in = normalize(x_in)
    x_out = normalize(rng.normal(size=(300, 3)))
    f = s.brtf(x_in, x_out)
    assert f.shape == (300,) and np.all(np.isfinite(f)) and np.all(f >= 0)
    flip = np.array([1.0, 1.0, -1.0])
    mirrored = s.brtf(x_in * flip, x_out * flip)
    assert np.all(np.isfinite(mirrored)) and np.all(mirrored >= 0)
    if s.symmetric_faces:   # a two-faced sample's faces are checked in test_two_faced_samples.py
        assert np.allclose(mirrored, f, rtol=1e-12, atol=0)
