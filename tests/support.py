"""Helpers shared by the test suites: a simulated rig reached only through python-can
and the python canopen package with protocol/gonio.eds, as any CANopen master would."""
import itertools
import logging
import threading
import time

import can
import pytest
import canopen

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
    """(network, node, frames) on a fresh simulated rig with the given bus options."""
    bus = can.Bus(interface="gonio_sim", channel=f"test-rig-{next(_ids)}", **options)
    bus.rig.run_while_busy()  # a master talks once the node has booted (the boot-up frame waits in the bus)
    net = canopen.Network(bus)
    frames = Frames()
    net.listeners.append(frames)
    net.connect()
    node = canopen.RemoteNode(NODE, str(EDS_PATH))
    net.add_node(node)
    return net, node, frames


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
    node.sdo[axis_index(n, 0x6060)].raw = 1  # bit 4 stays up until the next command drops it
    return node.sdo[axis_index(n, 0x6064)].raw


class SweepWatcher(can.Listener):
    """Collects the stream frames of the sweeps and signals each sweep's end (TPDO 4)."""

    def __init__(self, cob_ids):
        self.frames = {c: [] for c in cob_ids}
        self.done = threading.Event()
        self.state = None

    def on_message_received(self, msg):
        if msg.arbitration_id in self.frames:
            self.frames[msg.arbitration_id].append(bytes(msg.data))
        elif msg.arbitration_id == 0x480 + NODE:
            self.state = msg.data[0]
            if msg.data[0] in (5, 6):
                self.done.set()


def sweep(node, watcher, axis, start, end, velocity, rate=2000, timeout_s=120):
    """Runs one sweep and returns its final state (5 done, 6 aborted)."""
    watcher.done.clear()
    node.sdo[0x2100][1].raw = rate
    s = node.sdo[0x2140]
    s[1].raw, s[2].raw, s[3].raw, s[4].raw = axis, start, end, velocity
    s[5].raw = 1
    assert watcher.done.wait(timeout_s), "the sweep did not end"
    return s[6].raw


class StatuswordWatcher(can.Listener):
    """Statuswords of the four axes from TPDO 3 (which the host enables): a motion's end
    is seen without polling, so no host frame lands in the middle of a motion."""

    def __init__(self):
        self.history: list[tuple[int, int, int, int]] = []
        self.changed = threading.Condition()

    def on_message_received(self, msg):
        if msg.arbitration_id == 0x380 + NODE and len(msg.data) == 8:
            sw = tuple(int.from_bytes(msg.data[2 * i:2 * i + 2], "little") for i in range(4))
            with self.changed:
                self.history.append(sw)
                self.changed.notify_all()


def enable_statusword_pdo(node) -> None:
    node.sdo[0x1802][1].raw = 0x380 + NODE


def move_pdo(node, watcher: StatuswordWatcher, n: int, target: int, timeout_s: float = 60) -> int:
    """Profile-position move of axis n, waiting on TPDO 3 for its end."""
    with watcher.changed:
        start = len(watcher.history)
    # the whole set-point handshake happens at rest: bit 4 is dropped before it is raised,
    # not in the middle of the motion, so no host frame lands while the axis moves
    node.sdo[axis_index(n, 0x607A)].raw = target
    node.sdo[axis_index(n, 0x6040)].raw = 0x0F
    node.sdo[axis_index(n, 0x6040)].raw = 0x1F
    left_rest = False
    end = time.monotonic() + timeout_s
    with watcher.changed:
        while True:
            for sw in watcher.history[start:]:
                if not sw[n - 1] & 0x0400:
                    left_rest = True
                elif left_rest:
                    return node.sdo[axis_index(n, 0x6064)].raw
            start = len(watcher.history)
            if not watcher.changed.wait(max(0.0, end - time.monotonic())):
                raise AssertionError(f"axis {n}: no end of motion seen in TPDO 3")


def home_pdo(node, watcher: StatuswordWatcher, n: int, method: int = 19, timeout_s: float = 60) -> int:
    """Homes axis n, waiting on TPDO 3 for "homing attained" instead of polling."""
    node.sdo[axis_index(n, 0x6098)].raw = method
    node.sdo[axis_index(n, 0x6060)].raw = 6
    node.sdo[axis_index(n, 0x6040)].raw = 0x0F
    with watcher.changed:
        start = len(watcher.history)
    node.sdo[axis_index(n, 0x6040)].raw = 0x1F
    end = time.monotonic() + timeout_s
    with watcher.changed:
        while not any(sw[n - 1] & 0x1400 == 0x1400 for sw in watcher.history[start:]):
            if not watcher.changed.wait(max(0.0, end - time.monotonic())):
                raise AssertionError(f"axis {n}: homing attained never seen in TPDO 3")
    node.sdo[axis_index(n, 0x6060)].raw = 1  # bit 4 stays up until the next command drops it
    return node.sdo[axis_index(n, 0x6064)].raw


def start_stream(net, node, axis: int = 4):
    """The node started and `axis` enabled and homed, with a SweepWatcher on the stream."""
    from gonio.stream import StreamLayout
    layout = StreamLayout.from_files(NODE)
    watcher = SweepWatcher(layout.cob_ids)
    net.notifier.add_listener(watcher)
    node.nmt.state = "OPERATIONAL"
    enable(node, axis)
    home(node, axis)
    return layout, watcher


@pytest.fixture
def sim_device():
    """A gonio Device connected to the in-process simulated rig (closed afterwards)."""
    from gonio.driver.bus_uri import parse_bus_uri
    from gonio.driver.device import Device
    dev = Device(parse_bus_uri("sim"))
    dev.connect()
    try:
        yield dev
    finally:
        dev.close()
