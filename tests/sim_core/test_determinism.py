"""Determinism (DESIGN.md 6): the same host commands with the same seed give
bit-identical raw sample streams, whatever the load on the machine.  "The same
commands" includes when they land: the host waits for motions by PDO, not by polling
in the middle of them."""
import hashlib
import threading

from gonio.stream import StreamLayout

from ..support import (NODE, StatuswordWatcher, SweepWatcher, enable, enable_statusword_pdo, home_pdo, make_rig,
                       move_pdo, sweep)


def measure(load: bool) -> str:
    stop = threading.Event()
    burners = []
    # keep the other core (and the GIL) busy while the simulation runs.  One burner: with
    # two, on this 2-core machine (2026-12-17, AMD EPYC), the simulation slowed beyond the
    # 60-s homing wait -- the SIL's ctypes calls release the GIL and wait a switch interval
    # behind each CPU-bound thread to get it back (a GIL convoy); one burner takes ~85 s.
    if load:
        def burn():
            x = 0
            while not stop.is_set():
                x = (x * 1103515245 + 12345) % 2**31
        burners = [threading.Thread(target=burn, daemon=True) for _ in range(1)]
        for b in burners:
            b.start()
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
        stop.set()
        net.disconnect()


def test_same_commands_give_identical_streams_under_load():
    quiet = measure(load=False)
    assert measure(load=False) == quiet
    assert measure(load=True) == quiet
