"""A minimal CANopen session against the simulated rig for the simulator's tests: the
rig is reached only through python-can and canopen, as the host reaches hardware."""
from __future__ import annotations

import itertools
import struct
import threading
import time
from pathlib import Path

import can
import canopen

EDS = Path(__file__).resolve().parents[2] / "protocol" / "gonio.eds"
NODE = 0x10
_channels = itertools.count()


def axis_obj(n: int, local: int) -> int:
    return local + 0x800 * (n - 1)


def i24(b: bytes) -> int:
    return int.from_bytes(b, "little", signed=True)


class _Stream(can.Listener):
    def __init__(self):
        self.a: list[bytes] = []
        self.b: list[bytes] = []
        self.sweep_end = threading.Event()

    def on_message_received(self, msg):
        if msg.arbitration_id == 0x180 + NODE:
            self.a.append(bytes(msg.data))
        elif msg.arbitration_id == 0x280 + NODE:
            self.b.append(bytes(msg.data))
        elif msg.arbitration_id == 0x480 + NODE and msg.data[0] in (5, 6):
            self.sweep_end.set()


class Session:
    """Opens a rig with the given gonio_sim options; samples come back as tuples
    (t_us, det_counts, gain_stage, flags, ref_counts, latched_position)."""

    def __init__(self, **options):
        self.bus = can.Bus(interface="gonio_sim", channel=f"test-sim-{next(_channels)}", **options)
        self.rig = self.bus.rig
        self.plant = self.rig.plant
        self.net = canopen.Network(self.bus)
        self.stream = _Stream()
        self.net.listeners.append(self.stream)
        self.net.connect()
        self.node = canopen.RemoteNode(NODE, str(EDS))
        self.net.add_node(self.node)
        self.scale = {n: self.node.sdo[0x2010 + n - 1][1].raw / self.node.sdo[0x2010 + n - 1][2].raw
                      for n in (1, 2, 3, 4)}

    def close(self):
        self.net.disconnect()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- set-up ------------------------------------------------------------------------
    def start(self, shutter: bool = True, rate: int = 2000):
        self.node.nmt.state = "OPERATIONAL"
        self.node.sdo[0x2100][1].raw = rate
        self.node.sdo[0x2130][1].raw = 1 if shutter else 0

    def shutter(self, open_: bool):
        self.node.sdo[0x2130][1].raw = 1 if open_ else 0

    def manual_gain(self, stage: int | None):
        if stage is None:
            self.node.sdo[0x2120][1].raw = 0
        else:
            self.node.sdo[0x2120][2].raw = stage
            self.node.sdo[0x2120][1].raw = 1

    def _wait_bits(self, n, mask, timeout_s=120.0):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            sw = self.node.sdo[axis_obj(n, 0x6041)].raw
            if sw & mask == mask:
                return sw
        raise TimeoutError(f"axis {n}: statusword bits 0x{mask:04X} not set")

    def enable(self, *axes):
        for n in axes:
            for cw in (0x06, 0x07, 0x0F):
                self.node.sdo[axis_obj(n, 0x6040)].raw = cw

    def home(self, *axes):
        for n in axes:
            self.node.sdo[axis_obj(n, 0x6060)].raw = 6
            self.node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
            self.node.sdo[axis_obj(n, 0x6040)].raw = 0x1F
            sw = self._wait_bits(n, 0x0400)
            self.node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
            if not sw & 0x1000:
                raise RuntimeError(f"axis {n} did not home")
            self.node.sdo[axis_obj(n, 0x6060)].raw = 1

    def move(self, n: int, deg: float):
        self.node.sdo[axis_obj(n, 0x607A)].raw = round(deg * self.scale[n])
        self.node.sdo[axis_obj(n, 0x6040)].raw = 0x1F
        self._wait_bits(n, 0x1000)
        self.node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
        self._wait_bits(n, 0x0400)

    def ready(self, sample_axes: bool = True):
        """Operational, shutter open, all needed axes enabled and homed."""
        self.start()
        axes = (1, 2, 3, 4) if sample_axes else (3, 4)
        self.enable(*axes)
        self.home(*axes)

    # -- acquisition ------------------------------------------------------------------
    def _take(self, n_a0: int, n_b0: int):
        a, b = self.stream.a[n_a0:], self.stream.b[n_b0:]
        pending = list(a)
        out = []
        for fb in b:
            k = next((i for i, fa in enumerate(pending[:4]) if fa[0] == fb[0]), None)
            if k is None:
                continue
            fa = pending.pop(k)
            out.append((struct.unpack_from("<I", fa, 1)[0], i24(fa[5:8]), fb[1] & 7, fb[1], i24(fb[2:5]), i24(fb[5:8])))
        return out

    def sweep(self, axis: int, from_deg: float, to_deg: float, vel_deg_s: float):
        a0, b0 = len(self.stream.a), len(self.stream.b)
        sw = self.node.sdo[0x2140]
        sw[1].raw = axis
        sw[2].raw = round(from_deg * self.scale[axis])
        sw[3].raw = round(to_deg * self.scale[axis])
        sw[4].raw = round(vel_deg_s * self.scale[axis])
        self.stream.sweep_end.clear()
        sw[5].raw = 1
        if not self.stream.sweep_end.wait(120):
            raise TimeoutError("the sweep did not finish")
        kept = sw[8].raw
        end = time.monotonic() + 30
        while min(len(self.stream.a) - a0, len(self.stream.b) - b0) < kept and time.monotonic() < end:
            time.sleep(0.005)
        return self._take(a0, b0)

    def free_run(self, n: int):
        """The first n samples of free-running acquisition at the present position."""
        a0, b0 = len(self.stream.a), len(self.stream.b)
        self.node.sdo[0x2100][2].raw = 1
        end = time.monotonic() + 60
        while min(len(self.stream.a) - a0, len(self.stream.b) - b0) < n + 4 and time.monotonic() < end:
            time.sleep(0.005)
        self.node.sdo[0x2100][2].raw = 0
        return self._take(a0, b0)[:n]
