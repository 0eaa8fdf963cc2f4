"""The controller as the host sees it: connection, identity and dictionary check, NMT,
heartbeats both ways, emergencies, and the listener that records what the device
sends so that nothing ever waits by polling in the middle of a motion.

Threading: python-can's notifier thread runs RigListener.on_message_received; it only
records and notifies.  Every SDO request is made from the caller's thread (an SDO
call from the notifier thread would deadlock, REFERENCE.md 6).
"""
from __future__ import annotations

import collections
import configparser
import dataclasses
import hashlib
import math
import struct
import threading
import time
import zlib
from fractions import Fraction

import can
import canopen

from ..od_names import (AXIS_SCALE_DEGREES, AXIS_SCALE_INCREMENTS, CONSUMER_HEARTBEAT_TIME, DEVICE_INFO_DICTIONARY_VERSION,
                        DEVICE_TYPE, DICTIONARY_DIGEST, EMERGENCY_CODES, GAIN_SETTLING_TIME, GAIN_TIME_CONSTANT,
                        IDENTITY_OBJECT_PRODUCT_CODE, IDENTITY_OBJECT_REVISION_NUMBER, IDENTITY_OBJECT_SERIAL_NUMBER,
                        IDENTITY_OBJECT_VENDOR_ID, MANUFACTURER_DEVICE_NAME, MANUFACTURER_HARDWARE_VERSION,
                        MANUFACTURER_SOFTWARE_VERSION, PRODUCER_HEARTBEAT_TIME, STORE_EDS,
                        TPDO_COMMUNICATION_PARAMETER_COB_ID_USED_BY_TPDO)
from ..protocol_files import EDS_PATH
from ..stream import StreamLayout
from .bus_uri import BusSpec
from .sdo_retry import DEFAULT_POLICY, StallAwareSdoClient, idempotent_write

NODE_ID = 0x10
HOST_ID = 0x01

STATUSWORD_TPDO = 3   # TPDO 3 carries the four statuswords, sent on change once the host enables it

# Settling after a gain switch: the amplifier output is continuous across a switch and
# approaches the new stage's value with that stage's time constant, so the residual is
# |v_old / v_new - 1| exp(-t / tau).  Entering a stage from above (signal falling, up by
# decades) the factor is below 1; from below it is 9, or 99 after a saturated conversion
# (two stages down).  The device's default settling times are 10 tau (4.5e-5 of a
# one-decade step left, 4.5e-3 of a two-decade one); the reduction wants the residual below
# SETTLING_RESIDUAL, with the time constants up to 5 % longer than nominal.
SETTLING_RESIDUAL = 1e-5
TAU_TOLERANCE = 1.05
# canopen's SDO timeout is wall-clock (0.3 s); a simulated rig answers in virtual time
# but may compute for longer than that in wall time (optics tables on first use, two
# runs sharing the cores), which aborted runs with "no SDO answer" under load
SIMULATED_SDO_TIMEOUT_S = 10.0
# The device's heartbeat counts as missing when none has come for this many of its
# producer periods (0x1017).  On the in-process simulator the heartbeat's age is measured
# in the rig's virtual time; on any other bus in wall-clock time, against the period the
# heartbeats actually arrive at (a paced simulator or a slow adapter may stretch it).
HEARTBEAT_MARGIN = 3.0
# how often a wait looks at the heartbeat when nothing else wakes it (wall clock)
HEALTH_POLL_S = 0.2
BOOT_UP, OPERATIONAL = 0x00, 0x05
# what a transfer that may go through when made again fails with: no answer, or the bus
# refusing the request for a moment (an adapter's full queue, a gateway reconnecting:
# python-can's socketcand client raises OSError "Broken pipe" until it is back)
LOST_TRANSFER = (canopen.SdoCommunicationError, can.CanError, OSError)


class DeviceError(RuntimeError):
    """The controller did something the measurement cannot continue from, or is not the
    device (or dictionary) this host was built for."""


class TransientDeviceError(DeviceError):
    """The controller could not be heard for a while (answers, heartbeats or reports lost
    on the way) but has not restarted nor reported a fault: what was being done may be
    done again once it is heard again (execute/executor.py retries the sweep)."""


class ReportLost(TransientDeviceError):
    """A wait for something the controller sends of itself (a statusword, a sweep's end)
    can never end: on the in-process simulator, the rig has nothing left to do and every
    frame it sent has been taken in, so the report was lost on the way."""


@dataclasses.dataclass(frozen=True)
class Emergency:
    code: int
    register: int
    info: bytes
    timestamp: float

    @property
    def fatal(self) -> bool:
        """The run cannot go on from it (protocol/emcy.toml); a code the table lacks is not."""
        known = EMERGENCY_CODES.get(self.code)
        return known is not None and known.fatal

    def describe(self) -> str:
        known = EMERGENCY_CODES.get(self.code)
        return (f"EMCY 0x{self.code:04X} ({known.summary if known else 'unknown'}), "
                f"error register 0x{self.register:02X}")


class RigListener(can.Listener):
    """Records statuswords (TPDO 3), sweep states (TPDO 4), the stream, heartbeats and
    EMCYs of one node.  Runs in the notifier thread: records and notifies only."""

    def __init__(self, node_id: int, stream_cobs: tuple[int, ...]):
        self.node_id = node_id
        self.cond = threading.Condition()
        self.statuswords: list[tuple[int, int, int, int]] = []
        self.sweep_states: list[tuple[int, int, int]] = []  # (state, counter, samples)
        self.stream_cobs = stream_cobs
        self.collecting: dict[int, list[bytes]] | None = None
        self.emergencies: list[Emergency] = []
        self.last_heartbeat: tuple[float, int] | None = None  # (timestamp, state)
        self.heartbeat_arrivals: collections.deque[float] = collections.deque(maxlen=8)  # time.monotonic()
        self.boot_ups: list[float] = []
        self.last_timestamp = 0.0
        # health(what, first_emergency) -> None, called by wait() under the lock; raises
        # DeviceError when the device cannot be what the wait is waiting for (Device sets it)
        self.health = None
        # stalled() -> True when nothing the wait waits for can come any more (Device sets it
        # on the in-process simulator, whose clock stands still while it has nothing to do)
        self.stalled = None
        self.frames_in = 0    # every frame taken in (canopen's listener has seen it first)

    def on_message_received(self, msg: can.Message) -> None:
        cid, data = msg.arbitration_id, bytes(msg.data)
        with self.cond:
            self.frames_in += 1   # under the lock: a wait sees the count and what the frame said together
            self.last_timestamp = max(self.last_timestamp, msg.timestamp)
            if cid in self.stream_cobs:
                if self.collecting is not None:
                    self.collecting[cid].append(data)
                return
            n = self.node_id
            if cid == 0x380 + n and len(data) == 8:
                self.statuswords.append(struct.unpack("<4H", data))
            elif cid == 0x480 + n and len(data) == 7:
                self.sweep_states.append((data[0], data[1] | data[2] << 8, struct.unpack_from("<I", data, 3)[0]))
            elif cid == 0x700 + n and len(data) == 1:
                self.last_heartbeat = (msg.timestamp, data[0])
                self.heartbeat_arrivals.append(time.monotonic())
                if data[0] == BOOT_UP:
                    self.boot_ups.append(msg.timestamp)
            elif cid == 0x080 + n and len(data) == 8:
                code = data[0] | data[1] << 8
                self.emergencies.append(Emergency(code, data[2], data[3:8], msg.timestamp))
            else:
                return
            self.cond.notify_all()

    def wait(self, predicate, timeout_s: float, what: str):
        """Waits (wall clock) until predicate() is true under the lock; returns its value.
        Fails early, by cause, when the device restarts, falls silent or reports a fatal
        emergency meanwhile (the health check Device installs)."""
        end = time.monotonic() + timeout_s
        with self.cond:
            first_emergency = len(self.emergencies)
            while True:
                v = predicate()
                if v:
                    return v
                if self.health is not None:
                    self.health(what, first_emergency)
                if self.stalled is not None and self.stalled():
                    raise ReportLost(f"{what} did not come: the simulated rig has nothing left to do and the "
                                     f"host has taken in every frame it sent (lost on the way)")
                left = end - time.monotonic()
                if left <= 0:
                    raise TransientDeviceError(f"timed out after {timeout_s:.1f} s waiting for {what}")
                self.cond.wait(min(left, HEALTH_POLL_S) if self.health is not None else left)


@dataclasses.dataclass(frozen=True)
class Identity:
    name: str
    software_version: str
    hardware_version: str
    vendor_id: int
    product_code: int
    revision: int
    serial: int
    dictionary_version: int
    dictionary_digest: bytes

    def describe(self) -> str:
        v = self.dictionary_version
        return (f"{self.name} {self.software_version} ({self.hardware_version}), product 0x{self.product_code:08X} "
                f"rev 0x{self.revision:08X} serial {self.serial}, dictionary {v >> 16}.{v & 0xFFFF} "
                f"sha256 {self.dictionary_digest.hex()[:12]}")


def _eds_version(path) -> int:
    cp = configparser.RawConfigParser()
    cp.optionxform = str
    cp.read(path)
    return (int(cp.get("FileInfo", "FileVersion"), 0) << 16) | int(cp.get("FileInfo", "FileRevision"), 0)


def dictionary_differences(local: bytes, remote: bytes, limit: int = 12) -> list[str]:
    """Objects whose declaration differs between two EDS texts (index, type, access, default)."""
    def entries(text: bytes) -> dict[str, tuple]:
        cp = configparser.RawConfigParser(inline_comment_prefixes=(";",))
        cp.optionxform = str
        cp.read_string(text.decode("ascii", errors="replace"))
        out = {}
        for sec in cp.sections():
            if sec[:4].isalnum() and (len(sec) == 4 or "sub" in sec.lower()):
                g = lambda k: cp.get(sec, k, fallback=None)  # noqa: E731
                out[sec] = (g("ParameterName"), g("DataType"), g("AccessType"), g("DefaultValue"),
                            g("LowLimit"), g("HighLimit"), g("PDOMapping"))
        return out
    a, b = entries(local), entries(remote)
    diffs = []
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            diffs.append(f"[{k}] host: {a.get(k)} device: {b.get(k)}")
    if len(diffs) > limit:
        diffs = diffs[:limit] + [f"... {len(diffs) - limit} more"]
    return diffs


class Device:
    """One controller on one bus."""

    def __init__(self, spec: BusSpec, node_id: int = NODE_ID, host_id: int = HOST_ID,
                 heartbeat_s: float = 0.1, consumer_timeout_s: float = 0.5, eds_path=EDS_PATH):
        self.spec, self.node_id, self.host_id = spec, node_id, host_id
        self.heartbeat_s, self.consumer_timeout_s = heartbeat_s, consumer_timeout_s
        self.eds_path = eds_path
        self.layout = StreamLayout.from_files(node_id, eds_path)
        self.listener = RigListener(node_id, self.layout.cob_ids)
        self.network: canopen.Network | None = None
        self.node: canopen.RemoteNode | None = None
        self.identity: Identity | None = None
        self._hb_task = None
        self.scales: dict[int, Fraction] = {}
        self.producer_heartbeat_s = 0.0   # the device's heartbeat period (0x1017), 0: none
        self._boot_ups_before = 0         # boot-ups seen before the node was started
        self._watch_from = 0.0            # the heartbeat's age counts from here at the latest
        # one SDO transfer at a time: canopen's client is not thread-safe, and the lab's
        # interlock guard (lab/interlock.py) closes the shutter from its own thread
        self.sdo_lock = threading.RLock()

    # -- connection ---------------------------------------------------------------------
    def connect(self, start: bool = True) -> Identity:
        try:
            bus = can.Bus(**self.spec.kwargs)
        except (can.CanError, OSError, ValueError) as e:
            if self.spec.kwargs.get("interface") == "gs_usb":   # say whether the adapter or the permission lacks
                from .discovery import explain_gs_usb_failure
                raise DeviceError(f"cannot open the bus {self.spec.describe()}: "
                                  f"{explain_gs_usb_failure(self.spec.kwargs['index'], e)}") from e
            raise DeviceError(f"cannot open the bus {self.spec.describe()}: {e}") from e
        net = canopen.Network(bus)
        net.listeners.append(self.listener)
        net.connect()
        self.network = net
        self.node = canopen.RemoteNode(self.node_id, str(self.eds_path))
        net.add_node(self.node)
        if self.spec.simulated:
            self.node.sdo.RESPONSE_TIMEOUT = SIMULATED_SDO_TIMEOUT_S
            if getattr(self.simulated_rig, "busy", None) is not None:
                StallAwareSdoClient.adopt(self.node.sdo, self.rig_stalled)
                self.listener.stalled = self.rig_stalled
        self.sdo_retries = 0              # transfers made again after a lost frame, over the connection
        self._wait_alive()
        self.identity = self._check_identity()
        self.scales = {n: Fraction(self.read(*AXIS_SCALE_INCREMENTS.of(n)), self.read(*AXIS_SCALE_DEGREES.of(n)))
                       for n in (1, 2, 3, 4)}
        if start:
            self.start()
        return self.identity

    def _wait_alive(self) -> None:
        """A master speaks once the node has booted: wait for its boot-up or heartbeat."""
        try:
            self.listener.wait(lambda: self.listener.last_heartbeat, 1.6, "the node's boot-up or heartbeat")
        except DeviceError:
            try:  # heartbeat may be disabled: an SDO answer proves the node is there
                self.node.sdo.upload(*DEVICE_TYPE)
            except canopen.SdoCommunicationError as e:
                raise DeviceError(f"no CANopen node 0x{self.node_id:02X} answers on {self.spec.describe()}") from e

    def _check_identity(self) -> Identity:
        r = self.read_bytes
        ident = Identity(r(*MANUFACTURER_DEVICE_NAME).decode(errors="replace"),
                         r(*MANUFACTURER_SOFTWARE_VERSION).decode(errors="replace"),
                         r(*MANUFACTURER_HARDWARE_VERSION).decode(errors="replace"), self.read(*IDENTITY_OBJECT_VENDOR_ID),
                         self.read(*IDENTITY_OBJECT_PRODUCT_CODE), self.read(*IDENTITY_OBJECT_REVISION_NUMBER),
                         self.read(*IDENTITY_OBJECT_SERIAL_NUMBER), self.read(*DEVICE_INFO_DICTIONARY_VERSION),
                         r(*DICTIONARY_DIGEST))
        eds = self.eds_path.read_bytes()
        local_digest, local_version = hashlib.sha256(eds).digest(), _eds_version(self.eds_path)
        info = self.node.object_dictionary.device_information
        if ident.product_code != info.product_number:
            raise DeviceError(f"node 0x{self.node_id:02X} is product 0x{ident.product_code:08X}, not the "
                              f"goniophotometer controller 0x{info.product_number:08X} of {self.eds_path.name}")
        if ident.dictionary_digest != local_digest:
            diffs = []
            try:
                with self.node.sdo.open(*STORE_EDS, "rb", block_transfer=True) as f:
                    diffs = dictionary_differences(eds, zlib.decompress(f.read()))
            except (canopen.SdoAbortedError, canopen.SdoCommunicationError, zlib.error):
                pass
            v = ident.dictionary_version
            raise DeviceError(
                f"the device's dictionary {v >> 16}.{v & 0xFFFF} (sha256 {ident.dictionary_digest.hex()[:16]}) "
                f"differs from the host's {self.eds_path} {local_version >> 16}.{local_version & 0xFFFF} "
                f"(sha256 {local_digest.hex()[:16]})" + ("; differences:\n  " + "\n  ".join(diffs) if diffs else ""))
        return ident

    def start(self) -> None:
        """Host heartbeat, device consumer, statusword PDO, NMT start; from here on every
        wait on the device watches its heartbeat and boot-ups (check_health)."""
        self._hb_task = self.network.send_periodic(0x700 + self.host_id, [0x05], self.heartbeat_s)
        self.write(*CONSUMER_HEARTBEAT_TIME[0], (self.host_id << 16) | round(self.consumer_timeout_s * 1000))
        # statuswords on change (disabled by default)
        self.write(*TPDO_COMMUNICATION_PARAMETER_COB_ID_USED_BY_TPDO.of(STATUSWORD_TPDO), 0x380 + self.node_id)
        self.configure_settling()
        self.producer_heartbeat_s = self.read(*PRODUCER_HEARTBEAT_TIME) / 1000.0
        with self.listener.cond:
            self._boot_ups_before = len(self.listener.boot_ups)
            self._watch_from = self._heartbeat_clock()
            self.listener.health = self._health
        self.node.nmt.state = "OPERATIONAL"

    # -- the device's heartbeat and boot-ups -----------------------------------------------
    def _virtual_now_s(self) -> float | None:
        """The in-process simulator's virtual time (the time stamps of its frames), else None."""
        rig = self.simulated_rig
        now_us = getattr(rig, "now_us", None) if rig is not None else None
        return None if now_us is None else now_us * 1e-6

    def _heartbeat_clock(self) -> float:
        """Now, in the clock heartbeat ages are measured in: the rig's virtual time on the
        in-process simulator (its clock stops while it is idle), else wall-clock time."""
        v = self._virtual_now_s()
        return time.monotonic() if v is None else v

    def heartbeat_age_s(self) -> tuple[float, float] | None:
        """(seconds since the device's last heartbeat, the period it is expected at), or
        None when the device produces none.  Call with the listener's lock held."""
        if self.producer_heartbeat_s <= 0:
            return None
        L = self.listener
        now = self._virtual_now_s()
        if now is not None:
            last = L.last_heartbeat[0] if L.last_heartbeat else self._watch_from
            period = self.producer_heartbeat_s
        else:
            now = time.monotonic()
            last = L.heartbeat_arrivals[-1] if L.heartbeat_arrivals else self._watch_from
            gaps = sorted(b - a for a, b in zip(list(L.heartbeat_arrivals), list(L.heartbeat_arrivals)[1:]))
            period = max(self.producer_heartbeat_s, gaps[len(gaps) // 2] if gaps else 0.0)
        return now - max(last, self._watch_from), period

    def check_health(self, what: str = "", first_emergency: int | None = None) -> None:
        """Raises DeviceError when the controller restarted since start(), when its
        heartbeat has been missing for more than HEARTBEAT_MARGIN periods, or (with
        first_emergency) when an emergency the run cannot go on from came since that index."""
        L = self.listener
        during = f" (while waiting for {what})" if what else ""
        with L.cond:
            if len(L.boot_ups) > self._boot_ups_before:
                t = L.boot_ups[self._boot_ups_before]
                raise DeviceError(f"the controller restarted (boot-up seen at {t:.3f} s of rig time){during}; "
                                  f"its axes lost their position: home them again before measuring")
            if first_emergency is not None:
                for e in L.emergencies[first_emergency:]:
                    if e.fatal:
                        raise DeviceError(f"the controller reported {e.describe()}{during}")
            age = self.heartbeat_age_s()
            if age is not None and age[0] > HEARTBEAT_MARGIN * age[1]:
                last = (f"; its last one came at {L.last_heartbeat[0]:.3f} s of rig time" if L.last_heartbeat
                        else "; none has come since the node was started")
                raise TransientDeviceError(f"the controller's heartbeat is missing: none for {age[0]:.1f} s, it is sent "
                                  f"every {age[1]:.1f} s (0x1017){last}{during}; is the device powered and on "
                                  f"the bus?")

    def _health(self, what: str, first_emergency: int) -> None:
        self.check_health(what, first_emergency)

    def wait_heard(self, grace_s: float) -> None:
        """After a transient fault: returns once the device answers again and is healthy
        (no restart meanwhile); TransientDeviceError when it stays silent for grace_s (wall
        clock), DeviceError on a restart."""
        end = time.monotonic() + grace_s
        # asked often (a frame every 20 ms is 0.2 % of the bus): on the simulator a burst of
        # lost frames is measured in frames, and the rig sends none unasked while it is idle
        pause = self.retry_policy.backoff_s
        asked = 0
        while True:
            try:   # an answer proves the device is there, whether or not a heartbeat came meanwhile
                with self.sdo_lock:   # one attempt each: the loop is the retry, at an even pace
                    self.node.sdo.upload(*DEVICE_TYPE)
                break
            except LOST_TRANSFER as e:
                asked += 1
                if time.monotonic() > end:
                    raise TransientDeviceError(f"the controller stayed silent for {grace_s:g} s after a transient "
                                               f"fault ({asked} requests unanswered): {e}") from e
            except canopen.SdoAbortedError:   # an abort is an answer too
                break
            self.sdo_retries += 1
            time.sleep(pause)
        with self.listener.cond:
            self._watch_from = self._heartbeat_clock()   # the heartbeat's age counts from the answer
        self.check_health("the recovery from a transient fault")

    def configure_settling(self, residual: float = SETTLING_RESIDUAL) -> list[int]:
        """Sets each stage's settling time (GAIN_SETTLING_TIME) long enough for the switching transient
        to fall below `residual` of the value (never shorter than the device's setting);
        returns the settling times in us."""
        out = []
        for k in range(8):
            tau_us = float(self.read(*GAIN_TIME_CONSTANT[k])) * TAU_TOLERANCE
            factor = 1.0 if k == 7 else 99.0   # the top stage is only entered from below in gain
            need = math.ceil(tau_us * math.log(factor / residual))
            have = int(self.read(*GAIN_SETTLING_TIME[k]))
            if need > have:
                self.write(*GAIN_SETTLING_TIME[k], need)
            out.append(max(need, have))
        return out

    def close(self) -> None:
        if self.network is None:
            return
        with self.listener.cond:
            self.listener.health = None
        try:
            if self._hb_task is not None:
                self._hb_task.stop()
            try:
                self.write(*CONSUMER_HEARTBEAT_TIME[0], 0)  # the host leaves: no heartbeat to expect
                self.node.nmt.state = "PRE-OPERATIONAL"
            except (canopen.SdoCommunicationError, canopen.SdoAbortedError, DeviceError):
                pass
        finally:
            self.network.disconnect()
            self.network = None

    def __enter__(self):
        self.connect()
        return self

    def __exit__(self, *exc):
        self.close()

    # -- SDO -----------------------------------------------------------------------------
    def send_frame(self, cob_id: int, data: bytes) -> None:
        """One CAN frame from the host (an RPDO)."""
        if self.network is None:
            raise DeviceError("not connected")
        self.network.send_message(cob_id, bytes(data))

    def read_bytes(self, index: int, sub: int) -> bytes:
        """An SDO upload, made again after a lost frame (sdo_retry.py); an abort is the
        device's answer and is not retried."""
        try:
            return self._retried(lambda: self.node.sdo.upload(index, sub))
        except canopen.SdoAbortedError as e:
            raise DeviceError(f"reading 0x{index:04X}:{sub:02X} aborted with 0x{e.code:08X}") from e
        except LOST_TRANSFER as e:
            raise TransientDeviceError(f"no SDO answer reading 0x{index:04X}:{sub:02X} in "
                                       f"{self.retry_policy.attempts} attempts: {e}") from e

    retry_policy = DEFAULT_POLICY

    def _retried(self, transfer, arrived=None):
        """transfer() until it is answered, at most retry_policy.attempts times with the
        policy's pauses; before each repeat, arrived() (if given) may say that the lost
        attempt took effect after all (its answer was what got lost), and nothing is sent."""
        pauses = self.retry_policy.pauses_s()
        for attempt in range(len(pauses) + 1):
            try:
                with self.sdo_lock:
                    return transfer()
            except LOST_TRANSFER:
                if attempt == len(pauses):
                    raise
            time.sleep(pauses[attempt])
            self.sdo_retries += 1
            if arrived is not None and arrived():
                return None

    def read(self, index: int, sub: int = 0) -> int | float:
        var = self._var(index, sub)
        return var.decode_raw(self.read_bytes(index, sub))

    def write(self, index: int, sub: int, value, arrived=None) -> None:
        """An SDO download, made again after a lost frame when that is safe: at once for a
        value, and for an event (sdo_retry.EVENT_WRITES) only when arrived() -- by default
        the object read back -- says that the lost one never reached the device."""
        var = self._var(index, sub)
        data = var.encode_raw(value)
        if arrived is None and not idempotent_write(index, sub):
            arrived = lambda: self._shows(index, sub, data)  # noqa: E731
        try:
            self._retried(lambda: self.node.sdo.download(index, sub, data), arrived)
        except canopen.SdoAbortedError as e:
            raise DeviceError(f"writing {value!r} to 0x{index:04X}:{sub:02X} ({var.name}) aborted with "
                              f"0x{e.code:08X}: {e}") from e
        except LOST_TRANSFER as e:
            raise TransientDeviceError(f"no SDO answer writing 0x{index:04X}:{sub:02X} in "
                                       f"{self.retry_policy.attempts} attempts: {e}") from e

    def _shows(self, index: int, sub: int, data: bytes) -> bool:
        """True when the object reads back as `data` (an event write that did arrive)."""
        return self.read_bytes(index, sub)[:len(data)] == data

    def _var(self, index: int, sub: int):
        obj = self.node.object_dictionary[index]
        return obj if sub == 0 and not hasattr(obj, "subindices") else obj[sub]

    # -- state from the listener ------------------------------------------------------------
    def check_faults(self, since: int = 0) -> list[Emergency]:
        """Emergencies since index `since`; raises DeviceError on one the run cannot go on from."""
        with self.listener.cond:
            new = list(self.listener.emergencies[since:])
        for e in new:
            if e.fatal:
                raise DeviceError(f"the controller reported {e.describe()}")
        if self.listener.health is not None:   # a restart or a silent device is as fatal
            self.check_health()
        return new

    @property
    def simulated_rig(self):
        """The simulator's rig object when the bus is the in-process simulator, else None
        (the host never imports gonio_sim; it only looks for what the bus offers)."""
        return getattr(self.network.bus, "rig", None) if self.network else None

    def rig_stalled(self) -> bool:
        """On the in-process simulator: True when the rig has nothing left to do and the
        host has taken in every frame it delivered, so that an answer or report not here
        now never comes (the rig's clock stands still until the host sends); else False."""
        rig = self.simulated_rig
        busy = getattr(rig, "busy", None) if rig is not None else None
        if busy is None:
            return False
        with rig.cond:
            return not busy() and getattr(rig, "frames_to_host", -1) == self.listener.frames_in

    def rig_time_s(self) -> float:
        """Rig time so far: the time stamp of the newest frame (virtual time on a simulator)."""
        with self.listener.cond:
            return self.listener.last_timestamp
