"""NMT states, boot-up, heartbeat producer, and the consumer of the host's heartbeat."""
import canopen
import pytest

from ..support import axis_index, enable, sync

NODE = 0x10


def test_boot_up_then_heartbeat_every_producer_period(rig):
    net, node, frames = rig
    net.bus.advance(3.05)
    sync(node)
    hb = frames.by_id(0x700 + NODE)
    assert bytes(hb[0].data) == b"\x00", "the first frame of the node is its boot-up"
    beats = [m.timestamp for m in hb[1:]]
    assert len(beats) == 3
    # exact to the main-loop period of the firmware (100 us on the simulated board)
    assert [b - a for a, b in zip(beats, beats[1:])] == pytest.approx([1.0, 1.0], abs=1e-4)
    assert all(bytes(m.data) == b"\x7f" for m in hb[1:]), "pre-operational after boot"
    node.sdo[0x1017].raw = 100
    n0 = len(frames.by_id(0x700 + NODE))
    net.bus.advance(1.0)
    sync(node)
    assert len(frames.by_id(0x700 + NODE)) - n0 == 10


@pytest.mark.parametrize("command, code", [("OPERATIONAL", 0x05), ("STOPPED", 0x04), ("PRE-OPERATIONAL", 0x7F)])
def test_heartbeat_reports_the_nmt_state(rig, command, code):
    net, node, frames = rig
    node.nmt.state = command
    net.bus.advance(1.1)
    if command != "STOPPED":
        sync(node)
    else:
        net.bus.rig.run_while_busy()
        import time
        time.sleep(0.2)  # no SDO in STOPPED: give the notifier time to take the heartbeat
    assert bytes(frames.by_id(0x700 + NODE)[-1].data) == bytes([code])


def test_stopped_node_serves_no_sdo(rig):
    net, node, _ = rig
    node.nmt.state = "STOPPED"
    node.sdo.RESPONSE_TIMEOUT = 0.2
    with pytest.raises(canopen.SdoCommunicationError):
        node.sdo[0x1000].raw
    node.nmt.state = "PRE-OPERATIONAL"
    assert node.sdo[0x1000].raw == 0x00040192


def test_reset_node_restores_defaults_and_boots_again(rig):
    net, node, frames = rig
    node.sdo[0x2100][1].raw = 500
    enable(node, 1)
    node.nmt.state = "RESET"
    net.bus.rig.run_while_busy()
    sync(node)
    assert bytes(frames.by_id(0x700 + NODE)[-1].data) == b"\x00"
    assert node.sdo[0x2100][1].raw == 2000
    assert node.sdo[0x6041].raw & 0x4F == 0x40  # the axes start over in SWITCH ON DISABLED


def test_host_heartbeat_loss_stops_axes_and_closes_shutter_within_three_periods(manual_rig):
    net, node, frames = manual_rig
    rig_ = net.bus.rig
    period = 0.1
    task = net.send_periodic(0x701, [0x05], period)
    node.sdo[0x1016][1].raw = (0x01 << 16) | 150
    node.nmt.state = "OPERATIONAL"
    node.sdo[0x2130][1].raw = 1
    for n in (2, 4):
        enable(node, n)
        node.sdo[axis_index(n, 0x607A)].raw = 60000
        node.sdo[axis_index(n, 0x6040)].raw = 0x1F
        node.sdo[axis_index(n, 0x6040)].raw = 0x0F
    net.bus.advance(0.3)
    assert rig_.sil.outputs().shutter_open == 1
    assert rig_.sil.outputs().step_timer_on == 1, "the axes are moving"
    task.stop()
    silent_from = rig_.now_us / 1e6
    net.bus.advance(3 * period)
    out = rig_.sil.outputs()
    sync(node)
    assert out.shutter_open == 0, "shutter still open three heartbeat periods after the host fell silent"
    assert out.step_timer_on == 0, "axes still moving three heartbeat periods after the host fell silent"
    emcy = [m for m in frames.by_id(0x80 + NODE) if bytes(m.data[:2]) == b"\x30\x81"]
    assert emcy and emcy[0].timestamp - silent_from <= 3 * period
    for n in (2, 4):
        sw = node.sdo[axis_index(n, 0x6041)].raw
        assert sw & 0x4F == 0x08, f"axis {n} statusword 0x{sw:04X} is not FAULT"
        assert node.sdo[axis_index(n, 0x603F)].raw == 0x8130
    assert node.sdo[0x2150][1].raw == 1
