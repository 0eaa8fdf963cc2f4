"""The live page of a measurement (gonio measure --view) in a real browser: while a simulated
run measures, the page gains points sweep by sweep without being reloaded, a reloaded page
shows the run as it stands, and at the end the page holds every sample the measuring sweeps
wrote to the raw file, with the plan and the run's state."""
import shutil
import threading

import h5py
from playwright.sync_api import sync_playwright

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, measure
from gonio.scan.uniform import Uniform
from gonio.view.live import LiveRun
from gonio.view.server import ViewState, start_server, url_of

POINTS_ON_PAGE = """() => { const gd = document.getElementById('plot');
    return (gd.data || []).filter(t => t.type.startsWith('scatter')).reduce((n, t) => n + t.x.length, 0); }"""


def page_points(page) -> int:
    """Markers of both hemispheres: the side shown and the other (the page shows one at a time)."""
    return page.evaluate("""() => { const inc = window.gonioView.file && window.gonioView.file.incidences[0];
                                   return inc ? inc.n_points : 0; }""")


def measuring_samples(raw) -> int:
    with h5py.File(raw, "r") as f:
        return sum(g[s]["detector_raw"].shape[0] for name, g in f.items() if name.startswith("incidence_")
                   for s in g if s.startswith("sweep_"))


def test_the_live_page_gains_points_while_a_simulated_measurement_runs(tmp_path):
    raw = tmp_path / "live.h5"
    state = ViewState([])
    live = LiveRun(state, str(raw))
    server, _ = start_server(state, "127.0.0.1", 0)
    errors = []

    def run():
        try:
            with live.running(), Device(parse_bus_uri("sim?sample=lambert")) as dev:
                measure(dev, raw, MeasureOptions("lambert", [0.0], rate_hz=500, lag_calibration=False,
                                                closing_reference=False),
                        Uniform(spacing_deg=30.0, rate_hz=50), progress=live.progress(None), say=live.say(lambda *a, **k: None))
        except Exception as e:           # noqa: BLE001 -- reported by the test below
            errors.append(e)

    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1300, "height": 760})
            problems = []
            page.on("console", lambda m: m.type == "error" and problems.append(m.text))
            page.on("pageerror", lambda e: problems.append(str(e)))
            page.goto(url_of(server))
            page.wait_for_function("window.gonioView && window.gonioView.ready", timeout=60_000)
            assert page_points(page) == 0
            worker = threading.Thread(target=run, daemon=True)
            worker.start()
            page.wait_for_function("() => window.gonioView.file && window.gonioView.file.incidences.length > 0",
                                   timeout=180_000)
            first = page_points(page)
            assert first > 0
            page.wait_for_function(f"() => window.gonioView.file.incidences[0].n_points > {first}", timeout=180_000)
            assert page.evaluate(POINTS_ON_PAGE) > 0                 # drawn, not only loaded
            page.reload()                                            # a reopened page: the run as it stands
            page.wait_for_function("window.gonioView.ready && window.gonioView.file", timeout=60_000)
            assert page_points(page) >= first
            worker.join(timeout=300)
            assert not worker.is_alive() and not errors, errors
            page.wait_for_function("document.querySelector('#live .state').textContent.startsWith('finished')",
                                   timeout=30_000)
            page.wait_for_function(f"() => window.gonioView.file.incidences[0].n_points === {measuring_samples(raw)}",
                                   timeout=30_000)
            plan = page.locator("#live .plan").all_inner_texts()
            assert any(line.startswith("plan: uniform:") for line in plan), plan
            assert problems == []
            page.locator("body").screenshot(path=str(tmp_path / "viewer-live.png"))
            browser.close()
    finally:
        server.shutdown()
        server.server_close()
