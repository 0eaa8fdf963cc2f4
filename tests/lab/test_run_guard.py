"""The lab's part of a measurement: `gonio measure --lab` refuses an unsettled lamp or an
open interlock before anything moves, and a guarded run stops at once when the
emergency stop is pressed in the middle of a move."""
from __future__ import annotations

import pytest

from gonio.driver.axes import all_axes
from gonio.lab.lamp_warmup import LampNotSettled
from gonio.lab.run_guard import RunStoppedByInterlock, lab_guarded_run
from gonio.od_names import SHUTTER_STATE

from ..cli_in_process import gonio
from .lab_rig import SIM_LAB, connect, sim_lab_config

QUICK_LAB = SIM_LAB.replace("window_min = 2", "window_min = 0.2").replace("timeout_min = 15", "timeout_min = 0.5")


def test_measure_with_a_lab_configuration_checks_it_before_anything_moves(tmp_path):
    bad, no_chip, out = tmp_path / "bad.toml", tmp_path / "chip.toml", tmp_path / "run.h5"
    bad.write_text("[gpio]\nchip = \"sim\"\n")
    no_chip.write_text(SIM_LAB.replace('chip = "sim"', 'chip = "/dev/gpiochip7"'))
    r = gonio("measure", "--sample", "lambert", "--theta-in", "0", "-o", str(out), "--lab", str(bad))
    assert r.returncode == 2 and "Traceback" not in r.stderr and "missing lamp_relay" in r.stderr, r.stderr
    r = gonio("measure", "--sample", "lambert", "--theta-in", "0", "-o", str(out), "--lab", str(no_chip))
    assert r.returncode == 2 and "no GPIO chip at /dev/gpiochip7" in r.stderr, r.stderr
    assert not out.exists()


def test_a_guarded_run_refuses_a_lamp_that_is_off_or_still_warming_up():
    dev = connect("sim?sample=empty&lamp_drift_pct=0&arc_jump_pct=0")
    try:
        rig, cfg = dev.simulated_rig, sim_lab_config(QUICK_LAB)
        rig.lab.set_output("LAMP_RELAY", 0)      # someone switched it off at the supply
        with pytest.raises(LampNotSettled, match=r"the lamp is off \(its relay is open\): switch it on"):
            with lab_guarded_run(dev, cfg, say=lambda m: None):
                raise AssertionError("the run started with the lamp off")
        rig.lab.set_output("LAMP_RELAY", 1)
        rig.advance(2.0)                          # struck, ready, but warming: 15 %/min and falling
        assert rig.inputs["lamp_ready"]
        with pytest.raises(LampNotSettled, match=r"not settled after 0.5 min"):
            with lab_guarded_run(dev, cfg, say=lambda m: None):
                raise AssertionError("the run started on a warming lamp")
        with lab_guarded_run(dev, cfg, unsettled_ok=True, say=lambda m: None) as guard:
            assert not guard.tripped          # told otherwise: it starts
    finally:
        dev.close()


def test_a_guarded_run_refuses_to_start_with_the_door_open():
    dev = connect("sim?sample=empty")
    try:
        dev.simulated_rig.lab.open_door()
        dev.simulated_rig.advance(0.01)       # longer than the debounce: the line reads open
        with pytest.raises(RunStoppedByInterlock, match="cannot start: the door is open"):
            with lab_guarded_run(dev, sim_lab_config(), unsettled_ok=True, say=lambda m: None):
                raise AssertionError("the run started with the door open")
    finally:
        dev.close()


def test_the_emergency_stop_ends_a_waiting_move_at_once_with_the_shutter_closed():
    dev = connect("sim?sample=empty")
    try:
        rig = dev.simulated_rig
        axis = all_axes(dev)[3]
        axis.enable()
        start = axis.position_deg()
        target = start - 150.0           # 5 s of rig time at 30 deg/s
        said = []
        with pytest.raises(RunStoppedByInterlock, match="emergency stop is pressed"):
            with lab_guarded_run(dev, sim_lab_config(), unsettled_ok=True, say=said.append):
                rig.lab.press_estop(at_s=rig.now_us / 1e6 + 1.0)
                axis.move_to_deg(target)
        assert dev.read(*SHUTTER_STATE) == 0
        assert axis.statusword() & 0x6F == 0x07, "the axis is not in QUICK STOP"
        stopped = axis.position_deg()
        assert abs(stopped - start) < 149.0, "the move ran to its end despite the emergency stop"
        assert any("run paused: the emergency stop is pressed" in m for m in said)
        assert rig.lab.outputs["BEACON"] == 1
    finally:
        dev.close()
