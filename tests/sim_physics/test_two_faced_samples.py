"""A sample whose faces differ (samples/laminate.py): its exact tau_dh and rho_dh on
either face against numeric integration of its BRTF and an independent Fresnel
quadrature, energy on both faces, the reciprocity of its BRTF within a face and between
the faces, and the simulated rig's turn of the sample (the plant then evaluates the
back face, in the back face's frame)."""
import math

import numpy as np
import pytest
from scipy import integrate

from gonio_sim import truth
from gonio_sim.geometry import TURN_OVER, normalize, theta_phi
from gonio_sim.physical_plant import make_plant
from gonio_sim.samples import Laminate, get_sample
from gonio_sim.samples.base import incidence, numeric_flux

THETAS = [0.0, 10.0, 30.0, 50.0, 70.0, 85.0]


def fresnel_surface_transmittance(theta_deg, n=1.52):
    """1 - R of one air-glass surface, unpolarised, from the sine/tangent forms."""
    i = math.radians(theta_deg)
    if i == 0:
        return 1 - ((n - 1) / (n + 1)) ** 2
    t = math.asin(math.sin(i) / n)
    rs = (math.sin(i - t) / math.sin(i + t)) ** 2
    rp = (math.tan(i - t) / math.tan(i + t)) ** 2
    return 1 - 0.5 * (rs + rp)


def hemispherical(n=1.52):
    """2 int T(theta) cos sin dtheta by adaptive quadrature (independent of the sample's rule)."""
    val, _ = integrate.quad(lambda th: 2 * fresnel_surface_transmittance(math.degrees(th), n) * math.cos(th)
                            * math.sin(th), 0.0, math.pi / 2, epsabs=1e-13, epsrel=1e-13)
    return val


def test_the_hemispherical_transmittance_of_the_glass_surface_is_exact():
    assert Laminate().t_hh == pytest.approx(hemispherical(), abs=1e-11)


@pytest.mark.parametrize("theta", THETAS)
def test_each_faces_tau_and_rho_are_the_integrals_of_its_brtf(theta):
    s = Laminate()
    for phi in (0.0, 63.0):
        for face in ("front", "back"):
            t, p = truth.front_frame_deg(theta, phi, face)
            x_in = incidence(float(t), float(p))
            tau, rho = s.flux(x_in)
            tau_n, rho_n = numeric_flux(s, x_in, 96, 64)
            assert tau == pytest.approx(tau_n, abs=1e-9), (face, theta)
            assert rho == pytest.approx(rho_n, abs=1e-9), (face, theta)
            assert truth.tau_dh(s, theta, phi, face=face) == tau and truth.rho_dh(s, theta, phi, face=face) == rho


@pytest.mark.parametrize("theta", THETAS)
def test_the_faces_differ_as_the_closed_forms_say(theta):
    s = Laminate(tau_film=0.5, rho_front=0.2, rho_back=0.45)
    tg = fresnel_surface_transmittance(theta)
    t_hh = hemispherical()
    assert truth.tau_dh(s, theta) == pytest.approx(0.5 * tg, abs=1e-12)
    assert truth.rho_dh(s, theta) == pytest.approx(1 - tg + 0.2 * tg * t_hh, abs=1e-11)
    assert truth.tau_dh(s, theta, face="back") == pytest.approx(0.5 * t_hh, abs=1e-11)
    assert truth.rho_dh(s, theta, face="back") == pytest.approx(0.45, abs=1e-15)


def test_energy_is_conserved_on_both_faces_and_impossible_films_are_refused():
    s = get_sample("laminate")
    for theta in np.arange(0.0, 90.0, 1.0):
        for face in ("front", "back"):
            tau, rho = truth.tau_dh(s, theta, 20.0, face), truth.rho_dh(s, theta, 20.0, face)
            assert tau > 0 and rho > 0 and tau + rho <= 1.0 + 1e-12, (face, theta, tau, rho)
    with pytest.raises(ValueError, match="energy"):
        Laminate(tau_film=0.7, rho_back=0.4)


def _pairs(rng, n, a_side, b_side):
    a = normalize(rng.normal(size=(n, 3)))
    b = normalize(rng.normal(size=(n, 3)))
    a[:, 2] = a_side * (np.abs(a[:, 2]) + 0.02)
    b[:, 2] = b_side * (np.abs(b[:, 2]) + 0.02)
    return normalize(a), normalize(b)


@pytest.mark.parametrize("a_side,b_side", [(1, 1), (-1, -1), (1, -1)])
def test_the_brtf_is_reciprocal(a_side, b_side):
    s = Laminate()
    a, b = _pairs(np.random.default_rng(5), 400, a_side, b_side)
    f_ab, f_ba = s.brtf(a, b), s.brtf(b, a)
    assert np.all(f_ab > 0)
    assert np.allclose(f_ab, f_ba, rtol=1e-13, atol=0)


def test_transmission_is_reciprocal_between_the_face_frames():
    """Lit on the front from x_in and seen at x_out (behind) equals lit on the back from
    x_out and seen at x_in, each in its own face's frame: back-frame angles of a
    front-frame direction are (180 - theta, 180 - phi)."""
    s = Laminate()
    rng = np.random.default_rng(9)
    for _ in range(40):
        t_in, p_in = rng.uniform(0, 85), rng.uniform(0, 360)
        t_out, p_out = rng.uniform(95, 180), rng.uniform(0, 360)
        front = truth.brtf(s, t_in, p_in, [t_out], [p_out])[0]
        tb_in, pb_in = truth.front_frame_deg(t_out, p_out, "back")       # the same direction, back frame
        tb_out, pb_out = truth.front_frame_deg(t_in, p_in, "back")
        back = truth.brtf(s, float(tb_in), float(pb_in), [float(tb_out)], [float(pb_out)], face="back")[0]
        assert tb_in < 90 < tb_out
        assert back == pytest.approx(front, rel=1e-13)
    # and the faces are not mirror images: the same angles on the two faces differ
    assert truth.brtf(s, 0, 0, [120], [0])[0] != pytest.approx(truth.brtf(s, 0, 0, [120], [0], face="back")[0],
                                                               rel=0.05)


def test_the_turned_sample_is_seen_by_its_back_face_in_the_back_frame():
    """The plant after the operator's turn: for motor positions of incidence and detector,
    the current over the reference beam's integral and |cos theta_out| is the back
    face's BRTF at the directions of those positions in the back face's frame (and not
    the front face's)."""
    plant = make_plant("laminate", ideal=1)
    scale = plant.optics.scale                       # the full beam seen by the aperture: Sigma
    front_geometry = plant.geometry
    # oblique exits (60-75 deg), where the glass surface's transmittance sets the faces apart
    positions = [(0, 0, 99000, 4000), (0, 8000, 98000, -8000), (5000, -16000, 185600, 20000)]
    front = [plant.optics.current(p) / scale for p in positions]
    assert plant.turn_sample() == "back" and plant.face == "back"
    for p, seen_front in zip(positions, front):
        f = plant.optics.geometry.frames([p])
        x_in_b, d_b = TURN_OVER @ f["x_in"][0], TURN_OVER @ f["d"][0]   # the back face's frame
        assert np.allclose(x_in_b, front_geometry.frames([p])["x_in"][0], atol=1e-12)
        assert x_in_b[2] > 0 > d_b[2] and abs(d_b[2]) < math.cos(math.radians(55))
        t_in, p_in = (math.degrees(v) for v in theta_phi(x_in_b))
        t_out, p_out = (math.degrees(v) for v in theta_phi(d_b))
        expected = truth.brtf("laminate", t_in, p_in, [t_out], [p_out], face="back")[0]
        measured = plant.optics.current(p) / scale / abs(d_b[2])
        assert measured == pytest.approx(expected, rel=2e-3)
        assert abs(seen_front / abs(d_b[2]) / expected - 1) > 0.02   # the front face is not the back
    assert plant.turn_sample() == "front"
    # the front face again (its tables interpolate along whichever axis moved last: 1e-9)
    assert [plant.optics.current(p) / scale for p in positions] == pytest.approx(front, rel=1e-6)
