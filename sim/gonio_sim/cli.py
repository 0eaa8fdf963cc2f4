"""The simulator's command line, `gonio-sim SUBCOMMAND ...`.

    gonio-sim truth --sample aerogel --theta-in 30 [--phi-in 0] [--face back] [--at 150 0 --at 170 0] [--json]

prints a sample's exact tau_dh and rho_dh for one incidence, its singular parts, and
optionally its BRTF and instrument-averaged BRTF at given directions (theta_out,
phi_out in degrees).  Each subcommand registers itself in _SUBCOMMANDS.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

from . import truth
from .samples import BUILTIN, get_sample


def _cmd_truth(args) -> int:
    try:
        sample = get_sample(args.sample)
        tau = truth.tau_dh(sample, args.theta_in, args.phi_in, face=args.face)
        rho = truth.rho_dh(sample, args.theta_in, args.phi_in, face=args.face)
        # the singular parts are described in the front frame: only for the front face
        parts = truth.singular_parts(sample, args.theta_in, args.phi_in) if args.face == "front" else []
        rows = []
        if args.at:
            th = [a[0] for a in args.at]
            ph = [a[1] for a in args.at]
            f = truth.brtf(sample, args.theta_in, args.phi_in, th, ph, face=args.face)
            inst = truth.instrument_brtf(sample, args.theta_in, args.phi_in, th, ph,
                                         beam_diameter_mm=args.beam_diameter_mm, face=args.face)
            rows = [{"theta_out_deg": t, "phi_out_deg": p, "brtf_sr": float(a), "instrument_brtf_sr": float(b)}
                    for t, p, a, b in zip(th, ph, f, inst)]
    except ValueError as e:
        print(f"gonio-sim truth: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({"sample": args.sample, "face": args.face, "theta_in_deg": args.theta_in,
                          "phi_in_deg": args.phi_in,
                          "tau_dh": tau, "rho_dh": rho, "tau_plus_rho": tau + rho, "singular": parts,
                          "beam_diameter_mm": args.beam_diameter_mm, "directions": rows}, indent=2))
        return 0
    print(f"sample {args.sample}, {args.face} face, theta_in {args.theta_in:g} deg, phi_in {args.phi_in:g} deg")
    print(f"tau_dh  {tau:.9f}")
    print(f"rho_dh  {rho:.9f}")
    print(f"absorbed {1.0 - tau - rho:.9f}")
    for p in parts:
        if p["kind"] == "delta":
            print(f"delta   theta_out {p['theta_out_deg']:8.3f} phi_out {p['phi_out_deg']:8.3f}  flux {p['weight']:.9f}")
        elif p["kind"] == "ring":
            print(f"ring    theta_out {p['theta_out_deg']:8.3f}                   flux {p['weight']:.9f}")
        else:
            print(f"band    eta {p['eta_deg'][0]:.3f}..{p['eta_deg'][1]:.3f} beta {p['beta_deg'][0]:.3f}.."
                  f"{p['beta_deg'][1]:.3f} deg  {p['brtf_sr']:.6g} 1/sr  flux {p['weight']:.9f}")
    if rows:
        print(f"directions (instrument: beam {args.beam_diameter_mm:g} mm, 9 mm aperture at 1 m):")
        print("  theta_out  phi_out      brtf_1/sr   instrument_1/sr")
        for r in rows:
            print(f"  {r['theta_out_deg']:9.3f} {r['phi_out_deg']:8.3f} {r['brtf_sr']:14.6g} {r['instrument_brtf_sr']:17.6g}")
    return 0


def _add_truth(sub) -> None:
    p = sub.add_parser("truth", help="exact tau_dh, rho_dh and instrument-averaged BRTF of a sample",
                       description="Ground truth of a simulated sample for one incidence.")
    p.add_argument("--sample", required=True,
                   help=f"one of {', '.join(sorted(BUILTIN))}, module:attr, or pabopto:FILE[,FILE...]")
    p.add_argument("--theta-in", type=float, required=True, metavar="DEG")
    p.add_argument("--phi-in", type=float, default=0.0, metavar="DEG")
    p.add_argument("--at", nargs=2, type=float, action="append", metavar=("THETA_OUT", "PHI_OUT"),
                   help="a direction (degrees) at which to print the BRTF and its instrument average; repeatable")
    p.add_argument("--beam-diameter-mm", type=float, default=10.0)
    p.add_argument("--face", choices=("front", "back"), default="front",
                   help="the lit face; on the back, every angle is in the back face's frame (DESIGN.md 3)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_truth)


def _add_serve(sub) -> None:
    from . import serve
    p = sub.add_parser("serve", help="the live endpoint: the rig paced to wall-clock time behind socketcand",
                       description=serve.__doc__.splitlines()[0])
    serve.add_arguments(p)
    p.set_defaults(func=serve.run)


_SUBCOMMANDS = [_add_truth, _add_serve]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="gonio-sim", description="The open goniophotometer's rig simulator.")
    sub = ap.add_subparsers(dest="command", metavar="SUBCOMMAND")
    for add in _SUBCOMMANDS:
        add(sub)
    args = ap.parse_args(argv)
    if not getattr(args, "func", None):
        ap.print_help(sys.stderr)
        return 2
    if not math.isfinite(getattr(args, "theta_in", 0.0)):
        print("gonio-sim: theta_in must be finite", file=sys.stderr)
        return 2
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
