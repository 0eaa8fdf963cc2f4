"""The lab's part of a measurement (`gonio measure --lab FILE`): before the run, the lamp
must be on, ready and settled (unless --lamp-unsettled-ok) and the door and emergency
stop clear; during it, the interlock guard watches them in the background and stops the
rig at once when one trips.  Without a lab configuration none of this applies."""
from __future__ import annotations

import contextlib

from ..driver.axes import map_controlword_rpdo
from ..driver.device import DeviceError
from .config import LabConfig
from .interlock import InterlockGuard
from .lamp_warmup import LampNotSettled, watch_warmup
from .lines import LabLines


class RunStoppedByInterlock(DeviceError):
    """The interlock or the emergency stop tripped during the run."""


def check_lamp(dev, cfg: LabConfig, lines: LabLines, unsettled_ok: bool, say=print) -> None:
    if not lines.asserted("lamp_relay") or not lines.asserted("lamp_ready"):
        state = "off (its relay is open)" if not lines.asserted("lamp_relay") else "not ready (no lamp-ready signal)"
        raise LampNotSettled(f"the lamp is {state}: switch it on with `gonio lamp on --lab {cfg.path}` first")
    if unsettled_ok:
        say("lamp warm-up not checked (--lamp-unsettled-ok): the reference normalisation has to absorb its drift")
        return
    say(f"checking that the lamp has settled ({cfg.warmup.window_s / 60:g} min of reference samples)")
    watch_warmup(dev, cfg.warmup, progress=lambda p: None)


@contextlib.contextmanager
def lab_guarded_run(dev, cfg: LabConfig, unsettled_ok: bool = False, say=print):
    """Checks the lamp and the interlocks, then guards the run; yields the guard."""
    roles = ["lamp_relay", "lamp_ready", "door_interlock", "emergency_stop"] + (
        ["beacon"] if "beacon" in cfg.lines else [])
    with LabLines(cfg, roles, device=dev, outputs={"beacon": False} if "beacon" in cfg.lines else None) as lines:
        guard = InterlockGuard(dev, lines, map_controlword_rpdo(dev), say=say)
        guard.check_clear()
        if guard.tripped:
            raise RunStoppedByInterlock(f"the run cannot start: {guard.reason()}")
        check_lamp(dev, cfg, lines, unsettled_ok, say)
        L = dev.listener
        with L.cond:
            health = L.health

            def tripped_or(what, first_emergency):
                # every wait of the run looks here: a tripped guard ends it at once
                if guard.tripped:
                    raise RunStoppedByInterlock(f"{guard.reason()} (while waiting for {what})")
                if health is not None:
                    health(what, first_emergency)
            L.health = tripped_or
        guard.start()
        try:
            yield guard
        except DeviceError as e:
            if guard.trips:
                raise RunStoppedByInterlock(f"the run stopped: {guard.reason() if guard.tripped else 'tripped'} "
                                            f"(the axes were stopped and the shutter closed at "
                                            f"{guard.trips[0].reacted_s:.3f} s of rig time; the sweeps measured "
                                            f"so far are in the raw file): {e}") from e
            raise
        finally:
            guard.stop()
            with L.cond:
                L.health = health
