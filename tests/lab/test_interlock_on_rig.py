"""The host's reaction to the emergency stop and the door interlock on the simulated rig,
end to end: a GPIO edge of the simulated lab -> the host's guard -> frames to the real
firmware -> the firmware's reported state (shutter state 0x2130:02, statuswords,
positions).  Times are rig (virtual) time.

Stated bounds: the shutter reports closed and the axes report QUICK STOP within 2 ms of
rig time after the debounced edge (the host's own wall-clock latency is not in rig time:
docs/hardware.md); a moving axis comes to rest within v / a_qs of the stop, having run on
by at most v^2 / (2 a_qs) (its quick-stop deceleration 0x6085)."""
from __future__ import annotations

import pytest

from gonio.driver.acquisition import set_shutter
from gonio.lab.interlock import InterlockGuard
from gonio.lab.lines import LabLines
from gonio.od_names import (AXIS_PROFILE_VELOCITY, AXIS_QUICK_STOP_DECELERATION, EMCY_INTERLOCK, SHUTTER_STATE)

from .lab_rig import advance_until, connect, map_controlword_rpdo, sim_lab_config, start_move

REACTION_S = 0.002
DEBOUNCE_S = 0.005


@pytest.fixture(scope="module")
def dev():
    d = connect()
    yield d
    d.close()


def _guard(dev, messages):
    lines = LabLines(sim_lab_config(), ["door_interlock", "emergency_stop", "beacon"], device=dev,
                     outputs={"beacon": False})
    return InterlockGuard(dev, lines, map_controlword_rpdo(dev), say=messages.append)


def _rest(dev, axis, step_s=0.002, max_s=2.0):
    """(rig time, position) at which the axis's position stops changing."""
    rig = dev.simulated_rig
    last = axis.position()
    for _ in range(round(max_s / step_s)):
        rig.advance(step_s)
        p = axis.position()
        if p == last:
            return dev.rig_time_s() - step_s, p
        last = p
    raise AssertionError(f"axis {axis.n} still moving {max_s} s after the stop")


def test_emergency_stop_closes_the_shutter_and_quick_stops_the_moving_axis_within_its_braking_time(dev):
    rig, messages = dev.simulated_rig, []
    guard = _guard(dev, messages)
    guard.check_clear()
    axis = start_move(dev, 3, 170.0)
    set_shutter(dev, True)
    rig.advance(1.5)                       # at cruise speed
    v = axis.read(AXIS_PROFILE_VELOCITY) / float(axis.scale)
    a_qs = axis.read(AXIS_QUICK_STOP_DECELERATION) / float(axis.scale)
    pressed = rig.now_us / 1e6
    rig.lab.press_estop(bounce_ms=2.0)      # a bouncing contact: one debounced edge
    assert advance_until(rig, guard, 0.1), "the guard never saw the emergency stop"
    trip = guard.trips[0]
    assert trip.role == "emergency_stop" and len(guard.trips) == 1
    # the edge is reported once the contact has rested (2 ms of bounce) for the debounce period
    assert trip.event_s == pytest.approx(pressed + 0.002 + DEBOUNCE_S, abs=1e-6)
    at_stop = axis.position()
    assert dev.read(*SHUTTER_STATE) == 0, "the firmware reports the shutter open after the emergency stop"
    assert axis.statusword() & 0x6F == 0x07, f"axis not in QUICK STOP (statusword 0x{axis.statusword():04X})"
    assert dev.rig_time_s() - trip.event_s <= REACTION_S
    t_rest, p_rest = _rest(dev, axis)
    assert t_rest - trip.event_s <= REACTION_S + v / a_qs + 0.004
    assert abs(axis.to_degrees(p_rest - at_stop)) <= v * v / (2 * a_qs) + 0.05
    assert rig.lab.outputs["BEACON"] == 1 and guard.tripped
    assert any("emergency stop is pressed" in m for m in messages)
    # cleared: the run may go on, the beacon goes off, the axis moves again
    rig.lab.release_estop()
    assert advance_until(rig, guard, 0.1) and not guard.tripped
    guard.resume()
    assert rig.lab.outputs["BEACON"] == 0
    assert axis.statusword() & 0x6F == 0x27, "axis not OPERATION ENABLED after resume"
    before = axis.position()
    start_move(dev, 3, axis.position_deg() + 2.0)
    rig.advance(0.5)
    assert axis.position() - before == axis.to_increments(2.0), "the axis does not move again after resume"
    guard.lines.close()


def test_the_firmware_closes_the_shutter_on_the_door_by_itself_and_the_host_stops_the_axes(dev):
    rig, messages = dev.simulated_rig, []
    axis = start_move(dev, 4, 60.0)
    set_shutter(dev, True)
    rig.advance(0.5)
    first_emcy = len(dev.listener.emergencies)
    # the host not watching: the board's interlock loop alone closes the shutter, the axis runs on
    rig.lab.open_door()
    rig.advance(0.01)
    assert dev.read(*SHUTTER_STATE) == 0
    assert any(e.code == EMCY_INTERLOCK for e in dev.listener.emergencies[first_emcy:])
    p = axis.position()
    rig.advance(0.05)
    assert axis.position() != p, "the firmware's interlock does not stop the axes: only the host does"
    # the host watching: it sees the open door (already open: check_clear) and stops the axis
    guard = _guard(dev, messages)
    guard.check_clear()
    assert guard.tripped and guard.trips[0].role == "door_interlock"
    assert axis.statusword() & 0x6F == 0x07
    _rest(dev, axis)
    rig.lab.close_door()
    assert advance_until(rig, guard, 0.1) and not guard.tripped
    guard.resume()
    set_shutter(dev, True)   # the firmware lets it open again once the loop is closed
    assert dev.read(*SHUTTER_STATE) == 1
    set_shutter(dev, False)
    guard.lines.close()


def test_a_background_guard_reacts_without_the_run_polling_it(dev):
    rig, messages = dev.simulated_rig, []
    guard = _guard(dev, messages)
    axis = start_move(dev, 3, axis_target(dev))
    rig.advance(0.5)
    guard.start()
    try:
        rig.lab.press_estop()
        rig.advance(DEBOUNCE_S + 0.001)    # the edge is due; the guard's own thread must see it
        assert guard.wait_reacted(1, 30.0), "the background guard never tripped"
        assert guard.trips[0].role == "emergency_stop" and guard.tripped
        assert dev.read(*SHUTTER_STATE) == 0 and axis.statusword() & 0x6F == 0x07
        rig.lab.release_estop()
        rig.advance(0.01)
        assert guard.wait_cleared(30.0)
    finally:
        guard.stop()
        guard.lines.close()


def axis_target(dev) -> float:
    from gonio.driver.axes import all_axes
    return all_axes(dev)[3].position_deg() - 90.0
