"""The driver: everything the host says to the controller goes through here, over a
python-can bus and the python canopen package (DESIGN.md 4a)."""

from .bus_uri import BusSpec, parse_bus_uri, resolve_bus  # noqa: F401
from .device import Device, DeviceError  # noqa: F401
