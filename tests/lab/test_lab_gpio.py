"""The simulated lab's chip behaves as gpiod's request objects do for a kernel chip:
gpiod's own types in and out, active-low inverting values and edge types, debounce
reporting one edge per bouncing press at the instant the contact has rested, a request
seeing only edges after it was made, outputs driving the lab."""
from __future__ import annotations

from datetime import timedelta

import gpiod
import pytest
from gpiod.line import Direction, Edge, Value

from .lab_rig import connect


@pytest.fixture(scope="module")
def rig():
    dev = connect("sim?clock=manual")
    yield dev.simulated_rig
    dev.close()


def _input(active_low=False, debounce_ms=0.0):
    return gpiod.LineSettings(direction=Direction.INPUT, edge_detection=Edge.BOTH, active_low=active_low,
                              debounce_period=timedelta(milliseconds=debounce_ms))


def test_a_bouncing_press_gives_one_debounced_edge_when_the_contact_has_rested(rig):
    gpio = rig.lab.gpio
    with gpio.request_lines("sim", {"ESTOP": _input(debounce_ms=5)}, consumer="t") as req, \
            gpio.request_lines("sim", {3: _input()}, consumer="raw") as raw:
        t0 = rig.now_us
        rig.lab.press_estop(bounce_ms=2.0)
        rig.advance(0.004)
        assert not req.wait_edge_events(0) and req.get_value("ESTOP") == Value.INACTIVE
        rig.advance(0.004)
        assert req.wait_edge_events(timedelta(0))
        events = req.read_edge_events()
        assert len(events) == 1 and isinstance(events[0], gpiod.EdgeEvent)
        assert events[0].event_type == gpiod.EdgeEvent.Type.RISING_EDGE and events[0].line_offset == 3
        assert events[0].timestamp_ns == (t0 + 2000 + 5000) * 1000
        assert req.get_value("ESTOP") == Value.ACTIVE
        bounces = raw.read_edge_events()     # no debounce: every toggle of the contact
        assert len(bounces) == 5 and bounces[-1].event_type == gpiod.EdgeEvent.Type.RISING_EDGE
        rig.lab.release_estop()
        rig.advance(0.01)
        assert [e.event_type for e in req.read_edge_events()] == [gpiod.EdgeEvent.Type.FALLING_EDGE]


def test_active_low_inverts_the_value_and_the_edge_type(rig):
    gpio = rig.lab.gpio
    with gpio.request_lines("sim", {"DOOR": _input(active_low=True)}) as req:
        assert req.get_value("DOOR") == Value.ACTIVE          # closed door: low level, active-low reads active
        rig.lab.open_door()
        rig.advance(0.001)
        (e,) = req.read_edge_events()
        assert e.event_type == gpiod.EdgeEvent.Type.FALLING_EDGE and req.get_value("DOOR") == Value.INACTIVE
        rig.lab.close_door()
        rig.advance(0.001)
        req.read_edge_events()


def test_a_request_sees_only_edges_after_it_was_made(rig):
    rig.lab.press_estop()
    rig.advance(0.001)
    with rig.lab.gpio.request_lines("sim", {"ESTOP": _input()}) as req:
        assert req.get_value("ESTOP") == Value.ACTIVE and req.read_edge_events() == []
    rig.lab.release_estop()
    rig.advance(0.001)


def test_outputs_drive_the_lab_and_inputs_cannot_be_driven(rig):
    gpio = rig.lab.gpio
    out = gpiod.LineSettings(direction=Direction.OUTPUT, active_low=True, output_value=Value.INACTIVE)
    with gpio.request_lines("sim", {"BEACON": out}) as req:
        assert rig.lab.outputs["BEACON"] == 1                  # inactive on an active-low line: high level
        req.set_value("BEACON", Value.ACTIVE)
        assert rig.lab.outputs["BEACON"] == 0
    with pytest.raises(ValueError, match="is an input: it cannot be driven"):
        gpio.request_lines("sim", {"DOOR": out})
    with pytest.raises(ValueError, match="offset 9 out of range"):
        gpio.request_lines("sim", {9: None})
    with pytest.raises(FileNotFoundError, match="only the chip 'sim'"):
        gpio.request_lines("/dev/gpiochip0", {"DOOR": None})
    req = gpio.request_lines("sim", {"DOOR": _input()})
    req.release()
    with pytest.raises(gpiod.RequestReleasedError):
        req.get_value("DOOR")
