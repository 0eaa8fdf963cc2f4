"""Rigs by channel name, shared by the buses on that channel."""
from __future__ import annotations

import threading

from .rig import Rig

_lock = threading.Lock()
_rigs: dict[str, tuple[Rig, int]] = {}


def make_rig(**options) -> Rig:
    """Builds a rig from bus options (sample=..., seed=..., node_id=...)."""
    from .signal_plant import TestSignalPlant
    sample = options.pop("sample", None)
    node_id = int(options.pop("node_id", 0x10))
    clock = str(options.pop("clock", "free"))
    bitrate = int(options.pop("bitrate", 1_000_000))
    if bitrate != 1_000_000:
        raise ValueError(f"bitrate {bitrate}: the simulated bus runs at 1000000 bit/s only")
    if sample == "test" or (sample is None and not options):
        options.pop("seed", None)  # the test signal is noise-free
        if options:
            raise ValueError(f"unknown gonio_sim option(s) {sorted(options)} for the test-signal rig")
        plant = TestSignalPlant()
    else:  # the physical plant; with rig options but no sample, the empty holder
        from .physical_plant import make_plant
        plant = make_plant(sample, **options)
    return Rig(plant=plant, node_id=node_id, clock=clock)


def acquire(channel: str, **options) -> Rig:
    with _lock:
        if channel in _rigs:
            rig, n = _rigs[channel]
            if options:
                raise ValueError(f"rig '{channel}' exists already; options {sorted(options)} can only be given "
                                 f"by the first bus on a channel")
            _rigs[channel] = (rig, n + 1)
            return rig
        rig = make_rig(**options)
        _rigs[channel] = (rig, 1)
        return rig


def release(channel: str) -> None:
    with _lock:
        if channel not in _rigs:
            return
        rig, n = _rigs[channel]
        if n <= 1:
            del _rigs[channel]
            rig.close()
        else:
            _rigs[channel] = (rig, n - 1)
