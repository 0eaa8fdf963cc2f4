"""The live endpoint: a rig paced to wall-clock time behind a socketcand server.

    gonio-sim serve --port 29536 [--speed 1.0] [--sample aerogel --seed 3] [--fault ...]

Any python-can program then reaches the simulated rig across processes exactly as a
socketcand gateway next to a real rig:  can.Bus(interface="socketcand",
host="127.0.0.1", port=29536, channel="can0").  The protocol is socketcand's raw
mode: the server greets with "< hi >", answers "< open CH >" and "< rawmode >" with
"< ok >", forwards "< send ID DLC B0 .. >" to the bus and sends every frame as
"< frame ID SEC.USEC HEXDATA >" (SEC.USEC is the rig's virtual time).

Pacing: virtual time follows wall-clock time times `speed`; where the machine cannot
keep up, the rig's clock slips (it never runs more than MAX_LAG_US behind and then
races), so the host's frames keep their spacing in virtual time.  Determinism is not a
goal here (the host's timing is the wall clock); the in-process bus is the deterministic
one.

The operator's hands (what a person does at a real rig between commands) are one
extension command of this server, on any connection (a second one beside the bus's is
usual; it need not open a channel):

    < gonio_sim operator remove_sample >   empties the holder   -> < gonio_sim ok remove_sample holder empty >
    < gonio_sim operator insert_sample >   puts the sample back -> < gonio_sim ok insert_sample holder sample >
    < gonio_sim operator turn_sample >     turns it over        -> < gonio_sim ok turn_sample holder sample
                                                                   face front|back >
    < gonio_sim operator status >          asks                 -> < gonio_sim ok status holder empty|sample >

and "< gonio_sim error WHY >" when the rig cannot (the test-signal plant has no holder).
A real socketcand gateway takes "gonio_sim" for a bus name it does not serve and answers
"< error could not open bus >", so a host that asks a gateway learns that a person is at
the rig, without a frame on the CAN bus.
"""
from __future__ import annotations

import queue
import re
import socket
import threading
import time

from .rig import Rig, RigError

# How far the rig's clock may lag wall-clock time x speed before it slips (virtual us).
MAX_LAG_US = 20_000

_SEND = re.compile(r"<\s*send\s+([0-9A-Fa-f]+)\s+([0-9A-Fa-f]+)((?:\s+[0-9A-Fa-f]{1,2})*)\s*>")


def _one_line(text) -> str:
    return " ".join(str(text).replace("<", "(").replace(">", ")").split())


class _Client:
    def __init__(self, server: "LiveServer", conn: socket.socket, addr):
        self.server, self.conn, self.addr = server, conn, addr
        self.out: queue.Queue[bytes | None] = queue.Queue()
        self.raw = False
        self.alive = True

    def run(self) -> None:
        writer = threading.Thread(target=self._write, daemon=True)
        writer.start()
        self._send_now(b"< hi >")
        buf = ""
        try:
            while self.alive and not self.server.stopping.is_set():
                data = self.conn.recv(4096)
                if not data:
                    break
                buf += data.decode("ascii", errors="replace")
                while True:
                    start, end = buf.find("<"), buf.find(">")
                    if start < 0 or end < 0:
                        break
                    self._command(buf[start:end + 1])
                    buf = buf[end + 1:]
        except OSError:
            pass
        finally:
            self.close()

    def _send_now(self, msg: bytes) -> None:
        # handshake replies go out alone: python-can's client compares each recv() exactly
        self.conn.sendall(msg)

    def _command(self, cmd: str) -> None:
        words = cmd.strip("<> ").split()
        if not words:
            return
        if words[0] == "open":
            self._send_now(b"< ok >")
        elif words[0] == "rawmode":
            self.raw = True
            self._send_now(b"< ok >")
        elif words[0] == "gonio_sim":
            self.out.put(self.server.control(words[1:]).encode())
        elif words[0] == "send":
            m = _SEND.fullmatch(cmd.strip())
            if not m:
                self.out.put(f"< error malformed send: {cmd} >".encode())
                return
            can_id, dlc = int(m.group(1), 16), int(m.group(2), 16)
            data = bytes(int(b, 16) for b in m.group(3).split())
            if can_id > 0x7FF or dlc != len(data) or dlc > 8:
                self.out.put(f"< error unsupported frame: {cmd} >".encode())
                return
            self.server.rig.send(can_id, data)
        else:
            self.out.put(f"< error unsupported command: {words[0]} >".encode())

    def deliver(self, ts: float, can_id: int, data: bytes) -> None:
        if self.raw:
            sec = int(ts)
            usec = int(round((ts - sec) * 1e6))
            self.out.put(f"< frame {can_id:03X} {sec}.{usec:06d} {data.hex().upper()} >".encode())

    def _write(self) -> None:
        while True:
            msg = self.out.get()
            if msg is None:
                return
            chunk = [msg]
            while not self.out.empty() and len(chunk) < 256:
                nxt = self.out.get_nowait()
                if nxt is None:
                    self.out.put(None)
                    break
                chunk.append(nxt)
            try:
                self.conn.sendall(b"".join(chunk))
            except OSError:
                self.alive = False
                return

    def close(self) -> None:
        if self.alive:
            self.alive = False
            self.out.put(None)
            try:
                self.conn.close()
            except OSError:
                pass
            self.server._drop(self)


class LiveServer:
    """socketcand server in front of one rig, paced to wall-clock time."""

    def __init__(self, rig: Rig, host: str = "127.0.0.1", port: int = 29536, speed: float = 1.0,
                 log=None):
        if speed <= 0:
            raise ValueError(f"speed {speed}: expected a positive factor of wall-clock time")
        self.rig, self.speed = rig, speed
        self.log = log or (lambda text: None)   # what the serve command prints (the operator's actions)
        self.slipped_us = 0   # virtual time the clock fell behind wall-clock x speed (MAX_LAG_US)
        self.sock = socket.create_server((host, port))
        self.address = self.sock.getsockname()
        self.clients: list[_Client] = []
        self.lock = threading.Lock()
        self.stopping = threading.Event()
        rig.add_listener(self._broadcast)

    def _broadcast(self, ts, can_id, data) -> None:
        with self.lock:
            clients = list(self.clients)
        for c in clients:
            c.deliver(ts, can_id, data)

    def control(self, words: list[str]) -> str:
        """The extension commands ("< gonio_sim ... >", see the module's doc); the reply."""
        hands = self.rig.operator
        actions = ("remove_sample", "insert_sample", "turn_sample", "status")
        if len(words) == 2 and words[0] == "operator" and words[1] in actions:
            if words[1] != "status":
                try:
                    getattr(hands, words[1])()
                except RigError as e:
                    return f"< gonio_sim error {_one_line(e)} >"
                done = ("sample holder emptied" if hands.holder_empty else
                        f"sample turned over, {hands.face} face to the lamp" if words[1] == "turn_sample" else
                        "sample inserted")
                self.log(f"operator: {done} at {self.rig.now_us / 1e6:.3f} s of rig time")
            face = f" face {hands.face}" if words[1] == "turn_sample" else ""
            return f"< gonio_sim ok {words[1]} holder {'empty' if hands.holder_empty else 'sample'}{face} >"
        return f"< gonio_sim error unknown command {_one_line(' '.join(words))}; expected operator " \
               f"remove_sample, insert_sample, turn_sample or status >"

    def _drop(self, c: _Client) -> None:
        with self.lock:
            if c in self.clients:
                self.clients.remove(c)

    def _accept(self) -> None:
        self.sock.settimeout(0.2)
        while not self.stopping.is_set():
            try:
                conn, addr = self.sock.accept()
            except (socket.timeout, OSError):
                continue
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            c = _Client(self, conn, addr)
            with self.lock:
                self.clients.append(c)
            threading.Thread(target=c.run, daemon=True).start()

    def _pace(self) -> None:
        wall0, virt0 = time.monotonic(), self.rig.now_us
        while not self.stopping.is_set():
            target = virt0 + round((time.monotonic() - wall0) * 1e6 * self.speed)
            behind = target - self.rig.now_us - MAX_LAG_US
            if behind > 0:
                # the machine fell behind (a table build, a busy core): the rig's clock
                # slips instead of racing to catch up, which would squeeze the seconds the
                # host's frames (its heartbeat) arrived over into a fraction of their
                # virtual time and trip the node's heartbeat consumer
                virt0 -= behind
                target -= behind
                self.slipped_us += behind
            while self.rig.now_us < target and not self.stopping.is_set():
                self.rig.step(min(2000, target - self.rig.now_us))
            time.sleep(0.0005)

    def serve_forever(self) -> None:
        threading.Thread(target=self._accept, daemon=True).start()
        try:
            self._pace()
        finally:
            self.close()

    def start(self) -> "LiveServer":
        threading.Thread(target=self._accept, daemon=True).start()
        threading.Thread(target=self._pace, daemon=True).start()
        return self

    def close(self) -> None:
        self.stopping.set()
        with self.lock:
            clients = list(self.clients)
        for c in clients:
            c.close()
        try:
            self.sock.close()
        except OSError:
            pass
        self.rig.close()
