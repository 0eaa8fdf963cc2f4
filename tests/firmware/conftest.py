"""Fixtures for the firmware's protocol tests: a fresh simulated rig per test,
reached only through python-can and the python canopen package with
protocol/gonio.eds, as any CANopen master would."""
import itertools
import logging
import time

import can
import canopen
import pytest

from gonio.protocol_files import EDS_PATH

NODE = 0x10
_ids = itertools.count()

logging.getLogger("canopen").setLevel(logging.ERROR)


class Frames(can.Listener):
    """Every frame the host side receives, with its (virtual) time stamp."""

    def __init__(self):
        self.frames: list[can.Message] = []

    def on_message_received(self, msg):
        self.frames.append(msg)

    def by_id(self, can_id):
        return [m for m in self.frames if m.arbitration_id == can_id]


def make_rig(**options):
    bus = can.Bus(interface="gonio_sim", channel=f"fw-test-{next(_ids)}", **options)
    net = canopen.Network(bus)
    frames = Frames()
    net.listeners.append(frames)
    net.connect()
    node = canopen.RemoteNode(NODE, str(EDS_PATH))
    net.add_node(node)
    return net, node, frames


@pytest.fixture
def rig():
    """(network, node, frames): canopen master, RemoteNode 0x10 with the EDS, frame log.
    The rig's clock runs free: motions complete while the host waits."""
    net, node, frames = make_rig()
    try:
        yield net, node, frames
    finally:
        net.disconnect()


@pytest.fixture
def manual_rig():
    """Like rig, but virtual time passes only to carry frames and on bus.advance()."""
    net, node, frames = make_rig(clock="manual")
    try:
        yield net, node, frames
    finally:
        net.disconnect()


def sync(node) -> None:
    """Returns once the notifier has handled every frame received so far: the answer to
    an SDO request is dispatched after all frames that arrived before it."""
    node.sdo.upload(0x1000, 0)


def home(node, n: int, method: int = 19) -> int:
    node.sdo[axis_index(n, 0x6098)].raw = method
    node.sdo[axis_index(n, 0x6060)].raw = 6
    node.sdo[axis_index(n, 0x6040)].raw = 0x0F
    node.sdo[axis_index(n, 0x6040)].raw = 0x1F
    sw = wait_statusword(node, n, 0x0400)
    assert sw & 0x3000 == 0x1000, f"axis {n} homing status 0x{sw:04X}"
    node.sdo[axis_index(n, 0x6040)].raw = 0x0F
    node.sdo[axis_index(n, 0x6060)].raw = 1
    return node.sdo[axis_index(n, 0x6064)].raw


def axis_index(n: int, local: int) -> int:
    return local + 0x800 * (n - 1)


def enable(node, n: int) -> None:
    for cw in (0x06, 0x07, 0x0F):
        node.sdo[axis_index(n, 0x6040)].raw = cw
    assert node.sdo[axis_index(n, 0x6041)].raw & 0x6F == 0x27


def wait_statusword(node, n: int, mask: int, value: int | None = None, timeout_s: float = 30.0) -> int:
    value = mask if value is None else value
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        sw = node.sdo[axis_index(n, 0x6041)].raw
        if sw & mask == value:
            return sw
    raise AssertionError(f"axis {n}: statusword never had bits 0x{mask:04X} = 0x{value:04X} (last 0x{sw:04X})")


def move(node, n: int, target: int) -> int:
    node.sdo[axis_index(n, 0x607A)].raw = target
    node.sdo[axis_index(n, 0x6040)].raw = 0x1F
    wait_statusword(node, n, 0x1000)
    node.sdo[axis_index(n, 0x6040)].raw = 0x0F
    wait_statusword(node, n, 0x0400)
    return node.sdo[axis_index(n, 0x6064)].raw
