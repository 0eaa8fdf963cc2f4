"""The executor: runs the sweeps of a plan on the device, one by one, storing each in
the raw file as soon as it completes, with a progress bar whose ETA is the plan's
rig-time cost.  It never plans: strategies hand it plans (gonio.scan).  It returns
what it measured, so that the procedure need not read the file back."""
from __future__ import annotations

import dataclasses
import time

from ..driver.acquisition import SweepResult, run_sweep, set_gain, set_shutter
from ..driver.axes import all_axes, map_controlword_rpdo, move_together
from ..driver.device import Device, DeviceError
from .recovery import SWEEP_ATTEMPTS, with_recovery
from ..driver.kinematics import run_up_increments
from ..od_names import AXIS_PROFILE_ACCELERATION
from ..scan.plan import Plan, Sweep, estimate_cost, validate
from ..storage.raw import RawWriter, SweepRecord


@dataclasses.dataclass(frozen=True)
class ExecutedSweep:
    """One sweep as run: the raw-file group it went into (dark, reference, calibration,
    incidence_KK), the sweep as planned, what the device returned, and the sweep group
    as stored, which the readers of reduce/ take as they take the file's."""
    group: str
    sweep: Sweep
    result: SweepResult
    record: SweepRecord

    @property
    def name(self) -> str:
        """Its path in the raw file, e.g. /incidence_00/sweep_0003."""
        return self.record.name


class Executor:
    def __init__(self, device: Device, writer: RawWriter, progress=None):
        self.dev, self.writer = device, writer
        self.axes = all_axes(device)
        self.kinematics = {n: a.kinematics() for n, a in self.axes.items()}
        self._acceleration = {n: a.read(AXIS_PROFILE_ACCELERATION) for n, a in self.axes.items()}
        self._rpdo = map_controlword_rpdo(device)
        self.progress = progress   # a rich Progress (or None for silence)
        self.executed: list[Sweep] = []
        self._gain = "unset"
        self._shutter = None
        self.retried_sweeps = 0   # sweeps done again after a transient fault

    def positions_deg(self) -> dict[int, float]:
        return {n: a.position_deg() for n, a in self.axes.items()}

    def _prepare(self, s: Sweep, start: int, end: int, velocity: int) -> None:
        """Shutter, gain, and every axis where the sweep begins: the standing axes at
        their angles and the swept one at the firmware's run-up point, all moving at
        once (the firmware's own run-up then has nothing left to do)."""
        if self._shutter != s.shutter_open:
            set_shutter(self.dev, s.shutter_open)
            self._shutter = s.shutter_open
        if self._gain != s.gain_stage:
            set_gain(self.dev, s.gain_stage)
            self._gain = s.gain_stage
        targets = {self.axes[axis]: self.axes[axis].to_increments(deg) for axis, deg in s.fixed_deg}
        direction = 1 if end > start else -1
        targets[self.axes[s.axis]] = start - direction * run_up_increments(velocity, self._acceleration[s.axis])
        move_together(targets, rpdo_cob=self._rpdo)

    def _measured(self, i: int, s: Sweep, start: int, end: int, velocity: int) -> SweepResult:
        """Sweep i prepared and run.  After a transient fault (answers, reports or
        heartbeats lost on the way) the device is waited for, and the sweep done again
        from its start, up to SWEEP_ATTEMPTS times (recovery.with_recovery): what it had
        streamed is incomplete and is not stored, the sweeps stored before it are
        untouched.  Every fault is an event in the raw file; one that cannot be survived
        raises."""
        told = []

        def step():
            self._prepare(s, start, end, velocity)
            return run_sweep(self.dev, s.axis, start, end, velocity, s.rate_hz)

        def fault(e, attempt):
            last = attempt == SWEEP_ATTEMPTS
            self.writer.add_event({"sweep": i, "error" if last else "transient": str(e), "attempt": attempt,
                                   "rig_time_s": self.dev.rig_time_s()})
            told.append(e)
            if not last:
                self.retried_sweeps += 1
                self._gain, self._shutter = "unset", None     # set again: the device's state is not known
        try:
            return with_recovery(self.dev, self.axes, step, fault, SWEEP_ATTEMPTS)
        except DeviceError as e:
            if not told or e is not told[-1]:   # a fault the recovery itself met, or one not transient
                self.writer.add_event({"sweep": i, "error": str(e), "rig_time_s": self.dev.rig_time_s()})
            raise

    def run(self, plan: Plan, group_of=lambda s: s.kind) -> list[ExecutedSweep]:
        """Runs every sweep, each into the raw-file group group_of(sweep); returns them as
        executed, in order."""
        validate(plan, self.kinematics)
        cost = estimate_cost(plan, self.kinematics, self.positions_deg())
        task = None
        if self.progress is not None:
            task = self.progress.add_task(f"{plan.strategy or 'plan'}: {len(plan.sweeps)} sweeps",
                                          total=max(cost.total_s, 1e-9))
        done = []
        for i, s in enumerate(plan.sweeps):
            a = self.axes[s.axis]
            start, end = a.to_increments(s.start_deg), a.to_increments(s.end_deg)
            velocity = max(1, round(s.velocity_deg_s * float(a.scale)))
            t0 = time.monotonic()
            result = self._measured(i, s, start, end, velocity)
            group = group_of(s)
            done.append(ExecutedSweep(group, s, result, self.writer.add_sweep(group, s.to_dict(), result)))
            for e in result.emergencies:
                self.writer.add_event({"sweep": i, "emcy": e.describe(), "rig_time_s": e.timestamp})
            if result.missing:
                self.writer.add_event({"sweep": i, "warning": f"{result.missing} samples of {result.kept} missing"})
            self.executed.append(s)
            sweep_done = getattr(self.progress, "sweep_done", None)
            if sweep_done is not None:    # the live viewer (gonio measure --view, view/live.py) sees every sweep
                sweep_done(self, plan, s, result)
            if task is not None:
                self.progress.update(task, advance=cost.per_sweep_s[i],
                                     description=f"{plan.strategy or 'plan'}: sweep {i + 1}/{len(plan.sweeps)} "
                                                 f"({time.monotonic() - t0:.2f} s wall)")
        return done
