"""The rig configuration file, the lab commands and their error paths without hardware:
no GPIO chip, no USB adapter, a bad configuration, bad input -- each a one-line error
naming what was wrong and what was expected, exit 2."""
from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from gonio.driver.discovery import (ARPHRD_CAN, explain_gs_usb_failure, gs_usb_adapters, slcan_ports,
                                    socketcan_interfaces, socketcand_gateway)
from gonio.lab.config import LabConfigError, parse_lab_config
from gonio.lab.lines import LabLines, LabLinesError

from ..cli_in_process import gonio
from .lab_rig import SIM_LAB, connect, sim_lab_config


def _problems(text):
    with pytest.raises(LabConfigError) as e:
        parse_lab_config(text, "rig.toml")
    return e.value.problems


def test_a_complete_configuration_gives_each_role_its_line_and_active_level():
    cfg = parse_lab_config(SIM_LAB.replace('beacon = { line = "BEACON" }', 'beacon = { line = 4, active = "low" }'))
    assert cfg.chip == "sim" and cfg.debounce_s == 0.005
    assert cfg.lines["beacon"].line == 4 and cfg.lines["beacon"].active_low and cfg.lines["beacon"].output
    assert not cfg.lines["door_interlock"].active_low and not cfg.lines["door_interlock"].output
    assert (cfg.warmup.drift_pct_per_min, cfg.warmup.window_s, cfg.warmup.timeout_s) == (0.1, 120.0, 900.0)


def test_every_problem_of_a_bad_configuration_is_named_at_once():
    p = _problems('[gpio]\nchip = ""\n[gpio.lines]\nlamp_relay = { line = 17, active = "mid" }\n'
                  'door_interlock = 22\nlamp_ready = 22\nsiren = 3\n[lamp]\nwindow_min = -1\n')
    text = "\n".join(p)
    assert "gpio.chip = ''" in text
    assert "missing emergency_stop" in text
    assert "gpio.lines.lamp_relay.active = 'mid': expected \"high\" or \"low\"" in text
    assert "lamp_ready and door_interlock are both on line 22" in text
    assert "unknown line role(s) ['siren']" in text
    assert "lamp.window_min = -1" in text


def test_a_file_without_gpio_or_not_toml_says_what_was_expected():
    assert "no [gpio] table" in _problems("[lamp]\n")[0]
    assert "not valid TOML" in _problems("[gpio\n")[0]


def test_config_check_prints_the_lines_and_fails_with_exit_2_on_a_bad_file(tmp_path):
    good, bad = tmp_path / "rig.toml", tmp_path / "bad.toml"
    good.write_text(SIM_LAB)
    bad.write_text('[gpio]\nchip = "/dev/gpiochip0"\n[gpio.lines]\nlamp_relay = "GPIO17"\n')
    r = gonio("config", "check", str(good), "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["lines"]["emergency_stop"]["line"] == "ESTOP"
    r = gonio("config", "check", str(bad))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.startswith("gonio config: error:")
    assert "missing lamp_ready, door_interlock, emergency_stop" in r.stderr
    r = gonio("config", "check", str(tmp_path / "absent.toml"))
    assert r.returncode == 2 and "cannot read it" in r.stderr


def test_a_chip_that_is_not_there_is_a_clear_error_naming_it(tmp_path):
    cfg = parse_lab_config(SIM_LAB.replace('chip = "sim"', 'chip = "/dev/gpiochip9"'), "rig.toml")
    with pytest.raises(LabLinesError, match=r"no GPIO chip at /dev/gpiochip9 \(gpiodetect"):
        LabLines(cfg, ["lamp_relay"])
    path = tmp_path / "rig.toml"
    path.write_text(SIM_LAB.replace('chip = "sim"', 'chip = "/dev/gpiochip9"'))
    r = gonio("lamp", "status", "--lab", str(path), "--bus", "sim")
    assert r.returncode == 2 and "gonio lamp: error:" in r.stderr and "/dev/gpiochip9" in r.stderr


def test_the_simulated_chip_needs_the_in_process_simulator_and_known_lines():
    with pytest.raises(LabLinesError, match=r"only the in-process simulator has"):
        LabLines(sim_lab_config(), ["lamp_relay"], device=None)
    dev = connect("sim")
    try:
        cfg = parse_lab_config(SIM_LAB.replace('"ESTOP"', '"E_STOP"'))
        with pytest.raises(LabLinesError, match=r"line name 'E_STOP' not found"):
            LabLines(cfg, ["emergency_stop"], device=dev)
    finally:
        dev.close()


def test_lamp_status_and_switching_act_on_the_simulated_relay(tmp_path):
    path = tmp_path / "rig.toml"
    path.write_text(SIM_LAB)
    r = gonio("lamp", "status", "--lab", str(path), "--bus", "sim", "--json")
    assert r.returncode == 0 and json.loads(r.stdout) == {"relay_on": True, "lamp_ready": True}
    r = gonio("lamp", "off", "--lab", str(path), "--bus", "sim")
    assert r.returncode == 0 and "lamp relay off" in r.stdout
    r = gonio("lamp", "status", "--bus", "sim")
    assert r.returncode == 2 and "no rig configuration given: expected --lab FILE or $GONIO_LAB" in r.stderr


def test_socketcan_discovery_lists_only_can_interfaces_with_bitrate_and_state(tmp_path):
    for name, kind, extra in (("eth0", 1, {}), ("can0", ARPHRD_CAN, {"operstate": "up"}), ("vcan0", ARPHRD_CAN, {})):
        d = tmp_path / name
        d.mkdir()
        (d / "type").write_text(f"{kind}\n")
        for k, v in extra.items():
            (d / k).write_text(v + "\n")
    (tmp_path / "can0" / "can_bittiming").mkdir()
    (tmp_path / "can0" / "can_bittiming" / "bitrate").write_text("1000000\n")
    found = socketcan_interfaces(tmp_path)
    assert [(r.bus_uri, r.detail) for r in found] == [("socketcan://can0", "state up, 1000000 bit/s"),
                                                      ("socketcan://vcan0", "state unknown")]


def test_gs_usb_adapters_are_counted_in_index_order_and_a_failure_is_explained():
    fake = [SimpleNamespace(idVendor=0x1D50, idProduct=0x606F, bus=1, address=5),
            SimpleNamespace(idVendor=0x1234, idProduct=0x5678, bus=1, address=6)]

    def find(find_all, custom_match):
        return [d for d in fake if custom_match(d)]
    found = gs_usb_adapters(find)
    assert [r.bus_uri for r in found] == ["gs_usb://0"] and "1d50:606f" in found[0].detail
    msg = explain_gs_usb_failure(0, OSError("[Errno 13] Access denied (insufficient permissions)"), find)
    assert "no permission" in msg and 'ATTRS{idVendor}=="1d50"' in msg
    assert "only 1 adapter(s) found: gs_usb://0" in explain_gs_usb_failure(1, OSError("x"), find)
    assert "no gs_usb USB-CAN adapter" in explain_gs_usb_failure(0, OSError("x"), lambda **k: [])


def test_gs_usb_without_an_adapter_is_a_clear_error_not_a_traceback():
    r = gonio("status", "--bus", "gs_usb://0")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "no gs_usb USB-CAN adapter (candleLight 1d50:606f and its family) is connected" in r.stderr


class _Port:
    def __init__(self, answer):
        self.answer, self.sent = answer, b""

    def __enter__(self):
        return self

    def __exit__(self, *a):
        pass

    def reset_input_buffer(self):
        pass

    def write(self, b):
        self.sent += b

    def read(self, n):
        return self.answer if b"V\r" in self.sent else b""


def test_only_serial_ports_that_answer_the_slcan_version_query_are_listed():
    ports = [SimpleNamespace(device="/dev/ttyACM0", description="CANable"),
             SimpleNamespace(device="/dev/ttyUSB0", description="a GPS"),
             SimpleNamespace(device="/dev/ttyS0", description="busy")]
    answers = {"/dev/ttyACM0": _Port(b"\r\r\rV1013\r"), "/dev/ttyUSB0": _Port(b"$GPGGA,12\r")}

    def open_serial(dev):
        if dev not in answers:
            raise OSError("busy")
        return answers[dev]
    found = slcan_ports(comports=lambda: ports, open_serial=open_serial)
    assert [(r.bus_uri, r.detail) for r in found] == [("slcan:///dev/ttyACM0", "SLCAN version 1013 (CANable)")]


def test_devices_lists_the_simulator_and_names_an_unreachable_gateway():
    r = gonio("devices", "--socketcand", "127.0.0.1:9", "--json")
    found = json.loads(r.stdout)["reachable"]
    assert r.returncode == 0
    assert {"kind": "sim", "bus_uri": "sim"} == {k: found[-1][k] for k in ("kind", "bus_uri")}
    gw = [f for f in found if f["kind"] == "socketcand"]
    assert gw and gw[0]["detail"].startswith("not reachable")
    with pytest.raises(ValueError, match=r"expected HOST:PORT"):
        socketcand_gateway("localhost")
    r = gonio("devices", "--socketcand", "nohost")
    assert r.returncode == 2 and "gonio devices: error: --socketcand 'nohost': expected HOST:PORT" in r.stderr
