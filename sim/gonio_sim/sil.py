"""ctypes binding of the SIL build of the firmware (firmware/port/sil/sil_api.h).

Each :class:`Sil` is its own copy of the shared library, so every rig in a process
runs its own firmware with its own globals, as separate boards would.
"""
from __future__ import annotations

import ctypes
import os
import shutil
import tempfile
from pathlib import Path

ABI_VERSION = 2
BUSY_STEPPING, BUSY_CONVERTING, BUSY_BUS, BUSY_MAIN_LOOP = 1, 2, 4, 8

_REPO = Path(__file__).resolve().parents[2]
DEFAULT_LIBRARY = _REPO / "firmware" / "build" / "sil" / "libgonio_sil.so"


class SilError(RuntimeError):
    """The SIL library is missing, stale or does not match this binding."""


class Frame(ctypes.Structure):
    _fields_ = [("t_us", ctypes.c_uint64), ("id", ctypes.c_uint32), ("dlc", ctypes.c_uint8),
                ("data", ctypes.c_uint8 * 8), ("pad", ctypes.c_uint8 * 3)]


class BusStats(ctypes.Structure):
    _fields_ = [("frames_device", ctypes.c_uint64), ("frames_host", ctypes.c_uint64),
                ("bits_device", ctypes.c_uint64), ("bits_host", ctypes.c_uint64),
                ("error_frames", ctypes.c_uint64), ("dropped_to_host", ctypes.c_uint64),
                ("dropped_from_host", ctypes.c_uint64), ("host_queue_max", ctypes.c_uint64),
                ("tec", ctypes.c_uint32), ("error_state", ctypes.c_uint32)]


class Outputs(ctypes.Structure):
    _fields_ = [("gain_stage", ctypes.c_uint32), ("shutter_open", ctypes.c_uint32),
                ("step_timer_on", ctypes.c_uint32), ("adc_on", ctypes.c_uint32),
                ("adc_period_us", ctypes.c_uint32), ("axis_enabled", ctypes.c_uint32 * 4)]


ADC_CALLBACK = ctypes.CFUNCTYPE(None, ctypes.c_uint64, ctypes.POINTER(ctypes.c_int32), ctypes.c_uint32,
                                ctypes.c_uint32, ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_int32))

SWITCH_HOME, SWITCH_NEG, SWITCH_POS = 0, 1, 2
FAULT_DROP_TO_HOST, FAULT_DROP_FROM_HOST, FAULT_ERROR_FRAMES, FAULT_BUS_OFF, FAULT_DELAY_HOST = 1, 2, 3, 4, 5


def library_path() -> Path:
    p = Path(os.environ.get("GONIO_SIL_LIB", DEFAULT_LIBRARY))
    if not p.exists():
        raise SilError(f"the SIL firmware library {p} does not exist; build it with `make sil` "
                       f"(or point GONIO_SIL_LIB at a built libgonio_sil.so)")
    return p


class Sil:
    """One virtual board running the firmware."""

    def __init__(self, path: Path | None = None):
        src = Path(path) if path else library_path()
        # a private copy: dlopen of the same path would share the firmware's globals
        fd, tmp = tempfile.mkstemp(prefix="gonio_sil_", suffix=".so")
        os.close(fd)
        shutil.copyfile(src, tmp)
        try:
            self.lib = ctypes.CDLL(tmp, mode=os.RTLD_LOCAL)
        finally:
            os.unlink(tmp)
        L = self.lib
        L.sil_abi_version.restype = ctypes.c_int
        if L.sil_abi_version() != ABI_VERSION:
            raise SilError(f"{src} has SIL ABI {L.sil_abi_version()}, this simulator needs {ABI_VERSION}; "
                           f"rebuild with `make sil`")
        L.sil_power_on.argtypes = [ctypes.c_uint32, ctypes.c_uint32]
        L.sil_now.restype = ctypes.c_uint64
        L.sil_run_until.argtypes = [ctypes.c_uint64, ctypes.c_int]
        L.sil_run_until.restype = ctypes.c_int
        L.sil_busy.restype = ctypes.c_int
        L.sil_host_send.argtypes = [ctypes.POINTER(Frame)]
        L.sil_host_send.restype = ctypes.c_int
        L.sil_host_take.argtypes = [ctypes.POINTER(Frame), ctypes.c_int]
        L.sil_host_take.restype = ctypes.c_int
        L.sil_host_pending.restype = ctypes.c_int
        L.sil_set_adc.argtypes = [ADC_CALLBACK]
        L.sil_set_inputs.argtypes = [ctypes.c_int, ctypes.c_int]
        L.sil_set_switch.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int32, ctypes.c_int32]
        L.sil_phys_steps.argtypes = [ctypes.c_int]
        L.sil_phys_steps.restype = ctypes.c_int32
        L.sil_set_phys_steps.argtypes = [ctypes.c_int, ctypes.c_int32]
        L.sil_set_stall.argtypes = [ctypes.c_int, ctypes.c_int]
        L.sil_get_outputs.argtypes = [ctypes.POINTER(Outputs)]
        L.sil_bus_stats.argtypes = [ctypes.POINTER(BusStats)]
        L.sil_bus_fault.argtypes = [ctypes.c_int, ctypes.c_uint32]
        L.sil_set_main_loop_period.argtypes = [ctypes.c_uint32]
        L.sil_frame_bits.argtypes = [ctypes.c_uint32, ctypes.c_uint32, ctypes.POINTER(ctypes.c_uint8)]
        L.sil_frame_bits.restype = ctypes.c_uint32
        self._take_buf = (Frame * 512)()
        self._adc_cb = None

    # thin wrappers -----------------------------------------------------------------
    def power_on(self, node_id: int, clock_offset_us: int = 0) -> None:
        self.lib.sil_power_on(node_id, clock_offset_us & 0xFFFFFFFF)

    def now(self) -> int:
        return self.lib.sil_now()

    def run_until(self, t_us: int, stop_at_host_rx: bool = False) -> bool:
        """Simulates to t_us; True if it stopped early because a frame reached the host."""
        return bool(self.lib.sil_run_until(t_us, int(stop_at_host_rx)))

    def busy(self) -> int:
        """BUSY_* bits of what the rig is doing; 0 when the clock may stop."""
        return self.lib.sil_busy()

    def host_send(self, can_id: int, data: bytes) -> bool:
        f = Frame()
        f.id = can_id
        f.dlc = len(data)
        f.data[:len(data)] = data
        return bool(self.lib.sil_host_send(ctypes.byref(f)))

    def host_take(self) -> list[tuple[int, int, bytes]]:
        out = []
        while True:
            n = self.lib.sil_host_take(self._take_buf, len(self._take_buf))
            for i in range(n):
                f = self._take_buf[i]
                out.append((f.t_us, f.id, bytes(f.data[:f.dlc])))
            if n < len(self._take_buf):
                return out

    def set_adc(self, fn) -> None:
        self._adc_cb = ADC_CALLBACK(fn)  # keep a reference: the C side holds only the pointer
        self.lib.sil_set_adc(self._adc_cb)

    def set_inputs(self, interlock_closed: bool, lamp_ready: bool) -> None:
        self.lib.sil_set_inputs(int(interlock_closed), int(lamp_ready))

    def set_switch(self, axis: int, kind: int, lo: int, hi: int) -> None:
        self.lib.sil_set_switch(axis, kind, lo, hi)

    def phys_steps(self, axis: int) -> int:
        return self.lib.sil_phys_steps(axis)

    def set_phys_steps(self, axis: int, steps: int) -> None:
        self.lib.sil_set_phys_steps(axis, steps)

    def set_stall(self, axis: int, stalled: bool) -> None:
        self.lib.sil_set_stall(axis, int(stalled))

    def outputs(self) -> Outputs:
        o = Outputs()
        self.lib.sil_get_outputs(ctypes.byref(o))
        return o

    def bus_stats(self) -> BusStats:
        s = BusStats()
        self.lib.sil_bus_stats(ctypes.byref(s))
        return s

    def bus_fault(self, kind: int, count: int) -> None:
        self.lib.sil_bus_fault(kind, count)

    def frame_bits(self, can_id: int, data: bytes) -> int:
        buf = (ctypes.c_uint8 * 8)(*data)
        return self.lib.sil_frame_bits(can_id, len(data), buf)
