"""`--bus` URIs to python-can bus arguments (DESIGN.md 4a).

    sim[?sample=aerogel&seed=3&...]    the simulator in-process (python-can interface gonio_sim)
    socketcand://HOST:PORT[/CHANNEL]   the simulator's live endpoint, or a socketcand gateway
    socketcan://can0                   Linux SocketCAN
    gs_usb://[INDEX]                   candleLight-class USB adapters through pyusb
    slcan://SERIAL                     LAWICEL over a serial port, or socket://HOST:PORT

Which bus is used: --bus, else $GONIO_BUS, else `bus = "..."` in ./gonio.toml or
~/.config/gonio/config.toml, else the simulator.
"""
from __future__ import annotations

import dataclasses
import itertools
import os
import tomllib
from pathlib import Path
from urllib.parse import parse_qsl, urlsplit

BITRATE = 1_000_000
_sim_ids = itertools.count()


class BusUriError(ValueError):
    """A --bus URI that is not one of the accepted forms."""


@dataclasses.dataclass(frozen=True)
class BusSpec:
    uri: str
    kwargs: dict
    simulated: bool
    source: str  # where the URI came from: --bus, GONIO_BUS, a config file, default

    def describe(self) -> str:
        return f"{self.uri} ({self.source})"


def parse_bus_uri(uri: str, source: str = "--bus") -> BusSpec:
    u = uri.strip()
    if u == "sim" or u.startswith("sim?"):
        query = dict(parse_qsl(u[4:], keep_blank_values=False)) if "?" in u else {}
        channel = query.pop("channel", f"gonio-{os.getpid()}-{next(_sim_ids)}")
        return BusSpec(u, dict(interface="gonio_sim", channel=channel, **query), True, source)
    if u.startswith("gs_usb://"):  # not a valid URL scheme for urllib (underscore)
        index = u[len("gs_usb://"):].strip("/") or "0"
        if not index.isdigit():
            raise BusUriError(f"{uri!r}: expected gs_usb://[INDEX] with a number, e.g. gs_usb://0")
        return BusSpec(u, dict(interface="gs_usb", channel=int(index), index=int(index), bitrate=BITRATE),
                       False, source)
    parts = urlsplit(u)
    scheme = parts.scheme
    if scheme == "socketcand":
        if not parts.hostname or not parts.port:
            raise BusUriError(f"{uri!r}: expected socketcand://HOST:PORT[/CHANNEL], e.g. socketcand://127.0.0.1:29536")
        channel = parts.path.strip("/") or "can0"
        return BusSpec(u, dict(interface="socketcand", host=parts.hostname, port=parts.port, channel=channel),
                       False, source)
    if scheme == "socketcan":
        channel = (parts.netloc + parts.path).strip("/")
        if not channel:
            raise BusUriError(f"{uri!r}: expected socketcan://INTERFACE, e.g. socketcan://can0")
        return BusSpec(u, dict(interface="socketcan", channel=channel), False, source)
    if scheme == "slcan":
        serial = u[len("slcan://"):]
        if not serial:
            raise BusUriError(f"{uri!r}: expected slcan://SERIAL, e.g. slcan:///dev/ttyACM0 or "
                              f"slcan://socket://127.0.0.1:5555")
        return BusSpec(u, dict(interface="slcan", channel=serial, bitrate=BITRATE), False, source)
    raise BusUriError(f"{uri!r} is not a bus URI; expected one of sim[?k=v&...], socketcand://HOST:PORT, "
                      f"socketcan://IFACE, gs_usb://[INDEX], slcan://SERIAL")


def config_paths() -> list[Path]:
    return [Path.cwd() / "gonio.toml", Path.home() / ".config" / "gonio" / "config.toml"]


def resolve_bus(cli_uri: str | None = None) -> BusSpec:
    if cli_uri:
        return parse_bus_uri(cli_uri, "--bus")
    env = os.environ.get("GONIO_BUS")
    if env:
        return parse_bus_uri(env, "GONIO_BUS")
    for p in config_paths():
        if p.exists():
            try:
                cfg = tomllib.loads(p.read_text())
            except tomllib.TOMLDecodeError as e:
                raise BusUriError(f"{p}: not valid TOML ({e})") from e
            if "bus" in cfg:
                return parse_bus_uri(str(cfg["bus"]), str(p))
    return parse_bus_uri("sim", "default")


def with_simulator_options(spec: BusSpec, options: dict) -> BusSpec:
    """The simulated bus `spec` with `options` (sample, seed, ...) added to its query;
    options that are None are left out.  A bus that is not the simulator is returned as
    it is: the options describe the simulated rig only."""
    given = {k: v for k, v in options.items() if v is not None}
    if not spec.simulated or not given:
        return spec
    uri = spec.uri + ("&" if "?" in spec.uri else "?") + "&".join(f"{k}={v}" for k, v in given.items())
    return parse_bus_uri(uri, spec.source)
