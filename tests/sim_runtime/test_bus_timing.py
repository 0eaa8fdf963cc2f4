"""The simulated bus is a classic CAN bus at 1 Mbit/s: frame durations from the bit
count with stuffing, arbitration by identifier, and the bus load they imply."""
import random

from ..support import start_stream, sweep, sync


def reference_frame_bits(can_id: int, data: bytes) -> int:
    """Independent implementation (ISO 11898-1): stuffed SOF..CRC, then the fixed tail."""
    bits = [0] + [(can_id >> i) & 1 for i in range(10, -1, -1)] + [0, 0, 0]
    bits += [(len(data) >> i) & 1 for i in range(3, -1, -1)]
    for byte in data:
        bits += [(byte >> i) & 1 for i in range(7, -1, -1)]
    crc = 0
    for b in bits:
        crc = ((crc << 1) & 0x7FFF) ^ (0x4599 if b ^ ((crc >> 14) & 1) else 0)
    bits += [(crc >> i) & 1 for i in range(14, -1, -1)]
    out, run, last = [], 0, None
    for b in bits:
        out.append(b)
        run = run + 1 if b == last else 1
        last = b
        if run == 5:
            out.append(1 - b)
            last, run = 1 - b, 1
    return len(out) + 1 + 2 + 7 + 3  # CRC delimiter, ACK, EOF, intermission


def test_frame_bits_match_an_independent_stuffing_implementation(rig):
    net, _, _ = rig
    sil = net.bus.rig.sil
    rnd = random.Random(7)
    cases = [(0x000, b""), (0x7FF, b"\xff" * 8), (0x000, b"\x00" * 8), (0x555, b"\x55" * 8)]
    cases += [(rnd.randrange(0x800), bytes(rnd.randrange(256) for _ in range(rnd.randrange(9)))) for _ in range(500)]
    for can_id, data in cases:
        assert sil.frame_bits(can_id, data) == reference_frame_bits(can_id, data), (hex(can_id), data.hex())
    # an 8-byte frame takes 111 bits unstuffed, and stuffing adds at most (34 + 64 - 1) // 4 = 24
    eight = [reference_frame_bits(i, d) for i, d in cases if len(d) == 8]
    assert 111 <= min(eight) and max(eight) <= 135


def test_back_to_back_stream_frames_are_spaced_by_their_own_length(rig):
    net, node, frames = rig
    layout, watcher = start_stream(net, node)
    assert sweep(node, watcher, 4, -8000, 8000, 24000, rate=8000) == 5  # 8000 samples/s saturates the bus
    sync(node)
    sil = net.bus.rig.sil
    stream = [m for m in frames.frames if m.arbitration_id in layout.cob_ids]
    gaps = [(round((b.timestamp - a.timestamp) * 1e6), sil.frame_bits(b.arbitration_id, bytes(b.data)))
            for a, b in zip(stream, stream[1:])]
    back_to_back = [g for g in gaps if g[0] <= g[1]]
    assert len(back_to_back) > 0.5 * len(gaps), "at 8000 samples/s the stream should fill the bus"
    assert all(dt == bits for dt, bits in back_to_back), "a frame took other than its bit count in us"


def test_the_heartbeat_gets_through_a_saturated_stream(rig):
    net, node, frames = rig
    layout, watcher = start_stream(net, node)
    # the heartbeat (0x710) loses every arbitration against the stream (0x190, 0x290), but
    # the firmware queues service frames before the stream, so it gets the next mailbox
    node.sdo[0x1017].raw = 50
    assert sweep(node, watcher, 4, -8000, 8000, 24000, rate=8000) == 5
    sync(node)
    beats = frames.by_id(0x710)
    assert len(beats) >= 5, "the heartbeat still gets through a saturated stream (it waits, then wins a gap)"


def test_bus_load_at_2000_samples_per_second_is_about_half(rig):
    net, node, frames = rig
    layout, watcher = start_stream(net, node)
    rig_ = net.bus.rig
    before = rig_.bus_report()
    t0 = rig_.now_us
    assert sweep(node, watcher, 4, -40000, 40000, 24000, rate=2000) == 5
    after = rig_.bus_report()
    sync(node)
    stream = [m for m in frames.frames if m.arbitration_id in layout.cob_ids]
    span = (stream[-1].timestamp - stream[0].timestamp) * 1e6
    bits = sum(net.bus.rig.sil.frame_bits(m.arbitration_id, bytes(m.data)) for m in stream)
    load = bits / span
    assert 0.40 < load < 0.60, f"stream load {load:.3f} at 2000 samples/s"
    assert after["frames_device"] - before["frames_device"] >= len(stream)
    assert after["bits_device"] > before["bits_device"] and rig_.now_us > t0
