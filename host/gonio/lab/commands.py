"""The lab's commands of the `gonio` CLI (cli.py registers them):

    gonio config check FILE                    validate a rig configuration, say what is missing
    gonio lamp on|off|status --lab FILE        switch the lamp; `on` watches its warm-up
    gonio devices [--socketcand HOST:PORT]     what can be reached, each with its --bus URI
"""
from __future__ import annotations

import os
import sys

from .config import LabConfigError, load_lab_config
from .lamp_warmup import LampNotSettled
from .lines import LabLinesError

LAB_ERRORS = (LabConfigError, LabLinesError, LampNotSettled)


def lab_config_path(args) -> str:
    path = getattr(args, "lab", None) or os.environ.get("GONIO_LAB")
    if not path:
        raise LabConfigError("--lab", ["no rig configuration given: expected --lab FILE or $GONIO_LAB "
                                       "(gonio config check FILE validates one; docs/hardware.md)"])
    return path


def lab_of_run(args, dev, say):
    """What `gonio measure` does with the lab: nothing without a configuration; with one,
    the lamp and interlock checks and the guard (run_guard.py); lab errors become the
    DeviceError the CLI reports."""
    import contextlib

    from ..driver.device import DeviceError
    from .run_guard import lab_guarded_run
    path = getattr(args, "lab", None) or os.environ.get("GONIO_LAB")
    if not path:
        return contextlib.nullcontext()
    try:
        cfg = load_lab_config(path)
    except LabConfigError as e:
        raise DeviceError(str(e)) from e

    @contextlib.contextmanager
    def guarded():
        try:
            with lab_guarded_run(dev, cfg, args.lamp_unsettled_ok, say) as guard:
                yield guard
        except (LabLinesError, LampNotSettled) as e:
            raise DeviceError(f"{e}" + (" (or --lamp-unsettled-ok)" if isinstance(e, LampNotSettled) else "")) from e
    return guarded()


def cmd_config_check(args, emit) -> int:
    cfg = load_lab_config(args.file)
    emit(args, {"file": args.file, "ok": True, "chip": cfg.chip,
                "lines": {r: {"line": c.line, "active_low": c.active_low} for r, c in cfg.lines.items()}},
         f"{args.file}: ok\n  " + "\n  ".join(cfg.describe()))
    return 0


def cmd_lamp(args, emit, spec, console) -> int:
    from ..driver.device import Device
    from .lamp_warmup import watch_warmup
    from .lines import LabLines
    cfg = load_lab_config(lab_config_path(args))
    with Device(spec) as dev:
        if args.action == "status":
            with LabLines(cfg, ["lamp_relay", "lamp_ready"], device=dev) as lines:
                on, ready = lines.asserted("lamp_relay"), lines.asserted("lamp_ready")
            emit(args, {"relay_on": on, "lamp_ready": ready},
                 f"lamp relay {'on' if on else 'off'}, lamp {'ready' if ready else 'NOT ready'}")
            return 0
        want = args.action == "on"
        # the relay keeps its level once the request is released on the chips this was
        # built for (docs/hardware.md says which do not)
        with LabLines(cfg, ["lamp_relay"], device=dev, outputs={"lamp_relay": want}):
            pass
        if not want:
            emit(args, {"relay_on": False}, "lamp relay off")
            return 0
        if args.no_wait:
            emit(args, {"relay_on": True, "settled": None}, "lamp relay on (warm-up not watched: --no-wait)")
            return 0
        done = watch_warmup(dev, cfg.warmup, progress=lambda p: console.print(p.describe(cfg.warmup)))
        emit(args, {"relay_on": True, "settled": True, "drift_pct_per_min": done.drift_pct_per_min,
                    "warmup_s": done.elapsed_s}, done.describe(cfg.warmup))
    return 0


def cmd_devices(args, emit) -> int:
    from ..driver.discovery import reachable
    found = reachable(args.socketcand or [])
    emit(args, {"reachable": [vars(r) for r in found]},
         "\n".join(f"{r.kind:11s} --bus {r.bus_uri:32s} {r.detail}" for r in found) or "nothing reachable")
    return 0


def fail(args, error) -> int:
    """A lab error as the CLI reports bad input: one line on stderr, exit 2."""
    print(f"gonio {args.command}: error: {error}", file=sys.stderr)
    return 2


def add_commands(sub, common, emit, spec_of, console_of) -> None:
    """Registers config, lamp and devices on the CLI's subparsers."""
    def guarded(fn):
        def run(args):
            try:
                return fn(args)
            except LAB_ERRORS as e:
                return fail(args, e)
        return run

    p = common(sub.add_parser("config", help="the rig configuration file (lab GPIO lines, lamp warm-up)"), bus=False)
    csub = p.add_subparsers(dest="config_command", required=True)
    c = csub.add_parser("check", help="validate a rig configuration file and say what is missing")
    c.add_argument("file")
    c.add_argument("--json", action="store_true", help="machine-readable output")
    c.set_defaults(fn=guarded(lambda a: cmd_config_check(a, emit)))
    p = common(sub.add_parser("lamp", help="switch the lamp (GPIO relay) and watch its warm-up"))
    p.add_argument("action", choices=("on", "off", "status"))
    p.add_argument("--lab", help="rig configuration file (default $GONIO_LAB)")
    p.add_argument("--no-wait", action="store_true", help="on: do not watch the warm-up")
    p.set_defaults(fn=guarded(lambda a: cmd_lamp(a, emit, spec_of(a), console_of(a))))
    p = common(sub.add_parser("devices", help="what can be reached (SocketCAN, USB, SLCAN, socketcand, the "
                                               "simulator), each with its --bus URI"), bus=False)
    p.add_argument("--socketcand", action="append", metavar="HOST:PORT", help="a socketcand gateway to look at")
    p.set_defaults(fn=guarded(lambda a: cmd_devices(a, emit)))
