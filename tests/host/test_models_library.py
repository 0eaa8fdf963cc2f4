"""The other model terms against their formulas, written out independently here, and
the hemispherical quadrature against analytic integrals."""
import numpy as np
import pytest
from scipy import integrate

from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models import make_model
from gonio.models.quadrature import integrate_projected, model_hemispherical


def random_transmission_directions(n, seed=0):
    rng = np.random.default_rng(seed)
    theta = 90.0 + 90.0 * rng.uniform(0.001, 1.0, n)
    phi = rng.uniform(0.0, 360.0, n)
    return theta, phi, unit_vectors_from_angles_deg(theta, phi)


def test_trans_is_equation_a6_with_the_angle_to_the_forward_direction():
    a5, a6, a7 = 0.15, 0.8, 0.6
    theta_in, phi_in = 35.0, 70.0
    t, p, x_out = random_transmission_directions(2000)
    x_in = unit_vectors_from_angles_deg(theta_in, phi_in)
    cos_s = x_out @ (-x_in)
    cos_in, cos_out = np.cos(np.radians(theta_in)), -np.cos(np.radians(t))
    expected = a6 * (1 - a7) / np.pi + a6 * a7 * np.exp((2 * cos_s - 2) / a5 ** 2) / (
        np.pi * a5 ** 2 * np.sqrt(cos_in * cos_out))
    got = make_model("trans").brtf_deg([a5, a6, a7], theta_in, phi_in, t, p)
    assert np.allclose(got, expected, rtol=1e-12, atol=0)


def test_trans_lobe_integrates_to_about_its_specular_fraction_at_normal_incidence():
    # for a narrow lobe at theta_in = 0 the lobe part carries ~ a6 a7 (Radiance's normalisation)
    tau, err = model_hemispherical(make_model("trans"), [0.05, 0.9, 0.5], unit_vectors_from_angles_deg(0.0, 0.0))
    assert tau == pytest.approx(0.9 * 0.5 + 0.9 * 0.5 * 1.0, rel=2e-3)
    assert err < 1e-5


def test_lambert_tau_is_its_hemispherical_fraction():
    tau, _ = model_hemispherical(make_model("lambert"), [0.37], unit_vectors_from_angles_deg(50.0, 10.0))
    assert tau == pytest.approx(0.37, rel=1e-12)   # no lobe: nodes about the normal, exact


@pytest.mark.parametrize("k", [0, 1, 2, 7])
def test_quadrature_of_cosine_powers_is_exact(k):
    value, err = integrate_projected(lambda d: (-d[:, 2]) ** k, "transmission")
    assert value == pytest.approx(2 * np.pi / (k + 2), rel=1e-12)


@pytest.mark.parametrize("width_deg, theta_in", [(0.3, 0.0), (1.3, 40.0), (10.0, 70.0)])
def test_quadrature_resolves_a_narrow_gaussian_lobe(width_deg, theta_in):
    # reference: the lobe in its own polar coordinates, cos(theta_out) written out,
    # integrated by scipy's adaptive quad over beta and the azimuth about the axis
    m = make_model("gauss")
    p = [10.0, width_deg, 0.0]
    w = np.radians(width_deg)
    ti = np.radians(theta_in)

    def cos_out(beta, psi):   # forward axis at polar angle theta_in from -z
        return np.cos(beta) * np.cos(ti) + np.sin(beta) * np.cos(psi) * np.sin(ti)

    def f(psi, beta):
        c = cos_out(beta, psi)
        return 10.0 * np.exp(-0.5 * (beta / w) ** 2) * max(c, 0.0) * np.sin(beta)

    ref, _ = integrate.dblquad(f, 0.0, min(12 * w, np.pi), 0.0, 2 * np.pi, epsabs=1e-12, epsrel=1e-10)
    got, err = model_hemispherical(m, p, unit_vectors_from_angles_deg(theta_in, 0.0))
    assert got == pytest.approx(ref, rel=1e-5)


def test_gaussian_lobe_peaks_on_its_tilted_axis_with_the_stated_width():
    m = make_model("gauss")
    t = np.linspace(91.0, 179.9, 20001)
    f = m.brtf_deg([2.0, 4.0, 10.0], 30.0, 0.0, t, 180.0)
    assert 180.0 - t[np.argmax(f)] == pytest.approx(40.0, abs=0.01)
    one_sigma = m.brtf_deg([2.0, 4.0, 10.0], 30.0, 0.0, 180.0 - 44.0, 180.0)
    assert one_sigma == pytest.approx(2.0 * np.exp(-0.5), rel=1e-9)


def test_cosine_power_sum_and_real_exponents_follow_their_formulas():
    t, p, x_out = random_transmission_directions(500, 3)
    c = -np.cos(np.radians(t))
    got = make_model("cospow3").brtf_deg([0.1, -0.2, 0.3, 0.05], 20.0, 0.0, t, p)
    assert np.allclose(got, 0.1 - 0.2 * c + 0.3 * c ** 2 + 0.05 * c ** 3, rtol=1e-12)
    got = make_model("cospowreal").brtf_deg([0.2, 0.7, 0.5, 12.5], 20.0, 0.0, t, p)
    assert np.allclose(got, 0.2 * c ** 0.7 + 0.5 * c ** 12.5, rtol=1e-12)
    x_in = unit_vectors_from_angles_deg(20.0, 0.0)
    cs = np.clip(x_out @ (-x_in), 0, 1)
    got = make_model("cospow2_scatter").brtf([0.1, 0.0, 1.0], x_in, x_out)
    assert np.allclose(got, 0.1 + cs ** 2, rtol=1e-12)


def test_polynomial_sums_in_the_angle_and_the_flat_variant():
    t, p, _ = random_transmission_directions(500, 4)
    th = np.radians(180.0 - t)
    got = make_model("poly2").brtf_deg([0.3, -0.1, 0.02], 10.0, 0.0, t, p)
    assert np.allclose(got, 0.3 - 0.1 * th + 0.02 * th ** 2, rtol=1e-12)
    flat = make_model("polyflat3")
    assert flat.param_names == ("a0", "a2", "a3")
    got = flat.brtf_deg([0.3, -0.1, 0.02], 10.0, 0.0, t, p)
    assert np.allclose(got, 0.3 - 0.1 * th ** 2 + 0.02 * th ** 3, rtol=1e-12)


def test_a_sum_is_the_sum_of_its_terms_and_prefixes_repeated_names():
    s = make_model("lambert+gauss+gauss")
    assert s.param_names == ("lambert.r_hh", "gauss#1.amplitude", "gauss#1.width_deg", "gauss#1.tilt_deg",
                             "gauss#2.amplitude", "gauss#2.width_deg", "gauss#2.tilt_deg")
    t, p, _ = random_transmission_directions(300, 5)
    params = [0.3, 1.0, 5.0, 0.0, 0.2, 20.0, -10.0]
    expected = (make_model("lambert").brtf_deg(params[:1], 25, 0, t, p)
                + make_model("gauss").brtf_deg(params[1:4], 25, 0, t, p)
                + make_model("gauss").brtf_deg(params[4:], 25, 0, t, p))
    assert np.allclose(s.brtf_deg(params, 25, 0, t, p), expected, rtol=1e-13)
    assert s.amplitude_of["gauss#2.width_deg"] == "gauss#2.amplitude"


def test_reflection_side_models_are_written_about_the_mirror_direction():
    m = make_model("gauss", side="reflection")
    t = np.linspace(0.1, 89.9, 8981)
    f = m.brtf_deg([1.0, 3.0, 0.0], 35.0, 0.0, t, 180.0)
    assert t[np.argmax(f)] == pytest.approx(35.0, abs=0.01)
    assert np.all(m.brtf_deg([1.0, 3.0, 0.0], 35.0, 0.0, [95.0, 150.0], 180.0) == 0.0)


@pytest.mark.parametrize("spec, match", [("cosgaus", "unknown model term"), ("cospow", "needs an order"),
                                         ("lambert2", "takes no order"), ("gauss_scatter", "_scatter"),
                                         ("lambert+", "empty term"), ("cospow40", "order")])
def test_bad_model_specifications_say_what_is_wrong(spec, match):
    with pytest.raises(ValueError, match=match):
        make_model(spec)


def test_parameter_count_and_front_incidence_are_checked():
    m = make_model("cosgauss")
    with pytest.raises(ValueError, match="takes 6 parameters"):
        m.brtf_deg([1, 2, 3], 0, 0, 120, 0)
    with pytest.raises(ValueError, match="front incidence"):
        m.brtf_deg([0, 0, 1, 1, 1, 0], 120, 0, 120, 0)
    with pytest.raises(ValueError, match="finite"):
        m.brtf_deg([0, 0, 1, np.nan, 1, 0], 10, 0, 120, 0)
