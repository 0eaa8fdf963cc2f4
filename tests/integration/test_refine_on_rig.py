"""The project's strategy end to end on the simulated rig (firmware, dark, reference
beam, lamp drift and arc jumps, gain switching, lag): a clear sample's straight-through
delta, which a uniform grid of sweeps passes beside, is found, rastered and integrated;
tau_dh agrees with the Fresnel truth within its stated uncertainty, and the peak sits
on theta_out = 180 - theta_in."""
import numpy as np

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, measure
from gonio.reduce.pipeline import reduce_run
from gonio.scan.refine import Refine
from gonio_sim import truth


def test_refine_measures_clear_glass_within_its_sigma(tmp_path):
    raw = tmp_path / "clear.h5"
    with Device(parse_bus_uri("sim?sample=clear&seed=4")) as dev:
        measure(dev, raw, MeasureOptions("clear", [0.0]), Refine(), say=lambda *a, **k: None)
    run, _ = reduce_run(raw)
    inc = run.incidences[0]
    true = truth.tau_dh("clear", 0.0, 0.0)
    b = inc.tau
    assert 0 < b.sigma < 0.01 * true
    assert abs(b.value - true) <= 3 * b.sigma, f"tau {b.value:.5f} +- {b.sigma:.5f}, truth {true:.5f}"
    assert abs(b.value - true) < 0.005 * true
    peak = int(np.argmax(inc.brtf))
    assert abs(inc.theta_out_deg[peak] - 180.0) < 0.1, inc.theta_out_deg[peak]
