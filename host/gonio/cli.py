"""gonio -- the command line of the open goniophotometer.

    gonio status   [--bus URI]                    what the controller reports
    gonio home     [--bus URI] [--axes 1,2,3,4]   enable and home axes
    gonio plan     --strategy S --theta-in 30     print and cost a plan without a rig
    gonio measure  --sample NAME --theta-in 0,30,60 --strategy S -o run.h5
    gonio reduce   run.h5 -o brtf.h5 [--lamp-stability lamp.json]
    gonio lamp-stability RAW... -o lamp.json     the rig's arc-jump rate and change per jump
    gonio integrate FILE... [--json]              tau_dh and rho_dh +- sigma per incidence
    gonio fit      FILE --model cosgauss -o fit.json
    gonio export   FILE --format F -o OUT [--fit fit.json]
    gonio plot     FILE [--fit fit.json] -o DIR
    gonio view     FILE... [--port 8765]          an interactive page of the measurements
    gonio config check FILE                       validate a rig configuration (lab GPIO lines)
    gonio lamp on|off|status --lab FILE           switch the lamp, watch its warm-up
    gonio devices  [--socketcand HOST:PORT]       what can be reached, each with its --bus URI

FILE is a reduced file, a raw file (reduced on the way) or pab-opto files from another
goniophotometer.

Every command takes --json for machine-readable output.  The bus: --bus, else
$GONIO_BUS, else a config file, else the simulator (with a banner saying so).
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import sys
from pathlib import Path

# before numpy loads: threaded BLAS makes small calls crawl on a busy few-core machine
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from . import __version__


class UsageError(Exception):
    """Bad command-line input, found before anything moves."""


# -- option types: a value that is not a number is refused as the command line is read,
#    before anything moves (argparse names the option and exits 2) -------------------------

def finite_float(text: str) -> float:
    """A finite number: not empty, not nan, not inf."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number")
    return value


def degrees_list(text: str) -> tuple[float, ...]:
    """Comma-separated finite angles in degrees, at least one (e.g. 0,30,60)."""
    items = [x.strip() for x in text.split(",")]
    try:
        values = tuple(finite_float(x) for x in items)
    except argparse.ArgumentTypeError:
        values = ()
    if not values or not all(items):
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated numbers in degrees, e.g. 0,30,60")
    return values


def degrees_list_or_auto(text: str):
    """degrees_list, or AUTO_THETA_IN (incidences chosen as the run goes)."""
    return AUTO_THETA_IN if text.strip().lower() == AUTO_THETA_IN else degrees_list(text)


def axis_numbers(text: str) -> list[int]:
    """Comma-separated axis numbers 1..4."""
    try:
        axes = [int(x) for x in text.split(",")]
    except ValueError:
        axes = []
    if not axes or any(n not in (1, 2, 3, 4) for n in axes):
        raise argparse.ArgumentTypeError(f"{text!r}: expected axis numbers 1..4, e.g. 1,2,3,4")
    return axes


def _output(args, path, inputs=(), patterns=None) -> Path:
    """The command's output checked before its work (storage/safe_write.py): not one of its
    inputs, not an existing file unless --force, in a writable directory."""
    from .storage.safe_write import OutputError, check_output
    try:
        return check_output(path, force=args.force, inputs=inputs, patterns=patterns)
    except OutputError as e:
        raise UsageError(str(e)) from e


def _emit(args, data: dict, text: str) -> None:
    if args.json:
        print(json.dumps(data, indent=1, default=str))
    else:
        print(text)


def _console(args):
    from rich.console import Console
    return Console(stderr=True, quiet=args.json)


def _spec(args, sim_options: dict | None = None):
    from .driver.bus_uri import resolve_bus, with_simulator_options
    return with_simulator_options(resolve_bus(args.bus), sim_options or {})


def _banner(console, spec) -> None:
    if spec.simulated:
        console.print("[bold yellow]SIMULATED RIG[/]: the controller firmware runs in gonio_sim in virtual time "
                      f"({spec.describe()})")
    else:
        console.print(f"rig on {spec.describe()}")


# what `gonio plan` and `gonio measure` scan with unless --strategy says otherwise: the
# one that is right on every kind of material measured (docs/benchmarks.md, study 3)
DEFAULT_STRATEGY = "features"


def _strategy(name: str, args):
    from .scan.strategies import make_strategy
    return make_strategy(name, rate_hz=args.rate, spacing_deg=getattr(args, "spacing", None),
                         sides=getattr(args, "sides", None),
                         retro_exclusion_deg=getattr(args, "retro_exclusion_deg", None))


# -- commands -------------------------------------------------------------------------------

def cmd_status(args) -> int:
    from .driver.device import Device
    from .driver.status import controller_status
    console = _console(args)
    spec = _spec(args)
    _banner(console, spec)
    with Device(spec) as dev:
        data = controller_status(dev)
        lines = [f"device   {dev.identity.describe()}",
                 f"inputs   interlock {'closed' if data['interlock_closed'] else 'OPEN'}, lamp "
                 f"{'ready' if data['lamp_ready'] else 'NOT ready'}, shutter {'open' if data['shutter_open'] else 'closed'}",
                 f"stream   {data['sample_rate_hz']} samples/s (the bus carries up to {data['max_sample_rate_hz']})"]
        for n, a in data["axes"].items():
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
    wanted = args.axes
    out = {}
    with Device(spec) as dev:
        axes = all_axes(dev)
        for n in wanted:
            axes[n].enable()
            out[n] = axes[n].to_degrees(axes[n].home())
            console.print(f"axis {n} ({axes[n].name}) homed: {out[n]:.4f} deg")
    _emit(args, {"homed_deg": out}, "homed: " + ", ".join(f"axis {n} at {v:.4f} deg" for n, v in out.items()))
    return 0


def cmd_plan(args) -> int:
    from .driver.kinematics import eds_kinematics
    from .scan.plan import estimate_cost
    from .scan.strategy import first_plans, first_stage_plan
    if args.output:
        _output(args, args.output)
    strategy = _strategy(args.strategy, args)
    thetas = list(args.theta_in)
    kin = eds_kinematics()
    incidences = [(t, args.phi_in) for t in thetas]
    plans = first_plans(strategy, incidences)
    total = sum(estimate_cost(p, kin).total_s for p in plans)
    if args.output:   # one plan with every incidence (gonio measure --plan replays it)
        first_stage_plan(strategy, incidences).save(args.output)
    data = {"strategy": strategy.name, "incidences": thetas, "sweeps": sum(len(p.sweeps) for p in plans),
            "samples": sum(s.samples for p in plans for s in p.sweeps), "rig_time_s": total,
            "note": "adaptive strategies: first stage only" if getattr(strategy, "adaptive", False) else ""}
    text = "\n\n".join(p.describe(kin) for p in plans) + f"\n\ntotal rig time {total:.1f} s"
    _emit(args, data, text)
    return 0


def load_plan(path: str):
    """A saved plan (gonio plan -o), checked as data by Plan.load; a malformed one is a
    usage error naming the file, the sweep and what is wrong."""
    from .scan.plan import Plan, PlanError
    try:
        return Plan.load(path)
    except PlanError as e:
        raise UsageError(f"--plan {e}") from e


# --theta-in auto: incidences chosen as the run goes (scan/incidences.py, docs/measuring.md)
AUTO_THETA_IN = "auto"
DEFAULT_INCIDENCE_TOLERANCE = 0.01

# --faces: the faces measured, in order (the sample goes in front face first)
FACE_CHOICES = {"front": ("front",), "back": ("back",), "both": ("front", "back")}


def _resume_measurement(args, console) -> int:
    """gonio measure --resume RUN.h5: the run's options are the file's; only the bus is asked."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from .driver.device import Device
    from .resume import ResumeError, resume
    given = [o for o, v in (("--theta-in", args.theta_in), ("--strategy", args.strategy), ("--plan", args.plan),
                            ("--sample", args.sample), ("-o/--output", args.output), ("--spacing", args.spacing),
                            ("--phi-in", args.phi_in)) if v is not None]
    if given:
        raise UsageError(f"--resume continues the run in its file, with the file's options: {', '.join(given)} "
                         f"cannot go with it")
    path = Path(args.resume)
    if not path.is_file():
        raise UsageError(f"--resume {path}: no such file (the raw file of the interrupted run)")
    with h5py_attrs(path) as attrs:
        sample = str(attrs.get("sample_name", ""))
    spec = _spec(args, {"sample": sample, "seed": args.seed})
    _banner(console, spec)
    with Device(spec) as dev:
        with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("rig time ETA"),
                      TimeRemainingColumn(), console=console, disable=args.json) as progress:
            try:
                result = resume(dev, path, progress, say=console.print)
            except ResumeError as e:
                raise UsageError(str(e)) from e
    lost = result.lost_by_sweep
    _emit(args, {"raw_file": result.raw_path, "rig_time_s": result.rig_time_s, "lost_samples": sum(lost.values()),
                 "lost_by_sweep": lost, "resumed": True},
          f"raw data in {result.raw_path} (resumed; {result.rig_time_s:.1f} s of rig time in this session)")
    return 0


def h5py_attrs(path):
    """The root attributes of an HDF5 file, read and closed (a context manager)."""
    import contextlib

    import h5py

    @contextlib.contextmanager
    def opened():
        try:
            f = h5py.File(path, "r")
        except OSError as e:
            raise UsageError(f"{path} is not a readable HDF5 file: {e}") from e
        with f:
            yield dict(f.attrs)
    return opened()


def cmd_measure(args) -> int:
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from .driver.device import Device
    from .measure import MeasureOptions, Replay, measure
    console = _console(args)
    if args.resume:
        return _resume_measurement(args, console)
    missing = [o for o, v in (("--sample", args.sample), ("-o/--output", args.output)) if not v]
    if missing:
        raise UsageError(f"give {' and '.join(missing)} (or --resume RUN.h5 to continue an interrupted run)")
    if args.plan:
        given = [o for o, v in (("--theta-in", args.theta_in), ("--strategy", args.strategy),
                                ("--spacing", args.spacing), ("--phi-in", args.phi_in), ("--sides", args.sides),
                                ("--retro-exclusion-deg", args.retro_exclusion_deg)) if v is not None]
        if given:
            raise UsageError(f"--plan replays a saved plan, whose incidences and sweeps are given: "
                             f"{', '.join(given)} cannot go with it")
        plan = load_plan(args.plan)
        strategy = Replay(plan, args.plan)
        thetas = [t for t, _ in plan.incidences]
        args.phi_in = plan.incidences[0][1]
    elif args.theta_in is None:
        raise UsageError("give --theta-in (e.g. 0,30,60), or --plan plan.json to replay a saved plan")
    elif args.theta_in == AUTO_THETA_IN:
        from .scan.incidences import start_incidences
        if not 0.0 < args.theta_max < 90.0:
            raise UsageError(f"--theta-max {args.theta_max:g}: expected a theta_in in (0, 90) deg")
        thetas = start_incidences(args.theta_max)
        strategy = None
    else:
        thetas = list(args.theta_in)
        strategy = None
    adaptive = args.theta_in == AUTO_THETA_IN
    if not adaptive and args.incidence_tolerance is not None:
        raise UsageError("--incidence-tolerance is for --theta-in auto (incidences chosen as the run goes)")
    tolerance = DEFAULT_INCIDENCE_TOLERANCE if args.incidence_tolerance is None else args.incidence_tolerance
    if adaptive and not tolerance > 0:
        raise UsageError(f"--incidence-tolerance {tolerance:g}: expected > 0 (e.g. 0.01 for 1 %)")
    if adaptive and args.max_incidences < len(thetas):
        raise UsageError(f"--max-incidences {args.max_incidences}: at least the {len(thetas)} a run starts from")
    args.phi_in = 0.0 if args.phi_in is None else args.phi_in
    out = _output(args, args.output, inputs=[args.plan])
    strategy = strategy or _strategy(args.strategy or DEFAULT_STRATEGY, args)
    spec = _spec(args, {"sample": args.sample, "seed": args.seed})
    if not spec.simulated and args.seed is not None:
        raise UsageError("--seed is for the simulator (--bus sim); a real rig has no seed")
    _banner(console, spec)
    # --rate is the strategy's (make_strategy); the calibration plans keep their own rate,
    # or a slow rate would leave the narrow reference beam with a few samples (Sigma 9 %
    # uncertain and tau 12 % low at 50 Hz)
    opts = MeasureOptions(args.sample, thetas, args.phi_in, notes=args.notes or "",
                          peak_block=not args.no_peak_block, faces=FACE_CHOICES[args.faces])
    if adaptive:
        opts = dataclasses.replace(opts, incidence_tolerance=tolerance, theta_max_deg=args.theta_max,
                                   max_incidences=args.max_incidences)
    from .lab.commands import lab_of_run
    with Device(spec) as dev, lab_of_run(args, dev, console.print):
        with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("rig time ETA"),
                      TimeRemainingColumn(), console=console, disable=args.json) as progress:
            args.measuring = out          # what a Ctrl-C says was saved (main)
            live = None
            if args.view:                 # the live page: told of every sweep and every warning
                from .view.cli_view import start_live_view
                live = start_live_view(out, args.view_port, console.print)
            with (live.running() if live else contextlib.nullcontext()):
                result = measure(dev, out, opts, strategy, live.progress(progress) if live else progress,
                                 say=live.say(console.print) if live else console.print, overwrite=args.force)
    path, rig_s, lost = result.raw_path, result.rig_time_s, result.lost_by_sweep
    text = f"raw data in {path} ({rig_s:.1f} s of rig time)"
    if lost:
        text += (f"\nwarning: {sum(lost.values())} samples lost in sequence gaps in {len(lost)} sweeps "
                 f"({', '.join(f'{g} {n}' for g, n in list(lost.items())[:5])}{', ...' if len(lost) > 5 else ''})")
    _emit(args, {"raw_file": path, "rig_time_s": rig_s, "lost_samples": sum(lost.values()),
                 "lost_by_sweep": lost}, text)
    if live:
        live.serve_until_interrupted(console.print)
    return 0


def _budgets(inc) -> dict:
    """tau_dh and rho_dh of an incidence with their sigmas and budgets (None for a side
    not measured): tau_dh, sigma, coverage, budget; rho_dh, rho_sigma, rho_coverage,
    rho_budget; non_physical (either above 1 beyond its sigma) and the incidence's
    warnings (reduce/result_checks.py)."""
    from .reduce.result_checks import incidence_warnings, non_physical
    t, r = inc.tau, inc.rho
    return {"tau_dh": None if t is None else t.value, "sigma": None if t is None else t.sigma,
            "coverage": None if t is None else t.coverage, "budget": None if t is None else dataclasses.asdict(t),
            "rho_dh": None if r is None else r.value, "rho_sigma": None if r is None else r.sigma,
            "rho_coverage": None if r is None else r.coverage,
            "rho_budget": None if r is None else dataclasses.asdict(r),
            "non_physical": non_physical(t) or non_physical(r), "warnings": incidence_warnings(inc)}


def _budget_text(row: dict, coverage: bool = False) -> str:
    parts = []
    for name, value, sigma, cov in (("tau_dh", row["tau_dh"], row["sigma"], row["coverage"]),
                                    ("rho_dh", row["rho_dh"], row["rho_sigma"], row["rho_coverage"])):
        if value is not None:
            parts.append(f"{name} = {value:.5f} +- {sigma:.5f}" + (f" (coverage {cov:.4f})" if coverage else ""))
    return ", ".join(parts)


def cmd_reduce(args) -> int:
    from .reduce.lamp_stability import LampStability
    from .reduce.pipeline import reduce_run, reduction_warnings, write_reduction
    _output(args, args.output, inputs=[args.raw, args.lamp_stability])
    stability = LampStability.load(args.lamp_stability) if args.lamp_stability else None
    run, cal = reduce_run(args.raw, stability)
    write_reduction(args.output, run, cal)
    rows = [{"theta_in_deg": inc.theta_in_deg, "phi_in_deg": inc.phi_in_deg, "points": len(inc.brtf)}
            | _budgets(inc) | {"face": inc.face} for inc in run.incidences]
    faces = {r["face"] for r in rows} != {"front"}   # a run with the back face names the face of every row
    text = "\n".join(f"{r['face'] + ' ' if faces else ''}theta_in {r['theta_in_deg']:5.1f}: {r['points']:7d} points, "
                     f"{_budget_text(r)}" for r in rows)
    reciprocity = run.metadata.get("reciprocity", {})
    text += "".join(f"\nreciprocity, {p['kind']}: {p['a']['face']} incidence {p['a']['incidence']} at "
                    f"({p['a']['theta_out_deg']:.1f}, {p['a']['phi_out_deg']:.1f}) / {p['b']['face']} incidence "
                    f"{p['b']['incidence']} at ({p['b']['theta_out_deg']:.1f}, {p['b']['phi_out_deg']:.1f}): ratio "
                    f"{p['ratio']:.4f} +- {p['ratio_sigma']:.4f} ({p['deviation_sigma']:+.1f} sigma)"
                    for p in reciprocity.get("pairs", []))
    warnings = reduction_warnings(run, cal)
    text += "".join(f"\nwarning: {w}" for w in warnings)
    incomplete = run.metadata.get("incomplete", [])
    _emit(args, {"reduced_file": args.output, "complete": not incomplete, "incomplete": incomplete,
                 "incidences": rows, "warnings": warnings,
                 "calibration": cal.summary(), "reciprocity": reciprocity}, f"{text}\nreduced data in {args.output}")
    return 0


def cmd_lamp_stability(args) -> int:
    from .reduce.lamp_stability_from_raw import from_raw_files
    console = _console(args)
    if args.output:
        _output(args, args.output, inputs=args.raw)
    with console.status("calibrating raw files") as status:
        done = []
        st, pairs, skipped = from_raw_files(args.raw, jobs=args.jobs,
                                            progress=lambda p: (done.append(p), status.update(
                                                f"calibrated {len(done)}/{len(args.raw)} raw files")))
    for p, why in skipped.items():
        console.print(f"[yellow]left out {p}: {why}")
    if args.output:
        from .storage.safe_write import write_text
        write_text(args.output, json.dumps(st.to_dict(), indent=1) + "\n")
    spans = [q.span_s for q in pairs]
    text = (f"{st.runs} runs with two rasters (spans {min(spans):.0f}-{max(spans):.0f} s), "
            f"{st.runs_with_jump} saw the normalisation change:\n"
            f"  arc jumps        {st.jump_rate_per_s * 3600:.1f} per hour (one per {1 / st.jump_rate_per_s:.0f} s)\n"
            f"  change per jump  {st.change_rms_rel:.2e} rms (relative)"
            + (f"\nwritten to {args.output} (gonio reduce --lamp-stability {args.output})" if args.output else ""))
    _emit(args, {"lamp_stability": st.to_dict(), "skipped": skipped}, text)
    return 0


def cmd_integrate(args) -> int:
    from . import sphere
    from .inputs import read_labelled
    rows, warnings = [], []
    for label, incs, incomplete in read_labelled(args.files):
        warnings += [f"{label}: {w}" for w in incomplete]
        for inc in incs:
            if inc.tau is None and inc.rho is None:
                inc = sphere.integrate_incidence(inc)
            if inc.tau is None and inc.rho is None:
                raise UsageError(f"{label}: theta_in {inc.theta_in_deg:g} deg has no point in either hemisphere "
                                 f"that spans an area: there is no tau_dh or rho_dh to integrate")
            rows.append({"file": str(label), "theta_in_deg": inc.theta_in_deg, "phi_in_deg": inc.phi_in_deg}
                        | _budgets(inc) | {"face": inc.face})
            warnings += [f"{label}: {w}" for w in rows[-1]["warnings"]]
    faces = {r["face"] for r in rows} != {"front"}   # with the back face, every row names its face
    text = "\n".join(f"{Path(r['file']).name}: {r['face'] + ' ' if faces else ''}theta_in {r['theta_in_deg']:5.1f} "
                      f"phi_in {r['phi_in_deg']:5.1f}: {_budget_text(r, coverage=True)}" for r in rows)
    text += "".join(f"\nwarning: {w}" for w in warnings)
    _emit(args, {"incidences": rows, "warnings": warnings}, text)
    return 0


def _fit_slab(args, read_run) -> int:
    """`gonio fit --model slab...`: one parameter set for all incidences (gonio.fit.slab_fit)."""
    from .fit.slab_fit import fit_slab_run, summary_text
    from .models.slab.parameterisation import parse_slab_model
    if args.reflection_model:
        raise UsageError("--reflection-model does not apply to the slab model: it covers both hemispheres")
    parse_slab_model(args.model)          # a bad model string fails before the run is read
    sf = fit_slab_run(read_run(args.files), args.model, face=args.face)
    sf.write_json(args.output)
    for u in sf.undetermined:
        print(f"warning: {u['name']}: {u['reason']}", file=sys.stderr)
    _emit(args, {"fit_file": args.output, **sf.to_dict()}, summary_text(sf, args.output))
    return 0


def cmd_fit(args) -> int:
    from .fit.run_fit import fit_run
    from .inputs import read_run
    _output(args, args.output, inputs=args.files)
    from .fit.slab_fit import is_slab_model
    if is_slab_model(args.model):
        return _fit_slab(args, read_run)
    run = read_run(args.files)
    degree = args.degree if args.degree in ("auto", "pchip") else int(args.degree)
    rf = fit_run(run, args.model, reflection_model=args.reflection_model, degree=degree, face=args.face)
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
    from .inputs import read_run
    run = None
    model = args.fit
    if args.format in NEEDS_MODEL and model is None and len(args.files) == 1 and args.files[0].endswith(".json"):
        model = args.files[0]          # `gonio export fit.json --format ...` means --fit fit.json
    if args.format in NEEDS_MODEL and model is None:
        raise UsageError(f"--format {args.format} is written from a fitted model: give --fit fit.json "
                         f"(make one with `gonio fit FILE --model cosgauss -o fit.json`)")
    from .export.pabopto import WRITTEN_PATTERNS
    _output(args, args.output, inputs=[*args.files, model],
            patterns=WRITTEN_PATTERNS if args.format == "pabopto" else None)
    if args.format not in NEEDS_MODEL:
        run = read_run(args.files)
    options = {}
    if args.theta_in is not None:
        if args.format != "directions":
            raise UsageError("--theta-in is for --format directions")
        options["theta_in_deg"] = args.theta_in
    if args.tolerance is not None:
        if args.format not in ("directions", "tensor-tree", "ttree-data"):
            raise UsageError("--tolerance is for --format directions, tensor-tree and ttree-data")
        options["tolerance"] = args.tolerance
    if getattr(args, "depth", None) is not None:
        if args.format != "ttree-data":
            raise UsageError("--depth is for --format ttree-data")
        options["depth"] = args.depth
    if getattr(args, "assume_symmetric", False):
        if args.format != "klems-data":
            raise UsageError("--assume-symmetric is for --format klems-data")
        options["assume_symmetric"] = True
    res = write_export(args.format, args.output, model=model, run=run, **options)
    for w in res.get("warnings") or []:
        print(f"warning: {w}", file=sys.stderr)
    _emit(args, res, f"{args.format} written to {args.output}")
    return 0


def cmd_view(args) -> int:
    from .view.cli_view import run_view
    return run_view(args)


def cmd_raytrace(args) -> int:
    from .raytrace.run import OUTPUT_PATTERNS, run_command
    _output(args, args.output, inputs=[args.profile], patterns=OUTPUT_PATTERNS)
    if args.rays < 1:
        raise UsageError(f"--rays {args.rays}: expected at least 1 ray per incidence")
    if not 0 <= args.spread <= 10:
        raise UsageError(f"--spread {args.spread:g}: expected 0..10 deg")
    out = run_command(args)
    lines = [f"theta_in {r['theta_in_deg']:g}: tau {r['tau']:.4f} +- {r['tau_sigma']:.4f}, rho {r['rho']:.4f}, "
             f"absorbed {r['absorbed']:.4f} (1: {r['absorbed_1']:.4f}, 2: {r['absorbed_2']:.4f}, "
             f"3+: {r['absorbed_3plus']:.4f})" for r in out["incidences"]]
    _emit(args, out, "\n".join(lines + [f"wrote {out['summary']} and {len(out['files'])} pab-opto files"] +
                               [f"warning: {w}" for w in out["warnings"]]))
    return 0


def cmd_plot(args) -> int:
    from .inputs import read_run
    from .plot import WRITTEN_PATTERNS, save_all, save_measured
    _output(args, args.output, inputs=[*args.files, args.fit], patterns=WRITTEN_PATTERNS)
    run = read_run(args.files)
    if args.fit:
        from .fit.run_fit import RunFit
        written = save_all(args.output, run, RunFit.read(args.fit, run.sample_name))
    else:
        written = save_measured(args.output, run)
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
    p.add_argument("--axes", type=axis_numbers, default="1,2,3,4", help="axis numbers (default 1,2,3,4)")
    p.set_defaults(fn=cmd_home)

    def forced(p):
        p.add_argument("--force", action="store_true",
                       help="replace an existing output (never one of the command's own inputs)")

    def scan_opts(p, replay=False):
        p.add_argument("--strategy", default=None if replay else DEFAULT_STRATEGY,
                       help=f"{DEFAULT_STRATEGY} (default: docs/measuring.md, which strategy for which material), "
                            f"refine, uniform or adaptive (the 1995 scheme)")
        p.add_argument("--theta-in", required=not replay, type=degrees_list_or_auto if replay else degrees_list,
                       help="incidence angles in degrees, e.g. 0,30,60; for measure also auto (chosen as the run "
                            "goes: --incidence-tolerance, docs/measuring.md)")
        p.add_argument("--phi-in", type=finite_float, default=None if replay else 0.0,
                       help="incidence azimuth in degrees (default 0)")
        p.add_argument("--rate", type=int, help="samples per second (default: the strategy's own)")
        p.add_argument("--spacing", type=finite_float, help="sweep spacing in degrees (uniform)")
        p.add_argument("--sides", choices=("transmission", "reflection", "both"), default=None,
                       help="the hemispheres scanned: transmission (default), reflection or both "
                            "(docs/measuring.md)")
        p.add_argument("--retro-exclusion-deg", type=finite_float, default=None,
                       help="radius about the lamp direction x_in that the detector shadows, left out of the "
                            "reflection scan and integrated as a hole (default 2.5; docs/measuring.md)")

    p = common(sub.add_parser("plan", help="print and cost a plan without a rig"), bus=False)
    scan_opts(p)
    p.add_argument("-o", "--output", help="save the plan as JSON")
    forced(p)
    p.set_defaults(fn=cmd_plan)
    p = common(sub.add_parser("measure", help="measure a sample"))
    scan_opts(p, replay=True)
    p.add_argument("--plan", metavar="PLAN.json",
                   help="replay a saved plan (gonio plan -o) instead of --strategy/--theta-in/--phi-in/--spacing")
    p.add_argument("--sample", help="sample name (with --bus sim: the simulated sample); required unless --resume")
    p.add_argument("--seed", type=int, help="simulator seed (with --bus sim)")
    p.add_argument("--notes", help="operator notes stored in the file")
    p.add_argument("--no-peak-block", action="store_true",
                   help="do not re-measure a delta-like peak as one block in one lamp state (docs/measuring.md)")
    p.add_argument("--lab", help="rig configuration file (GPIO lamp, interlock, emergency stop; default "
                                 "$GONIO_LAB): the lamp must have settled and the interlocks are watched")
    p.add_argument("--lamp-unsettled-ok", action="store_true",
                   help="with --lab: measure even if the lamp has not settled")
    p.add_argument("--faces", choices=list(FACE_CHOICES), default="front",
                   help="the sample's faces to measure: front (default), back, or both (every incidence on the "
                        "front, then the operator turns the sample over, then on the back; docs/measuring.md)")
    p.add_argument("--incidence-tolerance", type=finite_float, default=None,
                   help="with --theta-in auto: add incidences until the interpolation of tau_dh between them is "
                        f"uncertain by less than this (relative; default {DEFAULT_INCIDENCE_TOLERANCE:g})")
    p.add_argument("--theta-max", type=finite_float, default=80.0,
                   help="with --theta-in auto: the largest theta_in the interpolation must cover (default 80)")
    p.add_argument("--max-incidences", type=int, default=12,
                   help="with --theta-in auto: stop at this many incidences per face (default 12)")
    p.add_argument("-o", "--output", help="raw HDF5 file to write; required unless --resume")
    p.add_argument("--resume", metavar="RUN.h5",
                   help="continue an interrupted run in its own raw file, from its last complete sweep, after "
                        "homing again (docs/reliability.md); the run's options are the file's")
    p.add_argument("--view", action="store_true",
                   help="serve a live page of the run (sweep by sweep) at 127.0.0.1; it stays up after the run "
                        "until Ctrl-C")
    p.add_argument("--view-port", type=int, default=8765, help="port of the live page (default 8765; 0: any free)")
    forced(p)
    p.set_defaults(fn=cmd_measure)
    p = common(sub.add_parser("reduce", help="raw file to BRTF with sigmas, tau_dh and rho_dh"), bus=False)
    p.add_argument("raw")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--lamp-stability", metavar="FILE",
                   help="the rig's lamp constants (gonio lamp-stability); default the simulated rig's")
    forced(p)
    p.set_defaults(fn=cmd_reduce)
    p = common(sub.add_parser("lamp-stability", help="the rig's arc-jump rate and normalisation change per "
                                                     "jump, from its raw files' opening and closing rasters"),
               bus=False)
    p.add_argument("raw", nargs="+", help="raw files, each with an opening and a closing reference raster")
    p.add_argument("-o", "--output", help="JSON file for gonio reduce --lamp-stability")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    forced(p)
    p.set_defaults(fn=cmd_lamp_stability)
    p = common(sub.add_parser("integrate", help="tau_dh and rho_dh +- sigma of reduced or pab-opto files"), bus=False)
    p.add_argument("files", nargs="+")
    p.set_defaults(fn=cmd_integrate)
    p = common(sub.add_parser("fit", help="fit a model per incidence and against theta_in (two-stage)"), bus=False)
    p.add_argument("files", nargs="+", help="reduced file, raw file, or pab-opto files")
    p.add_argument("--model", default="cosgauss", help="cosgauss, trans, lambert, ... (gonio.models); "
                   "slab[:PHASE,KEY=VALUE...] fits the multiple-scattering slab to all incidences at once "
                   "(docs/models.md)")
    p.add_argument("--reflection-model", help="a model for the reflection hemisphere too")
    p.add_argument("--degree", choices=("auto", "1", "3", "pchip"), default="auto",
                   help="stage 2: each parameter linear or cubic in 1 - cos(theta_in), or pchip: piecewise cubic "
                        "through the fitted values (default auto; docs/exports.md)")
    p.add_argument("--no-residuals", action="store_true",
                   help="leave the per-point residuals out of fit.json (gonio plot then draws no residual maps)")
    p.add_argument("--face", choices=("front", "back"), default="front",
                   help="the face whose incidences the model describes (default front; a run of both faces "
                        "has a model per face)")
    p.add_argument("-o", "--output", required=True, help="fit.json to write")
    forced(p)
    p.set_defaults(fn=cmd_fit)
    p = common(sub.add_parser("export", help="files that Radiance and WINDOW read"), bus=False)
    p.add_argument("files", nargs="*", help="reduced file (for klems-data, ttree-data, pabopto, csv)")
    p.add_argument("--format", required=True,
                   help="radiance-cal, klems-xml, klems-data, tensor-tree, ttree-data, pabopto, csv, directions")
    p.add_argument("--fit", help="fit.json (for radiance-cal, klems-xml, tensor-tree, directions)")
    p.add_argument("--assume-symmetric", action="store_true",
                   help="klems-data without back-face data: take the back face for the front (Reflection Back)")
    p.add_argument("--theta-in", type=finite_float, help="incidence for `directions` (default 0)")
    p.add_argument("--tolerance", type=finite_float,
                   help="directions, tensor-tree: interpolation error allowed, a fraction of the maximum (default 0.02); "
                        "ttree-data: the share of any incidence's flux the tree's reduction may move (default 0.02)")
    p.add_argument("--depth", type=int,
                   help="ttree-data: log2 of the tree's finest grid (default 6 for rank 3, 5 for rank 4)")
    p.add_argument("-o", "--output", required=True)
    forced(p)
    p.set_defaults(fn=cmd_export)
    p = common(sub.add_parser("plot", help="mountain views, in-plane cuts, parameters, residuals (PNG)"), bus=False)
    p.add_argument("files", nargs="+")
    p.add_argument("--fit", help="fit.json to draw with the data")
    p.add_argument("-o", "--output", required=True, help="directory for the PNG files")
    forced(p)
    p.set_defaults(fn=cmd_plot)
    p = common(sub.add_parser("raytrace", help="trace a translation-invariant profile (JSON): BRTF as pab-opto "
                                               "files and a summary (docs/models.md)"), bus=False)
    p.add_argument("profile", help="profile JSON (period_mm) or honeycomb cell JSON (depth_mm): docs/models.md, "
                                   "Ray-traced profiles")
    p.add_argument("--theta-in", type=degrees_list, default=(0.0, 30.0, 60.0), help="incidences (default 0,30,60)")
    p.add_argument("--phi-in", type=finite_float, default=90.0,
                   help="phi_in of every incidence (default 90: in the profile plane, lit from above)")
    p.add_argument("--rays", type=int, default=200000, help="rays per incidence (default 200000)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--bin-step", type=finite_float, default=2.0, help="theta_out ring width of the bins, deg (default 2)")
    p.add_argument("--spread", type=finite_float, default=0.0,
                   help="blur of the exit directions, deg (one sigma; beam divergence and surface waviness; default 0)")
    p.add_argument("-o", "--output", required=True, help="directory for the pab-opto files and raytrace_summary.json")
    forced(p)
    p.set_defaults(fn=cmd_raytrace)
    p = common(sub.add_parser("view", help="an interactive page of the measurements (local web server)"), bus=False)
    p.add_argument("files", nargs="+")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8765, help="port (default 8765; 0: any free port)")
    p.add_argument("--open", action="store_true", help="open the page in the default browser")
    p.add_argument("--fit", help="fit.json (gonio fit) of the first file: the model and its residuals on the page")
    p.set_defaults(fn=cmd_view)
    from .lab.commands import add_commands as add_lab_commands   # config, lamp, devices
    add_lab_commands(sub, common, _emit, _spec, _console)
    return ap


def _saved_when_interrupted(args) -> str:
    """What a Ctrl-C leaves: the raw file of a run so far, or the outputs as they were
    (every file is written whole or not at all: storage/safe_write.py)."""
    raw = getattr(args, "measuring", None)
    if raw is not None and Path(raw).exists():
        from .storage.raw import RawRun
        try:
            with RawRun(raw) as run:
                n = sum(len(run.sweeps(g)) for g in ("dark", "reference", "calibration", *run.incidences()))
                k = sum(1 for g in run.incidences() if run.sweeps(g))
        except (OSError, ValueError):
            return f"the raw file {raw} keeps what was measured before"
        return (f"{raw} keeps the {n} sweeps measured so far ({k} incidence{'' if k == 1 else 's'}); "
                f"its plan_status says the run did not finish"
                + (f": continue it with gonio measure --resume {raw}" if k else ""))
    output = getattr(args, "output", None)
    if not output:
        return "nothing was written"
    if Path(output).is_dir():
        return f"the files already in {output} are whole; the rest were not written"
    return f"{output} was not written (an existing file is as it was)"


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from .driver.bus_uri import BusUriError
    from .driver.device import DeviceError
    from .log_floods import library_logs_summarised
    with library_logs_summarised():
        try:
            return args.fn(args)
        except KeyboardInterrupt:
            print(f"gonio {args.command}: interrupted; {_saved_when_interrupted(args)}", file=sys.stderr)
            return 130
        except (UsageError, BusUriError, DeviceError, ValueError, FileExistsError, FileNotFoundError, OSError) as e:
            print(f"gonio {args.command}: error: {e}", file=sys.stderr)
            return 2


if __name__ == "__main__":
    sys.exit(main())
