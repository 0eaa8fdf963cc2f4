"""A measurement's steps (gonio.measure.Measurement) each run alone on a connected
device, after the steps they need: here the dark, on the simulated physical plant, whose
amplifier offsets the simulator knows."""
import math

import h5py
import numpy as np

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, Measurement
from gonio.reduce.dark import dark_from_sweeps
from gonio.scan.uniform import Uniform
from gonio_sim import electronics as sim_electronics


def test_the_dark_step_alone_has_every_gain_stage_with_the_shutter_closed_at_the_simulated_offsets(tmp_path):
    raw = tmp_path / "dark.h5"
    with Device(parse_bus_uri("sim?sample=lambert&seed=1")) as dev:
        plant = dev.simulated_rig.plant
        with Measurement(dev, raw, MeasureOptions("lambert", [0.0]), Uniform(spacing_deg=30.0),
                         say=lambda *a: None) as m:
            m.home_axes()
            sweeps = m.dark()
    assert {e.sweep.gain_stage for e in sweeps} == set(range(8))
    assert all(e.group == "dark" and not e.sweep.shutter_open for e in sweeps)
    # each sweep at the stage it asked for: nothing in the dark makes the firmware switch
    assert all(np.all(e.record["gain_stage"][()] == e.sweep.gain_stage) for e in sweeps)
    dark = dark_from_sweeps([e.record for e in sweeps])
    assert dark.positions_seen == 2
    amp = plant.detector
    for s, stage in enumerate(amp.stages):
        # the stage's offset and the cell's dark current through it, within the cable's
        # pick-up (it changes with the elevation) and the noise of the mean
        volts = (stage.offset_v + plant.dark_a * stage.gain_v_per_a) * amp.adc.gain + amp.adc.offset_v
        expected = volts * sim_electronics.ADC_SCALE
        tolerance = (plant.pickup_a * stage.gain_v_per_a * sim_electronics.ADC_SCALE
                     + 5 * dark.noise_counts[s] / math.sqrt(dark.n_samples[s]) + 1)
        assert abs(dark.offset_counts[s] - expected) <= tolerance, (s, dark.offset_counts[s], expected, tolerance)
    with h5py.File(raw) as f:
        assert sorted(g for g in f if isinstance(f[g], h5py.Group)) == ["dark"], "the dark step ran alone"
