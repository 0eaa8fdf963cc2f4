"""The viewer on a running measurement (gonio measure --view): after every sweep the page
gets what has been measured so far -- each measuring sweep's samples at their directions in
the sample frame (from the latched positions), valued by the detector signal not yet reduced
(raw counts over the gain stage's decade, so only its shape means something) -- and the
status: the plan, the sweeps done, the rig time left by the plan's cost, every warning.

LiveRun.progress(rich_progress) is handed to the measurement as its progress: it forwards
to the terminal's bar and takes the executor's per-sweep hook (sweep_done); LiveRun.say
wraps the measurement's `say`, so warnings reach the page too.  The server keeps the state,
so a page closed and reopened shows the run as it stands."""
from __future__ import annotations

import contextlib
import threading

import numpy as np

from ..brtf import IncidenceBRTF
from ..geometry.directions import angles_deg_from_unit_vectors
from ..geometry.frames import exit_direction
from .data import ViewFile, incidence_json
from .server import ViewState

DETECTOR_AXES = (3, 4)           # azimuth, elevation
SAMPLE_AXES = (1, 2)             # rotation, swivel


def sweep_angles_deg(executor, sweep, result) -> dict[int, np.ndarray]:
    """Each axis's angle at every sample of the sweep: the swept axis from its latched
    positions, the others where the plan stood them (or where they were before the sweep)."""
    n = len(result.stream)
    swept = result.stream.fields.get("latched_position")
    scale = float(executor.axes[sweep.axis].scale)
    angles = {sweep.axis: (np.asarray(swept, dtype=float) / scale if swept is not None
                           else np.linspace(sweep.start_deg, sweep.end_deg, n))}
    fixed = dict(sweep.fixed_deg)
    for axis in (*SAMPLE_AXES, *DETECTOR_AXES):
        if axis not in angles:
            deg = fixed.get(axis, float(result.positions.get(axis, 0)) / float(executor.axes[axis].scale))
            angles[axis] = np.full(n, float(deg))
    return angles


def raw_signal(result) -> np.ndarray:
    """Detector counts over the gain stage's decade: the signal's shape, before any reduction."""
    counts = np.asarray(result.stream.fields["detector_raw"], dtype=float)
    stage = np.asarray(result.stream.flags["gain_stage"], dtype=float)
    return np.clip(counts, 0.0, None) * 10.0 ** (-stage)


class _Progress:
    """A rich Progress's face (add_task, update) that also tells the LiveRun; the executor
    calls sweep_done after each sweep."""

    def __init__(self, live: "LiveRun", inner):
        self._live, self._inner, self._tasks = live, inner, {}

    def add_task(self, description, total=None, **kw):
        task = self._inner.add_task(description, total=total, **kw) if self._inner is not None else len(self._tasks)
        self._tasks[task] = [float(total or 0.0), 0.0]
        self._live.plan_lines.append(description)
        self._live.publish_status()
        return task

    def update(self, task, advance=None, **kw):
        if self._inner is not None:
            self._inner.update(task, advance=advance, **kw)
        if advance:
            self._tasks[task][1] += float(advance)

    def seconds_left(self) -> float:
        return sum(max(total - done, 0.0) for total, done in self._tasks.values())

    def sweep_done(self, executor, plan, sweep, result) -> None:
        self._live.sweep_done(executor, plan, sweep, result)

    def __getattr__(self, name):           # anything else a rich Progress offers
        return getattr(self._inner, name)


class LiveRun:
    """The state of a running measurement, published to a ViewState after every sweep."""

    def __init__(self, state: ViewState, raw_path: str):
        self.state, self.raw_path = state, str(raw_path)
        self.points: dict[tuple, list[np.ndarray]] = {}   # (theta_in, phi_in) -> [theta, phi, signal] per sweep
        self._plans: set[int] = set()
        self.sweeps_planned = 0
        self.plan_lines: list[str] = []
        self.warnings: list[str] = []
        self.sweeps_done = 0
        self.run_state = "measuring"
        self._progress: _Progress | None = None
        self.server, self.url = None, ""              # set by whoever serves the page (view.cli_view)
        self._lock = threading.Lock()

    def progress(self, inner=None) -> _Progress:
        self._progress = _Progress(self, inner)
        return self._progress

    def say(self, inner=print):
        def say(*args, **kw):
            text = " ".join(str(a) for a in args)
            if "warning" in text.lower():
                self.warnings.append(text.strip())
                self.publish_status()
            inner(*args, **kw)
        return say

    def sweep_done(self, executor, plan, sweep, result) -> None:
        with self._lock:
            if id(plan) not in self._plans:          # plans come one by one (dark, reference, incidences)
                self._plans.add(id(plan))
                self.sweeps_planned += len(plan.sweeps)
            self.sweeps_done += 1
            if sweep.kind == "measure" and sweep.incidence is not None and len(result.stream):
                a = sweep_angles_deg(executor, sweep, result)
                x_out = exit_direction(a[1], a[2], a[3], a[4])
                theta, phi = angles_deg_from_unit_vectors(x_out)
                key = tuple(float(v) for v in plan.incidences[sweep.incidence])
                self.points.setdefault(key, []).append(np.stack([theta, phi, raw_signal(result)]))
                self._publish(files=True)
            else:
                self._publish(files=False)

    @contextlib.contextmanager
    def running(self):
        """The run's block: the page says it finished, or stopped and why."""
        try:
            yield self
        except BaseException as e:
            self.finished(f"stopped: {type(e).__name__}: {e}" if str(e) else f"stopped: {type(e).__name__}")
            raise
        self.finished()

    def serve_until_interrupted(self, say=print) -> None:
        """After the run: the page stays up (its server) until Ctrl-C."""
        say(f"the live page stays at {self.url} until Ctrl-C")
        try:
            threading.Event().wait()
        except KeyboardInterrupt:
            pass
        finally:
            self.server.shutdown()
            self.server.server_close()

    def finished(self, state: str = "finished") -> None:
        with self._lock:
            self.run_state = state
            self._publish(files=False)

    def publish_status(self) -> None:
        with self._lock:
            self._publish(files=False)

    def _incidence(self, key: tuple) -> IncidenceBRTF:
        theta, phi, signal = np.concatenate(self.points[key], axis=1)
        return IncidenceBRTF(key[0], key[1], theta, phi, signal, np.zeros_like(signal))

    def status(self) -> dict:
        n = sum(a.shape[1] for sweeps in self.points.values() for a in sweeps)
        left = self._progress.seconds_left() if self._progress is not None else 0.0
        return {"state": self.run_state, "raw_file": self.raw_path, "sweeps_done": self.sweeps_done,
                "sweeps_planned": self.sweeps_planned,
                "points": n, "seconds_left": left, "plan": list(self.plan_lines), "warnings": list(self.warnings)}

    def _publish(self, files: bool) -> None:
        view = None
        if files:
            view = [ViewFile(f"live: {self.raw_path} (detector signal, not reduced)",
                             [incidence_json(self._incidence(key)) for key in self.points],
                             quantity="detector signal [counts / gain decade]")]
        self.state.publish(view, self.status())


__all__ = ["LiveRun", "sweep_angles_deg", "raw_signal"]
