"""--bus URIs (DESIGN.md 4a) to python-can arguments, and the order of precedence."""
import pytest

from gonio.driver.bus_uri import BusUriError, parse_bus_uri, resolve_bus


def test_sim_with_options():
    s = parse_bus_uri("sim?sample=aerogel&seed=3")
    assert s.simulated and s.kwargs["interface"] == "gonio_sim"
    assert s.kwargs["sample"] == "aerogel" and s.kwargs["seed"] == "3"


@pytest.mark.parametrize("uri, kwargs", [
    ("socketcand://127.0.0.1:29536", dict(interface="socketcand", host="127.0.0.1", port=29536, channel="can0")),
    ("socketcand://rig.local:29536/vcan1", dict(interface="socketcand", host="rig.local", port=29536, channel="vcan1")),
    ("socketcan://can0", dict(interface="socketcan", channel="can0")),
    ("gs_usb://1", dict(interface="gs_usb", channel=1, index=1, bitrate=1_000_000)),
    ("gs_usb://", dict(interface="gs_usb", channel=0, index=0, bitrate=1_000_000)),
    ("slcan:///dev/ttyACM0", dict(interface="slcan", channel="/dev/ttyACM0", bitrate=1_000_000)),
    ("slcan://socket://127.0.0.1:5555", dict(interface="slcan", channel="socket://127.0.0.1:5555", bitrate=1_000_000)),
])
def test_hardware_uris(uri, kwargs):
    s = parse_bus_uri(uri)
    assert not s.simulated and s.kwargs == kwargs


@pytest.mark.parametrize("uri", ["can0", "socketcand://host", "socketcan://", "gs_usb://x", "slcan://", "http://x"])
def test_bad_uris_say_what_is_accepted(uri):
    with pytest.raises(BusUriError, match="expected"):
        parse_bus_uri(uri)


def test_precedence_cli_env_config_default(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("GONIO_BUS", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert resolve_bus(None).source == "default"
    (tmp_path / "gonio.toml").write_text('bus = "socketcan://can1"\n')
    assert resolve_bus(None).kwargs["channel"] == "can1"
    monkeypatch.setenv("GONIO_BUS", "socketcan://can2")
    assert resolve_bus(None).kwargs["channel"] == "can2"
    assert resolve_bus("socketcan://can3").kwargs["channel"] == "can3"
    (tmp_path / "gonio.toml").write_text('bus = "socket can"\n[[')
    monkeypatch.delenv("GONIO_BUS")
    with pytest.raises(BusUriError, match="not valid TOML"):
        resolve_bus(None)
