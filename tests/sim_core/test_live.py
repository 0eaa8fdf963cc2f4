"""The live endpoint: another process reaches the rig through python-can's socketcand
interface and the canopen package, as it would a gateway next to a real rig."""
import re
import subprocess
import sys
import time

import can
import canopen
import pytest

from gonio.protocol_files import EDS_PATH


@pytest.fixture
def server():
    p = subprocess.Popen([sys.executable, "-m", "gonio_sim.cli", "serve", "--port", "0", "--speed", "1"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        m = re.search(r"listening on ([\d.]+):(\d+)", line)
        assert m, f"no address announced: {line!r} {p.stderr.read() if p.poll() is not None else ''}"
        yield m.group(1), int(m.group(2))
    finally:
        p.terminate()
        p.wait(10)


def test_canopen_over_socketcand_reaches_the_simulated_rig(server):
    host, port = server
    bus = can.Bus(interface="socketcand", host=host, port=port, channel="can0")
    net = canopen.Network(bus)
    net.connect()
    try:
        node = net.add_node(0x10, str(EDS_PATH))
        assert node.sdo[0x1000].raw == 0x00040192
        assert node.sdo[0x1018][2].raw == 0x474F4E49
        node.sdo[0x1017].raw = 100
        assert node.sdo[0x1017].raw == 100
        with pytest.raises(canopen.SdoAbortedError) as e:
            node.sdo[0x1000].raw = 1
        assert e.value.code == 0x06010002
        # the rig runs on wall-clock time: heartbeats every 100 ms arrive as such
        beats = []
        net.subscribe(0x710, lambda cid, data, ts: beats.append(time.monotonic()))
        time.sleep(1.05)
        assert 8 <= len(beats) <= 12, f"{len(beats)} heartbeats in 1.05 s at 100 ms"
    finally:
        net.disconnect()


def test_two_clients_share_one_rig(server):
    host, port = server
    a = can.Bus(interface="socketcand", host=host, port=port, channel="can0")
    b = can.Bus(interface="socketcand", host=host, port=port, channel="can0")
    try:
        a.send(can.Message(arbitration_id=0x610, data=[0x40, 0x00, 0x10, 0, 0, 0, 0, 0], is_extended_id=False))
        end = time.monotonic() + 2
        got = None
        while time.monotonic() < end and got is None:
            m = b.recv(0.2)
            if m is not None and m.arbitration_id == 0x590:
                got = bytes(m.data)
        assert got == bytes([0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x04, 0x00])
    finally:
        a.shutdown()
        b.shutdown()
