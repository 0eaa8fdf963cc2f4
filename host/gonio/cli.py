"""gonio -- the command line of the open goniophotometer.

    gonio status   [--bus URI]                    what the controller reports
    gonio home     [--bus URI] [--axes 1,2,3,4]   enable and home axes
    gonio plan     --strategy S --theta-in 30     print and cost a plan without a rig
    gonio measure  --sample NAME --theta-in 0,30,60 --strategy S -o run.h5
    gonio reduce   run.h5 -o brtf.h5 [--lamp-stability lamp.json]
    gonio lamp-stability RAW... -o lamp.json     the rig's arc-jump rate and change per jump
    gonio integrate FILE... [--json]              tau_dh +- sigma per incidence
    gonio fit      FILE --model cosgauss -o fit.json
    gonio export   FILE --format F -o OUT [--fit fit.json]
    gonio plot     FILE [--fit fit.json] -o DIR

FILE is a reduced file, a raw file (reduced on the way) or pab-opto files from another
goniophotometer.

Every command takes --json for machine-readable output.  The bus: --bus, else
$GONIO_BUS, else a config file, else the simulator (with a banner saying so).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path

# before numpy loads: threaded BLAS makes small calls crawl on a busy few-core machine
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from . import __version__


class UsageError(Exception):
    """Bad command-line input, found before anything moves."""


def _floats(text: str, what: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError as e:
        raise UsageError(f"{what} {text!r}: expected comma-separated numbers in degrees, e.g. 0,30,60") from e


def _emit(args, data: dict, text: str) -> None:
    if args.json:
        print(json.dumps(data, indent=1, default=str))
    else:
        print(text)


def _console(args):
    from rich.console import Console
    return Console(stderr=True, quiet=args.json)


def _spec(args, sim_options: dict | None = None):
    from .driver.bus_uri import parse_bus_uri, resolve_bus
    spec = resolve_bus(args.bus)
    if spec.simulated and sim_options:
        uri = spec.uri + ("&" if "?" in spec.uri else "?") + "&".join(f"{k}={v}" for k, v in sim_options.items()
                                                                       if v is not None)
        spec = parse_bus_uri(uri, spec.source)
    return spec


def _banner(console, spec) -> None:
    if spec.simulated:
        console.print("[bold yellow]SIMULATED RIG[/]: the controller firmware runs in gonio_sim in virtual time "
                      f"({spec.describe()})")
    else:
        console.print(f"rig on {spec.describe()}")


def _strategy(name: str, args):
    from .scan.strategies import make_strategy
    return make_strategy(name, rate_hz=args.rate, spacing_deg=getattr(args, "spacing", None))


# -- commands -------------------------------------------------------------------------------

def cmd_status(args) -> int:
    from .driver.acquisition import max_sample_rate_hz
    from .driver.axes import all_axes
    from .driver.device import Device
    console = _console(args)
    spec = _spec(args)
    _banner(console, spec)
    with Device(spec) as dev:
        axes = all_axes(dev)
        st = {n: {"name": a.name, "statusword": a.statusword(), "position_deg": a.position_deg(),
                  "homed": a.homed(), "mode": dev.read(a.obj(0x6061))} for n, a in axes.items()}
        data = {"identity": dataclasses.asdict(dev.identity) | {"dictionary_digest": dev.identity.dictionary_digest.hex()},
                "axes": st, "error_register": dev.read(0x1001),
                "interlock_closed": bool(dev.read(0x2131, 1)), "lamp_ready": bool(dev.read(0x2131, 2)),
                "shutter_open": bool(dev.read(0x2130, 2)), "sample_rate_hz": dev.read(0x2100, 1),
                "max_sample_rate_hz": max_sample_rate_hz(dev), "simulated": spec.simulated}
        lines = [f"device   {dev.identity.describe()}",
                 f"inputs   interlock {'closed' if data['interlock_closed'] else 'OPEN'}, lamp "
                 f"{'ready' if data['lamp_ready'] else 'NOT ready'}, shutter {'open' if data['shutter_open'] else 'closed'}",
                 f"stream   {data['sample_rate_hz']} samples/s (the bus carries up to {data['max_sample_rate_hz']})"]
        for n, a in st.items():
            lines.append(f"axis {n}   {a['name']:<19} statusword 0x{a['statusword']:04X}  {a['position_deg']:10.4f} deg"
                         f"  {'homed' if a['homed'] else 'NOT homed'}")
        _emit(args, data, "\n".join(lines))
    return 0


def cmd_home(args) -> int:
    from .driver.axes import all_axes
    from .driver.device import Device
    console = _console(args)
    spec = _spec(args)
    _banner(console, spec)
    wanted = [int(x) for x in args.axes.split(",")]
    if any(n not in (1, 2, 3, 4) for n in wanted):
        raise UsageError(f"--axes {args.axes}: expected axis numbers 1..4")
    out = {}
    with Device(spec) as dev:
        axes = all_axes(dev)
        for n in wanted:
            axes[n].enable()
            out[n] = axes[n].to_degrees(axes[n].home())
            console.print(f"axis {n} ({axes[n].name}) homed: {out[n]:.4f} deg")
    _emit(args, {"homed_deg": out}, "homed: " + ", ".join(f"axis {n} at {v:.4f} deg" for n, v in out.items()))
    return 0


def eds_kinematics():
    """Kinematics of the four axes from the EDS defaults (for costing without a rig)."""
    from fractions import Fraction

    import canopen

    from .driver.axes import Kinematics
    from .protocol_files import EDS_PATH
    od = canopen.import_od(str(EDS_PATH), 0x10)
    out = {}
    for n in (1, 2, 3, 4):
        b = 0x800 * (n - 1)
        scale = Fraction(od[0x2010 + n - 1][1].default, od[0x2010 + n - 1][2].default)
        f = float(scale)
        lo, hi = od[0x607D + b][1].default, od[0x607D + b][2].default
        out[n] = Kinematics(scale, od[0x607F + b].default / f, od[0x6083 + b].default / f,
                            od[0x6084 + b].default / f, (lo / f, hi / f) if lo < hi else None,
                            min(od[0x6081 + b].default, od[0x607F + b].default) / f)
    return out


def cmd_plan(args) -> int:
    from .geometry import axes_for_incidence
    from .scan.plan import estimate_cost
    from .scan.strategy import Incidence
    strategy = _strategy(args.strategy, args)
    thetas = _floats(args.theta_in, "--theta-in")
    kin = eds_kinematics()
    plans = []
    for k, t in enumerate(thetas):
        rot, sw = axes_for_incidence(t, args.phi_in)
        gen = strategy.plans(Incidence(k, t, args.phi_in, rot, sw))
        plans.append(next(gen))  # adaptive strategies refine from data: only their first stage is known
    total = sum(estimate_cost(p, kin).total_s for p in plans)
    if args.output:   # one plan with every incidence (gonio measure --plan replays it)
        from .scan.plan import Plan
        Plan([s for p in plans for s in p.sweeps], [(t, args.phi_in) for t in thetas], plans[0].strategy,
             plans[0].parameters).save(args.output)
    data = {"strategy": strategy.name, "incidences": thetas, "sweeps": sum(len(p.sweeps) for p in plans),
            "samples": sum(s.samples for p in plans for s in p.sweeps), "rig_time_s": total,
            "note": "adaptive strategies: first stage only" if getattr(strategy, "adaptive", False) else ""}
    text = "\n\n".join(p.describe(kin) for p in plans) + f"\n\ntotal rig time {total:.1f} s"
    _emit(args, data, text)
    return 0


def load_plan(path: str):
    """A saved plan (gonio plan -o), checked as data; a malformed file is refused naming
    the file, the sweep and what is wrong (its fit to the rig is checked on the rig)."""
    from .scan.plan import Plan, Sweep
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise UsageError(f"--plan {path}: cannot read it as a text file ({e}); a plan is the JSON that "
                         f"`gonio plan ... -o plan.json` writes") from e
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise UsageError(f"--plan {path}: not JSON ({e}); a plan is the JSON that `gonio plan ... -o plan.json` "
                         f"writes") from e
    if not isinstance(d, dict) or d.get("format") != "gonio-plan/1":
        fmt = d.get("format") if isinstance(d, dict) else type(d).__name__
        raise UsageError(f"--plan {path}: format {fmt!r}, expected 'gonio-plan/1' (gonio plan -o plan.json)")
    incs = d.get("incidences")
    if not isinstance(incs, list) or not incs or not all(
            isinstance(i, list) and len(i) == 2 and all(isinstance(v, (int, float)) for v in i) for i in incs):
        raise UsageError(f"--plan {path}: 'incidences' is {incs!r}; expected a list of [theta_in, phi_in] "
                         f"pairs in degrees")
    sweeps = d.get("sweeps")
    if not isinstance(sweeps, list) or not sweeps:
        raise UsageError(f"--plan {path}: 'sweeps' is {sweeps!r}; expected a list of sweeps")
    out = []
    fields = {f.name for f in dataclasses.fields(Sweep)}
    for i, sd in enumerate(sweeps):
        if not isinstance(sd, dict):
            raise UsageError(f"--plan {path}: sweep {i} is {sd!r}, not an object")
        unknown, missing = sorted(set(sd) - fields), sorted({"axis", "start_deg", "end_deg", "velocity_deg_s"} - set(sd))
        if unknown or missing:
            raise UsageError(f"--plan {path}: sweep {i} " + "; ".join(
                ([f"has unknown fields {unknown}"] if unknown else []) + ([f"lacks {missing}"] if missing else [])))
        try:
            out.append(Sweep.from_dict(sd))
        except (TypeError, ValueError) as e:
            raise UsageError(f"--plan {path}: sweep {i}: {e}") from e
    return Plan(out, [(float(t), float(p)) for t, p in incs], str(d.get("strategy", "")), d.get("parameters") or {})


def cmd_measure(args) -> int:
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from .driver.device import Device
    from .measure import MeasureOptions, Replay, measure
    console = _console(args)
    if args.plan:
        given = [o for o, v in (("--theta-in", args.theta_in), ("--strategy", args.strategy),
                                ("--spacing", args.spacing), ("--phi-in", args.phi_in)) if v is not None]
        if given:
            raise UsageError(f"--plan replays a saved plan, whose incidences and sweeps are given: "
                             f"{', '.join(given)} cannot go with it")
        plan = load_plan(args.plan)
        strategy = Replay(plan, args.plan)
        thetas = [t for t, _ in plan.incidences]
        args.phi_in = plan.incidences[0][1]
    elif args.theta_in is None:
        raise UsageError("give --theta-in (e.g. 0,30,60), or --plan plan.json to replay a saved plan")
    else:
        thetas = _floats(args.theta_in, "--theta-in")
        strategy = None
    args.phi_in = 0.0 if args.phi_in is None else args.phi_in
    out = Path(args.output)
    if out.exists():
        raise UsageError(f"{out} exists; choose another name (nothing measured is overwritten)")
    strategy = strategy or _strategy(args.strategy or "uniform", args)
    spec = _spec(args, {"sample": args.sample, "seed": args.seed})
    if not spec.simulated and args.seed is not None:
        raise UsageError("--seed is for the simulator (--bus sim); a real rig has no seed")
    _banner(console, spec)
    # --rate is the strategy's (make_strategy); the calibration plans keep their own rate,
    # or a slow rate would leave the narrow reference beam with a few samples (Sigma 9 %
    # uncertain and tau 12 % low at 50 Hz)
    opts = MeasureOptions(args.sample, thetas, args.phi_in, notes=args.notes or "",
                          peak_block=not args.no_peak_block)
    with Device(spec) as dev:
        with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("rig time ETA"),
                      TimeRemainingColumn(), console=console, disable=args.json) as progress:
            path = measure(dev, out, opts, strategy, progress, say=console.print)
        rig_s = dev.rig_time_s()
    lost = _lost_samples(path)
    text = f"raw data in {path} ({rig_s:.1f} s of rig time)"
    if lost:
        text += (f"\nwarning: {sum(lost.values())} samples lost in sequence gaps in {len(lost)} sweeps "
                 f"({', '.join(f'{g} {n}' for g, n in list(lost.items())[:5])}{', ...' if len(lost) > 5 else ''})")
    _emit(args, {"raw_file": path, "rig_time_s": rig_s, "lost_samples": sum(lost.values()),
                 "lost_by_sweep": lost}, text)
    return 0


def _lost_samples(path) -> dict[str, int]:
    """Samples lost in sequence gaps, per sweep of a raw file (only the sweeps that lost any)."""
    from .storage.raw import RawRun
    out = {}
    with RawRun(path) as run:
        for group in ("dark", "reference", "calibration", *run.incidences()):
            for g in run.sweeps(group):
                if int(g.attrs.get("lost", 0)) > 0:
                    out[g.name.lstrip("/")] = int(g.attrs["lost"])
    return out


def cmd_reduce(args) -> int:
    from .reduce.lamp_stability import LampStability
    from .reduce.pipeline import grid_of, reduce_run
    from .storage.reduced import write_reduced
    stability = LampStability.load(args.lamp_stability) if args.lamp_stability else None
    run, cal = reduce_run(args.raw, stability)
    write_reduced(args.output, run, cal.summary(), grids={k: grid_of(inc) for k, inc in enumerate(run.incidences)})
    rows = []
    for inc in run.incidences:
        t = inc.tau
        rows.append({"theta_in_deg": inc.theta_in_deg, "phi_in_deg": inc.phi_in_deg, "points": len(inc.brtf),
                     "tau_dh": t.value, "sigma": t.sigma, "budget": dataclasses.asdict(t)})
    text = "\n".join(f"theta_in {r['theta_in_deg']:5.1f}: {r['points']:7d} points, tau_dh = {r['tau_dh']:.5f} "
                     f"+- {r['sigma']:.5f}" for r in rows)
    warnings = list(cal.warnings)
    lonely = [inc.theta_in_deg for inc in run.incidences if inc.tau is not None and inc.tau.sigma_pointing is None]
    if lonely and cal.lamp_stability.pointing_rms_deg > 0:
        # the pointing term is the slope of tau_dh in theta_in times the beam's wander: without
        # a neighbouring incidence the slope is unknown, and sigma leaves the term out
        warnings.append(f"theta_in {', '.join(f'{t:g}' for t in lonely)} deg: no neighbouring incidence (same "
                        f"phi_in), so sigma has no lamp-pointing term (|d tau_dh / d theta_in| x "
                        f"{cal.lamp_stability.pointing_rms_deg:.4f} deg rms); where tau_dh changes fast with "
                        f"theta_in (delta-like, banded samples: honeycomb 0.0084 per deg at the normal) measure "
                        f"a neighbouring incidence too")
    text += "".join(f"\nwarning: {w}" for w in warnings)
    _emit(args, {"reduced_file": args.output, "incidences": rows, "warnings": warnings,
                 "calibration": cal.summary()}, f"{text}\nreduced data in {args.output}")
    return 0


def cmd_lamp_stability(args) -> int:
    from .reduce.lamp_stability import from_raw_files
    console = _console(args)
    with console.status("calibrating raw files") as status:
        done = []
        st, pairs, skipped = from_raw_files(args.raw, jobs=args.jobs,
                                            progress=lambda p: (done.append(p), status.update(
                                                f"calibrated {len(done)}/{len(args.raw)} raw files")))
    for p, why in skipped.items():
        console.print(f"[yellow]left out {p}: {why}")
    if args.output:
        Path(args.output).write_text(json.dumps(st.to_dict(), indent=1) + "\n")
    spans = [q.span_s for q in pairs]
    text = (f"{st.runs} runs with two rasters (spans {min(spans):.0f}-{max(spans):.0f} s), "
            f"{st.runs_with_jump} saw the normalisation change:\n"
            f"  arc jumps        {st.jump_rate_per_s * 3600:.1f} per hour (one per {1 / st.jump_rate_per_s:.0f} s)\n"
            f"  change per jump  {st.change_rms_rel:.2e} rms (relative)"
            + (f"\nwritten to {args.output} (gonio reduce --lamp-stability {args.output})" if args.output else ""))
    _emit(args, {"lamp_stability": st.to_dict(), "skipped": skipped}, text)
    return 0


def _integrate_inputs(files: list[str]) -> list[tuple[str, list]]:
    """(file label, incidences) for each input of `gonio integrate`: a reduced file, a raw
    file (reduced now) or pab-opto text files (read together, so that the transmission and
    reflection files of one incidence merge).  Anything else is refused by name."""
    import h5py

    from .storage.raw import FORMAT as RAW_FORMAT
    from .storage.reduced import FORMAT as REDUCED_FORMAT
    from .storage.reduced import read_reduced
    out, text_files = [], []
    for f in files:
        p = Path(f)
        if not p.is_file():
            raise FileNotFoundError(f"{f}: no such file")
        if not h5py.is_hdf5(p):
            text_files.append(f)
            continue
        try:
            with h5py.File(p, "r") as h:
                fmt = h.attrs.get("format")
        except OSError as e:
            raise UsageError(f"{f} looks like an HDF5 file but cannot be opened ({e}); expected a reduced file "
                             f"({REDUCED_FORMAT}), a raw file ({RAW_FORMAT}) or pab-opto text files") from e
        if fmt == REDUCED_FORMAT:
            out.append((f, read_reduced(f).incidences))
        elif fmt == RAW_FORMAT:
            from .reduce.pipeline import reduce_run
            out.append((f, reduce_run(f)[0].incidences))
        else:
            raise UsageError(f"{f} is an HDF5 file of format {fmt!r}; expected a reduced file ({REDUCED_FORMAT}), "
                             f"a raw file ({RAW_FORMAT}) or pab-opto text files")
    if text_files:
        from .export.pabopto import parse_pabopto, read_pabopto
        run = read_pabopto(text_files)   # a malformed file: PabOptoFormatError naming file and line
        files_of: dict[tuple, list[str]] = {}
        for f in text_files:             # which files made which incidence (read_pabopto's grouping)
            q = parse_pabopto(f)
            key = (round(q.theta_in, 6), round((q.phi_in + 90.0 - q.up_phi) % 360.0, 6) if q.theta_in > 0 else 0.0)
            files_of.setdefault(key, []).append(Path(f).name)
        for inc in run.incidences:
            names = files_of.get((round(inc.theta_in_deg, 6), round(inc.phi_in_deg, 6)), text_files)
            out.append((", ".join(names), [inc]))
    return out


def cmd_integrate(args) -> int:
    from . import sphere
    rows = []
    for label, incs in _integrate_inputs(args.files):
        for inc in incs:
            if inc.tau is None:
                inc = sphere.integrate_incidence(inc)
            t = inc.tau
            if t is None:
                raise UsageError(f"{label}: theta_in {inc.theta_in_deg:g} deg has no point in the transmission "
                                 f"hemisphere (theta_out >= 90 deg): there is no tau_dh to integrate")
            rows.append({"file": str(label), "theta_in_deg": inc.theta_in_deg, "phi_in_deg": inc.phi_in_deg,
                         "tau_dh": t.value, "sigma": t.sigma, "coverage": t.coverage,
                         "budget": dataclasses.asdict(t)})
    text = "\n".join(f"{Path(r['file']).name}: theta_in {r['theta_in_deg']:5.1f} phi_in {r['phi_in_deg']:5.1f}: "
                     f"tau_dh = {r['tau_dh']:.5f} +- {r['sigma']:.5f} (coverage {r['coverage']:.4f})" for r in rows)
    _emit(args, {"incidences": rows}, text)
    return 0


def load_reduced(paths: list[str]):
    """A ReducedRun from a reduced file, a raw file (reduced now) or pab-opto files."""
    from .storage.raw import FORMAT as RAW_FORMAT
    from .storage.reduced import is_reduced_file, read_reduced
    if len(paths) == 1 and is_reduced_file(paths[0]):
        return read_reduced(paths[0])
    if len(paths) == 1:
        try:
            import h5py
            with h5py.File(paths[0], "r") as f:
                fmt = f.attrs.get("format")
        except OSError:
            fmt = None
        if fmt == RAW_FORMAT:
            from .reduce.pipeline import reduce_run
            return reduce_run(paths[0])[0]
    from .export.pabopto import read_pabopto
    return read_pabopto(paths)


def cmd_fit(args) -> int:
    from .fit.run_fit import fit_run
    run = load_reduced(args.files)
    degree = args.degree if args.degree == "auto" else int(args.degree)
    rf = fit_run(run, args.model, reflection_model=args.reflection_model, degree=degree)
    # the residuals go into the file by default: `gonio plot --fit` draws its residual maps from them
    rf.write_json(args.output, include_residuals=not args.no_residuals)
    lines = [f"fit of {len(run.incidences)} incidences with {args.model} written to {args.output}"]
    for row in rf.summary:
        if row.get("tau_model_rel_diff") is not None:
            fit = f"{row['tau_fit']:.4f}" if row.get("tau_fit") is not None else "n/a"
            lines.append(f"  theta_in {row['theta_in_deg']:5.1f}: tau_dh measured {row['tau_measured']:.4f}, "
                         f"per-incidence fit {fit}, two-stage model {row['tau_model']:.4f} "
                         f"({100 * row['tau_model_rel_diff']:+.2f} %)")
    for w in rf.warnings:
        print(f"warning: {w}", file=sys.stderr)
    _emit(args, {"fit_file": args.output, "summary": rf.summary, "warnings": rf.warnings}, "\n".join(lines))
    return 0


def cmd_export(args) -> int:
    from .export.formats import NEEDS_MODEL, write_export
    run = None
    model = args.fit
    if args.format in NEEDS_MODEL and model is None and len(args.files) == 1 and args.files[0].endswith(".json"):
        model = args.files[0]          # `gonio export fit.json --format ...` means --fit fit.json
    if args.format in NEEDS_MODEL and model is None:
        raise UsageError(f"--format {args.format} is written from a fitted model: give --fit fit.json "
                         f"(make one with `gonio fit FILE --model cosgauss -o fit.json`)")
    if args.format not in NEEDS_MODEL:
        run = load_reduced(args.files)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    options = {}
    if args.theta_in is not None:
        if args.format != "directions":
            raise UsageError("--theta-in is for --format directions")
        options["theta_in_deg"] = args.theta_in
    if args.tolerance is not None:
        if args.format not in ("directions", "tensor-tree"):
            raise UsageError("--tolerance is for --format directions and tensor-tree")
        options["tolerance"] = args.tolerance
    res = write_export(args.format, args.output, model=model, run=run, **options)
    for w in res.get("warnings") or []:
        print(f"warning: {w}", file=sys.stderr)
    _emit(args, res, f"{args.format} written to {args.output}")
    return 0


def cmd_plot(args) -> int:
    from .plot import save_all
    from .plot.inplane import save_in_plane
    from .plot.mountain import save_mountain
    run = load_reduced(args.files)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    if args.fit:
        from .fit.run_fit import RunFit, read_fit_json
        model, fits, meta = read_fit_json(args.fit)
        written = save_all(out, run, RunFit(run.sample_name, fits, [], model, {}, [], {}))
    else:  # the measured points alone
        written = []
        for inc in run.incidences:
            tag = f"theta{inc.theta_in_deg:05.1f}_phi{inc.phi_in_deg:05.1f}"
            written.append(save_mountain(out / f"mountain_transmission_{tag}.png", inc=inc, side="transmission",
                                         title=f"{run.sample_name}: theta_in {inc.theta_in_deg:g} deg"))
            written.append(save_in_plane(out / f"inplane_{tag}.png", inc))
    _emit(args, {"plots": [str(p) for p in written]}, "\n".join(str(p) for p in written))
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="gonio", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--version", action="version", version=f"gonio {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    def common(p, bus=True):
        p.add_argument("--json", action="store_true", help="machine-readable output")
        if bus:
            p.add_argument("--bus", help="bus URI: sim[?k=v], socketcand://HOST:PORT, socketcan://IFACE, "
                                         "gs_usb://[N], slcan://SERIAL (default: $GONIO_BUS, gonio.toml, sim)")
        return p

    p = common(sub.add_parser("status", help="what the controller reports"))
    p.set_defaults(fn=cmd_status)
    p = common(sub.add_parser("home", help="enable and home axes"))
    p.add_argument("--axes", default="1,2,3,4")
    p.set_defaults(fn=cmd_home)

    def scan_opts(p, replay=False):
        p.add_argument("--strategy", default=None if replay else "uniform",
                       help="uniform (default), adaptive (the 1995 scheme) or refine")
        p.add_argument("--theta-in", required=not replay, help="incidence angles in degrees, e.g. 0,30,60")
        p.add_argument("--phi-in", type=float, default=None if replay else 0.0,
                       help="incidence azimuth in degrees (default 0)")
        p.add_argument("--rate", type=int, help="samples per second (default: the strategy's own)")
        p.add_argument("--spacing", type=float, help="sweep spacing in degrees (uniform)")

    p = common(sub.add_parser("plan", help="print and cost a plan without a rig"), bus=False)
    scan_opts(p)
    p.add_argument("-o", "--output", help="save the plan as JSON")
    p.set_defaults(fn=cmd_plan)
    p = common(sub.add_parser("measure", help="measure a sample"))
    scan_opts(p, replay=True)
    p.add_argument("--plan", metavar="PLAN.json",
                   help="replay a saved plan (gonio plan -o) instead of --strategy/--theta-in/--phi-in/--spacing")
    p.add_argument("--sample", required=True, help="sample name (with --bus sim: the simulated sample)")
    p.add_argument("--seed", type=int, help="simulator seed (with --bus sim)")
    p.add_argument("--notes", help="operator notes stored in the file")
    p.add_argument("--no-peak-block", action="store_true",
                   help="do not re-measure a delta-like peak as one block in one lamp state (docs/measuring.md)")
    p.add_argument("-o", "--output", required=True, help="raw HDF5 file to write")
    p.set_defaults(fn=cmd_measure)
    p = common(sub.add_parser("reduce", help="raw file to BRTF with sigmas and tau_dh"), bus=False)
    p.add_argument("raw")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--lamp-stability", metavar="FILE",
                   help="the rig's lamp constants (gonio lamp-stability); default the simulated rig's")
    p.set_defaults(fn=cmd_reduce)
    p = common(sub.add_parser("lamp-stability", help="the rig's arc-jump rate and normalisation change per "
                                                     "jump, from its raw files' opening and closing rasters"),
               bus=False)
    p.add_argument("raw", nargs="+", help="raw files, each with an opening and a closing reference raster")
    p.add_argument("-o", "--output", help="JSON file for gonio reduce --lamp-stability")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    p.set_defaults(fn=cmd_lamp_stability)
    p = common(sub.add_parser("integrate", help="tau_dh +- sigma of reduced or pab-opto files"), bus=False)
    p.add_argument("files", nargs="+")
    p.set_defaults(fn=cmd_integrate)
    p = common(sub.add_parser("fit", help="fit a model per incidence and against theta_in (two-stage)"), bus=False)
    p.add_argument("files", nargs="+", help="reduced file, raw file, or pab-opto files")
    p.add_argument("--model", default="cosgauss", help="cosgauss, trans, lambert, ... (gonio.models)")
    p.add_argument("--reflection-model", help="a model for the reflection hemisphere too")
    p.add_argument("--degree", choices=("auto", "1", "3"), default="auto",
                   help="stage 2: each parameter linear or cubic in theta_in (default auto)")
    p.add_argument("--no-residuals", action="store_true",
                   help="leave the per-point residuals out of fit.json (gonio plot then draws no residual maps)")
    p.add_argument("-o", "--output", required=True, help="fit.json to write")
    p.set_defaults(fn=cmd_fit)
    p = common(sub.add_parser("export", help="files that Radiance and WINDOW read"), bus=False)
    p.add_argument("files", nargs="*", help="reduced file (for pabopto, csv)")
    p.add_argument("--format", required=True, help="radiance-cal, klems-xml, tensor-tree, pabopto, csv, directions")
    p.add_argument("--fit", help="fit.json (for radiance-cal, klems-xml, tensor-tree, directions)")
    p.add_argument("--theta-in", type=float, help="incidence for `directions` (default 0)")
    p.add_argument("--tolerance", type=float,
                   help="directions, tensor-tree: interpolation error allowed, a fraction of the maximum (default 0.02)")
    p.add_argument("-o", "--output", required=True)
    p.set_defaults(fn=cmd_export)
    p = common(sub.add_parser("plot", help="mountain views, in-plane cuts, parameters, residuals (PNG)"), bus=False)
    p.add_argument("files", nargs="+")
    p.add_argument("--fit", help="fit.json to draw with the data")
    p.add_argument("-o", "--output", required=True, help="directory for the PNG files")
    p.set_defaults(fn=cmd_plot)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from .driver.bus_uri import BusUriError
    from .driver.device import DeviceError
    try:
        return args.fn(args)
    except (UsageError, BusUriError, DeviceError, ValueError, FileExistsError, FileNotFoundError, OSError) as e:
        print(f"gonio {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
