"""Plots: the projection puts directions where the dissertation's mountain view has them,
the in-plane cut selects the plane of incidence, and every figure is written as a PNG."""
import numpy as np
import pytest
from matplotlib.image import imread

from gonio.fit.run_fit import fit_run
from gonio.fit.synthetic import synthetic_run
from gonio.models.examples import aerogel_like, two_stage_from
from gonio.plot import save_in_plane, save_mountain, save_parameters, save_residuals
from gonio.plot.inplane import in_plane_points
from gonio.plot.mountain import model_grid
from gonio.plot.projection import contour_levels, project, unproject


@pytest.fixture(scope="module")
def fitted():
    model = aerogel_like()
    run = synthetic_run(model.brtf, [0, 20, 40, 60], rng=1, azimuth_step_deg=10.0)
    return model, run, fit_run(run, "cosgauss", run_checks=False)


def assert_png(path, min_size=(300, 300)):
    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    img = imread(path)
    assert img.shape[0] >= min_size[1] and img.shape[1] >= min_size[0]
    assert img[..., :3].std() > 0.05          # something was drawn


def test_projection_is_azimuthal_equidistant_about_the_hemisphere_normal():
    x, y = project([180.0, 150.0, 95.0], [0.0, 90.0, 225.0], "transmission")
    assert np.allclose(np.hypot(x, y), [0.0, 30.0, 85.0])
    assert np.allclose([x[1], y[1]], [0.0, 30.0], atol=1e-12)
    t, p = unproject(x, y, "transmission")
    assert np.allclose(t, [180.0, 150.0, 95.0]) and np.allclose(p[1:], [90.0, 225.0])
    assert np.allclose(contour_levels(2.0), [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 1.9])


def test_mountain_peak_sits_at_the_tilted_forward_direction():
    m = two_stage_from("gauss", {"amplitude": [1.0], "width_deg": [5.0], "tilt_deg": [-10.0]})
    x, y, v = model_grid(m, 40.0, 30.0)
    k = np.unravel_index(np.argmax(v), v.shape)
    assert np.hypot(x[k], y[k]) == pytest.approx(30.0, abs=0.5)          # 40 deg tilted by -10
    assert np.degrees(np.arctan2(y[k], x[k])) % 360 == pytest.approx(210.0, abs=1.0)


def test_in_plane_cut_selects_points_near_the_plane_of_incidence(fitted):
    _, run, _ = fitted
    inc = run.incidences[2]
    idx, angle = in_plane_points(inc, "transmission", 2.0)
    assert idx.size > 20
    dphi = np.abs(((inc.phi_out_deg[idx] - inc.phi_in_deg) + 180) % 360 - 180)
    r = 180 - inc.theta_out_deg[idx]
    off_plane = np.degrees(np.arcsin(np.abs(np.sin(np.radians(r)) * np.sin(np.radians(dphi)))))
    assert np.all(off_plane <= 2.0 + 1e-9)
    far = r > 10
    forward = dphi > 90                                  # azimuth opposite the source
    assert np.all(angle[forward & far] > 0) and np.all(angle[~forward & far] < 0)
    assert np.allclose(np.abs(angle[far]), r[far], atol=2.1)


def test_every_plot_is_written_as_png(fitted, tmp_path):
    _, run, rf = fitted
    inc, fit = run.incidences[2], rf.fits[2]
    assert_png(save_mountain(tmp_path / "m_model.png", model=rf.model, inc=inc, scale="log"))
    assert_png(save_mountain(tmp_path / "m_data.png", inc=inc, scale="linear", mark_points=True))
    assert_png(save_in_plane(tmp_path / "cut.png", inc, fit=fit, model=rf.model))
    assert_png(save_parameters(tmp_path / "params.png", rf.fits, rf.model))
    assert_png(save_residuals(tmp_path / "resid.png", inc, fit))
    with pytest.raises(ValueError, match="PNG"):
        save_mountain(tmp_path / "m.svg", model=rf.model, theta_in_deg=0.0)
    with pytest.raises(ValueError, match="scale"):
        save_mountain(tmp_path / "m.png", model=rf.model, theta_in_deg=0.0, scale="sqrt")


def test_gonio_fit_then_gonio_plot_draws_the_residual_maps(tmp_path):
    # `gonio fit` writes the per-point residuals by default, so `gonio plot --fit` can draw
    # the residual map of every incidence; with --no-residuals it cannot, and draws the rest
    import json

    from gonio.cli import main
    from gonio.storage.reduced import write_reduced
    model = aerogel_like()
    run = synthetic_run(model.brtf, [0, 30, 60], rng=3, azimuth_step_deg=15.0, sample_name="aerogel-like")
    red = tmp_path / "run.h5"
    write_reduced(red, run)
    fit = tmp_path / "fit.json"
    assert main(["fit", str(red), "--model", "cosgauss", "-o", str(fit)]) == 0
    doc = json.loads(fit.read_text())
    for inc in doc["incidences"]:
        assert len(inc["residuals"]) == len(inc["point_index"]) == len(inc["outlier"]) == inc["n_points"]
    out = tmp_path / "plots"
    assert main(["plot", str(red), "--fit", str(fit), "-o", str(out)]) == 0
    maps = sorted(out.glob("residuals_transmission_theta*.png"))
    assert [p.name[:31] for p in maps] == [f"residuals_transmission_theta{t:05.1f}"[:31] for t in (0.0, 30.0, 60.0)]
    for p in maps:
        assert_png(p)
    bare = tmp_path / "bare.json"
    assert main(["fit", str(red), "--model", "cosgauss", "--no-residuals", "-o", str(bare)]) == 0
    assert "residuals" not in json.loads(bare.read_text())["incidences"][0]
    assert main(["plot", str(red), "--fit", str(bare), "-o", str(tmp_path / "plots2")]) == 0
    assert not list((tmp_path / "plots2").glob("residuals_*.png"))
    assert list((tmp_path / "plots2").glob("mountain_*.png"))
