"""docs/benchmarks.md from bench/results/*.json: one section per study with its target,
whether it is met (and where not, the measured figure and the cause the results file
states), its table, the machine, date and commit it ran at, and its plot.

The page is generated: edit this file or the studies, never docs/benchmarks.md.  Needs the
standard library only.

    python bench/report.py [--results bench/results] [--out docs/benchmarks.md]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]

# (result name, script, its section number on the page, title used when the results file has none)
STUDIES = [
    ("throughput", "throughput.py", 1, "Acquisition throughput over classic CAN at 1 Mbit/s"),
    ("registration", "registration.py", 2, "Registration: bidirectional sweeps through a sharp feature"),
    ("speed_vs_error", "speed_vs_error.py", 3, "Speed against error"),
    ("coverage", "tau_coverage.py", 4, "Uncertainty that means what it says: coverage of tau_dh +- 2 sigma"),
    ("reduction_scaling", "reduction_scaling.py", 5, "Reduction scaling: compute time against points per incidence"),
    ("sim_speed", "sim_speed.py", 6, "Simulator speed: wall time per minute of rig time at 2000 samples/s"),
    ("bsdf_chain", "bsdf_chain.py", 7, "BSDF files from measured data against Radiance's chain: tau_dh and peaks"),
    ("incidence_choice", "incidence_choice.py", 8, "Incidences chosen adaptively: tau_dh between the measured incidences"),
    ("slab_solver", "slab_solver.py", 9, "The slab solver against DISORT and adding-doubling: agreement and evaluation time"),
    ("reliability", "reliability.py", 10, "Faults survived: what each costs in samples and in tau_dh"),
    ("raytrace", "raytrace.py", 11, "Ray tracing: rays per second and time to a 1 % BRTF"),
]

# Per study, the tables to show: (heading, where the rows are, columns).  "Where" is a key
# of the results file holding a list of dicts, or a dict of dicts (its keys become the
# first column, named by "key_name").  A column is a key ("a.b" for nested dicts) or
# (key, header, scale).  Studies not listed here, and tables whose key is missing, fall
# back to a generic table of the scalar keys.
TABLES = {
    "throughput": [
        ("Rate scan", "rows", [
            ("rate_hz", "rate asked (/s)"), ("actual_rate_hz", "rate (/s)"), "samples", "lost",
            "fifo_overflows", ("fifo_high_water", "FIFO high water"), ("bus_load", "bus load (%)", 100.0),
            ("mean_stream_frame_bits", "stream frame (bits)"), "error_frames", ("rig_seconds", "rig (s)"),
            ("wall_seconds", "wall (s)")]),
        ("Confirmation runs", "confirmation_attempts", [
            ("rate_hz", "rate asked (/s)"), ("actual_rate_hz", "rate (/s)"), "samples", "lost",
            "fifo_overflows", ("bus_load", "bus load (%)", 100.0), ("rig_seconds", "rig (s)"),
            ("wall_seconds", "wall (s)")]),
    ],
    "registration": [
        ("Up-down offset of the peak position", "table", [
            "feature", ("velocity_deg_s", "speed (deg/s)"), "pairs", ("stage_at_peak", "gain stage"),
            ("offset_deg", "compensated (mdeg)", 1e3), ("offset_spread_deg", "spread (mdeg)", 1e3),
            ("offset_halfmax_deg", "half-max (mdeg)", 1e3), ("offset_raw_deg", "raw (mdeg)", 1e3),
            ("expected_raw_deg", "2 v delay (mdeg)", 1e3)]),
    ],
    "speed_vs_error": [
        ("Runs", "rows", [
            "sample", ("theta_in_deg", "theta_in (deg)"), "strategy", "params", ("rig_s", "rig (s)"), "points",
            ("tau_error_rel", "abs tau_dh error (%)", 100.0), ("brtf_log_rms", "BRTF log rms"),
            ("cpu_s", "CPU (s)")]),
    ],
    "coverage": [
        ("Coverage per sample", "summary", {"key_name": "sample", "columns": [
            "runs", "failed", ("truth", "tau_dh truth"), ("coverage_2sigma", "within 2 sigma (%)", 100.0),
            ("coverage_sigma", "+- (%)", 100.0), ("binomial_p", "binomial p at 95.45 %"),
            ("coverage_1sigma", "within 1 sigma (%)", 100.0), "pull_mean", "pull_rms", "error_rms", "sigma_median", "points_median",
            ("rig_s_median", "rig (s)"), ("wall_s_median", "wall (s)")]}),
        ("Uncertainty budget (medians)", "summary", {"key_name": "sample", "columns": [
            ("term_median.sigma_statistical", "statistical"), ("term_median.sigma_reference", "reference"),
            ("term_median.sigma_discretisation", "discretisation"), ("term_median.sigma_missing", "missing"),
            ("dominant_term_runs.sigma_statistical", "runs stat. dominant"),
            ("dominant_term_runs.sigma_reference", "ref. dominant"),
            ("dominant_term_runs.sigma_discretisation", "disc. dominant"),
            ("dominant_term_runs.sigma_missing", "miss. dominant"),
            ("halving_used_runs", "disc. from halves")]}),
        ("Against the truth at the incidence the lamp gave (the simulator's knowledge: a diagnosis)", "summary",
         {"key_name": "sample", "columns": [
             ("at_true_incidence.coverage_2sigma", "within 2 sigma (%)", 100.0),
             ("at_true_incidence.one_lamp_state_runs", "runs in one lamp state"),
             ("at_true_incidence.one_lamp_state_covered_nominal", "of those within 2 sigma of the nominal truth"),
             ("at_true_incidence.one_lamp_state_covered_true", "of the truth at the true incidence")]}),
    ],
    "reduction_scaling": [
        ("CPU time per stage (median, s)", "rows", [
            ("n_points", "points"), "repeats", ("median_cpu_s.prepare", "prepare"), ("median_cpu_s.areas", "areas"),
            ("median_cpu_s.trapezoid", "trapezoid"), ("median_cpu_s.tau", "tau both ways"),
            ("median_cpu_s.grid", "grid"), ("median_cpu_s.total", "total"), ("median_s.total", "total wall"),
            ("median_cpu_s.fit", "cosgauss fit"), ("scipy_spherical_voronoi_areas_s", "scipy Voronoi areas")]),
    ],
    "bsdf_chain": [
        ("Per route: over every sample and theta_in 0, 30, 60 deg", "summary", [
            "method", "files", ("max_abs_tau_error", "max abs tau_dh error (%)", 100.0),
            ("median_abs_tau_error", "median abs tau_dh error (%)", 100.0),
            ("max_peak_deg", "max peak displacement (deg)"), ("median_kB", "median file (kB)")]),
        ("File size against error, per sample and route", "size_against_error", [
            "sample", "method", ("kB", "file (kB)"), ("max_abs_tau_error", "max abs tau_dh error (%)", 100.0),
            ("max_peak_deg", "max peak displacement (deg)")]),
        ("Every file and incidence (tau by the room of gonio.export.radiance_room; file: Radiance's SDdirectHemi)",
         "rows", ["sample", "method", ("theta_in_deg", "theta_in (deg)"), ("tau_truth", "tau_dh truth"),
                  ("tau_error", "room error (%)", 100.0), ("tau_file_error", "file error (%)", 100.0),
                  ("peak_kind", "peak"), ("peak_deg", "peak off (deg)"), ("bytes", "bytes"), ("write_s", "write (s)")]),
    ],
    "incidence_choice": [
        ("Per sample: the rule's tau_dh from the incidences it chose, and from 0, 30, 60 deg alone", "rows", [
            "sample", ("phi_in_deg", "phi_in (deg)"), "incidences", ("rule_met", "tolerance met"),
            ("max_abs_rel_error", "max error at the checks (%)", 100.0),
            ("worst_rel_error_1_to_80", "worst 1..80 deg (%)", 100.0), ("worst_at_deg", "at (deg)"),
            ("dense_within_2_sigma", "1..80 deg within 2 sigma (%)", 100.0),
            ("demo_max_abs_rel_error_inside", "0/30/60: max error to 60 deg (%)", 100.0),
            ("demo_max_abs_rel_error", "0/30/60: with 70, 80 (%)", 100.0),
            ("model_max_abs_tau_rel_error", "model tau_dh max error (%)", 100.0),
            ("model_max_brtf_rel_rms", "model BRTF rel. rms (%)", 100.0),
            ("model_demo_max_abs_tau_rel_error", "model from 0/30/60 (%)", 100.0), "theta_in_deg"]),
    ],
    "sim_speed": [
        ("Runs", "runs", [
            "sample", ("theta_in_deg", "theta_in (deg)"), ("rig_seconds", "rig (s)"), ("wall_seconds", "wall (s)"),
            ("wall_seconds_per_rig_minute", "wall per rig minute (s)"), "sweeps", "conversions", "stream_frames",
            ("convert_us_per_call", "convert() (us)"), ("convert_seconds_per_rig_minute", "convert() per rig min (s)")]),
    ],
}

# keys that are not shown in the generic key figures table
_META = {"study", "date", "commit", "machine", "title", "target", "target_met", "plot", "cause", "measured", "targets",
         "target_met_per_sample"}
# shown elsewhere in a section
_NOT_FIGURES = {"quick", "configuration", "description"}


# --- formatting ---------------------------------------------------------------------------
def fmt(v, sig: int = 4) -> str:
    """A value for a table cell: floats to `sig` significant digits, exponents outside
    1e-3..1e6, booleans yes/no, None as a dash, small lists and dicts inline."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v) or math.isinf(v):
            return str(v)
        v = float(f"{v:.{sig}g}")  # rounded first, so that 999999.5 is 1e6 and 9.9996e-4 is 0.001
        if v == 0:
            return "0"
        if v == int(v) and abs(v) < 1e6:
            return str(int(v))
        a = abs(v)
        if a < 1e-3 or a >= 1e6:
            mant, exp = f"{v:.{sig - 1}e}".split("e")
            mant = mant.rstrip("0").rstrip(".") if "." in mant else mant
            return f"{mant}e{int(exp)}"
        return f"{v:.{sig}g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt(x, sig) for x in v[:6]) + (f", ... ({len(v)})" if len(v) > 6 else "")
    if isinstance(v, dict):
        return ", ".join(f"{k}={fmt(x, sig)}" for k, x in v.items())
    return str(v)


def cell(v) -> str:
    return fmt(v).replace("|", "\\|").replace("\n", " ")


def get(d, dotted: str, default=None):
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return default
        d = d[part]
    return d


def _column(c):
    if isinstance(c, str):
        return c, c, None
    key, header, *rest = c
    return key, header, (rest[0] if rest else None)


def _scaled(v, scale):
    if scale is not None and isinstance(v, (int, float)) and not isinstance(v, bool):
        return v * scale
    return v


def md_table(headers, rows) -> list[str]:
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _scalar(v) -> bool:
    return v is None or isinstance(v, (bool, int, float, str))


def flatten(d: dict, prefix: str = "") -> list[tuple[str, object]]:
    """(dotted key, value) of every scalar (or list of scalars) inside nested dicts."""
    out = []
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out += flatten(v, name + ".")
        elif _scalar(v) or (isinstance(v, list) and all(_scalar(x) for x in v) and len(v) <= 6):
            out.append((name, v))
    return out


def _records(data: dict, where: str, key_name: str):
    """The rows at data[where]: a list of dicts, or a dict of dicts with its keys as the
    first column.  None if missing or of another shape."""
    v = data.get(where)
    if isinstance(v, list) and v and all(isinstance(r, dict) for r in v):
        return v
    if isinstance(v, dict) and v and all(isinstance(r, dict) for r in v.values()):
        return [{key_name: k, **r} for k, r in v.items()]
    return None


def table_of(records, columns) -> list[str]:
    cols = [_column(c) for c in columns]
    present = [c for c in cols if any(get(r, c[0]) is not None for r in records)]
    rows = [[cell(_scaled(get(r, key), scale)) for key, _, scale in present] for r in records]
    return md_table([h for _, h, _ in present], rows)


def generic_columns(records) -> list[str]:
    keys = []
    for r in records:
        for k, v in flatten(r):
            if k not in keys and not isinstance(v, list):
                keys.append(k)
    return keys[:14]


def generic_tables(data: dict) -> list[tuple[str, list[dict]]]:
    """Every list of dicts (or dict of dicts) at the top level of a results file."""
    out = []
    for k, v in data.items():
        if k in _META:
            continue
        recs = _records(data, k, "key")
        if recs:
            out.append((k, recs))
    return out


def key_figures(name: str, d: dict) -> list[tuple[str, object]]:
    """The top-level scalars and the flattened summary; for a study without a TABLES entry,
    every nested scalar that is not part of a table."""
    if name in TABLES:
        used = {w for _, w, _ in TABLES[name]}
        top = [(k, v) for k, v in d.items() if k not in _META and k not in _NOT_FIGURES and _scalar(v)]
        s = d.get("summary")
        summ = flatten(s, "summary.") if isinstance(s, dict) and "summary" not in used else []
        return top + summ
    tables = {k for k, _ in generic_tables(d)}
    return flatten({k: v for k, v in d.items() if k not in _META and k not in _NOT_FIGURES and k not in tables})


# --- verdicts -----------------------------------------------------------------------------
def _headline(name: str, d: dict) -> str | None:
    """The measured figure the target is about, from the study's summary."""
    s = d.get("summary") if isinstance(d.get("summary"), dict) else {}
    if name == "throughput":
        rate, n = s.get("highest_loss_free_rate_hz"), s.get("confirmed_samples")
        if rate is None:
            return "no loss-free rate found"
        load = s.get("bus_load_at_that_rate")
        return (f"{fmt(rate)} samples/s without loss over {fmt(n)} samples"
                + (f", bus load {fmt(100 * load, 3)} %" if isinstance(load, (int, float)) else ""))
    if name == "registration":
        w = s.get("worst_offset_at_20_deg_s")
        return None if w is None else f"worst compensated up-down offset at 20 deg/s {fmt(1e3 * w, 3)} mdeg"
    if name == "coverage" and isinstance(s, dict):
        parts = [f"{k} {fmt(100 * v['coverage_2sigma'], 3)} %" for k, v in s.items()
                 if isinstance(v, dict) and isinstance(v.get("coverage_2sigma"), (int, float))]
        return ("within 2 sigma: " + ", ".join(parts)) if parts else None
    if name == "reduction_scaling":
        cpu, e, nl = s.get("cpu_s_at_1e5_points"), get(s, "exponent_cpu_upper_half.total"), \
            s.get("exponent_n_log_n_same_range")
        parts = ["no 1e5-point incidence in the run" if cpu is None else f"1e5 points in {fmt(cpu, 3)} s CPU"]
        if e is not None:
            parts.append(f"cost exponent {fmt(e, 3)}" + (f" (N log N: {fmt(nl, 3)})" if nl is not None else ""))
        return "; ".join(parts)
    if name == "sim_speed":
        w = s.get("worst_wall_seconds_per_rig_minute")
        return None if w is None else (f"worst {fmt(w, 3)} s wall per rig minute"
                                       + (f" ({s['worst_sample']})" if s.get("worst_sample") else ""))
    return None


def _quick_cause(name: str, d: dict) -> str | None:
    """Where a quick run cannot meet the target by its own limits, say which (from the file)."""
    if not d.get("quick"):
        return None
    s = d.get("summary") if isinstance(d.get("summary"), dict) else {}
    if name == "throughput" and isinstance(s.get("confirmed_samples"), int) and s["confirmed_samples"] < 1_000_000:
        return (f"quick run: confirmed over {fmt(s['confirmed_samples'])} samples, the target asks for 10^6 "
                "(run without --quick)")
    if name == "reduction_scaling" and s.get("cpu_s_at_1e5_points") is None:
        return "quick run: sizes stop at 3e4 points, so there is no 1e5-point figure (run without --quick)"
    return "quick run (--quick): fewer seeds, sizes or repeats than the study asks for"


def verdict(name: str, d: dict) -> list[str]:
    met = d.get("target_met")
    measured = d.get("measured") if d.get("measured") is not None else _headline(name, d)
    out = []
    if met is True:
        out.append("**Target met.**" + (f" Measured: {measured}." if measured else ""))
    elif met is False:
        cause = d.get("cause") or d.get("gap") or _quick_cause(name, d) or (
            "per target, below" if isinstance(d.get("targets"), dict) and d["targets"]
            else "no cause stated in the results file")
        has_targets = isinstance(d.get("targets"), dict) and bool(d["targets"])
        out.append("**Target not met.**" + (f" Measured: {measured}." if measured else "" if has_targets else
                                            " No measured figure in the results file.")
                   + f" Cause: {cause}.")
    else:
        out.append("**Target met: not stated** (the results file has no `target_met`)."
                   + (f" Measured: {measured}." if measured else ""))
    targets = d.get("targets")
    if isinstance(targets, dict) and targets:
        out.append("")
        for k, t in targets.items():
            if not isinstance(t, dict):
                out.append(f"- `{k}`: {cell(t)}")
                continue
            ok = t.get("met")
            line = f"- `{k}`: " + {True: "met", False: "**not met**"}.get(ok, "met: not stated")
            if t.get("measured") not in (None, ""):
                line += f"; measured {t['measured']}"
            if ok is False:
                line += f"; cause: {t.get('cause') or 'no cause stated in the results file'}"
            out.append(line + ".")
    per = d.get("target_met_per_sample")
    if isinstance(per, dict) and per:
        out.append("")
        out.append("Per sample: " + ", ".join(f"{k} {'met' if v else 'not met'}" for k, v in per.items()) + ".")
    return out


# --- sections -----------------------------------------------------------------------------
def stamp_lines(d: dict) -> list[str]:
    m = d.get("machine") if isinstance(d.get("machine"), dict) else {}
    mach = ", ".join(x for x in [
        m.get("cpu"), f"{m['cpus']} CPUs" if m.get("cpus") else None, m.get("system"),
        f"Python {m['python']}" if m.get("python") else None, f"numpy {m['numpy']}" if m.get("numpy") else None,
        f"scipy {m['scipy']}" if m.get("scipy") else None,
        f"load average {fmt(m['load_average'])}" if m.get("load_average") else None] if x) or "missing"
    return md_table(["machine", "date", "commit"],
                    [[mach.replace("|", "\\|"), cell(d.get("date", "missing")), f"`{d['commit']}`" if d.get("commit")
                      else "missing"]])


def section(name: str, script: str, number, default_title: str, path: pathlib.Path, out_dir: pathlib.Path) -> list[str]:
    head = f"## {number}. " if number is not None else "## "
    rerun = f"`.venv/bin/python -m bench.{script.removesuffix('.py')} [--quick]`" if script else None
    if not path.exists():
        return [head + default_title, "", f"**Not run yet**: no `{path.name}` in the results directory."
                + (f" Run {rerun} or `make bench`." if rerun else ""), ""]
    try:
        d = json.loads(path.read_text())
        if not isinstance(d, dict):
            raise ValueError("not a JSON object")
    except (OSError, ValueError) as e:
        return [head + default_title, "", f"**Results file unreadable**: `{path.name}`: {e}.", ""]
    missing = [k for k in ("title", "target", "target_met", "date", "commit", "machine") if k not in d]
    out = [head + str(d.get("title") or default_title), ""]
    if rerun:
        out += [f"Script `bench/{script}`; rerun alone with {rerun}.", ""]
    out += [f"Target: {d.get('target', 'not stated in the results file')}.", ""]
    out += verdict(name, d) + [""]
    if d.get("quick"):
        out += ["*These figures come from a quick run (`--quick`): a smoke test, not the study's figures.*", ""]
    if missing:
        out += [f"*The results file lacks: {', '.join(missing)}.*", ""]
    if d.get("configuration") or d.get("description"):
        out += [f"Configuration: {d.get('configuration') or d.get('description')}", ""]
    out += stamp_lines(d) + [""]
    figures = key_figures(name, d)
    shown, fallback = set(), name not in TABLES
    for heading, where, spec in TABLES.get(name, []):
        key_name, columns = ("key", spec) if isinstance(spec, list) else (spec.get("key_name", "key"), spec["columns"])
        recs = _records(d, where, key_name)
        if recs is None:
            if where in d:
                out += [f"*{heading}: `{where}` is empty or not a table.*", ""]
            else:
                out += [f"*{heading}: `{where}` missing from the results file.*", ""]
            fallback = True
            continue
        shown.add(where)
        if isinstance(d.get(where), dict):
            columns = [key_name] + list(columns)
        out += [f"### {heading}", ""] + table_of(recs, columns) + [""]
    if fallback:  # a study without a TABLES entry, or one whose file has other tables than expected
        for k, recs in generic_tables(d):
            if k in shown:
                continue
            out += [f"### {k}", ""] + table_of(recs, generic_columns(recs)) + [""]
    if figures:
        out += ["### Key figures", ""] + md_table(["", "value"], [[f"`{k}`", cell(v)] for k, v in figures]) + [""]
    plot = d.get("plot") or f"{path.stem}.png"
    png = path.parent / plot
    rel = os.path.relpath(png, out_dir)
    if png.exists():
        out += [f"![{d.get('title') or default_title}]({rel})", ""]
    else:
        out += [f"*Plot `{rel}` missing.*", ""]
    return out


def render(results_dir: pathlib.Path, out_dir: pathlib.Path) -> str:
    results_dir, out_dir = pathlib.Path(results_dir), pathlib.Path(out_dir)
    lines = ["# Benchmarks", "",
             "Generated by `bench/report.py` from `bench/results/*.json`; do not edit by hand.", "",
             "Rerun every study and regenerate this page with `make bench` (the full studies; the coverage",
             "study alone takes about two hours on two cores).  `BENCH_QUICK=1 make bench` passes `--quick` to",
             "every study: a smoke run of about a quarter of an hour, whose figures are not the studies'.",
             "`BENCH_STUDIES=\"registration sim_speed\" make bench` runs only those; `make bench-report` only",
             "regenerates this page from the results already in `bench/results`.  Rig time is the simulator's",
             "virtual time; compute time is measured on the machine named in each study's stamp.", ""]
    summary_rows, sections = [], []
    known = {n for n, *_ in STUDIES}
    extra = sorted(p.stem for p in results_dir.glob("*.json") if p.stem not in known)
    for name, script, number, title in STUDIES + [(n, None, None, n) for n in extra]:
        path = results_dir / f"{name}.json"
        sections += section(name, script, number, title, path, out_dir)
        status, when = "not run yet", "-"
        if path.exists():
            try:
                d = json.loads(path.read_text())
                met = d.get("target_met") if isinstance(d, dict) else None
                status = {True: "met", False: "not met"}.get(met, "not stated")
                if isinstance(d, dict) and d.get("quick"):
                    status += " (quick run)"
                when = f"{str(d.get('date', '?')).replace(' UTC', '')}, `{d.get('commit', '?')}`" if isinstance(d, dict) else "-"
                title = (d.get("title") if isinstance(d, dict) else None) or title
            except (OSError, ValueError):
                status = "unreadable"
        summary_rows.append([fmt(number) if number is not None else "", title.split(":")[0], status, when])
    lines += md_table(["study", "", "target", "run at (UTC), commit"], summary_rows) + [""]
    return "\n".join(lines + sections).rstrip() + "\n"


def write_report(results_dir=None, out_path=None) -> pathlib.Path:
    results_dir = pathlib.Path(results_dir or REPO / "bench" / "results")
    out_path = pathlib.Path(out_path or REPO / "docs" / "benchmarks.md")
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(render(results_dir, out_path.parent))
    return out_path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=pathlib.Path, default=REPO / "bench" / "results")
    ap.add_argument("--out", type=pathlib.Path, default=REPO / "docs" / "benchmarks.md")
    args = ap.parse_args(argv)
    out = write_report(args.results, args.out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
