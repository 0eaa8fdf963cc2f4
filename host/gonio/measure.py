"""A measurement from start to raw file (DESIGN.md 5), in named steps:

    Measurement(...)      the run checked against the rig before anything moves; the raw
                          file opened with the plan as known now; the executor
    .home_axes()          every axis enabled and homed
    .dark()               shutter closed, every gain stage at two detector positions
    .reference()          the holder emptied; the beam found, rastered, the lag calibrated
    .insert_sample()      the sample in, its front face toward the lamp
    .incidence(k)         the sample turned, the strategy's plans, the peak block
    .next_incidence()     with --theta-in auto: the next theta_in the interpolation needs
    .turn_sample()        the sample turned over: the next incidences are on its back face
    .closing_reference()  the holder emptied again: a second raster, the lamp check
    .finish()             the plan as executed, the shutter closed: a MeasureResult

measure() runs them in that order (with options.faces both, the front face's incidences,
the turn, then the back face's: the same axis angles, since the sample frame turns with
the sample); each step can be run alone on a connected device once
the ones it needs have run.  Every sweep is in the raw file as soon as it completes (an
interrupted run keeps what it measured), and the steps take what they need from what the
executor returned.  Only the calibration reads the flushed file back: it is the
reduction's calibrate(), which takes the run's attributes and every group, as the
reduction of the finished file will.
"""
from __future__ import annotations

import contextlib
import copy
import dataclasses
import json

import numpy as np

from . import __version__
from .driver.acquisition import max_sample_rate_hz, set_shutter
from .driver.axes import all_axes
from .driver.device import Device, DeviceError
from .driver.operator import Operator
from .brtf import FACES
from .execute import ExecutedSweep, Executor
from .execute.recovery import with_recovery
from .geometry import axes_for_incidence
from .od_names import ADC_FULL_SCALE, EMCY_ERROR_RESET, GAIN_SETTLING_TIME, GAIN_TIME_CONSTANT, GAIN_TRANSIMPEDANCE
from .reduce.dark import Dark, dark_from_sweeps
from .reduce.electronics import Electronics
from .reduce.pipeline import Calibration, calibrate, quick_look
from .reduce.reference import beam_center, beam_extent_deg
from .reduce.samples import SweepSamples, sweep_samples
from .scan import peak_block
from .scan.detector_space import Frame
from .scan.plan import Plan, PlanError, validate
from .scan.standard import (FINDER_HALF_WIDTH_DEG, dark_plan, lag_calibration_plan, reference_finder_plan,
                            reference_plan)
from .scan.retro_shadow import specular_clear
from .scan.strategy import (Incidence, Look, Strategy, first_stage_plan, retro_exclusion_of, scanned_sides,
                            side_look)
from .storage.raw import RawRun, RawWriter


# plan_status of a run that stopped before its end (storage/raw.py): gonio measure --resume continues it
INTERRUPTED = "interrupted"


@dataclasses.dataclass
class MeasureOptions:
    sample_name: str
    theta_in_deg: list[float]
    phi_in_deg: float = 0.0
    rate_hz: int = 2000          # the dark, reference-beam and lag plans' rate (a strategy has its own):
    notes: str = ""              # the beam is 0.5 deg wide, and Sigma needs it finely sampled
    closing_reference: bool = True
    lag_calibration: bool = True
    peak_block: bool = True      # re-measure a delta-like peak in one lamp state (scan/peak_block.py)
    faces: tuple[str, ...] = ("front",)   # the faces measured, in order, each at every theta_in
    # incidences chosen adaptively (scan/incidences.py): with a tolerance, theta_in_deg are
    # only the first ones; after them the run adds, one at a time, the theta_in where the
    # interpolation of tau_dh (rho_dh) between the measured ones is least certain, until
    # its estimated error is below the tolerance everywhere in [0, theta_max_deg] or the
    # run has max_incidences on its first face
    incidence_tolerance: float | None = None
    theta_max_deg: float = 80.0
    max_incidences: int = 12


def run_incidences(options: MeasureOptions) -> list[tuple[str, float]]:
    """(face, theta_in_deg) of each of the run's incidences, in the order measured: every
    theta_in on the first face, then every one on the next (one turn of the sample)."""
    return [(face, t) for face in options.faces for t in options.theta_in_deg]


@dataclasses.dataclass(frozen=True)
class MeasureResult:
    """What a finished run measured."""
    raw_path: str
    rig_time_s: float            # at the end of the run
    lost_by_sweep: dict          # sweep group ("incidence_00/sweep_0003") -> samples lost in sequence
                                 # gaps, only the sweeps that lost any, in the raw file's order
    plan: Plan                   # as executed: dark, reference and calibration sweeps included


def device_metadata(dev: Device) -> dict:
    ident = dev.identity
    return {
        "identity": dataclasses.asdict(ident) | {"dictionary_digest": ident.dictionary_digest.hex()},
        "eds_sha256": ident.dictionary_digest.hex(),
        "eds_version": ident.dictionary_version,
        "node_id": dev.node_id,
        "bus": dev.spec.uri,
        "rig": "simulated" if dev.spec.simulated else "hardware",
        "host_version": __version__,
        "scales": {n: [s.numerator, s.denominator] for n, s in dev.scales.items()},
        "electronics": {"transimpedance_v_a": [dev.read(*e) for e in GAIN_TRANSIMPEDANCE],
                        "time_constant_us": [dev.read(*e) for e in GAIN_TIME_CONSTANT],
                        "settling_time_us": [dev.read(*e) for e in GAIN_SETTLING_TIME],
                        "adc_full_scale_v": dev.read(*ADC_FULL_SCALE)},
    }


def checked_options(dev: Device, options: MeasureOptions, strategy: Strategy, say=print) -> MeasureOptions:
    """The options as the run uses them, checked before anything moves: a strategy that
    samples faster than the bus carries is refused (DeviceError), an incidence the sample
    axes cannot set raises; on a slow bus the calibration plans run at what it carries."""
    bus_max = max_sample_rate_hz(dev)
    asked = getattr(strategy, "rate_hz", None)
    if asked is not None and asked > bus_max:
        raise DeviceError(f"the {strategy.name} strategy samples at {asked} Hz, more than the bus carries "
                          f"({bus_max} Hz); choose --rate {bus_max} or less")
    if options.rate_hz > bus_max:
        say(f"calibration plans at {bus_max} samples/s (the bus carries no more; asked {options.rate_hz})")
        options = dataclasses.replace(options, rate_hz=bus_max)
    for t in options.theta_in_deg:
        axes_for_incidence(t, options.phi_in_deg)
    if options.incidence_tolerance is not None:      # every incidence the rule may choose is settable
        if not options.incidence_tolerance > 0 or options.max_incidences < len(options.theta_in_deg):
            raise ValueError(f"incidence tolerance {options.incidence_tolerance} must be > 0 and max incidences "
                             f"{options.max_incidences} at least the {len(options.theta_in_deg)} to start from")
        axes_for_incidence(options.theta_max_deg, options.phi_in_deg)
    faces = tuple(options.faces)
    if not faces or any(f not in FACES for f in faces) or len(set(faces)) != len(faces):
        raise ValueError(f"faces {list(faces)}: expected one or both of {', '.join(FACES)}, each once")
    return dataclasses.replace(options, faces=faces)


def run_metadata(dev: Device, options: MeasureOptions, strategy: Strategy) -> dict:
    """The raw file's root attributes when the run starts: the device's and the run's."""
    meta = device_metadata(dev) | {"sample_name": options.sample_name, "operator_notes": options.notes,
                                   "strategy": strategy.name, "theta_in_deg": options.theta_in_deg,
                                   "phi_in_deg": options.phi_in_deg, "rate_hz": options.rate_hz,
                                   "faces": list(options.faces),
                                   "incidence_faces": [face for face, _ in run_incidences(options)],
                                   # the hemispheres scanned and the shadow about the lamp
                                   # left out of them: the reduction reads both
                                   "sides": list(scanned_sides(strategy)),
                                   "retro_exclusion_deg": retro_exclusion_of(strategy),
                                   # the options whole, so that gonio measure --resume continues the same run
                                   "measure_options": dataclasses.asdict(options)}
    if isinstance(strategy, Replay):
        meta["replayed_plan"] = strategy.source
    return meta


# The reference raster covers the beam out to where the finder saw 1e-5 of its peak, and
# this much more; never less than the 1.5 deg that a 10-mm beam needs, never more than
# the finder saw (a beam wider than that is a misaligned source: said, not hidden).
RASTER_MARGIN_DEG = 0.3
RASTER_MIN_HALF_WIDTH_DEG = 1.5


def raster_half_width_deg(extent_deg: float, writer: RawWriter, say) -> float:
    finder_half = FINDER_HALF_WIDTH_DEG
    hw = max(RASTER_MIN_HALF_WIDTH_DEG, extent_deg + RASTER_MARGIN_DEG)
    if hw > finder_half:
        msg = (f"the beam reaches {extent_deg:.2f} deg from its centre, beyond the finder's +-{finder_half:g} deg: "
               f"the raster stops at +-{finder_half:g} deg and Sigma may miss part of the beam")
        writer.add_event({"warning": msg})
        say(f"  warning: {msg}")
        hw = finder_half
    return hw


def note_emergencies(dev: Device, writer: RawWriter, since: int, during: str, say=print,
                     sweeps: tuple = ()) -> int:
    """The controller's emergencies since index `since` that no sweep recorded (those of
    `sweeps`, (start, end) rig-time windows, are in their sweep's events already): each a
    raw-file event and, unless it is an error reset, a warning line; a fatal one raises
    DeviceError (check_faults).  Returns the index to go on from."""
    new = dev.check_faults(since)
    for e in new:
        if any(t0 <= e.timestamp <= t1 for t0, t1 in sweeps):
            continue
        writer.add_event({"emcy": e.describe(), "during": during, "rig_time_s": e.timestamp})
        if e.code != EMCY_ERROR_RESET:
            say(f"  warning: {e.describe()} during {during} at {e.timestamp:.3f} s of rig time")
    return since + len(new)


class ReportingExecutor(Executor):
    """The executor, telling the person at the rig of every sweep that lost samples on
    the way (sequence gaps in the stream: an adapter overrun, error frames, a full FIFO)
    -- a warning event in the raw file and a line in the output, as it happens -- and of
    the emergencies that came while it positioned the axes and set up the sweeps, which
    the sweeps' own records do not hold (a fatal one raises DeviceError)."""

    def __init__(self, device, writer, progress=None, say=print):
        super().__init__(device, writer, progress)
        self.say = say
        self.lost = {}          # raw-file group of the sweep -> samples lost

    def run(self, plan, group_of=lambda s: s.kind) -> list[ExecutedSweep]:
        with self.dev.listener.cond:
            first_emcy = len(self.dev.listener.emergencies)
        done = super().run(plan, group_of)
        windows = tuple(tuple(json.loads(e.record.attrs["rig_time_s"])) for e in done)
        note_emergencies(self.dev, self.writer, first_emcy, f"positioning and set-up ({plan.strategy or 'plan'})",
                         self.say, windows)
        for e in done:
            a = e.record.attrs
            lost, kept, missing = int(a["lost"]), int(a["kept"]), int(a["missing"])
            if lost <= 0:
                continue
            self.lost[e.name] = lost
            sweep = json.loads(a["sweep"])
            msg = (f"{e.name}: {lost} of {kept} samples lost in sequence gaps ({missing} missing in all; "
                   f"{sweep.get('tag') or sweep.get('kind')}, axis {a['axis']})")
            self.writer.add_event({"sweep_group": e.name, "warning": msg, "lost": lost, "rig_time_s":
                                   json.loads(a["rig_time_s"])[-1]})
            self.say(f"  warning: {msg}")
        return done


class Replay(Strategy):
    """A saved plan (gonio plan -o plan.json, Plan.load) run again: per incidence its
    measuring sweeps, in their order.  Its dark, reference and calibration sweeps, if it
    has any (a plan as executed), are left out: every run measures its own."""

    def __init__(self, plan: Plan, source: str = "plan"):
        self.plan, self.source = plan, source
        self.name = f"replay:{plan.strategy or 'plan'}"
        self.left_out = sum(1 for s in plan.sweeps if s.kind != "measure")

    def sweeps_of(self, k: int) -> list:
        return [s for s in self.plan.sweeps if s.kind == "measure" and s.incidence == k]

    def check(self, kinematics: dict, max_rate_hz: int) -> None:
        """Refuses, by sweep and by what is wrong, a plan this rig cannot run or whose
        sweeps do not stand the sample where their incidence says (PlanError)."""
        src, plan = self.source, self.plan
        if not plan.incidences:
            raise PlanError(f"{src}: lists no incidences")
        phis = sorted({float(p) for _, p in plan.incidences})
        if len(phis) > 1:
            raise PlanError(f"{src}: its incidences have phi_in {', '.join(f'{p:g}' for p in phis)} deg; "
                            f"a run measures one phi_in (split the plan)")
        turns = [axes_for_incidence(float(t), float(p)) for t, p in plan.incidences]
        for i, s in enumerate(plan.sweeps):
            if s.kind != "measure":
                continue
            if s.incidence is None or not 0 <= s.incidence < len(plan.incidences):
                raise PlanError(f"{src}: sweep {i} ({s.tag or s.kind}) belongs to incidence {s.incidence}; the plan "
                                f"has incidences 0..{len(plan.incidences) - 1}")
            rot, swivel = turns[s.incidence]
            for axis, want in ((1, rot), (2, swivel)):
                have = s.fixed.get(axis)
                if have is None or abs(have - want) > 1e-6:
                    raise PlanError(f"{src}: sweep {i} ({s.tag or s.kind}) stands axis {axis} at "
                                    f"{'nothing' if have is None else f'{have:g} deg'}, but its incidence "
                                    f"{s.incidence} (theta_in {plan.incidences[s.incidence][0]:g}, phi_in "
                                    f"{plan.incidences[s.incidence][1]:g} deg) needs {want:g} deg")
            if s.rate_hz > max_rate_hz:
                raise PlanError(f"{src}: sweep {i} ({s.tag or s.kind}) samples at {s.rate_hz} Hz, more than the bus "
                                f"carries ({max_rate_hz} Hz)")
        for k in range(len(plan.incidences)):
            if not self.sweeps_of(k):
                raise PlanError(f"{src}: incidence {k} has no measuring sweep")
        try:
            validate(plan, kinematics)   # every sweep, so that the numbers are the file's
        except PlanError as e:
            raise PlanError(f"{src}: {e}") from e

    def face_sweeps(self, k: int) -> list:
        """Incidence k of a run that measures the plan's incidences on each of its faces in
        turn: the sweeps of the plan's incidence k modulo their number, as incidence k."""
        return [dataclasses.replace(s, incidence=k) for s in self.sweeps_of(k % len(self.plan.incidences))]

    def plans(self, inc: Incidence):
        yield Plan(self.face_sweeps(inc.index), [(inc.theta_in_deg, inc.phi_in_deg)], self.plan.strategy,
                   self.plan.parameters)


def planned(strategy: Strategy, options: MeasureOptions) -> Plan:
    """The run's plan as known before it starts: a replayed plan whole, else each
    incidence's first stage (adaptive strategies refine from the data; a copy of the
    strategy is asked, so the run's own keeps no trace of it)."""
    incidences = [(t, options.phi_in_deg) for _, t in run_incidences(options)]
    if isinstance(strategy, Replay):
        return Plan([s for k in range(len(incidences)) for s in strategy.face_sweeps(k)], incidences,
                    strategy.plan.strategy, strategy.plan.parameters)
    return first_stage_plan(copy.deepcopy(strategy), incidences)


class _IncidenceSweeps:
    """One incidence's sweeps so far, in the order they ran (the raw file's), with their
    samples as the quick look takes them, each computed once."""

    def __init__(self, group: str, cal: Calibration):
        self.group, self.cal = group, cal
        self.sweeps: list[ExecutedSweep] = []
        self.samples: list[SweepSamples] = []

    def add(self, done: list[ExecutedSweep]) -> list[str]:
        """Adds sweeps just run; returns their names."""
        c = self.cal
        for e in done:
            self.sweeps.append(e)
            self.samples.append(sweep_samples(e.record, c.electronics, c.dark, c.scales, c.reference.r0_counts))
        return [e.name for e in done]

    def look(self) -> Look:
        return quick_look(self.samples, self.cal)

    def index(self, name: str) -> int:
        return [e.name for e in self.sweeps].index(name)


def _file_order(name: str) -> tuple:
    """Sorts a sweep's group name ("/incidence_00/sweep_0003") as the raw file lists them:
    dark, reference, calibration, the incidences; within a group by name."""
    group, sweep = name.strip("/").split("/")
    fixed = ("dark", "reference", "calibration")
    return (fixed.index(group) if group in fixed else len(fixed), group, sweep)


class Measurement:
    """One run between its steps (module docstring): the device, the raw file being
    written, the executor, the options, and what the steps found -- the dark sweeps,
    the beam, the calibration.  Leaving it (a context manager) closes the raw file,
    whatever happened."""

    def __init__(self, dev: Device, out_path, options: MeasureOptions, strategy: Strategy, progress=None,
                 say=print, operator: Operator | None = None, overwrite: bool = False,
                 writer: RawWriter | None = None):
        """writer: the raw file of an interrupted run, reopened (resume.py), else a new one."""
        self.dev, self.strategy, self.say = dev, strategy, say
        self.options = checked_options(dev, options, strategy, say)
        self.operator = operator or Operator(dev, say)
        if isinstance(strategy, Replay):   # the saved plan against this rig, before anything moves
            strategy.check({n: a.kinematics() for n, a in all_axes(dev).items()}, max_sample_rate_hz(dev))
        start_plan = planned(strategy, self.options)
        self.plan_parameters = start_plan.parameters      # the strategy's (sides among them), kept in the executed plan
        meta = run_metadata(dev, self.options, strategy)
        self.electronics = Electronics.from_metadata(meta["electronics"])
        self.scales = {n: float(s) for n, s in dev.scales.items()}
        self.raw_path = str(out_path)
        self.writer = writer or RawWriter(out_path, meta, overwrite=overwrite)   # overwrite: gonio measure --force
        try:
            # the plan as known now, so that an interrupted run has it; replaced by the plan
            # as executed at the end (plan_status says which the file holds)
            self.writer.set_attrs(None, plan=json.loads(start_plan.to_json()), plan_status="planned")
            self.ex = ReportingExecutor(dev, self.writer, progress, say)
            self.writer.set_attrs(None, kinematics={n: dataclasses.asdict(k) | {"increments_per_degree": str(
                k.increments_per_degree)} for n, k in self.ex.kinematics.items()})
        except BaseException:
            self.writer.close()
            raise
        self.dark_sweeps: list[ExecutedSweep] = []
        self.dark_level: Dark | None = None               # from the dark sweeps, once the reference needs it
        self.beam_deg: tuple[float, float] | None = None  # the beam's centre (azimuth, elevation)
        self.half_width_deg: float | None = None          # of the opening raster, which the closing repeats
        self.cal: Calibration | None = None
        self._superseded: list[str] = []                  # the reference group's `superseded`
        self.face: str | None = None                      # the sample's face toward the lamp; None: holder empty
        self.looks: dict[int, Look] = {}                  # incidence -> its quick look (adaptive incidences only)
        self.quick_values: dict[int, tuple] = {}          # incidence -> its quick (values, sigmas)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.writer.close()

    def home_axes(self) -> None:
        """Every axis enabled and homed, in turn; the emergencies that came meanwhile are
        noted (a fatal one raises DeviceError)."""
        with self.dev.listener.cond:
            first_emcy = len(self.dev.listener.emergencies)
        for n, a in self.ex.axes.items():
            def fault(e, attempt, n=n):
                self.writer.add_event({"homing": n, "transient": str(e), "attempt": attempt,
                                       "rig_time_s": self.dev.rig_time_s()})
            pos = with_recovery(self.dev, self.ex.axes, lambda a=a: (a.enable(), a.home())[1], fault)
            self.say(f"axis {n} ({a.name}) homed at {a.to_degrees(pos):.4f} deg")
            first_emcy = note_emergencies(self.dev, self.writer, first_emcy, f"enabling and homing axis {n}",
                                          self.say)

    def dark(self) -> list[ExecutedSweep]:
        """Shutter closed: a short sweep per gain stage at each of two detector positions
        (scan/standard.py dark_plan).  Returns the sweeps."""
        self.say("dark: shutter closed, 8 gain stages at 2 detector positions")
        self.dark_sweeps = self.ex.run(dark_plan(self.options.rate_hz))
        return self.dark_sweeps

    def reference(self) -> Calibration:
        """The holder emptied; the beam found (two crossing passes), a raster over it as
        wide as the finder saw it (checked, and run again while the beam moves in it), the
        amplifier lag measured through it (options.lag_calibration); then the calibration
        of all that (Sigma, R0, the detector offsets), stored with the run.  Needs the
        dark."""
        rate = self.options.rate_hz
        self.operator.remove_sample()
        self._holding(None)
        self.say("reference beam: finding it, then a raster over it")
        found = self.ex.run(reference_finder_plan(rate))
        self.dark_level = dark_from_sweeps([e.record for e in self.dark_sweeps])
        finder = [sweep_samples(e.record, self.electronics, self.dark_level, self.scales, None) for e in found]
        caz, cel, peak = beam_center(finder)
        half_width = raster_half_width_deg(beam_extent_deg(finder, caz, cel), self.writer, self.say)
        self.beam_deg, self.half_width_deg = (caz, cel), half_width
        self.say(f"beam found at azimuth {caz:.3f}, elevation {cel:.3f} deg, peak {peak:.3e} A; "
                 f"raster +-{half_width:.2f} deg")
        self._reference_raster(reference_plan(caz, cel, rate, half_width_deg=half_width), "reference")
        if self.options.lag_calibration:
            self.ex.run(lag_calibration_plan(caz, cel, rate_hz=rate))
        cal = self.cal = self._calibration()
        self.writer.set_attrs("reference", **{"summary": cal.summary()})
        self.say(f"reference: Sigma = {cal.reference.sigma_a_sr:.4e} A sr (+- "
                 f"{100 * cal.reference.sigma_rel_uncertainty:.3f} %), detector offsets az "
                 f"{cal.offsets.azimuth_deg:+.4f} el {cal.offsets.elevation_deg:+.4f} deg")
        for c in cal.lag_checks:
            self.say(f"  registration at {c.velocity_deg_s:g} deg/s: up-down {c.offset_raw_deg * 1e3:+.2f} mdeg "
                     f"raw, {c.offset_deg * 1e3:+.2f} mdeg compensated (stages {list(c.stages)})")
        return cal

    def insert_sample(self) -> None:
        """The sample into the holder, its front face toward the lamp."""
        self.operator.insert_sample(self.options.sample_name)
        self._holding("front")

    def turn_sample(self) -> None:
        """The sample in the holder turned over (a half turn about its own y axis): the
        incidences after it are on the other face, described in that face's frame.  An
        event in the raw file says when."""
        if self.face is None:
            raise DeviceError("the sample holder is empty: insert the sample before turning it over")
        self.operator.turn_sample(self.options.sample_name)
        self._holding("back" if self.face == "front" else "front")
        self.writer.add_event({"operator": "turn_sample", "face": self.face, "rig_time_s": self.dev.rig_time_s()})
        self.say(f"the sample's {self.face} face is toward the lamp")

    def _holding(self, face: str | None) -> None:
        """What the holder holds now: the face toward the lamp, None when empty; every
        sweep from now on records it (storage/raw.py)."""
        self.face = self.writer.face = face

    def incidence(self, k: int, stored: list | None = None) -> list[ExecutedSweep]:
        """Incidence k of options.theta_in_deg: the sample turned, the strategy's plans
        run, each after a quick look at what the ones before it measured, then the peak
        block (options.peak_block).  Needs the reference; returns the incidence's sweeps.
        stored: the sweeps an interrupted run measured of it (resume.py), in their order;
        the strategy's plans are asked for as before and their first sweeps taken from
        these instead of measured again (a strategy plans from what was measured, so it
        plans the same sweeps).  The group's `complete` attribute says it is done."""
        stored = list(stored or [])
        o = self.options
        face, theta = run_incidences(o)[k]
        if self.face != face:
            raise DeviceError(f"incidence {k} is on the sample's {face} face, but the holder "
                              f"{'is empty' if self.face is None else f'shows its {self.face} face'}: "
                              f"{'insert the sample' if self.face is None else 'turn the sample over'} first")
        rot, swivel = axes_for_incidence(theta, o.phi_in_deg)
        inc = Incidence(k, theta, o.phi_in_deg, rot, swivel)
        measured = _IncidenceSweeps(self.writer.incidence_group(k), self.cal)
        self.writer.set_attrs(measured.group, theta_in_deg=theta, phi_in_deg=o.phi_in_deg, rotation_deg=rot,
                              swivel_deg=swivel, face=face)
        self.say(f"incidence {k}: {face} face, theta_in {theta:g} deg, phi_in {o.phi_in_deg:g} deg "
                 f"(rotation {rot:g}, swivel {swivel:g})")
        gen = self.strategy.plans(inc)
        plan = next(gen)
        while plan is not None:
            reused, stored = stored[:len(plan.sweeps)], stored[len(plan.sweeps):]
            measured.add(reused)
            if len(reused) < len(plan.sweeps):
                rest = dataclasses.replace(plan, sweeps=plan.sweeps[len(reused):])
                measured.add(self.ex.run(rest, group_of=lambda s, g=measured.group: g))
            try:
                plan = gen.send(measured.look())
            except StopIteration:
                plan = None
        measured.add(stored)    # an interrupted peak block's sweeps: ordinary data, the block is measured again
        if o.peak_block:
            self._peak_block(inc, measured)
        if o.incidence_tolerance is not None:
            self.looks[k] = measured.look()
        self.writer.set_attrs(measured.group, complete=1)
        return measured.sweeps

    def quick_hemispherical(self, k: int) -> tuple[list[float], list[float]]:
        """tau_dh and/or rho_dh (the scanned sides) of incidence k and their sigmas, from its
        quick look integrated on the sphere (gonio.sphere): the values the choice of the next
        incidence needs, not the reduction's (no lamp drift, no peak-block selection)."""
        from . import sphere
        look = self.looks[k]
        theta, phi = sphere.angles_deg_from_unit_vectors(look.x_out)
        values, sigmas = [], []
        for side in scanned_sides(self.strategy):
            budget = sphere.hemisphere_integral(theta, phi, look.brtf, look.sigma, side).budget
            values.append(budget.value)
            sigmas.append(budget.sigma)
        return values, sigmas

    def next_incidence(self) -> float | None:
        """With options.incidence_tolerance, after the first face's last incidence so far:
        the theta_in where the interpolation between the measured incidences is least
        certain (scan/incidences.py), appended to the run's incidences on that face; None
        when the tolerance is met, the run has max_incidences, or it is not adaptive.  The
        choice, with the quick values it was made from, is an event in the raw file."""
        from .scan.incidences import interpolation_error, suggest_incidences
        o = self.options
        if o.incidence_tolerance is None:
            return None
        thetas = list(o.theta_in_deg)
        for k in range(len(thetas)):
            if k not in self.quick_values:
                self.quick_values[k] = self.quick_hemispherical(k)
        quick = [self.quick_values[k] for k in range(len(thetas))]
        values = np.array([v for v, _ in quick])
        sigmas = np.array([s for _, s in quick])
        nxt = suggest_incidences(thetas, values, sigmas, o.incidence_tolerance, o.theta_max_deg)
        grid = np.linspace(0.0, o.theta_max_deg, 161)
        worst = float(np.max(interpolation_error(thetas, values, sigmas, grid)))
        full = nxt is not None and len(thetas) >= o.max_incidences
        event = {"incidence_choice": {"theta_in_deg": thetas, "values": values.tolist(), "sigmas": sigmas.tolist(),
                                      "sides": list(scanned_sides(self.strategy)), "tolerance": o.incidence_tolerance,
                                      "worst_interpolation_error": worst,
                                      "next_theta_in_deg": None if full else nxt}}
        self.writer.add_event(event)
        if nxt is None:
            self.say(f"incidences: interpolation within {100 * worst:.2g} % up to {o.theta_max_deg:g} deg "
                     f"(tolerance {100 * o.incidence_tolerance:g} %) with {len(thetas)} incidences")
            return None
        if full:
            self.say(f"incidences: {len(thetas)}, the most allowed; the interpolation is still uncertain by up to "
                     f"{100 * worst:.2g} % (tolerance {100 * o.incidence_tolerance:g} %)")
            return None
        self.say(f"incidences: interpolation uncertain by up to {100 * worst:.2g} %: theta_in {nxt:g} deg added")
        self.options = dataclasses.replace(o, theta_in_deg=thetas + [nxt])
        self.writer.set_attrs(None, theta_in_deg=self.options.theta_in_deg,
                              incidence_faces=[face for face, _ in run_incidences(self.options)])
        return nxt

    def incidences_from(self, k: int) -> None:
        """Incidences k, k+1, ... of the run, the sample turned over between the faces;
        with adaptive incidences the list grows as the first face's last one is done."""
        while k < len(run_incidences(self.options)):
            face, _ = run_incidences(self.options)[k]
            if face != self.face:
                self.turn_sample()
            self.incidence(k)
            if face == self.options.faces[0] and k == len(self.options.theta_in_deg) - 1:
                self.next_incidence()
            k += 1

    @contextlib.contextmanager
    def stops_told(self):
        """A run that cannot go on (a DeviceError, a Ctrl-C) leaves its raw file saying so:
        an event with the cause, plan_status "interrupted"; the error's message then says
        what was kept and how to go on (gonio measure --resume)."""
        try:
            yield
        except (DeviceError, KeyboardInterrupt) as e:
            cause = str(e) if isinstance(e, DeviceError) else "interrupted by the operator (Ctrl-C)"
            kept = self.writer.sweep_count() if self.writer.f else 0
            try:
                self.writer.add_event({"stopped": cause, "rig_time_s": self.dev.rig_time_s(), "sweeps_kept": kept})
                self.writer.set_attrs(None, plan_status=INTERRUPTED)
            except Exception:   # a file that cannot be written to any more must not hide the cause
                pass
            if isinstance(e, DeviceError):
                e.args = (f"{cause}\nthe run stopped; its {kept} complete sweeps are kept in {self.raw_path}: "
                          f"continue it with gonio measure --resume {self.raw_path}",)
            raise

    def closing_reference(self) -> None:
        """The holder emptied again and the opening raster's beam rastered once more at
        0.2 deg: the lamp's change over the run (reduce/pipeline.py lamp_interpolation).
        Needs the reference."""
        self.operator.remove_sample()
        self._holding(None)
        caz, cel = self.beam_deg
        closing = reference_plan(caz, cel, self.options.rate_hz, half_width_deg=self.half_width_deg,
                                 spacing_deg=0.2)
        closing.sweeps = [dataclasses.replace(s, tag="closing:" + s.tag) for s in closing.sweeps]
        self._reference_raster(closing, "closing reference")

    def finish(self) -> MeasureResult:
        """The plan as executed into the file, the shutter closed; what the run measured."""
        o = self.options
        executed = Plan(self.ex.executed, [(t, o.phi_in_deg) for _, t in run_incidences(o)], self.strategy.name,
                        self.plan_parameters)
        self.writer.set_attrs(None, plan=json.loads(executed.to_json()), plan_status="executed",
                              rig_time_s=self.dev.rig_time_s())
        set_shutter(self.dev, False)
        rig_s, lost = self.dev.rig_time_s(), self.ex.lost
        self.say(f"done: {len(self.ex.executed)} sweeps, {rig_s:.1f} s of rig time"
                 + (f"; {sum(lost.values())} samples lost in {len(lost)} sweeps (events in the raw file)"
                    if lost else ""))
        return MeasureResult(self.raw_path, rig_s, {n.lstrip("/"): lost[n] for n in sorted(lost, key=_file_order)},
                             executed)

    def _calibration(self) -> Calibration:
        """The reduction's calibration of the file so far.  This one reads the flushed file:
        calibrate() takes the run's attributes and every group (the gain ratios from every
        stage switch, the superseded rasters), as the reduction of the finished file does."""
        self.writer.f.flush()
        with RawRun(self.writer.path) as run:  # a second reader of the flushed file
            return calibrate(run)

    def _reference_raster(self, plan: Plan, what: str) -> None:
        """The reference raster with its flank line before and after it (scan/standard.py),
        run again while the two passes disagree: an arc jump inside the raster moves the beam
        between its lines, and Sigma would then be the integral of two beams.  Superseded
        attempts stay in the file, listed in the reference group's `superseded` attribute,
        which the reduction reads."""
        for attempt in range(1, peak_block.MAX_ATTEMPTS + 1):
            done = self.ex.run(plan)
            r0 = float(np.mean(done[0].record["reference_raw"][()])) - self.dark_level.reference_offset_counts
            first, last = (sweep_samples(e.record, self.electronics, self.dark_level, self.scales, r0)
                           for e in (done[0], done[-1]))
            try:
                check = peak_block.check_sweeps(first, last, rel=peak_block.CHECK_REL_REFERENCE)
            except ValueError as e:
                self.writer.add_event({"warning": f"{what}: {e}; the raster is used unchecked"})
                return
            self.say(f"  {what} check line: {100 * check.change_rel:+.3f} %, {1e3 * check.shift_deg:+.2f} mdeg -> "
                     f"{'steady' if check.stable else 'the beam moved during the raster'}")
            if check.stable:
                return
            if attempt < peak_block.MAX_ATTEMPTS:   # run it again; the last attempt is used regardless
                self._superseded += [e.name for e in done]
                self.writer.set_attrs("reference", superseded=self._superseded)
        self.writer.add_event({"warning": f"{what}: the beam moved in each of {peak_block.MAX_ATTEMPTS} rasters; "
                                          f"the last one is used"})

    def _peak_block(self, inc: Incidence, measured: _IncidenceSweeps) -> None:
        """Each scanned side's delta-like peak, if it has one, measured again as one short
        block until its check line agrees with itself (scan/peak_block.py); the accepted
        block is recorded in the group's attribute peak_block.record_attr(side), which the
        reduction reads.  A specular peak that reaches into the detector's shadow is left to
        the reduction's estimate (scan/retro_shadow.py)."""
        radius = retro_exclusion_of(self.strategy)
        for side in scanned_sides(self.strategy):
            if side == peak_block.REFLECTION and not specular_clear(inc.theta_in_deg, radius):
                continue
            self._side_peak_block(inc, measured, Frame(inc, side, radius))

    def _side_peak_block(self, inc: Incidence, measured: _IncidenceSweeps, frame: Frame) -> None:
        look = side_look(measured.look(), frame)
        box = peak_block.find_peak_box(look, frame, peak_block.background_factor(frame.side))
        if box is None:
            return
        group = measured.group
        record = {"box": box.to_dict(), "attempts": []}
        for attempt in range(1, peak_block.MAX_ATTEMPTS + 1):
            pos = self.ex.positions_deg()
            plan = peak_block.block_plan(look, inc, box, attempt, start_deg=(pos[3], pos[4]),
                                         max_rate_hz=self.options.rate_hz, frame=frame)
            if plan is None:
                return
            names = measured.add(self.ex.run(plan, group_of=lambda s, g=group: g))
            look_now = measured.look()
            first, last = measured.index(names[0]), measured.index(names[-1])
            try:
                check = peak_block.check_block(look_now, first, last)
            except ValueError as e:
                # the check line has too few usable samples (saturated, settling): the block
                # cannot be verified; its sweeps stay as ordinary data beside the strategy's
                self.writer.add_event({"incidence": group, "warning": f"peak block {attempt}: {e}; not used"})
                return
            record["attempts"].append({"sweeps": names, "check": check.to_dict()})
            self.say(f"  {'' if frame.side == peak_block.TRANSMISSION else frame.side + ' '}"
                     f"peak block {attempt}: {len(names)} sweeps over u {box.u_deg[0]:+.2f}..{box.u_deg[1]:+.2f}, "
                     f"e {box.e_deg[0]:+.2f}..{box.e_deg[1]:+.2f} deg; check line {100 * check.change_rel:+.3f} %, "
                     f"{1e3 * check.shift_deg:+.2f} mdeg -> {'steady' if check.stable else 'the beam moved: again'}")
            if check.stable:
                break
        else:
            self.writer.add_event({"incidence": group, "warning": f"peak block: the beam moved in each of "
                                   f"{peak_block.MAX_ATTEMPTS} attempts; the last one is used"})
        record["accepted"] = record["attempts"][-1]["sweeps"]
        self.writer.set_attrs(group, **{peak_block.record_attr(frame.side): record})


def measure(dev: Device, out_path, options: MeasureOptions, strategy: Strategy, progress=None, say=print,
            operator: Operator | None = None, overwrite: bool = False) -> MeasureResult:
    """Runs a whole measurement on a connected device: its steps, in order.  An existing
    file at out_path is replaced only with overwrite (storage/raw.py RawWriter)."""
    with Measurement(dev, out_path, options, strategy, progress, say, operator, overwrite) as m:
        with m.stops_told():
            m.home_axes()
            m.dark()
            m.reference()
            m.insert_sample()
            m.incidences_from(0)
            if m.options.closing_reference:
                m.closing_reference()
            return m.finish()
