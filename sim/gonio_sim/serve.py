"""`gonio-sim serve`: the live endpoint (see gonio_sim.live) as a command."""
from __future__ import annotations

import argparse
import signal
import sys

from . import faults, registry
from .live import LiveServer


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    ap.add_argument("--port", type=int, default=29536, help="TCP port (socketcand's default 29536; 0: any free)")
    ap.add_argument("--speed", type=float, default=1.0, help="virtual seconds per wall-clock second (default 1)")
    ap.add_argument("--sample", default=None, help="sample in the holder (default: the test signal)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                    help="further rig option, e.g. ideal=1 (repeatable)")
    ap.add_argument("--fault", action="append", default=[], metavar="KIND@SECONDS[:k=v,...]",
                    help="inject a fault at a virtual time, e.g. drop_to_host@2.5:count=10 (repeatable)")


def run(args: argparse.Namespace) -> int:
    options = dict(kv.split("=", 1) for kv in args.option)
    if args.sample:
        options.update(sample=args.sample, seed=args.seed)
    rig = registry.make_rig(**options)
    for spec in args.fault:
        kind, at_s, params = faults.parse_fault(spec)
        rig.schedule_fault(kind, at_s, **params)
    server = LiveServer(rig, args.host, args.port, args.speed,
                        log=lambda text: print(f"gonio-sim: {text}", flush=True))
    host, port = server.address[:2]
    print(f"gonio-sim: SIMULATED rig listening on {host}:{port} (socketcand raw mode), "
          f"speed {args.speed:g}x wall clock", flush=True)
    if options.get("sample"):
        print(f"gonio-sim: sample '{options['sample']}' in the holder; the operator's hands: "
              f"'< gonio_sim operator remove_sample|insert_sample|status >' on a connection "
              f"(gonio measure sends them)", flush=True)
    signal.signal(signal.SIGTERM, lambda *_: server.stopping.set())
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    if server.slipped_us:
        print(f"gonio-sim: the machine could not always keep up: the rig's clock slipped "
              f"{server.slipped_us / 1e6:.3f} s of virtual time behind wall clock x {args.speed:g}", flush=True)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="gonio-sim serve", description=__doc__.splitlines()[0])
    add_arguments(ap)
    return run(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
