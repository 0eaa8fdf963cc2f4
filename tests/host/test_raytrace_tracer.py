"""The profile ray tracer (gonio.raytrace) against closed forms and the simulator's
lamella: energy conservation per ray, a clear pane against Fresnel's slab formula, Snell's
law in vector form through a prism, a mirror rod against reflection geometry, a mirror-
lamella array at its cut-off angle against hand geometry, and the simulator's band model
(gonio_sim.samples.lamella, an independent implementation) for horizontal slats."""
import numpy as np
import pytest

from gonio.raytrace.profile import ProfileError, profile_from_dict
from gonio.raytrace.tracer import incident_direction, summary, trace
from gonio_sim.samples.lamella import Lamella


def pane(n=1.5, thickness=4.0, period=10.0):
    return profile_from_dict({"period_mm": period, "elements": [
        {"type": "interface", "polyline": [[0, 0], [period, 0]], "n_left": 1.0, "n_right": n},
        {"type": "interface", "polyline": [[0, -thickness], [period, -thickness]], "n_left": n, "n_right": 1.0}]})


def slab_fresnel(theta_deg, n):
    """(tau, rho) of a clear non-absorbing slab, incoherent multiple reflections, each
    polarisation on its own: T = (1 - R) / (1 + R), averaged over s and p."""
    ci = np.cos(np.radians(theta_deg))
    ct = np.sqrt(1 - (np.sin(np.radians(theta_deg)) / n) ** 2)
    rs = ((ci - n * ct) / (ci + n * ct)) ** 2
    rp = ((n * ci - ct) / (n * ci + ct)) ** 2
    tau = np.mean([(1 - r) / (1 + r) for r in (rs, rp)])
    return tau, 1 - tau


def lamellas(p=12.0, w=15.0, r_top=0.85, r_bottom=0.10):
    """Horizontal mirror slats along x, spacing p, depth w; left of the polyline (+y) is the
    slat's upper face."""
    return profile_from_dict({"period_mm": p, "elements": [
        {"type": "mirror", "polyline": [[0, 0], [0, -w]], "reflectance_left": r_top, "reflectance_right": r_bottom}]})


def test_energy_is_conserved_ray_by_ray_in_a_mixed_profile():
    prof = profile_from_dict({"period_mm": 10, "elements": [
        {"type": "mirror", "arc": {"centre": [5, -3], "radius": 2, "from_deg": 200, "to_deg": 340},
         "reflectance_left": 0.7, "reflectance_right": 0.9},
        {"type": "mirror", "polyline": [[0, 0], [1, -4], [0, -8]], "reflectance": 0.8},
        {"type": "prism", "polygon": [[3, -5], [8, -5], [6, -9]], "n": 1.6}]})
    for theta, phi in ((0, 0), (40, 90), (65, 250), (50, 20)):
        res = trace(prof, incident_direction(theta, phi), 20000, seed=theta)
        total = res.weight + res.absorbed.sum(axis=1) + res.lost
        assert np.allclose(total, 1.0, atol=1e-12)
        s = summary(res)
        assert s["tau"] + s["rho"] + s["absorbed"] + s["lost"] == pytest.approx(1.0, abs=1e-12)
        assert s["lost"] == 0.0
        assert s["absorbed"] > 0 and s["tau"] > 0
        # mirrors and interfaces have normals in the profile plane: n d_x is conserved, and
        # every ray leaves into air, so d_x leaves as it came
        left = res.weight > 0
        assert np.allclose(res.direction[left, 0], -incident_direction(theta, phi)[0], atol=1e-12)


@pytest.mark.parametrize("theta,phi", [(0, 0), (30, 90), (60, 37), (80, 200)])
def test_clear_pane_follows_fresnel(theta, phi):
    n = 1.5
    res = trace(pane(n), incident_direction(theta, phi), 60000, seed=7)
    s = summary(res)
    tau, rho = slab_fresnel(theta, n)
    assert abs(s["tau"] - tau) < 4 * s["tau_sigma"] + 1e-9
    assert abs(s["rho"] - rho) < 4 * s["rho_sigma"] + 1e-9
    assert s["absorbed"] == 0 and s["lost"] == 0
    x_in = incident_direction(theta, phi)
    t = res.side == "T"
    r = res.side == "R"
    assert np.allclose(res.direction[t], -x_in, atol=1e-12)           # parallel faces: undeviated
    assert np.allclose(res.direction[r], x_in * [-1, -1, 1], atol=1e-12)  # the mirror direction


def test_prism_refracts_by_snell_in_vector_form():
    """Normal top face, hypotenuse at alpha below: a ray of the first pass (no Fresnel
    reflection) keeps n times its direction's component along the face (vector Snell)."""
    n, alpha, p = 1.5, np.radians(25.0), 10.0
    prof = profile_from_dict({"period_mm": p, "elements": [
        {"type": "prism", "polygon": [[0, 0], [p, 0], [0, -p * np.tan(alpha)]], "n": n}]})
    normal = np.array([0.0, np.sin(alpha), -np.cos(alpha)])      # hypotenuse, outward (down-right)
    for theta, phi in ((0, 0), (35, 0), (20, 90), (40, 300)):
        x_in = incident_direction(theta, phi)
        d = -x_in
        # inside after the flat top: tangential (x, y) kept, times 1/n
        dg = np.array([d[0] / n, d[1] / n, -np.sqrt(1 - (d[0] ** 2 + d[1] ** 2) / n ** 2)])
        tang = n * (dg - (dg @ normal) * normal)
        if tang @ tang >= 1:
            continue                                                   # total internal reflection
        expected = tang + np.sqrt(1 - tang @ tang) * normal
        res = trace(prof, x_in, 4000, seed=3)
        first = (res.side == "T") & (res.fresnel_reflections == 0)
        if theta == 0:
            assert first.mean() > 0.8
        # the rays through the hypotenuse on their first pass (a steep ray can also leave
        # through the vertical face, which is another direction)
        hits = first & (np.abs(res.direction @ expected - 1) < 1e-6)
        assert hits.sum() > 0.5 * first.sum()
        assert np.allclose(res.direction[hits], expected, atol=1e-9)


def test_mirror_rod_reflects_by_the_geometry_of_a_circle():
    """A mirror cylinder of radius R: a ray at impact parameter b = R beta leaves in
    (2 beta sqrt(1 - beta^2), 1 - 2 beta^2) in the profile plane, d_x unchanged."""
    R, p = 1.0, 4.0
    prof = profile_from_dict({"period_mm": p, "elements": [
        {"type": "mirror", "arc": {"centre": [2.0, 0.0], "radius": R, "from_deg": 0, "to_deg": 360},
         "reflectance": 1.0}]})
    for theta, phi in ((0, 0), (40, 0)):      # in the x-z plane: the in-plane part is straight down
        x_in = incident_direction(theta, phi)
        res = trace(prof, x_in, 20000, seed=5)
        beta = (res.start_y - 2.0) / R
        hit = np.abs(beta) < 1
        assert np.all(res.metal_reflections[~hit] == 0)
        assert np.allclose(res.direction[~hit], -x_in, atol=1e-12)
        assert np.all(res.metal_reflections[hit] >= 1)
        one = hit & (res.metal_reflections == 1)
        assert one.sum() > 0.8 * hit.sum()
        b = beta[one]
        k = np.hypot(x_in[1], x_in[2])               # length of the in-plane part
        expected = np.stack([-x_in[0] * np.ones_like(b), k * 2 * b * np.sqrt(1 - b ** 2), k * (1 - 2 * b ** 2)], 1)
        assert np.allclose(res.direction[one], expected, atol=1e-9)
        assert np.all(res.side[one] == np.where(np.abs(b) < np.sqrt(0.5), "R", "T"))


def test_horizontal_lamellas_at_their_cut_off():
    """p = 12, w = 15: below the cut-off atan(p / w) = 38.66 deg the part 1 - u passes
    unreflected (u = w tan(theta) / p); above it none; with perfect mirrors an odd number
    of reflections sends the beam to the profile-plane mirror image (d_y flipped), an even
    number straight on."""
    p, w = 12.0, 15.0
    prof = lamellas(p, w, 1.0, 1.0)
    cut = np.degrees(np.arctan(p / w))
    for theta in (10.0, cut - 1.0, cut + 1.0, 60.0):
        x_in = incident_direction(theta, 90.0)
        res = trace(prof, x_in, 20000, seed=11)
        u = w * np.tan(np.radians(theta)) / p
        # where a ray starts fixes its number of reflections: lit from above, the unfolded
        # path runs down by u p from y0 (measured up from the lower slat) and crosses the
        # slats at y = 0, -p, -2p, ...: floor(u + 1 - y0 / p) of them (y0 where it reaches
        # the slats' front edges, z = 0, from the start plane a little above, in its channel)
        y0 = np.mod(res.start_y - prof.z_top * np.tan(np.radians(theta)), p)
        n_expected = np.floor(u + 1 - y0 / p).astype(int)
        assert np.array_equal(res.metal_reflections, n_expected)
        straight = (res.metal_reflections == 0).mean()
        assert straight == pytest.approx(max(0.0, 1 - u), abs=2e-3)
        if theta > cut:
            assert straight == 0
        assert np.all(res.side == "T") and np.allclose(res.weight, 1)
        odd = res.metal_reflections % 2 == 1
        assert np.allclose(res.direction[~odd], -x_in, atol=1e-12)
        assert np.allclose(res.direction[odd], -x_in * [1, -1, 1], atol=1e-12)


@pytest.mark.parametrize("theta,phi", [(20, 90), (50, 90), (70, 90), (45, 60), (55, 270), (30, 135)])
def test_lamellas_agree_with_the_simulators_band_model(theta, phi):
    """Horizontal slats (tilt 0, where the simulator's unfolding is exact), different top
    and underside reflectances, in and out of the profile plane: the flux leaving straight,
    after an even and after an odd number of reflections."""
    prof = lamellas(12.0, 15.0, 0.85, 0.10)
    truth = Lamella(spacing_mm=12.0, depth_mm=15.0, tilt_deg=0.0, top_reflectance=0.85, bottom_reflectance=0.10,
                    edge_fraction=0.0)
    x_in = incident_direction(theta, phi)
    straight, even, odd, _, _ = (float(v) for v in truth.fractions(x_in))
    res = trace(prof, x_in, 40000, seed=13)
    k = res.metal_reflections
    for name, mask, expected in (("straight", k == 0, straight), ("even", (k >= 2) & (k % 2 == 0), even),
                                 ("odd", k % 2 == 1, odd)):
        per_ray = np.where(mask & (res.side == "T"), res.weight, 0.0)
        got, sig = per_ray.mean(), per_ray.std() / np.sqrt(len(per_ray))
        assert abs(got - expected) < 4 * sig + 2e-4, (name, got, expected, sig)
    s = summary(res)
    assert s["tau"] + s["absorbed"] == pytest.approx(1.0, abs=1e-12)


def test_bad_profiles_are_refused_naming_what_was_expected():
    with pytest.raises(ProfileError, match="period_mm"):
        profile_from_dict({"elements": []})
    with pytest.raises(ProfileError, match=r"elements\[0\].*reflectance"):
        profile_from_dict({"period_mm": 1, "elements": [{"type": "mirror", "polyline": [[0, 0], [0, -1]]}]})
    with pytest.raises(ProfileError, match="0, 1"):
        profile_from_dict({"period_mm": 1, "elements": [{"type": "mirror", "polyline": [[0, 0], [0, -1]],
                                                         "reflectance": 1.5}]})
    with pytest.raises(ProfileError, match="counter-clockwise"):
        profile_from_dict({"period_mm": 1, "elements": [{"type": "mirror", "reflectance": 1, "arc": {
            "centre": [0, 0], "radius": 1, "from_deg": 90, "to_deg": 10}}]})
    with pytest.raises(ValueError, match="front side"):
        trace(pane(), [0, 0.5, -0.8], 10)
