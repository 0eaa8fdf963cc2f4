"""The physical plant behind the firmware: options, determinism, the ideal electronics'
transfer, the lamp's documented bounds and the noise floor.  Rig tests drive the
firmware through python-can and canopen only."""
import math

import can
import numpy as np
import pytest

from gonio_sim import electronics as el
from gonio_sim.lamp import Lamp, SPLIT_FRACTION, reference_share
from gonio_sim.optics import evaluate
from gonio_sim.physical_plant import PhysicalPlant, make_plant
from gonio_sim.samples import Empty, Lambert
from .rigsession import Session

LSB_V = el.ADC_FULL_SCALE_V / 2**23


# -- options --------------------------------------------------------------------------------
def test_string_options_from_a_uri_are_converted():
    p = make_plant("lambert", seed="3", ideal="1", beam_diameter_mm="12.5", misalign_az_deg="0.1",
                   tilt_deg="-0.2", lag="false")
    assert isinstance(p, PhysicalPlant) and isinstance(p.sample, Lambert)
    assert p.seed == 3 and p.ideal is True
    assert p.beam_nominal.diameter_m == pytest.approx(0.0125)
    assert math.degrees(p.geometry.misalign_rad[0]) == pytest.approx(0.1)


def test_no_sample_is_the_empty_holder():
    assert isinstance(make_plant().sample, Empty)
    assert isinstance(make_plant("empty").sample, Empty)


def test_unknown_options_are_rejected_by_name_with_the_accepted_ones():
    with pytest.raises(ValueError) as e:
        make_plant("lambert", beam_diameter=10)
    assert "beam_diameter" in str(e.value) and "beam_diameter_mm" in str(e.value) and "misalign_el_deg" in str(e.value)


@pytest.mark.parametrize("opt,value,words", [
    ("misalign_az_deg", 0.5, "expected -0.3..0.3"),
    ("tilt_deg", "0.31", "expected -0.3..0.3"),
    ("beam_diameter_mm", 30, "expected 5..25"),
    ("ideal", "maybe", "expected a boolean"),
    ("seed", "x", "expected an integer"),
    ("seed", 1.5, "expected an integer"),
    ("flicker_pct", "nan", "expected a finite number"),
])
def test_bad_option_values_say_what_was_expected(opt, value, words):
    with pytest.raises(ValueError) as e:
        make_plant("lambert", **{opt: value})
    assert opt in str(e.value) and words in str(e.value)


def test_the_bus_builds_a_physical_rig_from_string_options():
    bus = can.Bus(interface="gonio_sim", channel="test-plant-uri", sample="lambert", seed="2", ideal="true")
    try:
        assert isinstance(bus.rig.plant, PhysicalPlant) and bus.rig.plant.ideal and bus.rig.plant.seed == 2
    finally:
        bus.shutdown()
    with pytest.raises(ValueError, match="nonsense"):
        can.Bus(interface="gonio_sim", channel="test-plant-bad", sample="lambert", nonsense="1")


# -- determinism ------------------------------------------------------------------------------
def sweep_through_beam(**opts):
    """A sweep through the beam driven by the host's driver, which commands only at rest
    and waits by PDO: so every command lands at the same virtual instant each run."""
    from gonio.driver.acquisition import run_sweep, set_shutter
    from gonio.driver.axes import all_axes
    from gonio.driver.bus_uri import parse_bus_uri
    from gonio.driver.device import Device
    query = "&".join(f"{k}={v}" for k, v in dict(sample="empty", **opts).items())
    with Device(parse_bus_uri(f"sim?{query}")) as dev:
        axes = all_axes(dev)
        for n in (3, 4):
            axes[n].enable()
            axes[n].home()
        axes[3].move_to_deg(180.0)
        set_shutter(dev, True)
        r = run_sweep(dev, 4, axes[4].to_increments(-1.0), axes[4].to_increments(1.0), axes[4].to_increments(10.0),
                      2000)
    st = r.stream
    t0 = int(st.time_us[0])
    return [(int(t) - t0, int(d), int(g), int(ref), int(p)) for t, d, g, ref, p in
            zip(st.time_us, st.fields["detector_raw"], st.flags["gain_stage"], st.fields["reference_raw"],
                st.fields["latched_position"])], t0


def test_same_seed_and_commands_give_bit_identical_counts():
    # the full lamp model (drift and arc jumps, functions of absolute rig time) is on: the
    # same commands put the sweep at the same rig time, so the counts must be identical
    a, ta = sweep_through_beam(seed=5)
    b, tb = sweep_through_beam(seed=5)
    c, _ = sweep_through_beam(seed=6)
    assert len(a) > 300
    assert ta == tb, "the sweep started at another rig time"
    assert a == b
    assert [x[1] for x in a] != [x[1] for x in c]


class _Rig:
    class sil:
        @staticmethod
        def outputs():
            class O:
                adc_period_us = 500
            return O


def feed(plant, n=6000):
    plant._rig = _Rig
    out = []
    for k in range(n):
        el_steps = -4000 + 3 * k
        stage = 0 if abs(el_steps) < 600 else 3
        out.append(plant.convert(10_000_000 + 500 * k, (0, 0, 144000, el_steps), stage, k > 30))
    return out


def test_same_seed_and_conversions_give_bit_identical_counts_with_the_full_lamp_model():
    a = feed(make_plant("aerogel", seed=11, arc_jump_interval_s=1))
    b = feed(make_plant("aerogel", seed=11, arc_jump_interval_s=1))
    c = feed(make_plant("aerogel", seed=12, arc_jump_interval_s=1))
    assert a == b and a != c


# -- the ideal plant's electronics: counts -> current, exact to quantisation ----------------------
def test_ideal_counts_turn_back_into_the_true_current_in_every_unsaturated_stage():
    with Session(sample="lambert", ideal=1) as s:
        s.ready(sample_axes=False)
        s.move(3, 175.0)
        s.move(4, 2.5)
        plant = s.plant
        steps = tuple(s.rig.sil.phys_steps(n) for n in range(4))
        true_a = float(evaluate(plant.sample, plant.geometry, plant.beam_nominal, [steps])[0]) * plant.optics.scale
        assert 1e-8 < true_a < 1e-7                           # a diffuse level, as in the 1995 rig
        ref_true = SPLIT_FRACTION * plant.beam_current_a * reference_share(plant.beam_nominal)
        for stage in range(8):
            s.manual_gain(stage)
            samples = s.free_run(40)[5:]
            assert all(x[2] == stage for x in samples)
            det = {x[1] for x in samples}
            assert len(det) == 1                               # no noise, no drift
            counts = det.pop()
            gain = 10.0 ** (3 + stage)
            if true_a * gain < 2.4:
                assert abs(counts * LSB_V / gain - true_a) <= 0.5 * LSB_V / gain * 1.0001
            else:
                assert counts == el.ADC_MAX                    # saturated stage
            for x in samples:
                assert abs(x[4] * LSB_V / el.REFERENCE_GAIN_V_PER_A - ref_true) <= 0.5 * LSB_V / el.REFERENCE_GAIN_V_PER_A
        s.manual_gain(3)
        s.shutter(False)
        s.rig.advance(0.05)                                    # past the shutter's 10 ms ramp
        dark = s.free_run(20)
        assert {x[1] for x in dark} == {0} and {x[4] for x in dark} == {0}


def test_the_reference_beam_peaks_where_the_misaligned_detector_truly_points():
    with Session(sample="empty", ideal=1, misalign_el_deg=0.2) as s:
        s.ready(sample_axes=False)
        s.manual_gain(0)
        s.move(3, 180.0)
        samples = s.sweep(4, -1.2, 0.8, 5.0)
        plant = s.plant
        el_deg = np.array([x[5] for x in samples]) / s.scale[4]
        cur = np.array([x[1] for x in samples]) * LSB_V / 1e3
        k = int(np.argmax(cur))
        assert el_deg[k] == pytest.approx(-0.2, abs=0.004)
        peak = plant.beam_current_a * plant.beam_nominal.detector_solid_angle_sr * float(plant.beam_nominal.kernel(0.0))
        assert cur[k] == pytest.approx(peak, rel=2e-3)
        assert 5e-4 < peak < 1e-3


# -- electronics --------------------------------------------------------------------------------
def test_amplifier_step_response_is_first_order():
    stages = el.make_stages(np.random.default_rng(0), ideal=True)
    amp = el.Amplifier(stages, el.AdcChannel(np.random.default_rng(0), True), noise=False)
    amp.settle(0.0, 7)
    i = 1e-10
    tau, period = stages[7].tau_s, 500e-6
    v1 = amp.convert(i, i, 7, 500, 0.0, 0.0, 0.0)           # a step at the start of the period
    g = stages[7].gain_v_per_a
    assert v1 == pytest.approx(g * i * (1 - tau / period * (1 - math.exp(-period / tau))), rel=1e-12)
    v2 = amp.convert(i, i, 7, 500, 0.0, 0.0, 0.0)
    e = math.exp(-period / tau)
    assert v2 == pytest.approx(g * i * (1 - tau / period * (1 - e) * e), rel=1e-12)


def test_true_gains_and_time_constants_are_a_little_off_nominal():
    stages = el.make_stages(np.random.default_rng(np.random.SeedSequence([4, 1])), ideal=False)
    dev = [s.gain_v_per_a / g - 1 for s, g in zip(stages, el.NOMINAL_GAIN_V_PER_A)]
    assert all(abs(d) <= 0.006 for d in dev) and max(abs(d) for d in dev) > 5e-4
    dt = [s.tau_s / (t * 1e-6) - 1 for s, t in zip(stages, el.NOMINAL_TAU_US)]
    assert all(abs(d) <= 0.05 for d in dt)
    for st in stages:   # V_os + bias x gain + switch charge, each within 5 sigma
        assert abs(st.offset_v) <= 5 * 20e-6 + 5 * 1.5e-12 * st.gain_v_per_a + 5 * 10e-6
    offsets = [s.offset_v for s in stages]
    assert len(set(offsets)) == 8


def test_dark_noise_at_the_highest_gain_matches_the_amplifier_model():
    with Session(sample="empty", seed=9) as s:
        s.start(shutter=False)
        s.manual_gain(7)
        samples = s.free_run(3000)[100:]
        plant = s.plant
    counts = np.array([x[1] for x in samples], dtype=float)
    st = plant.detector.stages[7]
    tau, period = st.tau_s, 500e-6
    sigma = st.gain_v_per_a * math.sqrt(st.noise_a_rthz**2 + 2 * el.Q_E * plant.dark_a) / (2 * math.sqrt(tau))
    var_mean = sigma**2 * 2 * tau / period**2 * (period - tau * (1 - math.exp(-period / tau)))
    expected = math.sqrt(var_mean + el.ADC_NOISE_V**2) / LSB_V * plant.detector.adc.gain
    assert np.std(counts) == pytest.approx(expected, rel=0.25)
    # the mean is the stage's offset plus the dark current, which the host's dark scan measures
    v = st.offset_v + st.gain_v_per_a * (plant.dark_a + plant.pickup_a * math.sin(s.scale[4] * 0))
    assert np.mean(counts) * LSB_V == pytest.approx(v * plant.detector.adc.gain + plant.detector.adc.offset_v,
                                                    abs=5 * expected * LSB_V / math.sqrt(len(counts) / 20))


# -- lamp -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_lamp_slow_factor_stays_within_its_documented_bound_and_moves(seed):
    lamp = Lamp(seed)
    lo, hi = lamp.bound
    assert lo == pytest.approx(0.98 * 0.97) and hi == pytest.approx(1.02 * 1.03)
    t = np.arange(0, 4 * 3600 * 10**6, 10**6)
    f = np.array([lamp.slow_factor(int(x)) for x in t])
    assert f.min() >= lo and f.max() <= hi
    assert f.max() - f.min() > 0.01                      # a few percent over minutes: real work for R(t)/R0
    jumps = lamp.epoch(int(t[-1]))
    assert 20 <= jumps <= 80                             # Poisson, mean 48 in 4 h


def test_lamp_is_a_function_of_time_not_of_the_order_of_questions():
    a, b = Lamp(3), Lamp(3)
    times = [int(x) for x in np.linspace(0, 3600e6, 500)]
    fa = [a.slow_factor(t) for t in times]
    b.slow_factor(times[-1])
    fb = [b.slow_factor(t) for t in times]
    assert fa == fb


def test_ideal_lamp_is_constant():
    lamp = Lamp(0, ideal=True)
    assert {lamp.slow_factor(int(t)) for t in np.linspace(0, 1e10, 50)} == {1.0}


def test_an_arc_jump_changes_detector_and_reference_differently():
    plant = make_plant("empty", seed=1, arc_jump_interval_s=10)
    steps = (0, 0, 144000, 200)                          # on the beam's flank, 0.25 deg off centre
    ratios = []
    for epoch in range(4):
        t = plant.lamp.end_of_epoch_us(epoch) - 1
        plant._lamp_state_change(t)
        ratios.append(plant.optics.current(steps) / plant._ref_share)
    spread = (max(ratios) - min(ratios)) / np.mean(ratios)
    assert spread > 1e-3                                 # dividing by R(t)/R0 cannot undo a jump


# -- eq. 3.3 through the plant's own tables and geometry ---------------------------------------
def test_a_host_applying_eq_3_3_to_the_plants_currents_recovers_the_brtf():
    from gonio_sim.geometry import theta_phi
    ref = make_plant("empty", ideal=1)
    step = 8                                            # 0.01 deg on the detector axes
    az = np.arange(-1000, 1001, step) + 144000
    elv = np.arange(-1000, 1001, step)
    h = math.radians(step / 800.0)
    sigma = 0.0
    for e in elv:
        row = np.array([ref.optics.current((0, 0, int(a), int(e))) for a in az])
        sigma += float(row.sum()) * math.cos(math.radians(e / 800.0)) * h * h
    # Sigma: the solid-angle integral of the reference beam = the full beam seen by the aperture
    assert sigma == pytest.approx(ref.beam_current_a * ref.beam_nominal.detector_solid_angle_sr, rel=1e-4)
    lam = make_plant("lambert", ideal=1)
    for steps in [(0, 0, 136000, 4000), (0, 24000, 150000, -8000), (5000, -16000, 120000, 20000)]:
        current = lam.optics.current(steps)
        theta_out, _ = theta_phi(lam.geometry.frames([steps])["d"][0])
        brtf = current / (abs(math.cos(theta_out)) * sigma)
        assert brtf == pytest.approx(1.0 / math.pi, rel=3e-4)


def test_the_detector_head_shadows_the_beam_only_near_retro_reflection():
    from gonio_sim.beam import Beam
    from gonio_sim.geometry import detector_direction_lab
    from gonio_sim.shadow import HEAD_RADIUS_M, unblocked_fraction
    beam = Beam()
    sigma = math.hypot(beam.footprint_sigma_m, 0.5 * beam.source_radius_rad)
    d = detector_direction_lab(np.radians([0.0, 3.0, 90.0, 180.0]), np.zeros(4))
    f = unblocked_fraction(d, beam)
    assert f[0] == pytest.approx(math.exp(-HEAD_RADIUS_M**2 / (2 * sigma**2)), abs=1e-12)
    assert list(f[1:]) == [1.0, 1.0, 1.0]
    p = make_plant(Lambert(tau=0.5, rho=0.5), ideal=1)          # a diffuse reflector
    assert 0.0 <= p.optics.current((0, 0, 0, 0)) < 1e-6 * p.optics.current((0, 0, 4000, 0))


def test_the_signal_lags_the_latched_position_by_half_a_period_plus_tau():
    # bidirectional sweeps through the reference beam (the 1995 registration test, fig. 3.5)
    v, period = 20.0, 500e-6
    with Session(sample="empty", ideal=1) as s:
        s.ready(sample_axes=False)
        s.manual_gain(0)
        s.move(3, 180.0)
        centres = []
        for a, b in ((-1.0, 1.0), (1.0, -1.0)):
            smp = s.sweep(4, a, b, v)
            el_deg = np.array([x[5] for x in smp]) / s.scale[4]
            c = np.array([x[1] for x in smp], dtype=float)
            top = c > 1e-4 * c.max()                    # the whole peak: no bias from a threshold
            centres.append(float(np.sum(el_deg[top] * c[top]) / np.sum(c[top])))
        tau = s.plant.detector.stages[0].tau_s
    assert centres[0] - centres[1] == pytest.approx(v * (period + 2 * tau), abs=1e-4)
