"""The reflection hemisphere measured on the simulated rig (firmware, dark, reference,
lamp drift and arc jumps, gain switching, the detector head's shadow on the beam):
rho_dh of each kind of sample against the simulator's truth within its sigma and a
stated tolerance, a pane's specular delta found and re-measured as a block, the shadow
about the lamp left out of the data, and a specular peak inside the shadow (theta_in 0)
estimated from the run's other incidence, with a warning."""
import json

import h5py
import numpy as np
import pytest

from gonio.geometry.frames import incidence_direction
from gonio.reduce.pipeline import reduce_run, reduction_warnings
from gonio.scan.refine import Refine
from gonio.storage.reduced import read_reduced
from gonio.scan.retro_shadow import RETRO_EXCLUSION_DEG, within_deg
from gonio_sim import truth

from ..cli_in_process import gonio
from ..hard_cases.rigrun import measure_run


def test_clear_glass_reflection_through_the_cli(tmp_path):
    raw, red = tmp_path / "clear.h5", tmp_path / "clear-reduced.h5"
    r = gonio("measure", "--bus", "sim?sample=clear&seed=4", "--sample", "clear", "--theta-in", "30",
              "--strategy", "refine", "--sides", "reflection", "-o", str(raw), "--json")
    assert r.returncode == 0, r.stderr
    with h5py.File(raw) as f:
        assert json.loads(f.attrs["sides"]) == ["reflection"]
        assert f.attrs["retro_exclusion_deg"] == RETRO_EXCLUSION_DEG
        assert json.loads(f.attrs["plan"])["parameters"]["sides"] == "reflection"
        block = json.loads(f["incidence_00"].attrs["peak_block_reflection"])
        assert block["accepted"] and "peak_block" not in f["incidence_00"].attrs
    r = gonio("reduce", str(raw), "-o", str(red), "--json")
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)["incidences"][0]
    true = truth.rho_dh("clear", 30.0)                      # 0.0840: the pane's two surfaces, Fresnel
    assert row["tau_dh"] is None and row["rho_sigma"] > 0
    assert abs(row["rho_dh"] - true) <= 3 * row["rho_sigma"], row
    assert abs(row["rho_dh"] - true) < 2e-3 * true, row
    r = gonio("integrate", str(red), "--json")
    assert r.returncode == 0, r.stderr
    again = json.loads(r.stdout)["incidences"][0]
    assert again["rho_dh"] == pytest.approx(row["rho_dh"]) and again["rho_sigma"] == pytest.approx(row["rho_sigma"])
    assert "rho_dh = " in gonio("integrate", str(red)).stdout
    inc = read_reduced(red).incidences[0]
    # the delta where the mirror puts it: theta_out = theta_in, phi_out = phi_in + 180
    k = int(np.argmax(inc.brtf))
    assert abs(inc.theta_out_deg[k] - 30.0) < 0.1 and abs(inc.phi_out_deg[k] - 180.0) < 0.2


# the tolerance: the rig's calibration (the gain ratios of the stages the diffuse light is
# measured at are known to ~2e-4) and the refine strategy's target (3e-3 of the value)
@pytest.mark.parametrize("sample,tolerance", [("aerogel", 1e-3), ("polymer", 1e-3), ("lambert", 1e-4)])
def test_rho_dh_of_a_sample_with_diffuse_reflection(tmp_path, sample, tolerance):
    raw = measure_run(tmp_path / f"{sample}.h5", sample, 30.0, Refine(sides="reflection"), seed=4, rate_hz=2000)
    run, cal = reduce_run(raw)
    inc = run.incidences[0]
    true = truth.rho_dh(sample, 30.0)        # aerogel 0.383, polymer 0.184, lambert 0
    b = inc.rho
    assert abs(b.value - true) <= 3 * b.sigma, (b, true)
    assert abs(b.value - true) <= tolerance * max(true, 1.0) if sample == "lambert" else \
        abs(b.value - true) <= tolerance * true, (b.value, true)
    assert b.missing_estimate > 0 if true > 0 else abs(b.missing_estimate) < 1e-5
    # no point of the reduced data lies in the shadow about the lamp
    with h5py.File(raw) as f:
        g = f["incidence_00"].attrs
        x_in = incidence_direction(float(g["rotation_deg"]), float(g["swivel_deg"]))
        has_block = "peak_block_reflection" in g
    t, p = np.radians(inc.theta_out_deg), np.radians(inc.phi_out_deg)
    x = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=1)
    assert not within_deg(x, x_in, RETRO_EXCLUSION_DEG).any()
    # aerogel and polymer have a specular delta on their diffuse reflection; lambert none
    assert has_block == (sample != "lambert")


def test_a_specular_peak_in_the_shadow_is_estimated_from_the_other_incidence(tmp_path):
    raw = tmp_path / "clear.h5"
    from gonio.driver.bus_uri import parse_bus_uri
    from gonio.driver.device import Device
    from gonio.measure import MeasureOptions, measure
    with Device(parse_bus_uri("sim?sample=clear&seed=5")) as dev:
        measure(dev, raw, MeasureOptions("clear", [0.0, 30.0], lag_calibration=False), Refine(sides="reflection"),
                say=lambda *a, **k: None)
    run, cal = reduce_run(raw)
    at0, at30 = run.incidences
    true = truth.rho_dh("clear", 0.0)                       # 0.0817, all of it the specular delta
    assert abs(at0.rho.value - true) <= at0.rho.sigma, at0.rho
    assert at0.rho.sigma < 0.3 * true                       # from the measured neighbour, not energy alone
    assert at0.rho.missing_estimate > 0.9 * true
    assert abs(at30.rho.value - truth.rho_dh("clear", 30.0)) <= 3 * at30.rho.sigma
    warnings = reduction_warnings(run, cal)
    assert any("theta_in 0 deg" in w and "shadow" in w and "theta_in 30 deg" in w for w in warnings), warnings
