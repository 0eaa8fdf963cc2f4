"""The instrument average against the analytic cases: the empty holder (the beam
itself), a Lambertian diffuser (average 1/pi up to the kernel's second moment) and a
clear sample (Fresnel-weighted beams)."""
import math

import numpy as np
import pytest

from gonio_sim import fresnel, instrument, truth
from gonio_sim.beam import Beam
from gonio_sim.geometry import direction, normalize
from gonio_sim.samples import Clear, Empty, Honeycomb, Lamella, Lambert

DEG = math.pi / 180


def tangent_grid(centre, half_width_rad, n):
    """Directions on a square grid of the tangent plane at `centre` (gnomonic), with
    their solid angles."""
    c = np.asarray(centre, dtype=float)
    e1 = normalize(np.cross(c, [0.3, 0.5, 0.8]))
    e2 = np.cross(c, e1)
    t = np.linspace(-half_width_rad, half_width_rad, n)
    h = t[1] - t[0]
    u, v = np.meshgrid(t, t, indexing="ij")
    dirs = normalize(c + u[..., None] * e1 + v[..., None] * e2).reshape(-1, 3)
    d_omega = (h * h / (1 + u**2 + v**2) ** 1.5).ravel()
    return dirs, d_omega


def frames_for(theta_in, phi_in, x_out):
    return instrument.canonical_frames(theta_in * DEG, phi_in * DEG, x_out)


@pytest.mark.parametrize("diameter_mm", [5.0, 10.0, 25.0])
def test_empty_holder_signal_is_the_beam_kernel_and_integrates_to_one(diameter_mm):
    beam = Beam(diameter_m=diameter_mm * 1e-3)
    x_in = np.array([0.0, 0.0, 1.0])
    dirs, d_omega = tangent_grid(-x_in, beam.reach_rad, 401)
    xi, eb, ab = frames_for(0, 0, dirs)
    s = instrument.signal(Empty(), xi, dirs, beam, eb, ab)
    rho = 2 * np.arcsin(0.5 * np.linalg.norm(dirs + x_in, axis=1))
    assert np.allclose(s, beam.kernel(rho), rtol=0, atol=1e-9 * s.max())
    # Sigma / (I_beam Omega_det): the reference beam's solid-angle integral
    assert float(np.sum(s * d_omega)) == pytest.approx(1.0, abs=2e-5)


def lambert_second_moment(x_in, d, eb, beam):
    """E|o|^2 of the outgoing offsets o = (u - s_perp) / r, by linear algebra: u uniform
    on the aperture disk (E|u|^2 = a^2/2), s the footprint carried onto the sample."""
    proj = np.eye(3) - np.outer(d, d)
    es = 0.0
    for e in eb:
        s = e - (e[2] / x_in[2]) * x_in          # a unit cross-section vector on the sample plane
        es += beam.footprint_sigma_m**2 * float(np.sum((proj @ s) ** 2))
    return (0.5 * beam.aperture_radius_m**2 + es) / beam.distance_m**2


@pytest.mark.parametrize("theta_in,theta_out,phi_out", [(0, 180, 0), (0, 150, 30), (30, 150, 180), (30, 120, 90),
                                                        (60, 170, 200), (60, 100, 0), (0, 20, 0), (45, 30, 45)])
def test_lambertian_average_is_one_over_pi_to_the_kernels_second_moment(theta_in, theta_out, phi_out):
    beam = Beam(diameter_m=0.012)
    x_out = direction(np.array([theta_out * DEG]), np.array([phi_out * DEG]))
    xi, eb, ab = frames_for(theta_in, 0, x_out)
    sample = Lambert(tau=0.0, rho=1.0) if theta_out < 90 else Lambert(tau=1.0, rho=0.0)
    value = instrument.signal(sample, xi, x_out, beam, eb, ab)[0] / abs(x_out[0, 2])
    expected = (1.0 / math.pi) * (1.0 - 0.5 * lambert_second_moment(xi, x_out[0], eb, beam))
    # the second-order term is ~1e-5..1e-4; what is left is of fourth order (~1e-9)
    assert value == pytest.approx(expected, rel=1e-8)
    assert value == pytest.approx(1.0 / math.pi, rel=2e-4)
    assert abs(value * math.pi - 1.0) > 5e-6


@pytest.mark.parametrize("theta_in", [0.0, 30.0, 60.0, 80.0])
def test_clear_sample_is_the_beam_weighted_by_fresnel(theta_in):
    beam = Beam(diameter_m=0.01)
    x_in = direction(theta_in * DEG, 40 * DEG)
    r, t = fresnel.pane(x_in[2])
    for centre, weight in ((-x_in, t), (-x_in * [1, 1, -1], r)):
        dirs, d_omega = tangent_grid(centre, beam.reach_rad, 301)
        xi, eb, ab = frames_for(theta_in, 40, dirs)
        s = instrument.signal(Clear(), xi, dirs, beam, eb, ab)
        rho = 2 * np.arcsin(0.5 * np.linalg.norm(dirs - centre, axis=1))
        assert np.allclose(s, weight * beam.kernel(rho), rtol=0, atol=1e-9 * s.max())
        assert float(np.sum(s * d_omega)) == pytest.approx(weight, abs=2e-5)


def test_clear_instrument_brtf_at_the_peak_is_T_times_the_kernel_peak_over_cos():
    beam = Beam(diameter_m=0.01)
    value = truth.instrument_brtf("clear", 30.0, 0.0, 150.0, 180.0, beam=beam)[0]
    t = fresnel.pane(math.cos(30 * DEG))[1]
    assert value == pytest.approx(t * float(beam.kernel(0.0)) / math.cos(30 * DEG), rel=1e-12)


def test_ring_signal_integrates_to_the_ring_flux():
    beam = Beam(diameter_m=0.01)
    sample = Honeycomb()
    x_in = direction(3 * DEG, 0.0)
    ring = sample.rings(x_in)[0]
    # integrate over a square about the normal holding the whole ring (radius 3 deg) and
    # the straight beam
    dirs, d_omega = tangent_grid(np.array([0.0, 0.0, -1.0]), 3.0 * DEG + beam.reach_rad, 151)
    xi, eb, ab = frames_for(3, 0, dirs)
    s = instrument.singular_signal(sample, xi, dirs, beam, eb)   # the smooth part reflects only
    tau = sample.tau_dh(3.0)
    assert float(np.sum(s * d_omega)) == pytest.approx(tau, rel=2e-5)
    assert float(ring.weights.sum()) < tau


def test_band_far_from_its_edges_measures_its_value():
    sample = Lamella()
    x_in = direction(40 * DEG, 80 * DEG)
    band = sample.bands(x_in)[0]
    eta = 0.5 * sum(band.eta_rad)
    beta = 0.5 * sum(band.beta_rad)
    d = np.array([[math.sin(eta), math.cos(eta) * math.sin(beta), -math.cos(eta) * math.cos(beta)]])
    beam = Beam(diameter_m=0.005)
    s = instrument.band_signal(band, d, beam)[0] / abs(d[0, 2])
    # the band is 1.5 deg wide across: the kernel's outermost tail (<1e-6) falls outside
    assert s == pytest.approx(band.value, rel=1e-6)


def test_band_edge_is_half_the_value():
    sample = Lamella()
    x_in = direction(40 * DEG, 80 * DEG)
    band = sample.bands(x_in)[0]
    eta = 0.5 * sum(band.eta_rad)
    def at(beta):
        d = np.array([[math.sin(eta), math.cos(eta) * math.sin(beta), -math.cos(eta) * math.cos(beta)]])
        return instrument.band_signal(band, d, Beam())[0] / abs(d[0, 2])
    # on the upper profile edge half of the kernel is inside: half the value in the middle
    assert at(band.beta_rad[1]) == pytest.approx(0.5 * at(0.5 * sum(band.beta_rad)), rel=1e-9)
    assert at(band.beta_rad[1] + Beam().reach_rad) < 1e-12 * band.value


def _aperture_fraction_table(beam: Beam):
    """Q(m): the share of a 2-D Gaussian (sigma_g: the blur and the footprint at 1 m)
    centred m from the aperture's centre that falls inside the aperture (radius a/r), by
    scipy quadrature of the radial integral (r / s^2) exp(-(r^2 + m^2) / 2 s^2) I0(r m / s^2),
    tabulated and splined in m."""
    from scipy import integrate, interpolate, special
    sg, a = beam.sigma_g_rad, beam.aperture_rad

    def q(m):
        f = lambda r: r / sg**2 * math.exp(-0.5 * ((r - m) / sg) ** 2) * special.i0e(r * m / sg**2)  # noqa: E731
        return integrate.quad(f, 0.0, a, epsabs=1e-14, epsrel=1e-12, limit=200)[0]
    m = np.linspace(0.0, beam.source_radius_rad + a + 10 * sg, 1500)
    return interpolate.CubicSpline(m, [q(x) for x in m])


def _independent_beam_signal(beam: Beam, rho: float, q) -> float:
    """The empty holder's I / Sigma at rho from the beam's centre, from the physics of
    docs/simulator.md 2: rays from a uniform source disk (radius rs), spread by the
    Gaussian blur and the Gaussian footprint seen from 1 m, accepted by the 9-mm
    aperture at 1 m; the share accepted over the detector's solid angle.  The source disk
    average is a scipy dblquad in polar coordinates (nothing of gonio_sim's rules)."""
    from scipy import integrate
    rs = beam.source_radius_rad
    inner = lambda psi, r: q(math.sqrt(r * r + rho * rho + 2 * r * rho * math.cos(psi))) * r  # noqa: E731
    share = integrate.dblquad(inner, 0.0, rs, 0.0, 2 * math.pi, epsabs=1e-13, epsrel=1e-10)[0] / (math.pi * rs**2)
    return share / beam.detector_solid_angle_sr


@pytest.mark.parametrize("diameter_mm", [5.0, 10.0, 25.0])
def test_empty_holder_signal_against_an_independent_integral_of_the_beam_over_the_aperture(diameter_mm):
    """Not beam.kernel (what the delta path returns): the signal of an empty holder at
    several angles from the straight-through direction against a direct integral of the
    Gaussian-like beam from the source disk over the 9-mm aperture at 1 m."""
    beam = Beam(diameter_m=diameter_mm * 1e-3)
    q = _aperture_fraction_table(beam)
    x_in = np.array([0.0, 0.0, 1.0])
    e1 = normalize(np.array([0.6, 0.8, 0.0]))
    rhos = np.array([0.0, 0.5, 2.0, 4.0, 6.0, 8.0, 9.0, 10.0, 12.0, 15.0, 20.0, 25.0]) * 1e-3
    rhos = rhos[rhos < beam.reach_rad]
    dirs = -x_in * np.cos(rhos)[:, None] + e1 * np.sin(rhos)[:, None]
    xi, eb, ab = frames_for(0, 0, dirs)
    s = instrument.signal(Empty(), xi, dirs, beam, eb, ab)
    expected = np.array([_independent_beam_signal(beam, float(r), q) for r in rhos])
    peak = expected[0]
    # the peak is the share of the beam the aperture takes over its solid angle
    assert peak * beam.detector_solid_angle_sr < 1.0
    # agreement to 5e-6 of the peak (measured 1.1..1.8e-6: the tangent plane, the
    # kernel's interpolation table)
    assert np.max(np.abs(s - expected)) <= 5e-6 * peak, np.abs(s - expected) / peak
    assert s[-1] < 0.05 * peak          # the flank is in the comparison, not only the top
