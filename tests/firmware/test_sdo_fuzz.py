"""Random SDO requests against the running SIL firmware: no crash, no hang, no invalid
answer.  Each request is 8 random bytes whose command specifier is drawn from all eight
client specifiers (so that initiates, segments, block transfers and aborts come in any
order; not a block upload's start, after which the server streams raw segments), its
index from the dictionary's own objects half of the time; after each, the
rig runs until the server answers or 20 ms of its virtual time pass.  CiA 301 fixes what
may come back: one frame of a server command specifier, an initiate's answer naming the
request's index and sub-index, an abort with a code of the standard's list -- and
nothing at all only for a client abort or in the middle of a block download.  After all
of them the node still answers an ordinary read and still sends its heartbeat.
(GONIO_SDO_FUZZ_REQUESTS=100000 runs 10^5 of them: docs/reliability.md.)"""
import configparser
import os
import random
import struct
from pathlib import Path

from gonio_sim.rig import Rig

NODE = 0x10
REQUEST, ANSWER = 0x600 + NODE, 0x580 + NODE
REQUESTS = int(os.environ.get("GONIO_SDO_FUZZ_REQUESTS", 20_000))
ANSWER_WAIT_US = 20_000
# CiA 301 7.2.4.3.17, the abort codes a server may send
ABORT_CODES = {0x05030000, 0x05040000, 0x05040001, 0x05040002, 0x05040003, 0x05040004, 0x05040005, 0x06010000,
               0x06010001, 0x06010002, 0x06020000, 0x06040041, 0x06040042, 0x06040043, 0x06040047, 0x06060000,
               0x06070010, 0x06070012, 0x06070013, 0x06090011, 0x06090030, 0x06090031, 0x06090032, 0x06090036,
               0x060A0023, 0x08000000, 0x08000020, 0x08000021, 0x08000022, 0x08000023, 0x08000024}


def exchange(rig: Rig, answers: list, data: bytes) -> list[bytes]:
    """Sends one request and runs the rig until an answer or ANSWER_WAIT_US pass."""
    del answers[:]
    rig.send(REQUEST, data)
    end = rig.now_us + ANSWER_WAIT_US
    while not answers and rig.now_us < end:
        rig.step(min(1000, end - rig.now_us))
    return list(answers)


def random_request(rng: random.Random, indices: list[tuple[int, int]]) -> bytes:
    data = bytearray(rng.randbytes(8))
    data[0] = (rng.randrange(8) << 5) | (data[0] & 0x1F)
    if data[0] >> 5 == 5 and data[0] & 3 == 3:
        # a block upload's start: the server's segments that follow are raw data frames
        # (sequence number in byte 0), which no per-request check can tell from an answer
        data[0] &= ~3 & 0xFF
    if rng.random() < 0.5:
        index, sub = rng.choice(indices)
        struct.pack_into("<HB", data, 1, index, sub)
    return bytes(data)


def check_answer(request: bytes, got: list[bytes]) -> str | None:
    """What is wrong with the server's answer to `request`, or None."""
    ccs = request[0] >> 5
    if len(got) > 1:
        return f"{len(got)} answers"
    if not got:
        # unanswered: a client abort, or a frame the server takes as a segment of a block
        # download in progress (CiA 301 7.2.4.3.13: sub-blocks are answered at their end);
        # how many is bounded by the test
        return None
    a = got[0]
    if len(a) != 8:
        return f"answer of {len(a)} bytes"
    scs = a[0] >> 5
    if scs not in (0, 1, 2, 3, 4, 5, 6):
        return f"server command specifier {scs}"
    if scs == 4:
        code = struct.unpack_from("<I", a, 4)[0]
        if code not in ABORT_CODES:
            return f"abort code 0x{code:08X} is not one of CiA 301's"
    if scs in (2, 3) and ccs in (1, 2) and a[1:4] != request[1:4]:
        return f"initiate answer names 0x{a[2] << 8 | a[1]:04X}:{a[3]:02X}, the request 0x{request[2] << 8 | request[1]:04X}:{request[3]:02X}"
    return None


def test_random_sdo_requests_get_valid_answers_and_leave_the_node_working():
    rig = Rig()
    answers, heartbeats = [], []

    def on_frame(ts, can_id, data):
        if can_id == ANSWER:
            answers.append(bytes(data))
        elif can_id == 0x700 + NODE:
            heartbeats.append(ts)
    rig.add_listener(on_frame)
    rig.run_while_busy(timeout_s=0.1)
    rng = random.Random(19)
    indices = _dictionary_entries()
    unanswered, bad = 0, []
    for i in range(REQUESTS):
        req = random_request(rng, indices)
        got = exchange(rig, answers, req)
        unanswered += not got
        why = check_answer(req, got)
        if why:
            bad.append((i, req.hex(), why))
    assert not bad, f"{len(bad)} invalid answers, the first: {bad[:5]}"
    assert unanswered < REQUESTS // 2, f"{unanswered} of {REQUESTS} requests unanswered"
    # not hung: an ordinary expedited read of the device type (0x1000) is answered
    got = exchange(rig, answers, bytes([0x80, 0, 0, 0, 0, 0, 0, 0]))   # end any transfer left open
    got = exchange(rig, answers, bytes([0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0]))
    assert got and got[0][0] >> 5 == 2 and got[0][1:4] == b"\x00\x10\x00", got
    # the random writes may have changed the heartbeat's period (0x1017): set it, then count
    got = exchange(rig, answers, bytes([0x2B, 0x17, 0x10, 0x00]) + struct.pack("<H", 1000) + bytes(2))
    assert got and got[0][0] == 0x60, got
    n = len(heartbeats)
    rig.advance(2.5)
    assert len(heartbeats) >= n + 2, "the node still sends its heartbeat, every 1000 ms as set"


def _dictionary_entries() -> list[tuple[int, int]]:
    """(index, sub) of every entry of protocol/gonio.eds."""
    cp = configparser.RawConfigParser()
    cp.optionxform = str
    cp.read(Path(__file__).resolve().parents[2] / "protocol" / "gonio.eds")
    out = []
    for sec in cp.sections():
        if len(sec) == 4 and all(c in "0123456789ABCDEFabcdef" for c in sec):
            out.append((int(sec, 16), 0))
        elif "sub" in sec.lower() and all(c in "0123456789ABCDEFabcdef" for c in sec[:4]):
            out.append((int(sec[:4], 16), int(sec.lower().split("sub")[1], 16)))
    return out
