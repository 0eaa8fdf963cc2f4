"""The flashed board in QEMU: the STM32F4 image (firmware/build/stm32f4/gonio-fw.elf),
booted under ``qemu-system-arm -M netduinoplus2`` (an STM32F405) with USART1 on a TCP
socket, driven over CANopen through python-can's ``slcan`` interface on ``socket://``
and the python ``canopen`` package with protocol/gonio.eds.

What QEMU 7.2's netduinoplus2 emulates and what it does not (so what these tests can
and cannot reach):

- emulated: the Cortex-M4 with FPU, NVIC, SysTick (the step tick), TIM2..5 counters
  (TIM2 is the device clock), USART1..6 (USART1 carries SLCAN), SPI1..6 (with nothing
  on the bus), SYSCFG and EXTI registers;
- not emulated: bxCAN (CAN1/2 are unimplemented: the firmware finds no controller and
  runs the node on the SLCAN UART), GPIO (every port reads 0 and ignores writes: no
  switch, interlock or lamp input can change, no output can be observed, so the
  interlock-open EMCY 0x9000 cannot be provoked here), timer input capture (and no
  ADS131M04 on SPI1: no conversions, no sample stream, and the firmware reports the
  missing converter as EMCY 0x5010 after its boot-up, so the error register reads
  0x01 from then on), RCC/PLL (the clock set-up times
  out and the core runs at QEMU's fixed 168 MHz), the TXE interrupt of the USART, DMA,
  the watchdog.

Each test boots its own QEMU and always kills it.  In CI (CI=true) a missing QEMU or
ARM toolchain fails the run (tests/conftest.py turns the skip into a failure).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import socket
import struct
import subprocess
import threading
import time
import zlib
from pathlib import Path

import can
import canopen
import pytest

REPO = Path(__file__).resolve().parents[2]
FIRMWARE = REPO / "firmware"
ELF = FIRMWARE / "build" / "stm32f4" / "gonio-fw.elf"
EDS = REPO / "protocol" / "gonio.eds"
NODE = 0x10
HOST = 0x01
QEMU = os.environ.get("QEMU_SYSTEM_ARM", "qemu-system-arm")
ARM_CC = "arm-none-eabi-gcc"
BOOT_TIMEOUT_S = 20.0
# icount: the emulated CPU executes 2^-3 instructions per ns (125 MIPS, about what the
# 168 MHz M4 does) and the guest's clocks follow the instruction count, not the host's
# wall clock.  Without it QEMU cannot keep the 100 kHz SysTick (its ptimer code calls
# ~10 us periods the fastest that works) and the guest starves; with it the firmware's
# timing is the same on a loaded host as on an idle one, and time facts are checked in
# device time (0x2160), which is the clock the firmware itself keeps.
QEMU_TIMING = os.environ.get("QEMU_ICOUNT", "-icount shift=3").split()

# CiA 402 statusword (mask, value) pairs and bits, REFERENCE.md section 6
SW_OPERATION_ENABLED = (0x6F, 0x27)
SW_TARGET_REACHED = 1 << 10
SW_BIT12 = 1 << 12  # set-point acknowledge / homing attained
SW_HOMED = 1 << 14  # manufacturer specific: axis homed (docs/protocol.md)


@pytest.fixture(scope="module")
def image() -> Path:
    """The cross-built image, rebuilt by make if any source changed."""
    if shutil.which(ARM_CC) is None:
        pytest.skip(f"{ARM_CC} is not installed: the STM32F4 image cannot be built "
                    f"(Debian packages gcc-arm-none-eabi libnewlib-arm-none-eabi; `make deps`)")
    if shutil.which(QEMU) is None:
        pytest.skip(f"{QEMU} is not installed: the board cannot be emulated "
                    f"(Debian package qemu-system-arm; `make deps`)")
    r = subprocess.run(["make", "-C", str(FIRMWARE), "firmware"], capture_output=True, text=True)
    assert r.returncode == 0, f"make firmware failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    assert ELF.exists(), f"make firmware did not produce {ELF}"
    return ELF


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Board:
    """One QEMU running the image: USART1 on a TCP server socket (TCP_NODELAY, or
    every line after its first byte waits for the client's delayed ACK), the QEMU
    monitor on a second one."""

    def __init__(self, elf: Path):
        self.port = _free_port()
        self.monitor_port = _free_port()
        self.log = []
        self.proc = subprocess.Popen(
            [QEMU, "-M", "netduinoplus2", "-nographic", *QEMU_TIMING,
             "-monitor", f"tcp:127.0.0.1:{self.monitor_port},server=on,wait=off",
             "-serial", f"tcp:127.0.0.1:{self.port},server=on,wait=on,nodelay=on", "-kernel", str(elf)],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        threading.Thread(target=self._drain, daemon=True).start()

    def _drain(self):
        for line in self.proc.stdout:
            self.log.append(line)

    def output(self) -> str:
        return "".join(self.log)[-2000:]

    def wait_ready(self) -> None:
        """Connects once and asks for the SLCAN version until the firmware answers;
        QEMU starts the guest at this first connection and drops bytes until the
        firmware has enabled its USART."""
        deadline = time.monotonic() + BOOT_TIMEOUT_S
        while True:
            assert self.proc.poll() is None, f"QEMU exited with {self.proc.returncode}:\n{self.output()}"
            try:
                sock = socket.create_connection(("127.0.0.1", self.port), timeout=0.5)
                break
            except OSError:
                assert time.monotonic() < deadline, f"QEMU never listened on {self.port}:\n{self.output()}"
                time.sleep(0.05)
        with sock:
            sock.settimeout(0.1)
            got = b""
            while b"V0100\r" not in got:
                assert time.monotonic() < deadline, (
                    f"the firmware did not answer the SLCAN version request within {BOOT_TIMEOUT_S} s "
                    f"(got {got!r}):\n{self.output()}")
                sock.sendall(b"V\r")
                try:
                    got += sock.recv(256)
                except socket.timeout:
                    pass
            drain_end = time.monotonic() + 0.3  # answers to earlier probes still on their way
            while time.monotonic() < drain_end:
                try:
                    sock.recv(256)
                except socket.timeout:
                    pass

    def read_words(self, address: int, count: int) -> list[int]:
        """Words of guest memory, through the monitor's xp command."""
        with socket.create_connection(("127.0.0.1", self.monitor_port), timeout=5) as m:
            m.settimeout(0.5)
            out = b""
            m.sendall(f"xp /{count}wx 0x{address:08x}\n".encode())
            deadline = time.monotonic() + 20
            words: dict[int, int] = {}
            while len(words) < count and time.monotonic() < deadline:
                try:
                    out += m.recv(65536)
                except socket.timeout:
                    pass
                for line in out.decode(errors="replace").splitlines():
                    head, _, rest = line.partition(":")
                    head = head.strip()
                    if head.startswith("00000000") or head.startswith("0x"):
                        try:
                            base = int(head, 16)
                            vals = [int(v, 16) for v in rest.split()]
                        except ValueError:
                            continue
                        for i, v in enumerate(vals):
                            words[base + 4 * i] = v
        assert len(words) >= count, f"monitor returned {len(words)} of {count} words:\n{out[-500:]!r}"
        return [words[address + 4 * i] for i in range(count)]

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)


class Recorder(can.Listener):
    """Every frame the host receives, with the host's monotonic receive time."""

    def __init__(self):
        self.frames: list[tuple[float, int, bytes]] = []
        self.lock = threading.Lock()

    def on_message_received(self, msg: can.Message) -> None:
        with self.lock:
            self.frames.append((time.monotonic(), msg.arbitration_id, bytes(msg.data)))

    def of(self, cob_id: int) -> list[tuple[float, bytes]]:
        with self.lock:
            return [(t, d) for t, i, d in self.frames if i == cob_id]

    def wait_for(self, cob_id: int, count: int = 1, timeout: float = 5.0) -> list[tuple[float, bytes]]:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            got = self.of(cob_id)
            if len(got) >= count:
                return got
            time.sleep(0.01)
        raise AssertionError(f"expected {count} frame(s) 0x{cob_id:03X} within {timeout} s, got {self.of(cob_id)}")


@pytest.fixture
def board(image):
    b = Board(image)
    try:
        b.wait_ready()
        yield b
    finally:
        b.kill()


@pytest.fixture
def session(board):
    """(network, node, recorder) on the board's SLCAN link: python-can sends C, S8,
    a blank line, O, O and the frames flow."""
    net = canopen.Network()
    rec = Recorder()
    net.listeners.append(rec)  # before connect: the notifier copies the list
    net.connect(interface="slcan", channel=f"socket://127.0.0.1:{board.port}", bitrate=1_000_000,
                sleep_after_open=0)
    try:
        node = canopen.RemoteNode(NODE, str(EDS))
        # an emulated board runs as fast as the host lets QEMU run: on a loaded machine an
        # answer can take longer than canopen's 0.3 s default, which says nothing of the firmware
        node.sdo.RESPONSE_TIMEOUT = 3.0
        net.add_node(node)
        yield net, node, rec
    finally:
        net.disconnect()


def eds_default(index: int, sub: int = 0) -> int:
    od = canopen.import_od(str(EDS), NODE)
    obj = od[index]
    var = obj if sub == 0 and not hasattr(obj, "subindices") else obj[sub]
    return var.default


def abort_code(node, fn) -> int:
    with pytest.raises(canopen.SdoAbortedError) as e:
        fn()
    return e.value.code


def axis1(local: int) -> int:
    return local  # axis 1 sits at the standard CiA 402 indices


def wait_statusword(node, mask: int, value: int, timeout: float = 10.0) -> int:
    end = time.monotonic() + timeout
    sw = None
    while time.monotonic() < end:
        sw = node.sdo[0x6041].raw
        if sw & mask == value:
            return sw
    raise AssertionError(f"statusword 0x{sw:04X} never had (sw & 0x{mask:04X}) == 0x{value:04X}")


def wait_emcy(node, code: int, timeout: float = 5.0):
    """The first EMCY with `code` in the consumer's log since its last reset (polling
    the log: canopen's EmcyConsumer.wait misses one that arrives before it waits)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for err in list(node.emcy.log):
            if err.code == code:
                return err
        time.sleep(0.01)
    return None


def device_time_us(node) -> int:
    return node.sdo[0x2160].raw


def heartbeat_period_us(node, rec, beats: int) -> float:
    """Period of the node's heartbeat in device time: 0x2160 read right after one
    heartbeat arrives and right after `beats` more (each read lands within a few ms
    of its heartbeat, the same way both times)."""
    cob = 0x700 + NODE
    n0 = len(rec.of(cob))
    rec.wait_for(cob, count=n0 + 1, timeout=30)
    d0 = device_time_us(node)
    n1 = len(rec.of(cob))
    rec.wait_for(cob, count=n1 + beats, timeout=60)
    d1 = device_time_us(node)
    return (d1 - d0) / (len(rec.of(cob)) - n1)


# --- boot-up, heartbeat, identity -----------------------------------------------------

def test_boot_up_then_heartbeat_every_1000_ms_in_pre_operational(session):
    net, node, rec = session
    first = rec.wait_for(0x700 + NODE, count=1)[0]
    assert first[1] == b"\x00", f"the first frame of 0x710 must be the boot-up [00], got {first[1].hex()}"
    period = heartbeat_period_us(node, rec, beats=4)
    assert 0.95e6 < period < 1.05e6, f"heartbeat period 0x1017 = 1000 ms, got {period / 1e3:.1f} ms of device time"
    beats = rec.of(0x700 + NODE)[1:]
    assert beats and all(d == b"\x7f" for _, d in beats), f"heartbeats must report pre-operational 0x7F: {beats}"


def test_nmt_reset_node_sends_a_new_boot_up(session):
    net, node, rec = session
    cob = 0x700 + NODE
    rec.wait_for(cob, count=1)
    boots = sum(1 for _, d in rec.of(cob) if d == b"\x00")
    node.nmt.send_command(0x81)                        # reset node
    end = time.monotonic() + 10
    while sum(1 for _, d in rec.of(cob) if d == b"\x00") == boots:
        assert time.monotonic() < end, "no boot-up [00] after NMT reset node"
        time.sleep(0.01)
    n = len(rec.of(cob))
    node.nmt.send_command(0x01)                        # start
    end = time.monotonic() + 10
    while not any(d == b"\x05" for _, d in rec.of(cob)[n:]):
        assert time.monotonic() < end, f"no heartbeat [05] (operational) after NMT start: {rec.of(cob)[n:]}"
        time.sleep(0.01)


def test_identity_and_dictionary_digest_match_the_eds(session):
    net, node, rec = session
    assert node.sdo[0x1000].raw == eds_default(0x1000)
    assert node.sdo[0x1008].raw == "gonio-fw"
    assert node.sdo[0x1009].raw == eds_default(0x1009)
    assert node.sdo[0x100A].raw == eds_default(0x100A)
    for sub in (1, 2, 3, 4):
        assert node.sdo[0x1018][sub].raw == eds_default(0x1018, sub), f"0x1018:{sub:02X}"
    assert node.sdo[0x2001].raw == hashlib.sha256(EDS.read_bytes()).digest()


def test_stored_eds_block_upload_inflates_to_protocol_gonio_eds(session):
    net, node, rec = session
    with node.sdo.open(0x1021, 0, "rb", block_transfer=True) as f:
        blob = f.read()
    assert zlib.decompress(blob) == EDS.read_bytes()


# --- the SLCAN link itself (LAWICEL) ----------------------------------------------------

class Lines:
    """A raw client of the SLCAN socket: sends a command, collects the lines back."""

    def __init__(self, port: int):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.sock.settimeout(0.05)
        self.buf = b""
        self.ask(b"N", b"N0001\r")  # whatever an earlier client left in flight ends here
        self.buf = b""

    def ask(self, cmd: bytes, until: bytes, timeout: float = 5.0) -> list[bytes]:
        """Sends cmd + CR; returns every line (CR or BEL terminated) up to one equal to `until`."""
        self.sock.sendall(cmd + b"\r")
        got, end = [], time.monotonic() + timeout
        while time.monotonic() < end:
            while True:
                cut = min((i for i in (self.buf.find(b"\r"), self.buf.find(b"\a")) if i >= 0), default=-1)
                if cut < 0:
                    break
                line, self.buf = self.buf[:cut + 1], self.buf[cut + 1:]
                if line.startswith(b"V0100"):
                    continue  # late answers to the readiness probe
                got.append(line)
                if line == until or (until.endswith(b"*") and line.startswith(until[:-1])):
                    return got
            try:
                self.buf += self.sock.recv(4096)
            except socket.timeout:
                pass
        raise AssertionError(f"no {until!r} after {cmd!r}; got {got}")


def test_slcan_link_follows_lawicel(board):
    ln = Lines(board.port)
    sdo_1000 = b"t6108" + bytes([0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0]).hex().upper().encode()
    assert ln.ask(sdo_1000, b"\a") == [b"\a"], "a frame before the channel is open is refused"
    got = ln.ask(b"O", b"t710100\r")
    assert got[-1] == b"t710100\r", f"the boot-up held since power-on follows O: {got}"
    got = ln.ask(b"O", b"\a")
    assert got[-1] == b"\a", "O on an open channel is refused"
    assert b"t0908105001" + b"0" * 10 + b"\r" in got[:-1], (
        f"the EMCY 0x5010 (no ADC on QEMU's SPI1) held since boot follows the boot-up: {got}")
    assert ln.ask(b"S4", b"\a")[-1] == b"\a", "no bit-rate change while open"
    assert ln.ask(b"tFFF0", b"\a")[-1] == b"\a", "identifier above 0x7FF"
    assert ln.ask(sdo_1000[:-2], b"\a")[-1] == b"\a", "data shorter than the DLC"
    assert ln.ask(b"T000006108", b"Z\r")[-1] == b"Z\r", "an extended frame is taken (and ignored)"
    assert ln.ask(b"Z1", b"\r")[-1] == b"\r"
    got = ln.ask(sdo_1000, b"t590*")
    assert b"z\r" in got[:-1] and len(got[-1]) == 1 + 3 + 1 + 16 + 4 + 1, (
        f"t answered with z, then the SDO response with a 4-digit time stamp: {got}")
    assert got[-1][5:13] == b"43001000", "upload response of 0x1000:00 (4 bytes)"
    assert ln.ask(b"F", b"F*")[-1] == b"F00\r", "no overrun, no full queue"
    assert ln.ask(b"C", b"\r")[-1] == b"\r"
    assert ln.ask(sdo_1000, b"\a")[-1] == b"\a", "closed again: frames refused"
    assert ln.ask(b"Y", b"\a")[-1] == b"\a", "unknown command"


# --- SDO ----------------------------------------------------------------------------

def test_sdo_writes_read_back_and_take_effect(session):
    net, node, rec = session
    node.sdo[0x607A].raw = -123456                     # INTEGER32
    assert node.sdo[0x607A].raw == -123456
    node.sdo[0x6081].raw = 3000                        # UNSIGNED32 with limits
    assert node.sdo[0x6081].raw == 3000
    node.sdo.download(0x2120, 0x04, struct.pack("<I", 7000000))  # raw expedited download
    assert struct.unpack("<I", node.sdo.upload(0x2120, 0x04))[0] == 7000000
    node.sdo[0x1017].raw = 200                         # UNSIGNED16: heartbeat every 200 ms
    assert node.sdo[0x1017].raw == 200
    period = heartbeat_period_us(node, rec, beats=10)
    assert 185e3 < period < 215e3, f"0x1017 = 200 ms must give 200 ms heartbeats, got {period / 1e3:.1f} ms"


def test_bad_requests_get_their_abort_codes(session):
    net, node, rec = session
    assert abort_code(node, lambda: node.sdo.download(0x1000, 0, b"\x00\x00\x00\x00")) == 0x06010002
    assert abort_code(node, lambda: node.sdo.download(0x6041, 0, b"\x00\x00")) == 0x06010002
    assert abort_code(node, lambda: node.sdo.upload(0x1234, 0)) == 0x06020000
    assert abort_code(node, lambda: node.sdo.upload(0x1018, 0x07)) == 0x06090011
    assert abort_code(node, lambda: node.sdo.download(0x1017, 0, b"\x01\x02\x03\x04")) == 0x06070012
    assert abort_code(node, lambda: node.sdo.download(0x607A, 0, b"\x01\x02")) == 0x06070013
    assert abort_code(node, lambda: node.sdo.download(0x6081, 0, struct.pack("<I", 40001))) == 0x06090031
    assert abort_code(node, lambda: node.sdo.download(0x6060, 0, b"\x02")) == 0x06090030
    assert node.sdo[0x1000].raw == eds_default(0x1000), "a refused write must not change the value"


# --- axis 1: homing on the current position, then a profile-position move -------------

def test_axis1_homes_on_current_position_and_moves_exactly_to_target(session):
    net, node, rec = session
    home = 1000
    node.sdo[0x607C].raw = home
    node.sdo[0x6098].raw = 35                          # homing on the current position
    node.sdo[0x6060].raw = 6
    for cw, state in ((0x06, (0x6F, 0x21)), (0x07, (0x6F, 0x23)), (0x0F, SW_OPERATION_ENABLED)):
        node.sdo[0x6040].raw = cw
        sw = node.sdo[0x6041].raw
        assert sw & state[0] == state[1], f"after controlword 0x{cw:02X} statusword 0x{sw:04X}"
    node.sdo[0x6040].raw = 0x1F
    sw = wait_statusword(node, SW_BIT12 | SW_TARGET_REACHED, SW_BIT12 | SW_TARGET_REACHED)
    assert sw & SW_HOMED, f"statusword 0x{sw:04X} lacks bit 14 (homed)"
    node.sdo[0x6040].raw = 0x0F
    assert node.sdo[0x6064].raw == home, "method 35 makes the present position the home offset"

    node.sdo[0x6060].raw = 1
    assert node.sdo[0x6061].raw == 1
    # the test's own profile velocity: the EDS default of 0x6081 is the top speed 0x607F,
    # which 6000 steps at the default acceleration never reach (a triangle, no cruise)
    node.sdo[0x6081].raw = 4444
    v, a, d = node.sdo[0x6081].raw, node.sdo[0x6083].raw, node.sdo[0x6084].raw
    assert v == 4444, "0x6081 must read back what was written"
    target = home + 6000
    # trapezoid: accelerate to v, cruise, decelerate; the cruise checks below need a
    # cruise phase of a good length (v^2/2a + v^2/2d well below the distance)
    ramps = v * v / (2 * a) + v * v / (2 * d)
    assert ramps + 1000 < target - home, (
        f"no cruise phase to check: v {v}, a {a}, d {d} ramp over {ramps:.0f} of {target - home} steps")
    t_move = (target - home) / v + v / (2 * a) + v / (2 * d)
    node.sdo[0x607A].raw = target
    t0 = device_time_us(node)
    node.sdo[0x6040].raw = 0x1F
    wait_statusword(node, SW_BIT12, SW_BIT12)
    node.sdo[0x6040].raw = 0x0F
    # cruise: positions read between two device-time reads, so each sample's instant is
    # known to lie in [before, after]; the steps come at the profile velocity in device
    # time when the step tick (SysTick on the core clock) and the device clock agree
    cruise_from, cruise_to = home + v * v / (2 * a) + 50, target - v * v / (2 * d) - 50
    samples = []
    while True:
        before = device_time_us(node)
        p = node.sdo[0x6064].raw
        after = device_time_us(node)
        if cruise_from <= p <= cruise_to:
            samples.append((before, after, p))
        if p >= cruise_to or after - t0 > 20e6:
            break
    moving = node.sdo[0x606C].raw
    sw = wait_statusword(node, SW_TARGET_REACHED, SW_TARGET_REACHED, timeout=30.0)
    t1 = device_time_us(node)
    assert node.sdo[0x6064].raw == target, "position actual must equal the target after the move"
    assert sw & SW_OPERATION_ENABLED[0] == SW_OPERATION_ENABLED[1]
    assert len(samples) >= 2, f"too few samples in the cruise phase: {samples}"
    (a0, a1, pa), (b0, b1, pb) = samples[0], samples[-1]
    slowest, fastest = (pb - pa) / ((b1 - a0) / 1e6), (pb - pa) / ((b0 - a1) / 1e6)
    assert fastest - slowest < 0.1 * v, f"cruise samples too far apart in time to judge: {samples}"
    assert slowest <= 1.01 * v and fastest >= 0.99 * v, (
        f"cruise speed between {slowest:.0f} and {fastest:.0f} steps/s of device time, profile velocity {v}")
    assert 0 <= moving <= v, f"velocity actual {moving} outside 0..{v}"
    took = (t1 - t0) / 1e6
    # never faster than the profile; the host's polling adds a fraction of a second
    assert t_move * 0.98 <= took <= t_move + 1.0, f"move took {took:.3f} s of device time, profile {t_move:.3f} s"


# --- emergencies ---------------------------------------------------------------------

def test_missing_adc_raises_emcy_5010_after_boot_up(session):
    """QEMU's netduinoplus2 has no ADS131M04 on SPI1: the firmware must say so, once,
    after its boot-up, and keep the error active (generic bit of 0x1001, 0x1003:01)."""
    net, node, rec = session
    emcy = rec.wait_for(0x080 + NODE, count=1, timeout=10)
    adc = [(t, d) for t, d in emcy if d[:2] == b"\x10\x50"]
    assert adc, f"no EMCY 0x5010 (ADC not answering) after boot: {emcy}"
    assert adc[0][1] == bytes([0x10, 0x50, 0x01, 0, 0, 0, 0, 0]), (
        f"EMCY 0x5010 with error register 0x01 (generic) and no manufacturer bytes: {adc[0][1].hex()}")
    with rec.lock:
        order = [(i, d) for _, i, d in rec.frames if i in (0x080 + NODE, 0x700 + NODE)]
    assert order[0] == (0x700 + NODE, b"\x00"), f"the boot-up comes first, then the EMCY: {order[:3]}"
    assert node.sdo[0x1001].raw == 0x01, "error register: generic, while the ADC is missing"
    assert node.sdo[0x1003][1].raw & 0xFFFF == 0x5010, "0x1003:01 holds the newest error, 0x5010"
    assert node.sdo[0x2125][1].raw == 0, "0x2125:01 ADC present reads 0"
    assert node.sdo[0x2125][2].raw == 0 and node.sdo[0x2125][3].raw == 0, "no frame read: no CRC error, none missed"
    time.sleep(1.5)
    assert len([d for _, d in rec.of(0x080 + NODE) if d[:2] == b"\x10\x50"]) == 1, (
        "the lasting condition is sent once, not repeated")

def test_rpdo_shorter_than_its_mapping_raises_emcy_8210(session):
    net, node, rec = session
    cob = 0x200 + NODE
    node.sdo[0x1600][0].raw = 0
    node.sdo[0x1600][1].raw = 0x607A0020               # axis 1 target position, 32 bits
    node.sdo[0x1600][0].raw = 1
    node.sdo[0x1400][1].raw = cob                      # valid (bit 31 clear)
    node.nmt.state = "OPERATIONAL"                     # frames are served in order: it is
    net.send_message(cob, struct.pack("<i", 4321))      # operational before the RPDO arrives
    end = time.monotonic() + 3
    while node.sdo[0x607A].raw != 4321:
        assert time.monotonic() < end, "a full RPDO 1 must write 0x607A"
    node.emcy.reset()
    net.send_message(cob, b"\x01\x02")
    err = wait_emcy(node, 0x8210)
    assert err is not None, "an RPDO shorter than its mapping must raise EMCY 0x8210"
    assert err.data[:3] == bytes([1, 2, 4]), f"manufacturer bytes: PDO 1, got 2 bytes, mapped 4: {err.data.hex()}"
    assert node.sdo[0x607A].raw == 4321, "the short RPDO must not be applied"


def test_host_heartbeat_loss_raises_emcy_8130(session):
    net, node, rec = session
    node.sdo[0x1016][1].raw = (HOST << 16) | 200
    node.emcy.reset()
    net.send_message(0x700 + HOST, b"\x05")            # arms the consumer, then falls silent
    err = wait_emcy(node, 0x8130)
    assert err is not None, "a host heartbeat older than 200 ms must raise EMCY 0x8130"
    assert err.data[0] == HOST, f"the EMCY names the lost host: {err.data.hex()}"
    assert node.sdo[0x2150][1].raw == 1, "0x2150:01 counts the heartbeat loss"
    assert node.sdo[0x1001].raw & 0x11 == 0x11, "error register: generic + communication"


# --- the RAM budget: the main stack ----------------------------------------------------

def _symbol(elf: Path, name: str) -> int:
    out = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] == name:
            return int(parts[0], 16)
    raise AssertionError(f"{name} not in {elf}")


def test_main_stack_high_water_stays_inside_its_reservation(board, session, image):
    """After the heaviest paths (block upload of the stored EDS, abort handling,
    homing and a move with the step tick running), the painted stack still has
    untouched words at its bottom."""
    net, node, rec = session
    with node.sdo.open(0x1021, 0, "rb", block_transfer=True) as f:
        f.read()
    abort_code(node, lambda: node.sdo.upload(0x1234, 0))
    node.sdo[0x6098].raw = 35
    node.sdo[0x6060].raw = 6
    for cw in (0x06, 0x07, 0x0F, 0x1F, 0x0F):
        node.sdo[0x6040].raw = cw
    node.sdo[0x6060].raw = 1
    node.sdo[0x607A].raw = 2000
    node.sdo[0x6040].raw = 0x1F
    node.sdo[0x6040].raw = 0x0F
    wait_statusword(node, SW_TARGET_REACHED, SW_TARGET_REACHED, timeout=30.0)
    bottom, top = _symbol(image, "_sstack"), _symbol(image, "_estack")
    words = board.read_words(bottom, (top - bottom) // 4)
    untouched = next((i for i, w in enumerate(words) if w != 0x5354414B), len(words))
    used = top - bottom - 4 * untouched
    print(f"main stack: {used} of {top - bottom} bytes used")
    assert untouched * 4 >= 512, f"the main stack used {used} of {top - bottom} bytes: less than 512 bytes spare"
