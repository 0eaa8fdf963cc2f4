"""Where and when a benchmark ran: the machine, the date and the git commit, stamped on
every result file so that docs/benchmarks.md can say what each figure belongs to."""
from __future__ import annotations

import datetime
import json
import os
import pathlib
import platform
import subprocess

REPO = pathlib.Path(__file__).resolve().parents[1]
RESULTS = REPO / "bench" / "results"


def _cpu_model() -> str:
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_commit() -> str:
    """The commit the benchmark code ran at, '+dirty' if the work tree had changes.

    The benchmarks' own outputs (bench/results, docs/benchmarks.md) do not count: `make
    bench` rewrites them study after study, so counting them would mark every study but
    the first dirty although the code that ran was the commit's."""
    try:
        rev = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=REPO, capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                ":(exclude)bench/results", ":(exclude)docs/benchmarks.md"], cwd=REPO,
                               capture_output=True, text=True, check=True).stdout.strip()
        return rev + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine() -> dict:
    import numpy
    import scipy
    return {"cpu": _cpu_model(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "numpy": numpy.__version__, "scipy": scipy.__version__, "system": f"{platform.system()} {platform.release()}",
            "load_average": [round(x, 2) for x in os.getloadavg()],
            "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS")}


def stamp() -> dict:
    return {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "commit": git_commit(), "machine": machine()}


def write_result(name: str, result: dict) -> pathlib.Path:
    """bench/results/<name>.json with the stamp; no NaN (allow_nan=False)."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / f"{name}.json"
    out.write_text(json.dumps({"study": name, **stamp(), **result}, indent=2, allow_nan=False) + "\n")
    return out
