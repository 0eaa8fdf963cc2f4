"""The device's heartbeat, boot-ups and emergencies are watched during every wait on it:
a controller that restarted, fell silent or reported a fatal emergency in the middle of
a move or a sweep fails the wait at once, by cause -- not, a minute later, as a generic
time-out.  On the simulated bus, with the simulator's faults (gonio_sim.faults)."""

import pytest

from gonio.driver.acquisition import run_sweep
from gonio.driver.axes import all_axes
from gonio.driver.bus_uri import parse_bus_uri

from ..support import sim_device
from gonio.driver.device import HEARTBEAT_MARGIN, Device, DeviceError


device = sim_device   # the simulated rig, connected (tests/support.py)


def _homed_elevation(dev):
    a = all_axes(dev)[4]
    a.enable()
    a.home()
    return a


def test_a_controller_that_restarts_mid_move_fails_the_wait_naming_the_restart(device):
    a = _homed_elevation(device)
    rig = device.simulated_rig
    rig.schedule_fault("node_reset", at_s=rig.now_us / 1e6 + 0.5)     # brown-out during the move
    with pytest.raises(DeviceError) as e:
        a.move_to_deg(80.0)                                           # ~3 s of rig time
    msg = str(e.value)
    assert "the controller restarted (boot-up seen at" in msg and "its axes lost their position" in msg, msg
    assert "axis 4" in msg, "the wait that failed is named"
    # (a wait that ran into its 120-s time-out would say "timed out", not name the restart)
    with pytest.raises(DeviceError, match="the controller restarted"):
        device.check_faults()                                         # and between waits too


def test_a_silent_controller_fails_the_sweep_with_its_missing_heartbeat(device):
    _homed_elevation(device)
    rig = device.simulated_rig
    assert device.producer_heartbeat_s == 1.0                         # 0x1017 default, 1000 ms
    # the adapter loses everything the device sends from 1 s into a 20-s sweep on
    rig.schedule_fault("drop_to_host", at_s=rig.now_us / 1e6 + 1.0, count=10**7)
    scale = float(device.scales[4])
    with pytest.raises(DeviceError) as e:
        run_sweep(device, 4, round(-50 * scale), round(50 * scale), round(5 * scale), 200)
    msg = str(e.value)
    assert "the controller's heartbeat is missing" in msg and "every 1.0 s (0x1017)" in msg, msg
    assert "while waiting for the end of sweep" in msg, msg
    # The wait looks at the heartbeat's age on wall-clock polls while the simulated clock
    # runs free, so how far past the margin it notices depends on the machine's load (4..19 s
    # seen).  The rig's clock stops when the sweep's motion ends (~21 s of motion after the
    # last heartbeat here; heartbeats alone do not run it): the age can grow no further, and
    # the wait fails on it instead of timing out after 90 s (the message above says which).
    age = float(msg.split("none for ")[1].split(" s")[0])
    assert HEARTBEAT_MARGIN < age < 25.0, msg
    rig.schedule_fault("drop_to_host", count=0)                       # the adapter works again


def test_a_fatal_emergency_fails_the_wait_it_arrives_in(device):
    _homed_elevation(device)
    rig = device.simulated_rig
    rig.schedule_fault("interlock", at_s=rig.now_us / 1e6 + 2.0, closed=False)
    scale = float(device.scales[4])
    with pytest.raises(DeviceError) as e:
        run_sweep(device, 4, round(-50 * scale), round(50 * scale), round(5 * scale), 200)
    msg = str(e.value)
    assert "EMCY 0x9000 (safety interlock open)" in msg and "while waiting for the end of sweep" in msg, msg


def _deliver_as_the_device(device, at_s: float, can_id: int, data: bytes) -> list[float]:
    """Has the simulated bus hand `data` on `can_id` to the host as if the device had sent
    it, right after the device's first frame at rig time at_s or later; returns the list
    that then holds the rig time it went at."""
    bus, sent = device.network.bus, []

    def after(ts: float, cid: int, d: bytes) -> None:
        if not sent and ts >= at_s:
            sent.append(ts)
            bus._on_frame(ts, can_id, data)   # where the bus queues what the rig delivers
    device.simulated_rig.add_listener(after)
    return sent


def test_an_absent_adc_fails_the_wait_it_arrives_in_naming_it(device):
    _homed_elevation(device)
    rig = device.simulated_rig
    # The SIL's ADC is ideal: it never reports a fault to the core, so the emergency the
    # firmware sends for an absent ADC (firmware/tests/test_services.c: code 0x5010, error
    # register 0x01, no manufacturer bytes) is put on the simulated bus 2 s into the sweep.
    emcy = bytes([0x10, 0x50, 0x01, 0, 0, 0, 0, 0])
    sent = _deliver_as_the_device(device, rig.now_us / 1e6 + 2.0, 0x080 + device.node_id, emcy)
    scale = float(device.scales[4])
    with pytest.raises(DeviceError) as e:
        run_sweep(device, 4, round(-50 * scale), round(50 * scale), round(5 * scale), 200)   # 20 s
    msg = str(e.value)
    assert sent, "the emergency was not delivered"
    assert "EMCY 0x5010 (ADC not answering)" in msg and "while waiting for the end of sweep" in msg, msg


def test_an_ordinary_run_is_not_disturbed_by_the_watch(device):
    a = _homed_elevation(device)
    scale = float(device.scales[4])
    r = run_sweep(device, 4, round(-40 * scale), round(40 * scale), round(10 * scale), 500)   # 8 s of rig time
    assert r.missing == 0
    a.move_to_deg(0.0)
    device.check_faults()


def test_a_fatal_emergency_while_homing_stops_the_run_before_the_dark(tmp_path):
    from gonio.measure import MeasureOptions, measure
    from gonio.scan.uniform import Uniform
    raw = tmp_path / "run.h5"
    with Device(parse_bus_uri("sim?sample=lambert")) as dev:
        dev.simulated_rig.schedule_fault("interlock", at_s=3.0, closed=False)
        with pytest.raises(DeviceError) as e:
            measure(dev, raw, MeasureOptions("lambert", [0.0]), Uniform(spacing_deg=30.0), say=lambda *a: None)
    msg = str(e.value)
    assert "EMCY 0x9000 (safety interlock open)" in msg and "homing attained" in msg, msg
    import h5py
    with h5py.File(raw) as f:
        assert "dark" not in f


def test_an_emergency_while_positioning_is_an_event_and_a_warning(device, tmp_path):
    from gonio.measure import ReportingExecutor
    from gonio.scan.plan import Plan, Sweep
    from gonio.storage.raw import RawWriter
    import json
    _homed_elevation(device)
    for n in (1, 2, 3):
        all_axes(device)[n].enable()
    said = []
    writer = RawWriter(tmp_path / "raw.h5", {"sample_name": "test"})
    try:
        ex = ReportingExecutor(device, writer, say=said.append)
        plan = Plan([Sweep(4, -10.0, 10.0, 10.0, 200, "measure", ((3, 150.0),), tag="a"),
                     Sweep(4, 10.0, -10.0, 10.0, 200, "measure", ((3, 170.0),), tag="b")], [(0.0, 0.0)], "test")
        # the device's next transmission -- in the positioning before the first sweep -- is
        # destroyed 17 times: its controller goes error passive (EMCY 0x8120), then recovers
        device.simulated_rig.schedule_fault("error_frames", count=17)
        ex.run(plan)
        events = json.loads(writer.f.attrs["events"])
    finally:
        writer.close()
    passive = [e for e in events if "0x8120" in e.get("emcy", "")]
    assert passive and passive[0]["during"].startswith("positioning and set-up"), events
    assert any("warning: EMCY 0x8120 (CAN error passive)" in s and "during positioning" in s for s in said), said
