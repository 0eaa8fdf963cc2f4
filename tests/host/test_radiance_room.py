"""A box room behind a window of our BSDF files, rendered with Radiance's rtrace
(gonio.export.radiance_room): the transmitted flux is tau_dh times the incident flux
within 2 % for every built-in sample, and the transmitted light goes where the data
send it.  Files from the measured data (tensor trees, gonio.bsdf.tensor_tree, and the
data-driven Klems matrix, gonio.bsdf.klems) of runs made from the simulator's truth on
scan-like point sets (truth_runs.py); an analytic stand-in with a tilted lobe checks the
frames on an asymmetric case."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gonio.bsdf import tensor_tree as tt
from gonio.bsdf.measured import MeasuredBSDF
from gonio.export import radiance_room as room
from gonio.export.radiance_tools import check_bsdf
from gonio_sim import truth
from gonio_sim.samples import get_sample
from gonio_sim.samples.base import incidence

from .bsdf_standin import AnalyticBSDF
from .test_bsdf_tensor_tree import problems
from .truth_runs import truth_run

SAMPLES = ("lambert", "aerogel", "polymer", "clear", "honeycomb", "lamella")
THETAS = (0.0, 30.0, 60.0)
DEPTH = 5
N_GRID = 128          # a multiple of 2^DEPTH: the sensor's cells nest in the tree's leaves
_cache: dict = {}


def data_tree(sample, tmp_path_factory):
    if sample not in _cache:
        run = truth_run(sample, THETAS)
        bsdf = MeasuredBSDF.from_run(run)
        path = tmp_path_factory.mktemp("room") / f"{sample}_tt.xml"
        res = tt.write_data_tensor_tree(bsdf, path, measured=tt.measured_incidences(run), depth=DEPTH,
                                        components=["Transmission Front"], name=sample)
        _cache[sample] = run, bsdf, res
    return _cache[sample]


def angle_deg(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.degrees(math.acos(float(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))))


def data_centroid(fp) -> np.ndarray:
    v = (fp.flux[:, None] * fp.x_out).sum(axis=0)
    for d, w in fp.deltas:
        v = v + w * np.asarray(d)
    return v / np.linalg.norm(v)


def data_peak(fp) -> np.ndarray:
    """The data's brightest direction: the largest delta, else the point of largest BRTF."""
    if fp.deltas:
        return np.asarray(max(fp.deltas, key=lambda dw: dw[1])[0], float)
    brtf = fp.flux / (fp.cell_sr * np.abs(fp.x_out[:, 2]))
    return fp.x_out[int(np.argmax(brtf))]


def klems_patch(x_sample) -> int:
    """The outgoing Klems patch (klems_basis: ring by polar angle, patch 0 straddling
    phi = 0) of a transmitted sample-frame direction of Transmission Front."""
    from gonio.export import klems_basis as kb
    b = tt.radiance_from_lit("Transmission Front", np.asarray(x_sample, float))
    theta = math.degrees(math.acos(float(np.clip(b[2], -1, 1))))
    ring = int(np.searchsorted(kb.RING_UPPER_DEG, theta, side="right"))
    n = int(kb.RING_NPHI[ring])
    k = int(round((math.degrees(math.atan2(b[1], b[0])) % 360.0) / (360.0 / n))) % n
    return int(np.sum(kb.RING_NPHI[:ring])) + k


def tree_cell(x_sample, n) -> np.ndarray:
    """The outgoing Shirley-Chiu cell (rank 3, sun at phi_in 0: no turn) of a transmitted
    sample-frame direction."""
    v = tt.radiance_from_lit("Transmission Front", np.asarray(x_sample, float))
    sx, sy = tt.disk_to_square(v[0], v[1])
    return np.array([int(n * float(sx)), int(n * float(sy))])


@pytest.mark.parametrize("sample", SAMPLES)
def test_room_behind_a_data_tensor_tree_transmits_tau_dh_and_puts_the_peak_where_the_data_do(
        sample, tmp_path_factory):
    run, bsdf, res = data_tree(sample, tmp_path_factory)
    report = check_bsdf(res.path)
    # Radiance takes a tree with one value everywhere for what it is
    expected = "Pure_Lambertian" if sample == "lambert" else "Isotropic_Tensor_Tree"
    assert report["type"] == expected and not problems(report), report["text"]
    s = get_sample(sample)
    n = 1 << DEPTH
    for theta in THETAS:
        r = room.room_transmission(res.path, theta, 0.0, n_grid=N_GRID)
        tau_true = truth.tau_dh(sample, theta)
        tau_meas = bsdf.hemispherical("Transmission Front", theta, 0.0)[0]
        fp = bsdf.flux_points("Transmission Front", theta, 0.0)
        flux = r.radiance * math.pi / N_GRID ** 2
        centroid = (flux[:, None] * r.directions_sample).sum(axis=0)
        peak = data_peak(fp)
        print(f"{sample} theta_in {theta:4.1f}: room tau {r.tau:.5f}, truth {tau_true:.5f} ({r.tau / tau_true - 1:+.4f}),"
              f" measured {tau_meas:.5f}; centroid off by {angle_deg(centroid, data_centroid(fp)):.2f} deg, peak "
              f"{angle_deg(r.peak_sample, peak):.2f} deg from the data's, lands on {r.peak_landing[0]}")
        assert r.tau == pytest.approx(tau_true, rel=0.02)
        assert r.tau == pytest.approx(tau_meas, rel=0.01)
        # where the light goes: the flux-weighted mean direction within a leaf (2/n rad, 3.6
        # deg: a delta goes whole into the leaf of its direction)
        assert angle_deg(centroid, data_centroid(fp)) < math.degrees(2.0 / n)
        x_in = incidence(theta, 0.0)
        if s.rings(x_in) and not any(dl.weight > 0 for dl in s.deltas(x_in)):
            # a narrow ring crosses the leaves along paths of different lengths, so its
            # brightest leaf is where the path is longest: the peak's polar angle is the ring's
            ring_theta = math.degrees(s.rings(x_in)[0].theta_rad)
            assert abs(math.degrees(math.acos(r.peak_sample[2])) - ring_theta) < 360.0 / n / max(
                0.3, abs(math.cos(math.radians(ring_theta))))
        elif sample != "lambert":
            # the brightest ray in the leaf of the data's brightest direction or its neighbour
            # (the normal is the corner of four leaves); a smooth peak may have a flat top
            # wider than a leaf: then where the data are within 10 % of their maximum
            d = np.abs(tree_cell(r.peak_sample, n) - tree_cell(peak, n))
            top = float(np.max(fp.flux / (fp.cell_sr * np.abs(fp.x_out[:, 2]))))
            at_peak = float(bsdf.brtf("Transmission Front", theta, 0.0, r.peak_sample[None, :])[0])
            print(f"   leaves apart {d.max()}; data's BRTF at the room's peak {at_peak:.4f}, their maximum {top:.4f}")
            assert d.max() <= 1 or (not fp.deltas and at_peak > 0.9 * top), (tree_cell(r.peak_sample, n),
                                                                              tree_cell(peak, n))


def test_a_tilted_peak_lands_on_the_correct_side_of_the_room(tmp_path):
    """A redirecting film: the lobe is turned back toward the sun's side (tilt -70 deg in the
    plane of incidence).  The sun shines from the +X side of the outside (sample +x,
    phi_in 0) and from above (sample +y, phi_in 90): straight-through light would go to
    -X (resp. down), the film's lobe must land on the +X wall half (resp. up)."""
    film = AnalyticBSDF(lambert_t=0.05, lobe_amp=20.0, lobe_width_deg=4.0, lobe_tilt_deg=-70.0, spacing_deg=1.5)
    res = tt.write_data_tensor_tree(film, tmp_path / "film.xml", measured={"front": [(40.0, 0.0)]}, depth=6,
                                    components=["Transmission Front"])
    report = check_bsdf(res.path)
    assert report["type"] == "Isotropic_Tensor_Tree" and not problems(report), report["text"]
    for phi, axis, sign in ((0.0, 0, +1.0), (90.0, 2, +1.0)):
        r = room.room_transmission(res.path, 40.0, phi, n_grid=256)
        lobe = film.lobe_axis(40.0, phi)                     # the data's lobe, sample frame
        landing = np.array(r.peak_landing[1])
        print(f"phi_in {phi:g}: peak {np.round(r.peak_sample, 3)} (lobe {np.round(lobe, 3)}), "
              f"lands on {r.peak_landing[0]} at {np.round(landing, 2)}, tau {r.tau:.4f}")
        assert angle_deg(r.peak_sample, lobe) < 3.0
        # the sun's side of the room: +X for phi_in 0, up (+Z) for phi_in 90
        assert sign * (landing[axis] - 1.5) > 0.5
        assert r.tau == pytest.approx(film.hemispherical("Transmission Front", 40.0, phi)[0], rel=0.02)


def test_back_face_lit_from_the_room(tmp_path):
    """Lit from the back (the sun in the room), Transmission Back carries the light out."""
    film = AnalyticBSDF(lambert_t=0.3, lobe_amp=10.0, lobe_width_deg=5.0, lobe_tilt_deg=20.0, spacing_deg=2.0,
                        faces=("back",))
    res = tt.write_data_tensor_tree(film, tmp_path / "back.xml", measured={"back": [(30.0, 0.0)]}, depth=5,
                                    components=["Transmission Back"])
    report = check_bsdf(res.path)
    assert "Int->Ext Trans" in report["components"] and not problems(report), report["text"]
    r = room.room_transmission(res.path, 30.0, 0.0, face="back", n_grid=N_GRID)
    tau = film.hemispherical("Transmission Back", 30.0, 0.0)[0]
    print(f"back face: room tau {r.tau:.5f}, data {tau:.5f}; peak {angle_deg(r.peak_sample, film.lobe_axis(30, 0)):.2f} "
          f"deg from the lobe")
    assert r.tau == pytest.approx(tau, rel=0.02)
    # within a leaf of the lobe's axis: leaves are 2/n across in the disk, 2/n / cos(theta) in angle
    lobe = film.lobe_axis(30.0, 0.0)
    assert angle_deg(r.peak_sample, lobe) < math.degrees(2.0 / (1 << 5) / abs(lobe[2]))


def test_radiances_own_hemisphere_sampling_agrees_on_smooth_data(tmp_path_factory):
    """rtrace -I -ab 1 (Radiance's irradiance, its own sampling of the window) gives the
    same transmitted flux as the sensor's quadrature on a smooth sample."""
    run, bsdf, res = data_tree("aerogel", tmp_path_factory)
    for theta in (0.0, 60.0):
        e = room.room_irradiance(res.path, theta, 0.0, ambient_divisions=4096)
        tau = truth.tau_dh("aerogel", theta)
        print(f"aerogel theta_in {theta:g}: rtrace -I {e:.5f}, truth {tau:.5f} ({e / tau - 1:+.4f})")
        assert e == pytest.approx(tau, rel=0.02)


def test_room_behind_a_data_klems_matrix(tmp_path):
    """The data-driven Klems file (gonio.bsdf.klems) of clear glass, whose delta fills one
    patch: the room's sensor integrates every patch by its Gauss nodes."""
    from gonio.bsdf.klems import write_klems_data_xml
    run = truth_run("clear", THETAS)
    bsdf = MeasuredBSDF.from_run(run)
    path = tmp_path / "clear_klems.xml"
    write_klems_data_xml(bsdf, path)
    report = check_bsdf(path)
    assert report["type"] == "Klems_Full" and not problems(report), report["text"]
    for theta in THETAS:
        r = room.room_transmission(path, theta, 0.0)
        tau = truth.tau_dh("clear", theta)
        print(f"clear Klems theta_in {theta:g}: room tau {r.tau:.5f}, truth {tau:.5f}; peak "
              f"{angle_deg(r.peak_sample, -incidence(theta, 0.0)):.2f} deg from straight through")
        assert r.tau == pytest.approx(tau, rel=0.02)
        # the brightest direction: in the straight-through patch
        assert klems_patch(r.peak_sample) == klems_patch(-incidence(theta, 0.0))
