"""Determinism (DESIGN.md 6): the same host commands with the same seed give
bit-identical raw sample streams, whatever the load on the machine.  "The same
commands" includes when they land: the host waits for motions by PDO, not by polling
in the middle of them."""
import contextlib
import hashlib
import threading

import pytest

from gonio.stream import StreamLayout

from ..support import (NODE, StatuswordWatcher, SweepWatcher, enable, enable_statusword_pdo, home_pdo, make_rig,
                       move_pdo, sweep)


@contextlib.contextmanager
def cpu_load(threads: int = 2):
    """Keeps the cores busy while the block runs, so that anything in the simulation that
    depended on wall-clock timing would show.  Each thread hashes a 4-MB buffer over and
    over, which hashlib does without the GIL: the threads take the CPUs from the
    simulation and the host's threads, and the GIL between hashes, without the convoy of
    pure-Python loops (a ctypes call into the SIL releases the GIL, then waits a switch
    interval behind every CPU-bound Python thread to get it back, which made the
    simulation minutes slower rather than differently timed)."""
    stop = threading.Event()
    block = bytes(range(256)) * (1 << 14)

    def burn():
        while not stop.is_set():
            hashlib.sha256(block).digest()
    burners = [threading.Thread(target=burn, daemon=True) for _ in range(threads)]
    for b in burners:
        b.start()
    try:
        yield
    finally:
        stop.set()
        for b in burners:
            b.join()


def measure(load: bool) -> str:
    with cpu_load() if load else contextlib.nullcontext():
        return _stream_digest()


def _stream_digest() -> str:
    net, node, frames = make_rig()
    try:
        layout = StreamLayout.from_files(NODE)
        watcher = SweepWatcher(layout.cob_ids)
        status = StatuswordWatcher()
        net.notifier.add_listener(watcher)
        net.notifier.add_listener(status)
        enable_statusword_pdo(node)
        net.send_periodic(0x701, [0x05], 0.1)
        node.sdo[0x1016][1].raw = (1 << 16) | 300
        node.nmt.state = "OPERATIONAL"
        node.sdo[0x2130][1].raw = 1
        for n in (3, 4):
            enable(node, n)
            home_pdo(node, status, n)
        for az in (144000, 140000):
            assert move_pdo(node, status, 3, az) == az
            assert sweep(node, watcher, 4, -4000, 4000, 16000) == 5
        h = hashlib.sha256()
        for cob in layout.cob_ids:
            for data in watcher.frames[cob]:
                h.update(data)
        h.update(str(net.bus.rig.now_us).encode())
        return h.hexdigest()
    finally:
        net.disconnect()


def test_same_commands_give_identical_streams_under_load():
    quiet = measure(load=False)
    assert measure(load=False) == quiet
    assert measure(load=True) == quiet


# -- a whole measurement on the physical plant ---------------------------------------------

def _sample_data_digest(path) -> tuple[str, int, list]:
    """sha256 over every dataset of every sweep group (and the sweep's own attributes,
    all of them rig-time quantities), in name order; the number of samples; and each
    sweep's (name, rig times, sha256), to name the first that differs."""
    import h5py
    h = hashlib.sha256()
    samples, sweeps = 0, []
    with h5py.File(path, "r") as f:
        for group in sorted(f):
            for name in sorted(n for n in f[group] if n.startswith("sweep_")):
                g = f[group][name]
                one = hashlib.sha256(f"{group}/{name}".encode())
                for k in sorted(g.attrs):
                    one.update(f"{k}={g.attrs[k]!r}".encode())
                for ds in sorted(g):
                    a = g[ds][()]
                    one.update(f"{ds}:{a.dtype.str}:{a.shape}".encode())
                    one.update(a.tobytes())
                h.update(one.digest())
                sweeps.append((f"{group}/{name}", str(g.attrs.get("rig_time_s")), one.hexdigest()))
                samples += len(g["time_us"])
    return h.hexdigest(), samples, sweeps


def _first_difference(a: list, b: list) -> str:
    for x, y in zip(a, b):
        if x != y:
            return f"first differing sweep {x[0]}: rig time {x[1]} vs {y[1]}"
    return f"{len(a)} vs {len(b)} sweeps"


def _measure_aerogel(path, load: bool) -> tuple[str, int, list]:
    from ..hard_cases.rigrun import SweepsThroughBeam, measure_run
    with cpu_load() if load else contextlib.nullcontext():
        # the physical plant with everything random on: noise, offsets, gains, lamp drift,
        # flicker and arc jumps (one every 20 s on average), through the host's measure()
        measure_run(path, "aerogel", 30.0, SweepsThroughBeam(12.0, 20.0, azimuths_deg=(150.0, 180.0)), seed=3,
                    closing_reference=False, arc_jump_interval_s=20)
    return _sample_data_digest(path)


@pytest.mark.slow
def test_a_seeded_measurement_on_the_physical_plant_is_bit_identical_under_load(tmp_path):
    """The host's measure() on the physical plant (aerogel, seed 3), twice: once quiet,
    once with two CPU-burning threads; every dataset of every sweep must be identical."""
    quiet = _measure_aerogel(tmp_path / "quiet.h5", load=False)
    loaded = _measure_aerogel(tmp_path / "loaded.h5", load=True)
    assert quiet[1] > 20_000, quiet[:2]
    assert loaded[:2] == quiet[:2], _first_difference(quiet[2], loaded[2])
