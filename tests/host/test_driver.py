"""The driver against the simulated controller: identity and dictionary checks, exact
moves, sweeps decoded without gaps, and refusals before anything moves."""
import shutil

import pytest

from gonio.driver.acquisition import max_sample_rate_hz, run_sweep, set_sample_rate
from gonio.driver.axes import all_axes
from gonio.driver.bus_uri import parse_bus_uri

from ..support import sim_device
from gonio.driver.device import Device, DeviceError
from gonio.protocol_files import EDS_PATH


device = sim_device   # the simulated rig, connected (tests/support.py)


def test_connect_checks_identity_and_starts_the_node(device):
    assert device.identity.product_code == 0x474F4E49
    assert device.identity.name == "gonio-fw"
    assert device.read(0x1016, 1) == (0x01 << 16) | 500
    assert device.read(0x1802, 1) == 0x390  # statusword PDO enabled by the host


def test_a_different_dictionary_is_refused_naming_both_versions(tmp_path):
    eds = tmp_path / "gonio.eds"
    text = EDS_PATH.read_text().replace("FileRevision=0", "FileRevision=7")
    text = text.replace("[2160]\nParameterName=Device time", "[2160]\nParameterName=Device clock")
    eds.write_text(text)
    shutil.copy(EDS_PATH.parent / "sample_stream.toml", tmp_path)
    dev = Device(parse_bus_uri("sim"), eds_path=eds)
    with pytest.raises(DeviceError) as e:
        dev.connect()
    msg = str(e.value)
    assert "dictionary 1.0" in msg and "1.7" in msg, msg
    assert "[2160]" in msg, "the differing object is named"
    dev.network.disconnect()


def test_moves_are_exact_and_homing_sets_the_home_offset(device):
    axes = all_axes(device)
    a = axes[4]
    a.enable()
    assert a.home() == 0
    assert a.homed()
    assert a.move_to(12345) == 12345
    assert a.move_to_deg(-30.0) == pytest.approx(-30.0)
    assert device.simulated_rig.sil.phys_steps(3) == a.position()


def test_sweep_is_decoded_complete(device):
    a = all_axes(device)[4]
    a.enable()
    a.home()
    r = run_sweep(device, 4, -8000, 8000, 16000, 2000)
    assert r.kept == len(r.stream) and r.missing == 0 and r.stream.lost == 0
    assert r.positions[4] == 0
    assert set((r.stream.time_us[1:] - r.stream.time_us[:-1]).tolist()) == {500}


def test_sample_rate_the_bus_cannot_carry_is_refused(device):
    limit = max_sample_rate_hz(device)
    assert 3000 <= limit <= 3400  # two 8-byte frames per sample, worst-case stuffing, 90 % of 1 Mbit/s
    with pytest.raises(DeviceError, match="fits the 1 Mbit/s bus only up to"):
        set_sample_rate(device, limit + 1)


def test_faulted_axis_refuses_enable_with_its_error_code(device):
    axes = all_axes(device)
    device.write(0x1016, 1, (0x01 << 16) | 100)
    device.simulated_rig.advance(0.25)  # the consumer arms with the first heartbeat after configuration
    device._hb_task.stop()
    device.simulated_rig.advance(0.5)
    with pytest.raises(DeviceError, match="FAULT.*0x8130"):
        axes[2].enable()
    device._hb_task = device.network.send_periodic(0x701, [0x05], 0.1)
    device.simulated_rig.advance(0.2)
    axes[2].fault_reset()
    axes[2].enable()
