"""The live endpoint: another process reaches the rig through python-can's socketcand
interface and the canopen package, as it would a gateway next to a real rig."""
import re
import socket
import subprocess
import sys
import threading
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


# -- the operator's hands: the "< gonio_sim operator ... >" extension ----------------------

def _ask(address, command: str, timeout_s: float = 5.0) -> str:
    """One extension command on a connection of its own; the reply without its brackets."""
    with socket.create_connection(address, timeout=timeout_s) as s:
        buf = b""
        for expect in ("hi", None):
            while b">" not in buf:
                chunk = s.recv(256)
                if not chunk:
                    break
                buf += chunk
            text, _, rest = buf.decode().partition(">")
            buf = rest.encode()
            if expect:
                assert text.strip("< ") == expect
                s.sendall(command.encode())
    return text.strip("< ")


@pytest.fixture
def live_lambert():
    from gonio_sim import registry
    from gonio_sim.live import LiveServer
    log = []
    server = LiveServer(registry.make_rig(sample="lambert", seed=1), port=0, speed=1.0, log=log.append).start()
    try:
        yield server, log
    finally:
        server.close()


def test_the_operator_command_empties_and_refills_the_served_holder(live_lambert):
    server, log = live_lambert
    rig = server.rig
    sample_optics = rig.plant.optics
    assert _ask(server.address, "< gonio_sim operator status >") == "gonio_sim ok status holder sample"
    assert _ask(server.address, "< gonio_sim operator remove_sample >") == "gonio_sim ok remove_sample holder empty"
    assert rig.operator.holder_empty and rig.plant.optics is not sample_optics
    assert rig.plant.optics.sample.name == "empty"
    assert _ask(server.address, "< gonio_sim operator insert_sample >") == "gonio_sim ok insert_sample holder sample"
    assert rig.plant.optics is sample_optics and not rig.operator.holder_empty
    assert [a for _, a in rig.operator.log] == ["remove_sample", "insert_sample"]
    assert len(log) == 2 and "sample holder emptied" in log[0] and "sample inserted" in log[1]
    reply = _ask(server.address, "< gonio_sim operator dance >")
    assert reply.startswith("gonio_sim error unknown command")


def test_the_operator_command_turns_the_served_sample_over(live_lambert):
    server, log = live_lambert
    rig = server.rig
    front = rig.plant.optics
    assert _ask(server.address, "< gonio_sim operator turn_sample >") == \
        "gonio_sim ok turn_sample holder sample face back"
    assert rig.operator.face == "back" and rig.plant.optics is not front and rig.plant.optics.geometry.turned_over
    assert "turned over, back face to the lamp" in log[-1]
    assert _ask(server.address, "< gonio_sim operator remove_sample >") == "gonio_sim ok remove_sample holder empty"
    reply = _ask(server.address, "< gonio_sim operator turn_sample >")
    assert reply.startswith("gonio_sim error") and "insert the sample before turning it over" in reply
    assert _ask(server.address, "< gonio_sim operator insert_sample >") == "gonio_sim ok insert_sample holder sample"
    assert rig.plant.optics is not front and rig.plant.face == "back", "the sample goes back in as it was"
    assert [a for _, a in rig.operator.log] == ["turn_sample", "remove_sample", "insert_sample"]


def test_the_operator_command_on_a_bus_connection_does_not_disturb_its_frames(live_lambert):
    server, _ = live_lambert
    bus = can.Bus(interface="socketcand", host=server.address[0], port=server.address[1], channel="can0")
    try:
        # python-can's client ignores what is not a frame; the SDO answer still arrives
        sock = bus._SocketCanDaemonBus__socket
        sock.sendall(b"< gonio_sim operator remove_sample >")
        bus.send(can.Message(arbitration_id=0x610, data=[0x40, 0x00, 0x10, 0, 0, 0, 0, 0], is_extended_id=False))
        end, got = time.monotonic() + 2, None
        while time.monotonic() < end and got is None:
            m = bus.recv(0.2)
            if m is not None and m.arbitration_id == 0x590:
                got = bytes(m.data)
        assert got == bytes([0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x04, 0x00])
        assert server.rig.operator.holder_empty
    finally:
        bus.shutdown()


def test_a_rig_without_a_holder_says_so():
    from gonio_sim import registry
    from gonio_sim.live import LiveServer
    server = LiveServer(registry.make_rig(), port=0).start()     # the test-signal plant
    try:
        reply = _ask(server.address, "< gonio_sim operator insert_sample >")
        assert reply.startswith("gonio_sim error") and "no sample holder" in reply
    finally:
        server.close()


def test_the_clock_slips_instead_of_racing_after_a_stall():
    """When the machine falls behind (here one step takes 0.5 s of wall time), virtual
    time must not then run ahead of the wall clock to catch up: the host's heartbeats of
    those 0.5 s would land within a few milliseconds of virtual time, and the node's
    consumer (0.5 s) would report them lost."""
    from gonio_sim import registry
    from gonio_sim.live import MAX_LAG_US, LiveServer
    rig = registry.make_rig()
    step, stall = rig.step, threading.Event()

    def slow_step(max_us=2000):
        if stall.is_set():
            stall.clear()
            time.sleep(0.5)
        return step(max_us)
    rig.step = slow_step
    server = LiveServer(rig, port=0, speed=1.0).start()
    try:
        time.sleep(0.2)
        stall.set()
        while stall.is_set():
            time.sleep(0.01)
        t0, w0 = rig.now_us, time.monotonic()   # the stalled step has begun
        time.sleep(0.7)
        virt, wall = (rig.now_us - t0) / 1e6, time.monotonic() - w0
        assert server.slipped_us > 0.3e6, server.slipped_us
        # over 0.7 s of wall time after a 0.5-s stall: no more virtual time than wall time
        # (and the lag allowance), not the 0.5 s of catch-up on top
        assert virt <= wall + MAX_LAG_US / 1e6 + 0.01, (virt, wall)
        assert virt >= 0.1, virt
    finally:
        server.close()


def test_serve_fault_option_takes_effect_at_its_rig_time():
    """`gonio-sim serve --fault lamp_ready@3:ready=false`: the lamp-ready input the
    firmware reports (0x2131:02) is 1 before 3 s of rig time and 0 after."""
    p = subprocess.Popen([sys.executable, "-m", "gonio_sim.cli", "serve", "--port", "0", "--speed", "1",
                          "--fault", "lamp_ready@3:ready=false"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        m = re.search(r"listening on ([\d.]+):(\d+)", p.stdout.readline())
        assert m
        bus = can.Bus(interface="socketcand", host=m.group(1), port=int(m.group(2)), channel="can0")
        try:
            seen = []     # (rig time of the answer, lamp ready)
            end = time.monotonic() + 20
            while time.monotonic() < end and not (seen and seen[-1][0] > 3.5):
                bus.send(can.Message(arbitration_id=0x610, data=[0x40, 0x31, 0x21, 0x02, 0, 0, 0, 0],
                                     is_extended_id=False))
                deadline = time.monotonic() + 2
                while time.monotonic() < deadline:
                    r = bus.recv(0.2)
                    if r is not None and r.arbitration_id == 0x590 and bytes(r.data[1:4]) == b"\x31\x21\x02":
                        seen.append((r.timestamp, r.data[4]))
                        break
                time.sleep(0.1)
        finally:
            bus.shutdown()
        assert any(t < 3.0 for t, _ in seen) and seen[-1][0] > 3.5, seen
        assert all(v == (1 if t < 3.0 else 0) for t, v in seen), seen
    finally:
        p.terminate()
        p.wait(10)
