"""SocketCAN on a virtual CAN interface (vcan0), run by `make test-vcan` only: it needs
root and a kernel with the vcan module, which CI's and this machine's do not have (CI
counts a skip as a failure, so this suite is not in `make test`)."""
from __future__ import annotations

import can

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.discovery import socketcan_interfaces

IFACE = "vcan0"


def test_vcan0_is_listed_with_its_bus_uri():
    found = {r.bus_uri: r.detail for r in socketcan_interfaces()}
    assert f"socketcan://{IFACE}" in found, found


def test_a_frame_crosses_vcan0_between_two_buses_opened_from_the_uri():
    spec = parse_bus_uri(f"socketcan://{IFACE}")
    with can.Bus(**spec.kwargs) as a, can.Bus(**spec.kwargs) as b:
        a.send(can.Message(arbitration_id=0x610, data=bytes([0x40, 0x00, 0x10, 0x00]), is_extended_id=False))
        msg = b.recv(2.0)
    assert msg is not None and msg.arbitration_id == 0x610 and bytes(msg.data) == bytes([0x40, 0x00, 0x10, 0x00])
