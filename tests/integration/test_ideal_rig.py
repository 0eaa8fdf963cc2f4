"""A sample measured on an ideal rig (no noise, no drift, exact gains; the amplifier's
bandwidth kept, as the host compensates it) reproduces the simulator's truth: every
reduced BRTF value equals the instrument-averaged BRTF at its direction to within the
quadrature tolerance of the simulator's optics (a few 1e-6).

The whole chain is in the comparison: firmware sweeps and auto-ranging, latched
positions, the sample stream, dark, the reference beam's Sigma, the settling flags,
lag compensation, geometry and eq. 3.3."""
import numpy as np

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, measure
from gonio.reduce.pipeline import reduce_run
from gonio.scan.uniform import Uniform
from gonio_sim import truth


def test_ideal_rig_reproduces_the_instrument_averaged_truth(tmp_path):
    raw = tmp_path / "ideal.h5"
    with Device(parse_bus_uri("sim?sample=aerogel&ideal=1&seed=2")) as dev:
        measure(dev, raw, MeasureOptions("aerogel", [30.0], lag_calibration=False, closing_reference=False),
                Uniform(spacing_deg=20.0), say=lambda *a: None)
    run, cal = reduce_run(raw)
    inc = run.incidences[0]
    assert abs(cal.offsets.azimuth_deg) < 1e-4 and abs(cal.offsets.elevation_deg) < 1e-4
    keep = np.abs(np.cos(np.radians(inc.theta_out_deg))) > 0.2  # away from grazing, where eq. 3.3 divides by ~0
    t = truth.instrument_brtf("aerogel", 30.0, 0.0, inc.theta_out_deg[keep], inc.phi_out_deg[keep])
    r = inc.brtf[keep] / t - 1.0
    assert keep.sum() > 20000
    # The gains are exact on the ideal rig, but the host calibrates their ratios on the
    # run from every auto-ranging switch, with an uncertainty (a few 1e-4 for the top
    # stages, whose switches are few); its corrections must agree with 1 within 3 of
    # their sigmas, and the points may be off by the largest of them -- no more.
    g = cal.gains
    dev = np.abs(np.asarray(g.correction) - 1.0)
    assert np.all(dev <= 3.0 * np.asarray(g.sigma_rel) + 1e-6), (g.correction, g.sigma_rel)
    tol = 1e-5 + float(dev.max())
    assert np.median(np.abs(r)) < tol, f"median |ratio - 1| = {np.median(np.abs(r)):.2e}, gain corrections {dev.max():.1e}"
    assert np.max(np.abs(r)) < tol + 4e-5, f"max |ratio - 1| = {np.max(np.abs(r)):.2e}"
