"""The shared test vectors, replayed against the SIL build of the firmware through
python-can, and the sample-stream vectors decoded by the host's decoder.  The C unit
tests replay the same files against the firmware core (firmware/tests/test_vectors.c)."""
import can
import pytest

from gonio.stream import StreamLayout, decode

from .vectors import load

NODE = 0x10


def replay(name: str) -> None:
    bus = None
    try:
        for step in load(name):
            if step.kind == "reset":
                if bus is not None:
                    bus.shutdown()
                bus = can.Bus(interface="gonio_sim", channel=f"vectors-{name}")
            elif step.kind == "send":
                can_id, data = step.frame
                bus.send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))
                bus.rig.run_while_busy(timeout_s=1.0)
            elif step.kind == "wait":
                bus.advance(step.wait_ms / 1000)
            got = []
            while (msg := bus.recv(timeout=0)) is not None:
                got.append((msg.arbitration_id, bytes(msg.data)))
            want = sorted(step.expect)
            assert sorted(got) == want, (
                f"{name}:{step.line}: the firmware sent {[(hex(i), d.hex(' ')) for i, d in sorted(got)]}, "
                f"the vector expects {[(hex(i), d.hex(' ')) for i, d in want]}")
    finally:
        if bus is not None:
            bus.shutdown()


@pytest.mark.parametrize("name", ["sdo_server.txt", "nmt_heartbeat.txt"])
def test_firmware_answers_as_the_vectors_say(name):
    replay(name)


def test_host_decodes_the_stream_vectors():
    layout = StreamLayout.from_files(NODE)
    samples = [s for s in load("sample_stream.txt") if s.kind == "sample"]
    assert len(samples) == 3
    for s in samples:
        frames = {}
        for can_id, data in s.expect:
            frames.setdefault(can_id, []).append(data)
        d = decode(layout, frames)
        v = s.sample
        assert len(d) == 1 and d.unpaired == 0
        assert int(d.seq[0]) == v["seq"]
        assert int(d.time_us[0]) == v["time"]
        assert int(d.fields["detector_raw"][0]) == v["det"]
        assert int(d.fields["reference_raw"][0]) == v["ref"]
        assert int(d.fields["latched_position"][0]) == v["pos"]
        assert int(d.flags["gain_stage"][0]) == v["gain"]
        flag_bits = sum(int(d.flags[k][0]) << layout.bits[k][0]
                        for k in ("saturated", "settling", "shutter_closed", "samples_lost", "reference_saturated"))
        assert flag_bits == v["flags"]
