"""Honeycomb cells traced in 3-D (gonio.raytrace.cell) against closed forms: a square
cell is two crossed mirror channels whose reflections are independent (each axis
unfolds on its own: N_x reflections with probability Lambda(u_x - N_x), u_x = h
|tan| / a), and a round capillary against the simulator's honeycomb truth
(gonio_sim.samples.honeycomb, open fraction 1: an independent implementation)."""
import numpy as np
import pytest

from gonio.raytrace.cell import cell_from_dict, trace_cell
from gonio.raytrace.profile import ProfileError
from gonio.raytrace.tracer import incident_direction, summary
from gonio_sim.samples.honeycomb import Honeycomb

A, H, R_WALL = 3.5, 35.0, 0.96


def parity_fluxes(u, r):
    """(even, odd): the flux after an even and an odd number of reflections in one
    channel, N = floor(u) with weight 1 - f, floor(u) + 1 with weight f."""
    n = np.floor(u)
    f = u - n
    even = odd = 0.0
    for k, lam in ((n, 1 - f), (n + 1, f)):
        if k % 2 == 0:
            even += lam * r ** k
        else:
            odd += lam * r ** k
    return even, odd


@pytest.mark.parametrize("theta,phi", [(20, 30), (45, 10), (60, 245)])
def test_square_cell_is_two_crossed_channels(theta, phi):
    cell = cell_from_dict({"depth_mm": H, "elements": [
        {"type": "mirror", "polyline": [[0, 0], [A, 0], [A, A], [0, A], [0, 0]], "reflectance": R_WALL}]})
    x_in = incident_direction(theta, phi)
    res = trace_cell(cell, x_in, 30000, seed=4)
    s = summary(res)
    assert s["tau"] + s["absorbed"] + s["lost"] == pytest.approx(1.0, abs=1e-12)
    ex, ox = parity_fluxes(H * abs(x_in[0] / x_in[2]) / A, R_WALL)
    ey, oy = parity_fluxes(H * abs(x_in[1] / x_in[2]) / A, R_WALL)
    assert abs(s["tau"] - (ex + ox) * (ey + oy)) < 4 * s["tau_sigma"] + 1e-4
    out = res.weight > 0
    d = res.direction[out]
    # walls along x and y only flip the signs of d_x, d_y; d_z is kept
    assert np.allclose(np.abs(d), np.abs(x_in), atol=1e-12)
    flip_x = np.sign(d[:, 0]) == np.sign(x_in[0])        # -x_in is straight on: same sign = odd
    flip_y = np.sign(d[:, 1]) == np.sign(x_in[1])
    w = res.weight[out]
    n = res.n_rays
    for fx, fy, expected in ((False, False, ex * ey), (True, False, ox * ey), (False, True, ex * oy),
                             (True, True, ox * oy)):
        got = w[(flip_x == fx) & (flip_y == fy)].sum() / n
        assert got == pytest.approx(expected, abs=0.01), (fx, fy)


@pytest.mark.parametrize("theta,phi", [(2, 0), (10, 40), (30, 90), (60, 200)])
def test_round_capillary_agrees_with_the_simulators_honeycomb(theta, phi):
    radius = 1.75
    cell = cell_from_dict({"depth_mm": 2 * radius * 10, "elements": [
        {"type": "mirror", "arc": {"centre": [0, 0], "radius": radius, "from_deg": 0, "to_deg": 360},
         "reflectance": R_WALL}]})
    truth = Honeycomb(aspect=10, wall_reflectance=R_WALL, open_fraction=1.0)
    x_in = incident_direction(theta, phi)
    res = trace_cell(cell, x_in, 30000, seed=6)
    s = summary(res)
    tau_truth = truth._flux_front(x_in)[0]
    assert abs(s["tau"] - tau_truth) < 4 * s["tau_sigma"] + 2e-4
    straight = (res.metal_reflections == 0).mean()
    assert straight == pytest.approx(truth.unobstructed_fraction(x_in[2]), abs=0.01)
    # the ring: every ray leaves at theta_out = 180 - theta_in
    out = res.weight > 0
    assert np.allclose(res.direction[out, 2], -x_in[2], atol=1e-12)


def test_hexagonal_cell_conserves_energy_and_keeps_the_ring():
    hexagon = [[np.cos(np.radians(60 * k)) * 2.0, np.sin(np.radians(60 * k)) * 2.0] for k in range(7)]
    cell = cell_from_dict({"depth_mm": 20.0, "elements": [{"type": "mirror", "polyline": hexagon,
                                                           "reflectance": 0.9}]})
    x_in = incident_direction(40, 17)
    res = trace_cell(cell, x_in, 20000, seed=8)
    assert np.allclose(res.weight + res.absorbed.sum(axis=1) + res.lost, 1.0, atol=1e-12)
    out = res.weight > 0
    assert np.allclose(res.direction[out, 2], -x_in[2], atol=1e-12)
    assert np.allclose(np.linalg.norm(res.direction[out], axis=1), 1.0, atol=1e-12)
    # the start points fill the hexagon uniformly: their mean is its centre
    assert abs(res.start_x.mean()) < 0.03 and abs(res.start_y.mean()) < 0.03
    assert np.all(np.hypot(res.start_x, res.start_y) <= 2.0)


def test_cells_refuse_interfaces_and_need_a_depth():
    with pytest.raises(ProfileError, match="depth_mm"):
        cell_from_dict({"elements": []})
    with pytest.raises(ProfileError, match="must be mirrors"):
        cell_from_dict({"depth_mm": 1, "elements": [{"type": "prism", "polygon": [[0, 0], [1, 0], [0, 1]], "n": 1.5}]})
