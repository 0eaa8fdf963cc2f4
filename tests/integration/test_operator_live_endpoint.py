"""The operator's step (empty the holder for the reference beam, put the sample back)
across processes: over socketcand to `gonio-sim serve` the host's Operator has the served
rig's holder emptied through the endpoint's "< gonio_sim operator ... >" command; over a
real socketcand gateway (which refuses that command) and over every other bus it asks
the person at the rig.  The host never imports gonio_sim; these tests use both sides."""
import re
import socket
import subprocess
import sys
import threading
from types import SimpleNamespace

import pytest

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import DeviceError
from gonio.driver.operator import Operator


def _device(uri: str):
    return SimpleNamespace(simulated_rig=None, spec=parse_bus_uri(uri))


class _Recorder:
    def __init__(self):
        self.said, self.asked = [], []

    def operator(self, uri: str) -> Operator:
        return Operator(_device(uri), say=self.said.append, ask=self.asked.append)


class _FakeGateway:
    """Answers as socketcand's no-bus state does (src/state_nobus.c): "< hi >", then a
    command that is not "open" but has two words is taken as "< BUS OP ... >" for a bus it
    does not serve: "< error could not open bus >", and the connection is closed."""

    def __init__(self):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.address = self.sock.getsockname()
        self.commands = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            with conn:
                conn.sendall(b"< hi >")
                buf = b""
                while b">" not in buf:
                    chunk = conn.recv(256)
                    if not chunk:
                        break
                    buf += chunk
                self.commands.append(buf.decode())
                conn.sendall(b"< error could not open bus >")

    def close(self):
        self.sock.close()


@pytest.fixture
def served_lambert():
    from gonio_sim import registry
    from gonio_sim.live import LiveServer
    server = LiveServer(registry.make_rig(sample="lambert", seed=1), port=0).start()
    try:
        yield server
    finally:
        server.close()


def test_over_socketcand_to_the_simulator_the_served_holder_is_emptied(served_lambert):
    rec = _Recorder()
    host, port = served_lambert.address[:2]
    op = rec.operator(f"socketcand://{host}:{port}")
    op.remove_sample()
    assert served_lambert.rig.operator.holder_empty
    assert served_lambert.rig.plant.optics.sample.name == "empty"
    op.insert_sample("lambert")
    assert not served_lambert.rig.operator.holder_empty
    assert served_lambert.rig.plant.optics.sample.name == "lambert"
    assert rec.asked == [], "nobody should have been asked"
    assert "at the live endpoint" in rec.said[0] and "emptied" in rec.said[0]


def test_over_a_real_socketcand_gateway_the_person_is_asked():
    gw = _FakeGateway()
    try:
        rec = _Recorder()
        op = rec.operator(f"socketcand://{gw.address[0]}:{gw.address[1]}")
        op.remove_sample()
        op.insert_sample("aerogel")
        assert rec.asked == ["Remove the sample (empty holder) and press Enter ",
                             "Insert the sample 'aerogel' and press Enter "]
        # the gateway was asked once; after its refusal the host did not ask it again
        assert gw.commands == ["< gonio_sim operator remove_sample >"]
    finally:
        gw.close()


def test_over_other_buses_the_person_is_asked():
    rec = _Recorder()
    rec.operator("socketcan://can0").remove_sample()
    assert rec.asked == ["Remove the sample (empty holder) and press Enter "]


def test_a_served_rig_that_stops_answering_stops_the_run(served_lambert):
    rec = _Recorder()
    host, port = served_lambert.address[:2]
    op = rec.operator(f"socketcand://{host}:{port}")
    op.remove_sample()
    served_lambert.close()
    with pytest.raises(DeviceError, match="did not answer"):
        op.insert_sample("lambert")
    assert rec.asked == [], "a person must not be asked to do what the simulator's hands did"


def test_a_served_rig_without_a_holder_stops_the_run():
    from gonio_sim import registry
    from gonio_sim.live import LiveServer
    server = LiveServer(registry.make_rig(), port=0).start()     # the test-signal plant
    try:
        op = _Recorder().operator(f"socketcand://{server.address[0]}:{server.address[1]}")
        with pytest.raises(DeviceError, match="no sample holder"):
            op.insert_sample("lambert")
    finally:
        server.close()


@pytest.mark.slow
def test_gonio_measure_over_socketcand_takes_the_reference_on_the_empty_holder(tmp_path):
    """`gonio-sim serve` in one process, `gonio measure --bus socketcand://...` in another
    (stdin closed: a prompt would fail the run).  The reference beam must be measured with
    the served rig's holder empty: lambert's tau_dh is then 1 (through a Lambertian sample
    the "reference" would be ~1e-5 of the beam and tau_dh ~1e5)."""
    from gonio.reduce.pipeline import reduce_run
    from gonio_sim import truth
    # speed 2: the host's heartbeat (0.1 s wall) lands every 0.2 s of rig time, well
    # inside the node's 0.5-s consumer timeout even when a process is slow for a while
    serve = subprocess.Popen([sys.executable, "-m", "gonio_sim.cli", "serve", "--port", "0", "--speed", "2",
                              "--sample", "lambert", "--seed", "1"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = serve.stdout.readline()
        m = re.search(r"listening on ([\d.]+):(\d+)", line)
        assert m, f"no address announced: {line!r}"
        raw = tmp_path / "lambert.h5"
        meas = subprocess.run([sys.executable, "-m", "gonio.cli", "measure",
                               "--bus", f"socketcand://{m.group(1)}:{m.group(2)}",
                               "--strategy", "uniform", "--spacing", "30", "--theta-in", "0",
                               "--sample", "lambert", "-o", str(raw)],
                              stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=900,
                              cwd=tmp_path)
        assert meas.returncode == 0, meas.stderr[-3000:] + meas.stdout[-3000:]
        said = " ".join((meas.stderr + meas.stdout).split())   # rich wraps its lines
        assert said.count("at the live endpoint") == 3, said[-3000:]
    finally:
        serve.terminate()
        out, _ = serve.communicate(timeout=30)
    actions = re.findall(r"operator: (sample holder emptied|sample inserted) at ([\d.]+) s", out)
    assert [a for a, _ in actions] == ["sample holder emptied", "sample inserted", "sample holder emptied"], out
    run, cal = reduce_run(raw)
    tau = run.incidences[0].tau.value
    truth_tau = truth.tau_dh("lambert", 0.0)
    assert abs(tau / truth_tau - 1) < 0.02, (tau, truth_tau)


def test_over_socketcand_to_the_simulator_the_served_sample_is_turned_over():
    from gonio_sim import registry
    from gonio_sim.live import LiveServer
    server = LiveServer(registry.make_rig(sample="laminate", seed=1), port=0).start()
    try:
        rec = _Recorder()
        op = rec.operator(f"socketcand://{server.address[0]}:{server.address[1]}")
        plant = server.rig.plant
        front_optics = plant.optics
        op.turn_sample("laminate")
        assert server.rig.operator.face == "back" and plant.face == "back"
        assert plant.optics is not front_optics and plant.optics.geometry.turned_over
        assert rec.asked == [] and "turned over" in rec.said[-1] and "at the live endpoint" in rec.said[-1]
        op.turn_sample("laminate")
        assert plant.face == "front" and plant.optics is front_optics
        op.remove_sample()                       # an empty holder has nothing to turn: the run stops
        with pytest.raises(DeviceError, match="insert the sample before turning it over"):
            op.turn_sample("laminate")
    finally:
        server.close()


def test_over_a_real_socketcand_gateway_a_person_turns_the_sample():
    gw = _FakeGateway()
    try:
        rec = _Recorder()
        rec.operator(f"socketcand://{gw.address[0]}:{gw.address[1]}").turn_sample("laminate")
        assert len(rec.asked) == 1 and rec.asked[0].startswith("Turn the sample 'laminate' over")
        assert "back face meets the beam" in rec.asked[0]
        assert gw.commands == ["< gonio_sim operator turn_sample >"]
    finally:
        gw.close()
