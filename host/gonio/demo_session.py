"""A short CANopen session against the controller, printing what it does.

Until the measurement job lands this is `make demo`: it checks the device's identity
and dictionary against protocol/gonio.eds, starts the node with a host heartbeat,
homes the detector axes, points the detector at the straight-through direction and
sweeps the elevation through the beam at 2000 samples/s, decoding the sample stream.

    python -m gonio.demo_session [--bus gonio_sim:rig0]
"""
from __future__ import annotations

import argparse
import hashlib
import logging
import struct
import sys
import threading
import time
from pathlib import Path

import can
import canopen

EDS = Path(__file__).resolve().parents[2] / "protocol" / "gonio.eds"
NODE = 0x10
HOST = 0x01
AXIS_BASE = {n: 0x6000 + 0x800 * (n - 1) for n in (1, 2, 3, 4)}


def axis_obj(n: int, local: int) -> int:
    return local + 0x800 * (n - 1)


class StreamRecorder(can.Listener):
    """Collects the raw sample-stream frames (TPDO 1 and 2) without decoding in the
    notifier thread."""

    def __init__(self):
        self.a: list[bytes] = []
        self.b: list[bytes] = []
        self.sweep_state = threading.Event()

    def on_message_received(self, msg: can.Message) -> None:
        if msg.arbitration_id == 0x180 + NODE:
            self.a.append(bytes(msg.data))
        elif msg.arbitration_id == 0x280 + NODE:
            self.b.append(bytes(msg.data))
        elif msg.arbitration_id == 0x480 + NODE and msg.data[0] in (5, 6):
            self.sweep_state.set()


def i24(b: bytes) -> int:
    return int.from_bytes(b, "little", signed=True)


def enable(node, n: int) -> None:
    for cw in (0x06, 0x07, 0x0F):
        node.sdo[axis_obj(n, 0x6040)].raw = cw


def wait_bits(node, n: int, mask: int, timeout_s: float = 60.0) -> int:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        sw = node.sdo[axis_obj(n, 0x6041)].raw
        if sw & mask == mask:
            return sw
    raise TimeoutError(f"axis {n}: statusword bits 0x{mask:04X} not set within {timeout_s} s")


def home(node, n: int) -> int:
    node.sdo[axis_obj(n, 0x6060)].raw = 6
    node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
    node.sdo[axis_obj(n, 0x6040)].raw = 0x1F
    sw = wait_bits(node, n, 0x0400)
    node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
    if not sw & 0x1000:
        raise RuntimeError(f"axis {n} did not home (statusword 0x{sw:04X})")
    node.sdo[axis_obj(n, 0x6060)].raw = 1
    return node.sdo[axis_obj(n, 0x6064)].raw


def move(node, n: int, target: int) -> int:
    node.sdo[axis_obj(n, 0x607A)].raw = target
    node.sdo[axis_obj(n, 0x6040)].raw = 0x1F
    wait_bits(node, n, 0x1000)
    node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
    wait_bits(node, n, 0x0400)
    return node.sdo[axis_obj(n, 0x6064)].raw


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bus", default="gonio_sim:rig0", help="python-can INTERFACE:CHANNEL (default: the simulator)")
    args = ap.parse_args(argv)
    interface, _, channel = args.bus.partition(":")
    logging.basicConfig(level=logging.ERROR)
    if interface == "gonio_sim":
        print("== SIMULATED RIG: the firmware runs in the gonio_sim simulator, in virtual time ==")
    wall0 = time.monotonic()
    net = canopen.Network()
    rec = StreamRecorder()
    net.listeners.append(rec)  # before connect: the notifier copies the list
    net.connect(interface=interface, channel=channel or None)
    rig = getattr(net.bus, "rig", None)
    try:
        node = canopen.RemoteNode(NODE, str(EDS))
        net.add_node(node)
        eds_digest = hashlib.sha256(EDS.read_bytes()).digest()
        name = node.sdo[0x1008].raw
        sw_version = node.sdo[0x100A].raw
        ident = [node.sdo[0x1018][i].raw for i in (1, 2, 3, 4)]
        digest = node.sdo[0x2001].raw
        print(f"device  : {name} {sw_version}, vendor 0x{ident[0]:08X} product 0x{ident[1]:08X} "
              f"revision 0x{ident[2]:08X} serial {ident[3]}")
        print(f"dictionary: device digest {digest.hex()[:16]}..., protocol/gonio.eds {eds_digest.hex()[:16]}... "
              f"-> {'match' if digest == eds_digest else 'MISMATCH'}")
        if digest != eds_digest:
            return 1
        t = time.monotonic()
        stored = node.sdo.open(0x1021, 0, "rb", block_transfer=True).read()
        print(f"stored EDS: {len(stored)} bytes by SDO block upload in {time.monotonic() - t:.3f} s wall")

        net.send_periodic(0x700 + HOST, [0x05], 0.1)  # host heartbeat, 100 ms
        node.sdo[0x2130][1].raw = 1  # open the shutter
        node.sdo[0x1016][1].raw = (HOST << 16) | 300
        node.nmt.state = "OPERATIONAL"
        print("NMT     : node started (OPERATIONAL), host heartbeat 100 ms, consumer timeout 300 ms; shutter open")

        for n in (3, 4):
            enable(node, n)
        scale = {n: node.sdo[0x2010 + n - 1][1].raw / node.sdo[0x2010 + n - 1][2].raw for n in (3, 4)}
        for n in (3, 4):
            pos = home(node, n)
            print(f"axis {n}  : homed (method {node.sdo[axis_obj(n, 0x6098)].raw}), position {pos} "
                  f"= {pos / scale[n]:.3f} deg")
        pos = move(node, 3, round(180 * scale[3]))
        print(f"axis 3  : detector azimuth moved to {pos} = {pos / scale[3]:.3f} deg (straight through)")

        e1, e2, v, rate = -5.0, 5.0, 20.0, 2000
        node.sdo[0x2100][1].raw = rate
        sw = node.sdo[0x2140]
        sw[1].raw, sw[2].raw, sw[3].raw, sw[4].raw = 4, round(e1 * scale[4]), round(e2 * scale[4]), round(v * scale[4])
        t_rig0 = rig.now_us if rig else None
        sw[5].raw = 1
        print(f"sweep   : elevation {e1:+.1f} .. {e2:+.1f} deg at {v} deg/s, {rate} samples/s ...")
        if not rec.sweep_state.wait(60):
            raise TimeoutError("the sweep did not finish")
        kept = sw[8].raw
        state = sw[6].raw
        while len(rec.b) < kept and len(rec.a) < kept:
            time.sleep(0.01)
        # frame A of a sample may arrive after frame B of the next one: pair in arrival order
        pending_a = list(rec.a)
        samples = []
        for fb in rec.b:
            k = next((i for i, fa in enumerate(pending_a[:4]) if fa[0] == fb[0]), None)
            if k is None:
                continue
            fa = pending_a.pop(k)
            t_us = struct.unpack_from("<I", fa, 1)[0]
            samples.append((t_us, i24(fa[5:8]), fb[1] & 7, i24(fb[2:5]), i24(fb[5:8])))
        seqs = [f[0] for f in rec.b]
        gaps = sum(1 for x, y in zip(seqs, seqs[1:]) if (y - x) % 256 != 1)
        # detector current from counts and stage: 2.5 V full scale over 2^23 counts, 1e3..1e10 V/A
        cur = [(d / 2**23 * 2.5) / 10.0 ** (3 + g) for _, d, g, _, _ in samples]
        peak = max(range(len(cur)), key=cur.__getitem__)
        stages = sorted({g for _, _, g, _, _ in samples})
        dts = [y[0] - x[0] for x, y in zip(samples, samples[1:])]
        print(f"stream  : sweep state {state} (5 = done), {kept} samples kept, {len(samples)} decoded, "
              f"{gaps} sequence gaps, period {min(dts)}..{max(dts)} us")
        print(f"          gain stages used {stages}; peak {cur[peak]:.3e} A at elevation "
              f"{samples[peak][4] / scale[4]:+.4f} deg (the test beam is centred at 0)")
        if rig is not None:
            st = rig.sil.bus_stats()
            rig_s = (rig.now_us - t_rig0) / 1e6
            load = (st.bits_device + st.bits_host) / rig.now_us
            print(f"rig     : sweep took {rig_s:.3f} s of rig time; bus load over the session {100 * load:.1f} %, "
                  f"{st.frames_device} device frames, {st.frames_host} host frames")
        print(f"done in {time.monotonic() - wall0:.2f} s wall time")
        return 0 if gaps == 0 and state == 5 else 1
    finally:
        net.disconnect()


if __name__ == "__main__":
    sys.exit(main())
