"""Every bad request gets its exact abort code (REFERENCE.md 6), seen through the
python canopen package's SDO client."""
import struct

import canopen
import pytest

from ..support import axis_index, enable


def abort_code(fn):
    with pytest.raises(canopen.SdoAbortedError) as e:
        fn()
    return e.value.code


@pytest.mark.parametrize("what, call, code", [
    ("unknown index", lambda n: n.sdo.upload(0x3456, 0), 0x06020000),
    ("unknown sub-index", lambda n: n.sdo.upload(0x1018, 9), 0x06090011),
    ("write to read-only", lambda n: n.sdo.download(0x1000, 0, b"\x01\x00\x00\x00"), 0x06010002),
    ("write to a constant", lambda n: n.sdo.download(0x1022, 0, b"\x00"), 0x06010002),
    ("read of write-only", lambda n: n.sdo.upload(0x2150, 5), 0x06010001),
    ("too long", lambda n: n.sdo.download(0x1017, 0, b"\x01\x02\x03\x04"), 0x06070012),
    ("too short", lambda n: n.sdo.download(0x1016, 1, b"\x01\x02"), 0x06070013),
    ("above the high limit", lambda n: n.sdo.download(0x2100, 1, struct.pack("<H", 8001)), 0x06090031),
    ("below the low limit", lambda n: n.sdo.download(0x2100, 1, struct.pack("<H", 0)), 0x06090032),
    ("unsupported mode", lambda n: n.sdo.download(0x6060, 0, b"\x04"), 0x06090030),
    ("unsupported homing method", lambda n: n.sdo.download(0x6098, 0, b"\x01"), 0x06090030),
    ("SYNC transmission type", lambda n: n.sdo.download(0x1800, 2, b"\x01"), 0x06090030),
    ("mapping a valid PDO", lambda n: n.sdo.download(0x1A00, 0, b"\x00"), 0x06010000),
    ("no hysteresis left", lambda n: n.sdo.download(0x2120, 5, struct.pack("<I", 900000)), 0x06090030),
])
def test_bad_request_aborts_with_its_code(rig, what, call, code):
    net, node, _ = rig
    assert abort_code(lambda: call(node)) == code, what


def test_sample_rate_cannot_change_during_acquisition_08000022(rig):
    net, node, _ = rig
    node.nmt.state = "OPERATIONAL"
    node.sdo[0x2100][2].raw = 1
    assert abort_code(lambda: node.sdo.download(0x2100, 1, struct.pack("<H", 1000))) == 0x08000022
    node.sdo[0x2100][2].raw = 0
    node.sdo[0x2100][1].raw = 1000
    assert node.sdo[0x2100][8].raw == 1000  # conversion period follows the rate


def test_mode_cannot_change_while_moving_08000022(manual_rig):
    net, node, _ = manual_rig
    enable(node, 2)
    node.sdo[axis_index(2, 0x607A)].raw = 50000
    node.sdo[axis_index(2, 0x6040)].raw = 0x1F
    assert abort_code(lambda: node.sdo.download(axis_index(2, 0x6060), 0, b"\x03")) == 0x08000022


def test_sweep_needs_an_enabled_axis_08000022(rig):
    net, node, _ = rig
    node.nmt.state = "OPERATIONAL"
    assert abort_code(lambda: node.sdo.download(0x2140, 5, b"\x01")) == 0x08000022


def test_sweep_faster_than_the_axis_allows_aborts_06090031(rig):
    net, node, _ = rig
    node.nmt.state = "OPERATIONAL"
    enable(node, 4)
    node.sdo[0x2140][2].raw = -1000
    node.sdo[0x2140][3].raw = 1000
    node.sdo[0x2140][4].raw = node.sdo[axis_index(4, 0x607F)].raw + 1
    assert abort_code(lambda: node.sdo.download(0x2140, 5, b"\x01")) == 0x06090031


def test_sweep_whose_run_up_leaves_the_limits_aborts_06090030(rig):
    net, node, _ = rig
    node.nmt.state = "OPERATIONAL"
    enable(node, 4)
    hi = node.sdo[axis_index(4, 0x607D)][2].raw
    node.sdo[0x2140][2].raw = 0
    node.sdo[0x2140][3].raw = hi
    assert abort_code(lambda: node.sdo.download(0x2140, 5, b"\x01")) == 0x06090030


def test_shutter_refuses_to_open_with_the_interlock_open_08000022(rig):
    net, node, _ = rig
    net.bus.rig.sil.set_inputs(interlock_closed=False, lamp_ready=True)
    net.bus.rig.run_while_busy()
    assert abort_code(lambda: node.sdo.download(0x2130, 1, b"\x01")) == 0x08000022
    assert node.sdo[0x2131][1].raw == 0


def test_sweep_fixes_rate_position_axis_and_acquisition_control_08000022(manual_rig):
    """From run-up to run-out a sweep owns the acquisition, though the ADC only runs
    between: the sample rate, the position axis and the acquisition control are refused
    in every phase (run-up 1, acquiring 3, run-out 4), and accepted once it is over."""
    net, node, _ = manual_rig
    node.nmt.state = "OPERATIONAL"
    enable(node, 4)
    node.sdo[0x2100][1].raw = 2000
    sweep = node.sdo[0x2140]
    sweep[1].raw, sweep[2].raw, sweep[3].raw, sweep[4].raw = 4, 0, 4000, 24000
    sweep[5].raw = 1

    def refused_in(phase):
        step_s, limit_s = 0.002, 30.0
        waited = 0.0
        while sweep[6].raw != phase:
            assert waited < limit_s, f"sweep never reached state {phase} (state {sweep[6].raw})"
            net.bus.advance(step_s)
            waited += step_s
        assert abort_code(lambda: node.sdo.download(0x2100, 1, struct.pack("<H", 1000))) == 0x08000022
        assert abort_code(lambda: node.sdo.download(0x2100, 7, b"\x01")) == 0x08000022
        assert abort_code(lambda: node.sdo.download(0x2100, 2, b"\x01")) == 0x08000022
        assert sweep[6].raw == phase, "the refused writes must not have ended the phase early"

    refused_in(1)  # run-up: the ADC is idle
    refused_in(3)  # acquiring
    refused_in(4)  # run-out: the ADC is idle again
    assert node.sdo[0x2100][1].raw == 2000 and node.sdo[0x2100][8].raw == 500
    sweep[5].raw = 0  # abort what is left of the run-out
    assert sweep[6].raw in (5, 6)
    node.sdo[0x2100][1].raw = 1000  # over: accepted
    assert node.sdo[0x2100][8].raw == 1000
