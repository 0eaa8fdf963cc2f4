"""What can be reached from this computer, each with the --bus URI that reaches it
(`gonio devices`): SocketCAN interfaces (with bitrate and state), gs_usb-family USB
adapters (pyusb), serial ports that answer an SLCAN version query, a socketcand gateway
named on the command line, and the simulator.  Also the explanation of a gs_usb adapter
that cannot be opened (no adapter, no permission: the udev rule of docs/hardware.md)."""
from __future__ import annotations

import dataclasses
import socket
from pathlib import Path

ARPHRD_CAN = 280     # /sys/class/net/IFACE/type of a CAN interface (linux/if_arp.h)
# the adapters Linux's gs_usb driver and python-can's gs_usb interface serve
GS_USB_IDS = {(0x1D50, 0x606F): "candleLight / CANable / CANtact", (0x1209, 0x2323): "candleLight (bytewerk)",
              (0x1CD2, 0x606F): "CES CANext FD", (0x16D0, 0x10B8): "ABE CANdebugger FD",
              (0x1209, 0xCA01): "CANnectivity"}
UDEV_RULE = ('SUBSYSTEM=="usb", ATTRS{idVendor}=="1d50", ATTRS{idProduct}=="606f", MODE="0660", GROUP="plugdev"'
             "  (in /etc/udev/rules.d/99-gonio-gs-usb.rules; then udevadm control --reload and replug)")


@dataclasses.dataclass(frozen=True)
class Reachable:
    kind: str          # socketcan, gs_usb, slcan, socketcand, sim
    bus_uri: str
    detail: str


def socketcan_interfaces(sys_net: Path = Path("/sys/class/net")) -> list[Reachable]:
    """CAN network interfaces the kernel has (type 280), with bitrate and state when known."""
    out = []
    for iface in sorted(sys_net.iterdir()) if sys_net.is_dir() else []:
        try:
            if int((iface / "type").read_text().strip()) != ARPHRD_CAN:
                continue
        except (OSError, ValueError):
            continue
        state = _read(iface / "operstate") or "unknown"
        bitrate = _read(iface / "can_bittiming" / "bitrate")
        detail = f"state {state}" + (f", {int(bitrate)} bit/s" if bitrate and bitrate.isdigit() else "")
        out.append(Reachable("socketcan", f"socketcan://{iface.name}", detail))
    return out


def _read(p: Path) -> str | None:
    try:
        return p.read_text().strip()
    except OSError:
        return None


def gs_usb_adapters(find=None) -> list[Reachable]:
    """USB adapters of the gs_usb family, in the order gs_usb://INDEX counts them."""
    if find is None:
        import usb.core
        find = usb.core.find
    out = []
    try:
        devices = list(find(find_all=True, custom_match=lambda d: (d.idVendor, d.idProduct) in GS_USB_IDS))
    except Exception as e:   # no libusb backend on this computer
        return [Reachable("gs_usb", "gs_usb://", f"USB not searchable here: {e}")]
    for k, d in enumerate(devices):
        name = GS_USB_IDS[(d.idVendor, d.idProduct)]
        out.append(Reachable("gs_usb", f"gs_usb://{k}", f"{name} {d.idVendor:04x}:{d.idProduct:04x} on USB bus "
                                                        f"{d.bus} address {d.address}"))
    return out


def slcan_ports(timeout_s: float = 0.2, comports=None, open_serial=None) -> list[Reachable]:
    """Serial ports that answer the LAWICEL version query ("V\\r" -> "Vhhss\\r")."""
    if comports is None:
        from serial.tools.list_ports import comports
    if open_serial is None:
        import serial

        def open_serial(dev):
            return serial.Serial(dev, 115200, timeout=timeout_s)
    out = []
    for port in comports():
        try:
            with open_serial(port.device) as s:
                s.reset_input_buffer()
                s.write(b"\r\r\rV\r")
                answer = s.read(32)
        except Exception:   # busy, no permission, not a serial device: not an SLCAN adapter to offer
            continue
        version = next((w for w in answer.split(b"\r") if w[:1] == b"V" and len(w) >= 5), None)
        if version is not None:
            out.append(Reachable("slcan", f"slcan://{port.device}",
                                 f"SLCAN version {version[1:].decode(errors='replace')} ({port.description})"))
    return out


def socketcand_gateway(host_port: str, timeout_s: float = 1.0) -> list[Reachable]:
    """A socketcand gateway at HOST:PORT, with the buses it announces (its '< hi >' greeting;
    socketcand also answers '< open BUS >' for each of them)."""
    host, _, port = host_port.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"--socketcand {host_port!r}: expected HOST:PORT, e.g. 127.0.0.1:29536")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s) as s:
            hello = s.recv(64).decode(errors="replace").strip()
    except OSError as e:
        return [Reachable("socketcand", f"socketcand://{host}:{port}", f"not reachable: {e}")]
    return [Reachable("socketcand", f"socketcand://{host}:{port}/can0", f"answers {hello!r}")]


def simulator() -> list[Reachable]:
    # the simulator registers itself as a python-can interface (DESIGN.md 4a); the host
    # never imports it, it only looks whether python-can would find it
    from importlib.metadata import entry_points
    if not any(e.name == "gonio_sim" for e in entry_points(group="can.interface")):
        return []
    return [Reachable("sim", "sim", "the simulated rig in-process (gonio_sim), e.g. sim?sample=aerogel&seed=3")]


def reachable(socketcand: list[str] = ()) -> list[Reachable]:
    out = socketcan_interfaces() + gs_usb_adapters() + slcan_ports()
    for hp in socketcand:
        out += socketcand_gateway(hp)
    return out + simulator()


def explain_gs_usb_failure(index: int, error: Exception, find=None) -> str:
    """Why gs_usb://INDEX did not open: no adapter, or no permission to use it."""
    adapters = [a for a in gs_usb_adapters(find) if a.bus_uri != "gs_usb://"]
    if not adapters:
        return (f"no gs_usb USB-CAN adapter (candleLight 1d50:606f and its family) is connected "
                f"(lsusb lists what is); python-can said: {error}")
    if index >= len(adapters):
        return (f"gs_usb://{index}: only {len(adapters)} adapter(s) found: "
                + ", ".join(a.bus_uri for a in adapters))
    if "ccess denied" in str(error) or "Errno 13" in str(error) or "ermission" in str(error):
        return (f"gs_usb://{index}: no permission to use the USB adapter ({adapters[index].detail}); "
                f"install this udev rule and add yourself to the plugdev group: {UDEV_RULE}")
    return f"gs_usb://{index} ({adapters[index].detail}) did not open: {error}"
