"""The viewer page in a real browser (Debian's Chromium, headless, driven by Playwright): it
loads without console errors, names the file it could not read, draws one marker per measured
point of the file, and a click on a point reads that point's direction and value exactly as
the file holds them.  Screenshots of each view are written under the test's tmp path.

The expected numbers are read from the reduced file with h5py directly, not through the
viewer's own code."""
import http.client
import re
import shutil

import h5py
import numpy as np
import pytest
from playwright.sync_api import sync_playwright

from gonio import sphere
from gonio.brtf import ReducedRun
from gonio.fit.run_fit import fit_run, read_fit_json
from gonio.fit.synthetic import synthetic_run
from gonio.geometry.directions import unit_vectors_from_angles_deg
from gonio.models.examples import aerogel_like
from gonio.storage.reduced import write_reduced
from gonio.view.data import load_view_files
from gonio.view.server import ViewState, start_server, url_of

READY = "window.gonioView && window.gonioView.ready"
THETA_IN = (0.0, 40.0)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """(reduced file, not-a-measurement file, its fit.json): two incidences of a smooth sample, coarse sweeps."""
    d = tmp_path_factory.mktemp("view")
    run = synthetic_run(aerogel_like().brtf, THETA_IN, rng=3, azimuth_step_deg=30.0)
    run = ReducedRun(run.sample_name, [sphere.integrate_incidence(i) for i in run.incidences], run.metadata)
    write_reduced(d / "aerogel.h5", run)
    (d / "notes.txt").write_text("these are not measurements\n")
    fit_run(run, "cosgauss", run_checks=False).write_json(d / "fit.json", include_residuals=True)
    return d / "aerogel.h5", d / "notes.txt", d / "fit.json"


def stored(path, k):
    """Incidence k as the file holds it: theta_out, phi_out, brtf, sigma and tau, rho attributes."""
    with h5py.File(path, "r") as f:
        g = f[f"incidence_{k:02d}"]
        return {name: g[name][()] for name in ("theta_out_deg", "phi_out_deg", "brtf", "sigma")} | \
            {"tau": g.attrs["tau"], "rho": g.attrs["rho"]}


@pytest.fixture(scope="module")
def server(files):
    srv, _ = start_server(ViewState(load_view_files([str(p) for p in files[:2]], fit_path=files[2])), "127.0.0.1", 0)
    yield srv
    srv.shutdown()
    srv.server_close()


@pytest.fixture(scope="module")
def browser():
    chromium = shutil.which("chromium")
    assert chromium, "Debian's chromium is not installed: run `make deps`"
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def page(browser, server):
    """The viewer page, loaded once (a load costs seconds on a busy machine; each test sets the
    controls it needs); page.problems collects console errors and uncaught exceptions."""
    pg = browser.new_page(viewport={"width": 1300, "height": 760})
    pg.problems = []
    pg.on("console", lambda m: m.type == "error" and pg.problems.append(m.text))
    pg.on("pageerror", lambda e: pg.problems.append(f"{e}: {e.stack}"))
    pg.goto(url_of(server))
    pg.wait_for_function(READY, timeout=60_000)
    yield pg
    pg.close()


def choose(page, select, value):
    page.select_option(select, value)
    page.wait_for_function(READY, timeout=60_000)


def traces(page):
    """[(type, number of points, visible)] of the plot's traces."""
    return page.evaluate("document.getElementById('plot').data.map(t => [t.type, (t.x || []).length, t.visible])")


def test_the_page_loads_without_console_errors_and_names_the_file_it_could_not_read(page, files):
    _, bad, _ = files
    errors = page.locator("#errors .file-error").all_inner_texts()
    assert len(errors) == 1 and str(bad) in errors[0]
    assert page.locator("#file option").all_inner_texts() == ["aerogel.h5"]
    assert page.problems == []


@pytest.mark.parametrize("view", ["map", "mountain"])
def test_each_side_shows_one_marker_per_measured_point_of_that_side(page, files, view):
    good, _, _ = files
    choose(page, "#view", view)
    for k in (1,):             # one incidence: each draw costs seconds of a busy machine's browser
        theta = stored(good, k)["theta_out_deg"]
        choose(page, "#incidence", str(k))
        for side, on_side in (("transmission", theta >= 90.0), ("reflection", theta < 90.0)):
            choose(page, "#side", side)
            points = [n for kind, n, _ in traces(page) if kind in ("scatter", "scattergl", "scatter3d")]
            assert points == [np.count_nonzero(on_side)], (view, k, side)
    assert page.problems == []


def test_points_can_be_hidden(page):
    choose(page, "#view", "map")
    page.uncheck("#points")
    page.wait_for_function(READY, timeout=60_000)
    assert [v for kind, _, v in traces(page) if kind == "scatter"] == [False]
    page.check("#points")
    page.wait_for_function(READY, timeout=60_000)


def readout_numbers(page):
    text = page.inner_text("#readout")
    head, rest = text.split(":", 1)
    nums = [float(t) for t in re.findall(r"-?\d+(?:\.\d*)?(?:e[-+]?\d+)?", rest.replace("1/sr", ""))]
    return int(head.split()[1]), nums[:4]        # theta_out, phi_out, BRTF, sigma (then the model's, if fitted)


def test_clicking_a_point_on_the_map_reads_its_direction_and_value_as_stored(page, files):
    good, _, _ = files
    choose(page, "#view", "map")
    choose(page, "#side", "transmission")
    choose(page, "#incidence", "1")
    f = stored(good, 1)
    t, p = f["theta_out_deg"], f["phi_out_deg"]
    # an isolated point (its neighbours far on the screen), so the click cannot pick another
    k = int(np.flatnonzero(t >= 90)[np.argmin(np.abs(t[t >= 90] - 140.0))])
    r = 180.0 - t[k]
    x, y = r * np.cos(np.radians(p[k])), r * np.sin(np.radians(p[k]))
    px, py = page.evaluate("""([x, y]) => { const gd = document.getElementById('plot'), L = gd._fullLayout,
                                  box = gd.getBoundingClientRect();
                                  return [box.left + L.xaxis._offset + L.xaxis.l2p(x), box.top + L.yaxis._offset + L.yaxis.l2p(y)]; }""",
                           [x, y])
    page.mouse.move(px, py)
    page.mouse.click(px, py)
    page.mouse.move(1, 1)                  # off the plot: later views are not drawn under a hovering mouse
    page.wait_for_function("(k) => document.getElementById('readout').dataset.point === String(k)", arg=k,
                           timeout=10_000)
    index, (theta, phi, brtf, sigma) = readout_numbers(page)
    assert index == k
    assert theta == pytest.approx(t[k], rel=1e-7) and phi == pytest.approx(p[k], rel=1e-7, abs=1e-6)
    assert brtf == pytest.approx(f["brtf"][k], rel=1e-7) and sigma == pytest.approx(f["sigma"][k], rel=1e-2)
    assert page.problems == []


def test_a_point_picked_in_the_3d_mountain_reads_the_files_values(page, files):
    # a mouse click on a WebGL scene lands on whatever the camera puts there; plotly's own click
    # event for a chosen point drives the same handler
    good, _, _ = files
    choose(page, "#view", "mountain")
    choose(page, "#side", "transmission")
    choose(page, "#incidence", "0")
    f = stored(good, 0)
    k = int(np.argmax(np.where(f["theta_out_deg"] >= 90, f["brtf"], -np.inf)))
    page.evaluate("""(k) => { const gd = document.getElementById('plot');
                       const n = gd.data.findIndex(t => t.type === 'scatter3d');
                       const j = gd.data[n].customdata.indexOf(k);
                       gd.emit('plotly_click', {points: [{curveNumber: n, pointNumber: j, customdata: gd.data[n].customdata[j]}]}); }""",
                  k)
    index, (theta, phi, brtf, _) = readout_numbers(page)
    assert index == k
    assert (theta, phi, brtf) == pytest.approx((f["theta_out_deg"][k], f["phi_out_deg"][k], f["brtf"][k]), rel=1e-7)


def marker_colours(page):
    """(point indices, marker colours) of the measured-points trace."""
    return page.evaluate("""() => { const t = document.getElementById('plot').data.find(t => t.name === 'measured points');
                                   return [t.customdata, t.marker.color]; }""")


def test_the_fitted_model_and_its_residuals_are_drawn_at_the_measured_points(page, files):
    import json
    good, _, fit_path = files
    model, _, _ = read_fit_json(fit_path)
    doc = json.loads(fit_path.read_text())
    k = 1
    f = stored(good, k)
    choose(page, "#view", "map")
    choose(page, "#scale", "linear")
    choose(page, "#incidence", str(k))
    choose(page, "#side", "transmission")
    choose(page, "#quantity", "model")
    idx, colours = marker_colours(page)
    x_out = unit_vectors_from_angles_deg(f["theta_out_deg"][idx], f["phi_out_deg"][idx])
    assert np.allclose(colours, model.brtf(unit_vectors_from_angles_deg(THETA_IN[k], 0.0), x_out), rtol=1e-9, atol=0)
    choose(page, "#quantity", "residual")
    idx, colours = marker_colours(page)
    (fit,) = [d for d in doc["incidences"] if d["theta_in_deg"] == THETA_IN[k] and d["side"] == "transmission"]
    expected = dict(zip(fit["point_index"], fit["residuals"]))
    assert len(expected) > 100 and len(idx) == len(colours)
    for i, c in zip(idx, colours):
        assert (c is None and i not in expected) or c == pytest.approx(expected[i], rel=1e-3), i
    choose(page, "#quantity", "brtf")
    assert page.problems == []


def test_a_cut_through_a_plane_holds_the_points_near_it_at_their_angles_in_it(page, files):
    good, _, _ = files
    f = stored(good, 1)
    for control, value in (("#quantity", "brtf"), ("#scale", "linear"), ("#side", "transmission"), ("#incidence", "1")):
        choose(page, control, value)
    page.fill("#cut-phi", "30")
    page.fill("#cut-tol", "2")
    choose(page, "#view", "cut")
    idx, angle, value = page.evaluate("""() => { const t = document.getElementById('plot').data[0];
                                                return [t.customdata, t.x, t.y]; }""")
    r = np.radians(180.0 - f["theta_out_deg"])
    dphi = np.radians(f["phi_out_deg"] - 30.0)
    off_deg = np.degrees(np.arcsin(np.abs(np.sin(r) * np.sin(dphi))))
    near = np.flatnonzero((f["theta_out_deg"] >= 90.0) & (off_deg <= 2.0))
    assert near.size > 20 and sorted(idx) == near.tolist()
    expected_angle = np.degrees(np.arctan2(np.sin(r) * np.cos(dphi), np.cos(r)))
    assert np.allclose(angle, expected_angle[idx], atol=1e-9) and np.array_equal(value, f["brtf"][idx])
    assert page.problems == []


def test_the_table_shows_each_incidences_tau_and_rho_with_sigma(page, files):
    import json
    good, _, _ = files
    rows = page.locator("#budgets tbody tr").all()
    assert len(rows) == 2
    for k, row in enumerate(rows):
        cells = row.locator("td").all_inner_texts()
        tau = json.loads(stored(good, k)["tau"])
        value, sigma = (float(s) for s in cells[4].split("\u00b1"))
        assert value == pytest.approx(tau["value"], rel=1e-4)
        total = np.sqrt(sum((tau[c] or 0.0) ** 2 for c in ("sigma_statistical", "sigma_reference",
                                                           "sigma_discretisation", "sigma_missing", "sigma_pointing")))
        assert sigma == pytest.approx(total, rel=0.01)
        assert int(cells[3]) == stored(good, k)["brtf"].size


def test_a_screenshot_of_each_view_is_written(page, tmp_path):
    from matplotlib.image import imread
    shots = []
    for view in ("map", "mountain", "cut"):
        for scale in ("log", "linear"):
            choose(page, "#view", view)
            choose(page, "#scale", scale)
            page.wait_for_timeout(300)         # WebGL draws after plotly resolves
            shots.append(tmp_path / f"viewer-{view}-{scale}.png")
            page.locator("#main").screenshot(path=str(shots[-1]))
    for path in shots:
        img = imread(path)
        assert img.shape[0] > 400 and img[..., :3].std() > 0.05, path
    print("viewer screenshots:", *shots)
    assert page.problems == []


@pytest.mark.parametrize("path", ["/../../../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/static/../server.py",
                                  "/app.js/../../cli.py", "/aerogel.h5", "/notes.txt", "/api/file/2", "/api/file/-1",
                                  "/api/file/../../etc/passwd", "//etc/passwd", "/server.py", "/static/app.js"])
def test_the_server_serves_nothing_but_its_page_and_the_files_it_was_given(server, files, path):
    host, port = server.server_address[:2]
    for p in (path, str(files[0]), "/" + str(files[0])):
        conn = http.client.HTTPConnection(host, port, timeout=10)
        conn.request("GET", p)
        resp = conn.getresponse()
        body = resp.read()
        conn.close()
        assert resp.status == 404, (p, body[:80])
