"""Fault injection: things that go wrong on a real rig, scheduled at virtual instants.

    rig.schedule_fault("drop_to_host", at_s=2.0, count=5)

Kinds (parameters):
  drop_to_host (count)      the next `count` device frames never reach the host (adapter overrun)
  drop_from_host (count)    the next `count` host frames never reach the device
  error_frames (count)      the device's next `count` transmissions are destroyed and repeated;
                            enough of them drive its controller error passive, then bus-off
  bus_off                   the device's CAN controller goes bus-off now (it recovers by itself)
  drop_to_host_rate (per_mille, seed)
                            from now on each device frame is lost on its way to the host with
                            probability per_mille / 1000, drawn from `seed` (0 ends it)
  delay_host (us)           host frames wait `us` microseconds before they compete for the bus
  delay_to_host (us)        device frames reach the host `us` microseconds after they left the bus
                            (a slow adapter or gateway; in order; 0 ends it, the queue drains)
  corrupt_to_host (count)   the next `count` device frames reach the host with every data bit
  corrupt_from_host (count) inverted, or the next `count` host frames reach the device so (an
                            adapter or gateway that mangles payloads: CAN's CRC would catch it on
                            the wire, an adapter's firmware does not)
  node_reset                the controller board resets (brown-out): it boots again, unhomed
  stall (axis, on)          axis 1..4 stops following its step pulses (on=True) or follows again
  interlock (closed)        the safety interlock loop opens (closed=False) or closes again
  lamp_ready (ready)        the lamp supply reports (not) ready
  lamp_failure, lamp_restore  the plant's lamp goes out / comes back (plants that model a lamp)
"""
from __future__ import annotations

import dataclasses
import random

from . import sil as _sil

KINDS = ("drop_to_host", "drop_to_host_rate", "drop_from_host", "error_frames", "bus_off", "delay_host", "delay_to_host",
         "corrupt_to_host", "corrupt_from_host", "node_reset", "stall", "interlock", "lamp_ready", "lamp_failure",
         "lamp_restore")


@dataclasses.dataclass
class Fault:
    kind: str
    at_us: int
    params: dict

    def describe(self) -> str:
        p = ", ".join(f"{k}={v}" for k, v in self.params.items())
        return f"{self.kind}({p}) at {self.at_us / 1e6:.6f} s"


def make_fault(kind: str, at_us: int, params: dict) -> Fault:
    if kind not in KINDS:
        raise ValueError(f"unknown fault {kind!r}; expected one of {', '.join(KINDS)}")
    needed = {"drop_to_host": {"count"}, "drop_to_host_rate": {"per_mille", "seed"}, "drop_from_host": {"count"},
              "error_frames": {"count"},
              "delay_host": {"us"}, "delay_to_host": {"us"}, "corrupt_to_host": {"count"},
              "corrupt_from_host": {"count"}, "stall": {"axis", "on"}, "interlock": {"closed"}, "lamp_ready": {"ready"}}
    want = needed.get(kind, set())
    if set(params) != want:
        raise ValueError(f"fault {kind!r} takes parameters {sorted(want) or 'none'}, got {sorted(params)}")
    for k in ("count", "us", "per_mille", "seed"):
        if k in params and (not isinstance(params[k], int) or isinstance(params[k], bool) or params[k] < 0):
            raise ValueError(f"fault {kind!r}: {k}={params[k]!r} is not a whole number >= 0")
    if kind == "stall" and not 1 <= int(params["axis"]) <= 4:
        raise ValueError(f"stall: axis {params['axis']} is not 1..4")
    return Fault(kind, at_us, dict(params))


def parse_fault(spec: str) -> tuple[str, float, dict]:
    """'KIND@SECONDS[:k=v,k=v]' (the gonio-sim serve --fault syntax)."""
    try:
        head, _, args = spec.partition(":")
        kind, _, at = head.partition("@")
        at_s = float(at)
        params = {}
        for kv in filter(None, args.split(",")):
            k, v = kv.split("=", 1)
            params[k.strip()] = _value(v.strip())
    except ValueError as e:
        raise ValueError(f"fault {spec!r}: expected KIND@SECONDS[:k=v,...], e.g. drop_to_host@2.5:count=10") from e
    return kind, at_s, params


def _value(v: str):
    if v.lower() in ("true", "false"):
        return v.lower() == "true"
    try:
        return int(v, 0)
    except ValueError:
        return float(v)


def apply(rig, f: Fault) -> None:
    s, p = rig.sil, f.params
    if f.kind == "drop_to_host":
        s.bus_fault(_sil.FAULT_DROP_TO_HOST, int(p["count"]))
    elif f.kind == "drop_to_host_rate":
        rig.drop_to_host_per_mille = int(p["per_mille"])
        rig.drop_rng = random.Random(int(p["seed"]))
    elif f.kind == "drop_from_host":
        s.bus_fault(_sil.FAULT_DROP_FROM_HOST, int(p["count"]))
    elif f.kind == "error_frames":
        s.bus_fault(_sil.FAULT_ERROR_FRAMES, int(p["count"]))
    elif f.kind == "bus_off":
        s.bus_fault(_sil.FAULT_BUS_OFF, 0)
    elif f.kind == "delay_host":
        s.bus_fault(_sil.FAULT_DELAY_HOST, int(p["us"]))
    elif f.kind == "delay_to_host":
        rig.delay_to_host_us = int(p["us"])
    elif f.kind == "corrupt_to_host":
        rig.corrupt_to_host += int(p["count"])
    elif f.kind == "corrupt_from_host":
        rig.corrupt_from_host += int(p["count"])
    elif f.kind == "node_reset":
        s.power_on(rig.node_id, rig.clock_offset_us)
    elif f.kind == "stall":
        s.set_stall(int(p["axis"]) - 1, bool(p["on"]))
    elif f.kind == "interlock":
        rig.inputs["interlock_closed"] = bool(p["closed"])
        s.set_inputs(**rig.inputs)
    elif f.kind == "lamp_ready":
        rig.inputs["lamp_ready"] = bool(p["ready"])
        s.set_inputs(**rig.inputs)
    elif f.kind in ("lamp_failure", "lamp_restore"):
        inject = getattr(rig.plant, "inject", None)
        if inject is None:
            raise ValueError(f"fault {f.kind}: the plant {type(rig.plant).__name__} has no lamp")
        inject(f.kind)
