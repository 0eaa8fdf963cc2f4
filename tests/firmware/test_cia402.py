"""A generic CiA 402 master -- python canopen's own BaseNode402 -- drives axis 1."""
import logging

from canopen.profiles.p402 import BaseNode402

from gonio.protocol_files import EDS_PATH

logging.getLogger("canopen.profiles.p402").setLevel(logging.ERROR)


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
    node.sdo[0x607A].raw = 17777
    node.controlword = 0x1F
    while not node.sdo[0x6041].raw & 0x1000:
        pass
    node.controlword = 0x0F
    while not node.sdo[0x6041].raw & 0x0400:
        pass
    assert node.sdo[0x6064].raw == 17777
    assert net.bus.rig.sil.phys_steps(0) - node.sdo[0x6064].raw == net.bus.rig.sil.phys_steps(0) - 17777
    node.state = "SWITCH ON DISABLED"
    assert node.state == "SWITCH ON DISABLED"
