"""The person at the rig, who empties the sample holder for the reference beam, puts
the sample back and turns it over for its back face: on a simulated rig the
simulator's operator, reached through what the bus offers (the host never imports the
simulator), else a person asked at the terminal."""
from __future__ import annotations

import socket

from .device import Device, DeviceError


class Operator:
    """The person at the rig.  On a simulated rig the simulator's operator does the same
    (the host never imports the simulator: it uses what the bus offers): in-process the
    bus's rig.operator; behind `gonio-sim serve` (a socketcand URI) the endpoint's
    "< gonio_sim operator ... >" command, sent on a second connection of its own.  A real
    socketcand gateway refuses that command ("< error ... >", no frame on the CAN bus), and
    then, as on every other bus, a person is asked."""

    ENDPOINT_TIMEOUT_S = 5.0

    def __init__(self, device: Device, say=print, ask=input):
        rig = device.simulated_rig
        self.hands = getattr(rig, "operator", None) if rig is not None else None
        self.say, self.ask = say, ask
        kw = device.spec.kwargs
        self.endpoint = ((kw["host"], int(kw["port"])) if self.hands is None and kw.get("interface") == "socketcand"
                         else None)   # (host, port) while it may be a simulator's live endpoint
        self.served = False           # the endpoint has answered as a simulator's

    def _endpoint_hands(self, action: str) -> bool:
        """Asks a `gonio-sim serve` endpoint to do `action`; False when it is not one (a
        gateway next to a real rig), after which a person is asked."""
        if self.endpoint is None:
            return False

        def reply(sock) -> str:
            buf = b""
            while b">" not in buf:
                chunk = sock.recv(256)
                if not chunk:
                    break
                buf += chunk
            return buf.decode("ascii", errors="replace").split(">", 1)[0].strip("< ")

        try:
            with socket.create_connection(self.endpoint, timeout=self.ENDPOINT_TIMEOUT_S) as sock:
                reply(sock)                                    # the greeting, "< hi >"
                sock.sendall(f"< gonio_sim operator {action} >".encode())
                words = reply(sock).split()
        except OSError as e:
            if self.served:   # it was the simulator a moment ago: the run cannot go on unseen
                raise DeviceError(f"the simulated rig at {self.endpoint[0]}:{self.endpoint[1]} did not answer "
                                  f"the operator's {action.replace('_', ' ')}: {e}") from e
            words = []
        if words[:2] == ["gonio_sim", "error"]:
            raise DeviceError(f"the simulated rig at {self.endpoint[0]}:{self.endpoint[1]} could not "
                              f"{action.replace('_', ' ')}: {' '.join(words[2:])}")
        if words[:2] != ["gonio_sim", "ok"]:
            if self.served:
                raise DeviceError(f"the simulated rig at {self.endpoint[0]}:{self.endpoint[1]} answered the "
                                  f"operator's {action.replace('_', ' ')} with {' '.join(words) or 'nothing'}")
            self.endpoint = None
            return False
        self.served = True
        return True

    def _act(self, action: str, done: str, request: str) -> None:
        """`action` by the simulator's operator in-process or at its live endpoint (then
        `done` is said), else a person is asked with `request`."""
        if self.hands is not None:
            getattr(self.hands, action)()
            face = getattr(self.hands, "face", None) if action == "turn_sample" else None
            self.say(f"operator (simulated): {done}" + (f", {face} face to the lamp" if face else ""))
        elif self._endpoint_hands(action):
            self.say(f"operator (simulated, at the live endpoint {self.endpoint[0]}:{self.endpoint[1]}): {done}")
        else:
            self.ask(request)

    def remove_sample(self) -> None:
        self._act("remove_sample", "sample holder emptied", "Remove the sample (empty holder) and press Enter ")

    def insert_sample(self, name: str) -> None:
        self._act("insert_sample", f"sample '{name}' inserted", f"Insert the sample '{name}' and press Enter ")

    def turn_sample(self, name: str) -> None:
        """The sample turned over in its holder, a half turn about its own vertical (y)
        axis, so that its back face meets the beam: the back face's frame is then the
        front frame turned 180 deg about y (gonio.brtf), and the same axis positions set
        the same incidences on it."""
        self._act("turn_sample", f"sample '{name}' turned over",
                  f"Turn the sample '{name}' over -- a half turn about its vertical axis, so that its back "
                  f"face meets the beam and its top stays on top -- and press Enter ")
