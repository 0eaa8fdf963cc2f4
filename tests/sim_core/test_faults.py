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
