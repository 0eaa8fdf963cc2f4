"""The python-can interface ``gonio_sim``: a CAN bus whose other end is the
simulated rig.  Registered under the entry point group ``can.interface``, so::

    can.Bus(interface="gonio_sim", channel="rig0", sample="aerogel", seed=3)

creates (or joins) the rig named by the channel.  Buses on one channel share one
rig, like nodes on one cable; the rig goes away with its last bus.
"""
from __future__ import annotations

import collections
import threading

import can
from can.broadcastmanager import ModifiableCyclicTaskABC

from . import registry


class SimCyclicTask(ModifiableCyclicTaskABC):
    """python-can periodic send in the rig's virtual time."""

    def __init__(self, rig, message: can.Message, period: float, duration: float | None):
        super().__init__(message, period)
        self._rig = rig
        self._duration = duration
        self._task = rig.send_periodic(message.arbitration_id, bytes(message.data), period, duration)

    def stop(self) -> None:
        self._task.active = False

    def modify_data(self, messages) -> None:
        msg = messages[0] if isinstance(messages, (list, tuple)) else messages
        self._task.data = bytes(msg.data)

    def start(self) -> None:  # restart after stop()
        if not self._task.active:
            self._task = self._rig.send_periodic(self._task.can_id, self._task.data, self.period, self._duration)


class SimBus(can.BusABC):
    """A python-can bus attached to a simulated rig."""

    def __init__(self, channel: str = "rig0", can_filters=None, receive_own_messages: bool = False,
                 rig=None, **rig_options):
        self.channel = str(channel)
        self.channel_info = f"gonio_sim rig '{self.channel}' (simulated rig, virtual time)"
        self._receive_own = receive_own_messages
        self._queue: collections.deque[can.Message] = collections.deque()
        self._lock = threading.Lock()
        self.rig = rig if rig is not None else registry.acquire(self.channel, **rig_options)
        self._owns_rig = rig is None
        self.rig.add_listener(self._on_frame)
        super().__init__(channel=self.channel, can_filters=can_filters)

    # frames from the rig ----------------------------------------------------------------
    def _on_frame(self, ts: float, can_id: int, data: bytes) -> None:
        self._queue.append(can.Message(timestamp=ts, arbitration_id=can_id, data=data,
                                       is_extended_id=False, channel=self.channel, check=False))

    def _recv_internal(self, timeout):
        if not self._queue:
            self.rig.wait_for_traffic(lambda: bool(self._queue), timeout)
        try:
            return self._queue.popleft(), False
        except IndexError:
            return None, False

    def send(self, msg: can.Message, timeout=None) -> None:
        if msg.is_extended_id or msg.arbitration_id > 0x7FF:
            raise can.CanOperationError(f"0x{msg.arbitration_id:X}: the rig's bus uses 11-bit identifiers only")
        if msg.is_remote_frame or msg.is_fd or msg.dlc > 8:
            raise can.CanOperationError("the rig's bus carries classic CAN data frames of at most 8 bytes")
        data = bytes(msg.data[:msg.dlc])
        self.rig.send(msg.arbitration_id, data)
        if self._receive_own:
            self._queue.append(can.Message(timestamp=self.rig.now_us * 1e-6, arbitration_id=msg.arbitration_id,
                                           data=data, is_extended_id=False, channel=self.channel))

    def _send_periodic_internal(self, msgs, period, duration=None, autostart=True, modifier_callback=None):
        if modifier_callback is not None:
            raise can.CanOperationError("periodic sends with a modifier callback are not simulated")
        msg = msgs[0] if isinstance(msgs, (list, tuple)) else msgs
        return SimCyclicTask(self.rig, msg, period, duration)

    # simulator conveniences (not part of python-can) -------------------------------------
    def advance(self, seconds: float) -> None:
        """Lets virtual time pass (e.g. to see the firmware react to silence)."""
        self.rig.advance(seconds)

    def shutdown(self) -> None:
        self.rig.remove_listener(self._on_frame)
        if self._owns_rig:
            registry.release(self.channel)
        super().shutdown()

    @staticmethod
    def _detect_available_configs():
        return [{"interface": "gonio_sim", "channel": "rig0"}]
