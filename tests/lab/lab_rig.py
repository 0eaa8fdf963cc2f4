"""A simulated rig with its lab (gonio_sim.lab), connected through the host's Device, on
the manual clock: virtual time passes only to carry frames and when a test advances it,
so an edge and the host's reaction land at the same rig instants on every machine."""
from __future__ import annotations

from gonio.driver.axes import MODE_PP, all_axes, map_controlword_rpdo
from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.lab.config import parse_lab_config
from gonio.od_names import AXIS_CONTROLWORD, AXIS_TARGET_POSITION

SIM_LAB = '''
[gpio]
chip = "sim"
debounce_ms = 5
[gpio.lines]
lamp_relay = { line = "LAMP_RELAY" }
lamp_ready = { line = "LAMP_READY" }
door_interlock = { line = "DOOR" }
emergency_stop = { line = "ESTOP" }
beacon = { line = "BEACON" }
[lamp]
drift_pct_per_min = 0.1
window_min = 2
timeout_min = 15
'''


def sim_lab_config(text: str = SIM_LAB):
    return parse_lab_config(text, "sim-lab.toml")


def connect(uri: str = "sim?clock=manual&sample=empty") -> Device:
    dev = Device(parse_bus_uri(uri))
    dev.connect()
    return dev


def start_move(dev: Device, axis: int, target_deg: float):
    """Starts a profile-position move and returns without waiting for its end."""
    a = all_axes(dev)[axis]
    a.enable()
    a.set_mode(MODE_PP)
    a.write(AXIS_TARGET_POSITION, a.to_increments(target_deg))
    a.write(AXIS_CONTROLWORD, 0x0F)
    a.write(AXIS_CONTROLWORD, 0x1F)
    return a


def advance_until(rig, guard, max_s: float, step_s: float = 0.0005) -> bool:
    """Lets rig time pass in small steps, the guard reacting between them; True once it has."""
    for _ in range(round(max_s / step_s)):
        if guard.poll(0):
            return True
        rig.advance(step_s)
    return False


__all__ = ["SIM_LAB", "sim_lab_config", "connect", "start_move", "advance_until", "map_controlword_rpdo"]
