"""CiA 402 axis control over plain SDOs, for the studies that drive the firmware directly
(throughput, simulator speed) rather than through the host's driver: what they measure
is the stream and the simulator, so the fewer host layers in between the better."""
from __future__ import annotations

import time

from bench.stamp import REPO

EDS = REPO / "protocol" / "gonio.eds"
NODE = 0x10


def axis_obj(n: int, local: int) -> int:
    """Index of a CiA 402 object of axis n (1..4): 0x6000 + 0x800 (n - 1)."""
    return local + 0x800 * (n - 1)


def wait_bits(node, n: int, mask: int, timeout_s: float = 120.0) -> int:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        sw = node.sdo[axis_obj(n, 0x6041)].raw
        if sw & mask == mask:
            return sw
    raise TimeoutError(f"axis {n}: statusword bits 0x{mask:04X} not set within {timeout_s} s")


def enable(node, n: int) -> None:
    for cw in (0x06, 0x07, 0x0F):
        node.sdo[axis_obj(n, 0x6040)].raw = cw


def home(node, n: int) -> None:
    """Homing method 6, then back to profile position."""
    node.sdo[axis_obj(n, 0x6060)].raw = 6
    node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
    node.sdo[axis_obj(n, 0x6040)].raw = 0x1F
    sw = wait_bits(node, n, 0x0400)
    node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
    if not sw & 0x1000:
        raise RuntimeError(f"axis {n} did not home (statusword 0x{sw:04X})")
    node.sdo[axis_obj(n, 0x6060)].raw = 1


def move(node, n: int, target: int, wait: bool = True) -> None:
    """Profile-position move to `target` increments; waits for target reached unless told not to."""
    node.sdo[axis_obj(n, 0x607A)].raw = target
    node.sdo[axis_obj(n, 0x6040)].raw = 0x1F
    wait_bits(node, n, 0x1000)
    node.sdo[axis_obj(n, 0x6040)].raw = 0x0F
    if wait:
        wait_bits(node, n, 0x0400)
