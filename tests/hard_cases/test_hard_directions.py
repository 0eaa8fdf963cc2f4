"""Hard directions for the sphere numerics, against analytic truth: points exactly at the
pole and on the equator, repeated and nearly repeated directions (1e-7 rad) right
there, and a boundary that folds back in azimuth around a delta-like peak (the
serpentine sweeps' alternating ends) -- where the band estimate once took the wrong
root and reported sigma_missing = 7e4."""
import numpy as np

from gonio import sphere


def _grid(step_deg, alpha_max_deg=90.0, side="transmission"):
    """Rings of constant alpha every step from the pole, the pole itself repeated at every
    azimuth of the first ring (identical vectors), the last ring exactly on alpha_max."""
    alphas = np.arange(0.0, alpha_max_deg + 1e-9, step_deg)
    t, p = [], []
    for a in alphas:
        n = max(8, int(round(360.0 * np.sin(np.radians(max(a, step_deg))) / step_deg)))
        phi = np.arange(n) * 360.0 / n
        t.append(np.full(n, 180.0 - a if side == "transmission" else a))
        p.append(phi)
    return np.concatenate(t), np.concatenate(p)


def _tau(t, p, f, s, side="transmission"):
    return sphere.hemisphere_integral(t, p, f, s, side)


def test_pole_repeated_at_every_azimuth_and_the_equator_exactly_integrate_a_cos2_lobe():
    t, p = _grid(2.0)
    assert np.sum(t == 180.0) >= 8 and np.sum(t == 90.0) > 100
    alpha = np.radians(180.0 - t)
    f = 2.0 / np.pi * np.cos(alpha) ** 2          # tau = 1
    res = _tau(t, p, f, np.full(len(t), 1e-3))
    b = res.budget
    assert res.n_merged_away == np.sum(t == 180.0) - 1, "the copies of the pole are one direction"
    assert b.coverage == 1.0 and b.missing_estimate == 0.0, "points on the equator close the hemisphere"
    assert abs(b.value - 1.0) <= 2 * b.sigma and abs(b.value - 1.0) < 1e-3
    # the Voronoi cells of the hemisphere add up to 2 pi with the pole and the equator in it
    cells = sphere.voronoi_solid_angles_sr(res.hemisphere.require_triangulation(), "hemisphere")
    assert abs(cells.sum() - 2 * np.pi) < 1e-10


def test_equator_points_belong_to_both_hemispheres_once_each():
    t, p = _grid(3.0)
    refl_t, refl_p = _grid(3.0, side="reflection")
    t_all, p_all = np.concatenate([t, refl_t]), np.concatenate([p, refl_p])  # the equator twice
    f = np.full(len(t_all), 0.25 / np.pi)
    s = np.zeros(len(t_all))
    tau = sphere.tau_dh(t_all, p_all, f, s)
    rho = sphere.rho_dh(t_all, p_all, f, s)
    assert abs(tau.value - 0.25) < 1e-12 and abs(rho.value - 0.25) < 1e-12
    assert tau.coverage == 1.0 and rho.coverage == 1.0


def test_directions_repeated_and_1e_7_rad_apart_at_the_pole_and_across_the_equator_merge():
    rng = np.random.default_rng(17)
    t, p = _grid(2.5)
    alpha = np.radians(180.0 - t)
    f = 2.0 / np.pi * np.cos(alpha) ** 2
    s = 1e-3 + 0.01 * f
    single = _tau(t, p, f, s).budget
    # each direction three times: exactly, and twice 1e-7 rad off in a random direction --
    # at the pole that crosses it, at the equator half of them land in the other hemisphere
    reps_t, reps_p, reps_f = [t], [p], [f]
    v = sphere.unit_vectors_from_angles_deg(t, p)
    for _ in range(2):
        d = rng.normal(size=v.shape)
        d -= np.einsum("ij,ij->i", d, v)[:, None] * v
        d /= np.linalg.norm(d, axis=1)[:, None]
        w = np.cos(1e-7) * v + np.sin(1e-7) * d
        tt, pp = sphere.angles_deg_from_unit_vectors(w)
        reps_t.append(tt)
        reps_p.append(pp)
        reps_f.append(f)
    t3, p3, f3 = np.concatenate(reps_t), np.concatenate(reps_p), np.concatenate(reps_f)
    assert np.any(t3 < 90.0), "some equator copies are on the reflection side, within the equator tolerance"
    res = _tau(t3, p3, f3, np.tile(s, 3))
    triple = res.budget
    assert res.n_merged_away >= 2 * len(t)
    assert abs(triple.value - single.value) < 1e-7
    assert abs(triple.value - 1.0) <= 2 * triple.sigma
    assert triple.sigma_statistical < single.sigma_statistical / np.sqrt(3) * 1.01


def test_folded_boundary_around_a_delta_like_peak_keeps_the_band_estimate_finite_and_right():
    # serpentine elevation sweeps (lab azimuth 95..265 every 10 deg) whose ends alternate
    # between 87.00 and 87.24 deg, plus a 0.1-deg raster over the straight-through peak
    # (theta_out = 180) of a clear sample: T = 0.9 in a Gaussian of 0.15 deg; elsewhere dark
    # noise, BRTF = noise / |cos| (huge near grazing)
    rng = np.random.default_rng(3)
    dirs = []
    for k, az in enumerate(np.arange(95.0, 266.0, 10.0)):
        e_max = 87.0 if k % 2 == 0 else 87.24
        el = np.arange(-e_max, e_max + 1e-9, 0.05)
        dirs.append(np.stack([np.full(len(el), az), el], axis=1))
    for az in np.arange(178.5, 181.51, 0.1):
        el = np.arange(-1.5, 1.5 + 1e-9, 0.01)
        dirs.append(np.stack([np.full(len(el), az), el], axis=1))
    ae = np.radians(np.concatenate(dirs))
    a, e = ae[:, 0], ae[:, 1]
    v = np.stack([np.cos(e) * np.sin(a), np.sin(e), np.cos(e) * np.cos(a)], axis=1)  # sample frame, theta_in 0
    t, p = sphere.angles_deg_from_unit_vectors(v)
    cos = np.abs(v[:, 2])
    beta = np.arccos(np.clip(-v[:, 2], -1, 1))
    width = np.radians(0.15)
    peak = 0.9 / (2 * np.pi * width ** 2) * np.exp(-0.5 * (beta / width) ** 2)
    g_noise = 1e-7 * rng.normal(size=len(t))          # dark noise of the integrand I / Sigma
    f = peak + g_noise / cos
    s = np.full(len(t), 1e-7) / cos
    res = _tau(t, p, f, s)
    b, band = res.budget, res.missing
    assert band.surrounds_pole and band.detected
    assert 84.9 < band.edge_alpha_min_deg and band.edge_alpha_max_deg < 90.0
    tri = res.hemisphere.require_triangulation()
    ends = tri.vertices[tri.boundary_edges]
    dphi = np.angle(np.exp(1j * (np.arctan2(ends[:, 1, 1], ends[:, 1, 0]) - np.arctan2(ends[:, 0, 1], ends[:, 0, 0]))))
    assert np.any(dphi < 0), "the boundary should fold back in azimuth somewhere (the case under test)"
    # the band holds only dark noise: its estimate and uncertainty are of the noise's size
    unmeasured_sr = band.projected_solid_angle_sr
    assert abs(band.estimate) < 1e-5 and band.sigma < 1e-5, (band.estimate, band.sigma)
    # what the sweeps leave out, projected: the two lunes between the grazing great
    # circle (lab azimuth 90 and 270) and the outermost sweeps (95, 265),
    # 2 * (pi/2) * (1 - cos 5 deg) = 0.01196 sr, plus the caps beyond elevation 87 deg (2e-4)
    lunes = np.pi * (1.0 - np.cos(np.radians(5.0)))
    assert lunes <= unmeasured_sr < lunes + 5e-4, unmeasured_sr
    truth = 0.9 * (1 - np.exp(-0.5 * (np.pi / 2 / width) ** 2))
    assert abs(b.value - truth) <= 2 * b.sigma and abs(b.value - truth) < 2e-3 * truth
