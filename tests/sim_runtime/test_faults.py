"""Fault injection: each fault does to the rig what it does on a real one, and the
firmware reacts as the protocol says."""
import pytest

from gonio.stream import decode

from ..support import NODE, enable, home, start_stream, sweep, sync


def emcy_codes(frames):
    return [int.from_bytes(m.data[:2], "little") for m in frames.by_id(0x80 + NODE)]


@pytest.fixture
def streaming(rig):
    net, node, frames = rig
    layout, watcher = start_stream(net, node)
    return net, node, frames, layout, watcher


def test_frames_dropped_on_the_way_to_the_host_show_as_lost_samples(streaming):
    net, node, frames, layout, watcher = streaming
    rig = net.bus.rig
    # 2 s after the command the sweep (1 s run-up, 2 s acquiring) is streaming
    rig.schedule_fault("drop_to_host", at_s=rig.now_us / 1e6 + 2.0, count=6)
    assert sweep(node, watcher, 4, -16000, 16000, 16000) == 5
    d = decode(layout, watcher.frames, period_us=500)
    kept = node.sdo[0x2140][8].raw
    # six frames vanished: between three (whole samples) and six samples cannot be decoded
    assert 3 <= kept - len(d) <= 6
    assert d.lost == kept - len(d)
    assert rig.bus_report()["dropped_to_host"] == 6


def test_error_frames_make_the_controller_error_passive_and_back(streaming):
    net, node, frames, layout, watcher = streaming
    rig = net.bus.rig
    rig.schedule_fault("error_frames", count=17)  # TEC 136 > 127
    rig.run_while_busy(timeout_s=0.1)
    node.sdo[0x1017].raw = 1000  # a few frames later the TEC is below 128 again
    for _ in range(12):
        node.sdo[0x1000].raw
    sync(node)
    codes = emcy_codes(frames)
    assert 0x8120 in codes, f"EMCY codes {codes}"
    assert codes[-1] == 0x0000, "error passive should clear with successful frames"
    assert rig.bus_report()["error_frames"] == 17


def test_bus_off_recovers_and_reports_8140(streaming):
    net, node, frames, layout, watcher = streaming
    rig = net.bus.rig
    rig.schedule_fault("bus_off")
    rig.run_while_busy(timeout_s=0.1)
    rig.advance(0.01)
    assert node.sdo[0x2150][4].raw == 1
    sync(node)
    assert 0x8140 in emcy_codes(frames)
    assert rig.bus_report()["device_error_state"] == "active"


def test_node_reset_boots_the_board_again_unhomed(rig):
    net, node, frames = rig
    enable(node, 4)
    home(node, 4)
    assert node.sdo[0x7841].raw & 0x4000
    net.bus.rig.schedule_fault("node_reset")
    net.bus.rig.run_while_busy()
    sync(node)
    assert bytes(frames.by_id(0x700 + NODE)[-1].data) == b"\x00"
    assert not node.sdo[0x7841].raw & 0x4000, "homed bit survived a reset"
    assert node.sdo[0x7841].raw & 0x4F == 0x40


def test_stalled_axis_loses_its_steps(rig):
    net, node, frames = rig
    rig_ = net.bus.rig
    enable(node, 1)
    before = rig_.sil.phys_steps(0)
    rig_.schedule_fault("stall", axis=1, on=True)
    node.sdo[0x607A].raw = 4000
    node.sdo[0x6040].raw = 0x1F
    node.sdo[0x6040].raw = 0x0F
    rig_.run_while_busy()
    assert node.sdo[0x6064].raw == 4000, "the firmware counts the steps it emitted"
    assert rig_.sil.phys_steps(0) == before, "a stalled motor does not move"


def test_interlock_opening_closes_the_shutter_with_emcy_9000(rig):
    net, node, frames = rig
    node.sdo[0x2130][1].raw = 1
    net.bus.rig.schedule_fault("interlock", closed=False)
    net.bus.rig.run_while_busy()
    sync(node)
    assert node.sdo[0x2130][2].raw == 0
    assert 0x9000 in emcy_codes(frames)


def test_unknown_fault_is_refused_with_the_accepted_kinds(rig):
    net, node, frames = rig
    with pytest.raises(ValueError, match="expected one of"):
        net.bus.rig.schedule_fault("meteor")
    with pytest.raises(ValueError, match="takes parameters"):
        net.bus.rig.schedule_fault("stall", axis=2)


def test_lamp_failure_darkens_both_channels_and_drops_lamp_ready():
    from ..support import make_rig
    net, node, frames = make_rig(sample="empty", seed=1)
    try:
        rig = net.bus.rig
        assert node.sdo[0x2131][2].raw == 1
        rig.schedule_fault("lamp_failure")
        rig.run_while_busy()
        assert node.sdo[0x2131][2].raw == 0, "lamp-ready input still up"
        det, ref = rig.plant.convert(rig.now_us + 500, (0, 0, 144000, 0), 0, True)
        assert abs(ref) < 2000, f"reference channel still lit: {ref} counts"
        rig.schedule_fault("lamp_restore")
        rig.run_while_busy()
        assert node.sdo[0x2131][2].raw == 1
    finally:
        net.disconnect()


# -- faults between the host and the bus: each one measured taking effect ------------------

def _sdo_round_trip_us(net, node, frames) -> int:
    """An SDO upload in rig time: from the instant the host sends to the answer's stamp."""
    t0 = net.bus.rig.now_us
    node.sdo.upload(0x1000, 0)
    return round(frames.by_id(0x580 + NODE)[-1].timestamp * 1e6) - t0


@pytest.mark.parametrize("fault, delay_us", [("delay_host", 20000), ("delay_to_host", 15000)])
def test_a_delay_makes_the_sdo_round_trip_longer_by_the_delay(rig, fault, delay_us):
    net, node, frames = rig
    base = [_sdo_round_trip_us(net, node, frames) for _ in range(3)]
    assert max(base) < 1000, base
    net.bus.rig.schedule_fault(fault, us=delay_us)
    delayed = _sdo_round_trip_us(net, node, frames)
    # the firmware's main loop runs on a 100-us grid: the answer may move by one period
    assert abs(delayed - delay_us - min(base)) <= 100 + (max(base) - min(base)), (delayed, base)
    net.bus.rig.schedule_fault(fault, us=0)
    assert _sdo_round_trip_us(net, node, frames) <= max(base) + 100


def test_delay_to_host_keeps_the_frames_in_order_and_late(streaming):
    net, node, frames, layout, watcher = streaming
    rig = net.bus.rig
    rig.schedule_fault("delay_to_host", us=2000)
    assert sweep(node, watcher, 4, -16000, 16000, 16000) == 5
    d = decode(layout, watcher.frames, period_us=500)
    assert d.lost == 0 and len(d) == node.sdo[0x2140][8].raw
    stamps = [m.timestamp for m in frames.frames]
    assert stamps == sorted(stamps)
    # a stream frame carries its sample's time stamp; delayed, it arrives >= 2 ms after it
    a = [m for m in frames.frames if m.arbitration_id == layout.cob_ids[0]]
    lag = [m.timestamp * 1e6 - t for m, t in zip(a[-50:], d.time_us[-50:])]
    assert 2000 <= min(lag) and max(lag) < 2000 + 1000, (min(lag), max(lag))


def test_drop_from_host_loses_an_sdo_request(rig):
    import canopen
    net, node, frames = rig
    net.bus.rig.schedule_fault("drop_from_host", count=1)
    with pytest.raises(canopen.SdoCommunicationError):
        node.sdo.upload(0x1000, 0)
    assert net.bus.rig.bus_report()["dropped_from_host"] == 1
    assert node.sdo[0x1000].raw == 0x00040192, "the next request gets through"


def test_drop_from_host_loses_the_host_heartbeat_emcy_8130(rig):
    net, node, frames = rig
    rig_ = net.bus.rig
    node.sdo[0x1016][1].raw = (1 << 16) | 300        # expect the host's heartbeat every 300 ms
    net.send_periodic(0x701, [0x05], 0.1)
    rig_.advance(1.0)
    sync(node)
    assert 0x8130 not in emcy_codes(frames), "heartbeat lost without a fault"
    rig_.schedule_fault("drop_from_host", count=4)   # 0.4 s without a heartbeat
    rig_.advance(1.0)
    sync(node)
    assert 0x8130 in emcy_codes(frames)
    assert rig_.bus_report()["dropped_from_host"] == 4


def test_corrupt_to_host_delivers_a_bad_payload_once(rig):
    net, node, frames = rig
    net.bus.rig.schedule_fault("corrupt_to_host", count=1)
    # the answer arrives with every bit inverted: canopen sees no valid SDO answer
    import canopen
    with pytest.raises((canopen.SdoCommunicationError, canopen.SdoAbortedError)):
        node.sdo.upload(0x1000, 0)
    bad = frames.by_id(0x580 + NODE)[-1]
    assert bytes(bad.data) == bytes(b ^ 0xFF for b in (0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x04, 0x00))
    assert node.sdo[0x1000].raw == 0x00040192


def test_corrupt_from_host_delivers_a_bad_request_to_the_device(rig):
    import canopen
    net, node, frames = rig
    before = node.sdo[0x1017].raw
    net.bus.rig.schedule_fault("corrupt_from_host", count=1)
    # a download of 0x1017 arrives as a block-transfer command for another object: the
    # device refuses it (or does not answer), and 0x1017 keeps its value
    with pytest.raises((canopen.SdoAbortedError, canopen.SdoCommunicationError)):
        node.sdo[0x1017].raw = before + 7
    assert node.sdo[0x1017].raw == before


def test_lamp_ready_is_reported_by_the_firmware(manual_rig):
    net, node, frames = manual_rig
    rig_ = net.bus.rig
    assert node.sdo[0x2131][2].raw == 1
    rig_.schedule_fault("lamp_ready", at_s=rig_.now_us / 1e6 + 0.5, ready=False)
    rig_.advance(0.4)
    assert node.sdo[0x2131][2].raw == 1, "lamp-ready dropped before its time"
    rig_.advance(0.2)
    assert node.sdo[0x2131][2].raw == 0
    rig_.schedule_fault("lamp_ready", ready=True)
    assert node.sdo[0x2131][2].raw == 1
    assert [f.split("(")[0] for f in rig_.fault_log] == ["lamp_ready", "lamp_ready"]


def test_fault_parameters_must_be_whole_numbers(rig):
    net, node, frames = rig
    for bad in (-1, 2.5, True):
        with pytest.raises(ValueError, match="whole number"):
            net.bus.rig.schedule_fault("drop_to_host", count=bad)
