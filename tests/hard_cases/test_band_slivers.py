"""The grazing band's estimate on sweep data whose ends are collinear: the samples of one
elevation sweep lie on a great circle, so the boundary triangles at a sweep's end can
be slivers (three samples of the same sweep).  The band's M0 estimate takes the edge's
linear interpolant at the boundary point; through the sliver's cofactors those weights
reached |lambda| ~ 500 with sums off by 30, and a Lambertian measured on the rig at
theta_in 85 had its band 6 % high or 1 % low depending on one sample.  For a constant
BRTF the estimate must be that constant times the band's projected solid angle (M0 is
exact for a Lambertian), whatever the pattern."""
import numpy as np
import pytest

from gonio import sphere


def _serpentine(theta_in_deg, ends_deg, az_step_deg, el_step_deg, jitter, seed):
    """Detector elevation sweeps (lab azimuth a, elevation e) of a sample turned to
    theta_in about the vertical axis, as sample-frame (theta, phi); sweep ends alternate
    between the given elevations; positions jittered by `jitter` of a step (latched
    positions of a real sweep are not on a perfect grid)."""
    rng = np.random.default_rng(seed)
    rows = []
    # the sample's back half-space: lab azimuths theta_in + 90 .. theta_in + 270 (as the rig's plans)
    for k, az in enumerate(np.arange(theta_in_deg + 90.0 + az_step_deg / 2, theta_in_deg + 270.0, az_step_deg)):
        e_max = ends_deg[k % len(ends_deg)]
        el = np.arange(-e_max, e_max + 1e-9, el_step_deg)
        el = el + jitter * el_step_deg * rng.uniform(-0.5, 0.5, el.size)
        el = np.clip(el, -e_max, e_max)
        rows.append(np.stack([np.full(el.size, az), el], axis=1))
    ae = np.radians(np.concatenate(rows))
    a, e = ae[:, 0], ae[:, 1]
    lab = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=1)
    # the sample's normal (toward the source) at lab azimuth 0 turned by theta_in; sample z = that normal
    t = np.radians(theta_in_deg)
    z = np.array([np.cos(t), np.sin(t), 0.0])
    x = np.array([-np.sin(t), np.cos(t), 0.0])
    y = np.cross(z, x)
    v = np.stack([lab @ x, lab @ y, lab @ z], axis=1)
    return sphere.angles_deg_from_unit_vectors(v)


@pytest.mark.parametrize("theta_in, ends, seed", [(85.0, (86.3, 86.3), 1), (85.0, (86.3, 85.9), 2),
                                                  (60.0, (86.3, 87.0), 3), (30.0, (86.3, 86.3), 4)])
def test_band_of_a_lambertian_is_its_projected_solid_angle_over_pi(theta_in, ends, seed):
    t, p = _serpentine(theta_in, ends, 10.0, 0.05, 0.3, seed)
    trans = t > 90.0
    t, p = t[trans], p[trans]
    f = np.full(t.size, 1.0 / np.pi)
    res = sphere.hemisphere_integral(t, p, f, np.full(t.size, 1e-4), "transmission")
    band = res.missing
    assert band.detected and band.surrounds_pole
    assert band.weights_sr.sum() == pytest.approx(band.projected_solid_angle_sr, rel=1e-9)
    assert band.estimate == pytest.approx(band.projected_solid_angle_sr / np.pi, rel=1e-9)
    assert abs(res.budget.value - 1.0) < 1e-9 and res.budget.sigma_missing < 1e-9
