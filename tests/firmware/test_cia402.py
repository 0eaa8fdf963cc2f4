"""A generic CiA 402 master -- python canopen's own BaseNode402 -- drives axis 1."""
import logging
import time

from canopen.profiles.p402 import BaseNode402

from gonio.protocol_files import EDS_PATH

logging.getLogger("canopen.profiles.p402").setLevel(logging.ERROR)


def wait_bit(node, mask, what, timeout_s=30.0):
    end = time.monotonic() + timeout_s
    while not node.sdo[0x6041].raw & mask:
        assert time.monotonic() < end, f"statusword bit 0x{mask:04X} ({what}) not set within {timeout_s} s"


def test_basenode402_enables_axis_1_and_runs_a_profile_position_move(rig):
    net, _, _ = rig
    node = BaseNode402(0x10, str(EDS_PATH))
    net.add_node(node)
    node.nmt.state = "PRE-OPERATIONAL"
    node.setup_402_state_machine()
    node.nmt.state = "OPERATIONAL"
    node.state = "OPERATION ENABLED"
    assert node.state == "OPERATION ENABLED"
    node.sdo[0x6098].raw = 35
    assert node.homing(timeout=10)
    assert node.is_homed()
    node.op_mode = "PROFILED POSITION"
    assert node.op_mode == "PROFILED POSITION"
    node.controlword = 0x0F  # bit 4 is edge-triggered: drop it after homing
    sil = net.bus.rig.sil
    pos0, phys0 = node.sdo[0x6064].raw, sil.phys_steps(0)  # the motor's steps since power-on
    node.sdo[0x607A].raw = 17777
    node.controlword = 0x1F
    wait_bit(node, 0x1000, "set-point acknowledge")
    node.controlword = 0x0F
    wait_bit(node, 0x0400, "target reached")
    assert node.sdo[0x6064].raw == 17777
    # the steps the simulated motor received, not the firmware's own count
    assert sil.phys_steps(0) - phys0 == 17777 - pos0, (
        f"the motor moved {sil.phys_steps(0) - phys0} steps for a move of {17777 - pos0}")
    node.state = "SWITCH ON DISABLED"
    assert node.state == "SWITCH ON DISABLED"
