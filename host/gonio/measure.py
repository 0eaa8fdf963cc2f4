"""A measurement from start to raw file (DESIGN.md 5):

connect and check -> enable and home the axes -> dark (shutter closed, every stage,
two detector positions) -> reference beam with the holder empty (find, raster, lag
calibration) -> the sample in -> per incidence: turn the sample, run the strategy's
plans -> a closing reference (lamp check) -> done.  Every sweep is in the raw file as
soon as it completes; an interrupted run keeps what it measured.
"""
from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np

from . import __version__
from .driver.acquisition import max_sample_rate_hz, set_shutter
from .driver.axes import all_axes
from .driver.device import Device, DeviceError
from .execute import Executor
from .geometry import axes_for_incidence
from .reduce.dark import dark_from_sweeps
from .reduce.electronics import Electronics
from .reduce.pipeline import Calibration, quick_look
from .reduce.reference import beam_center, beam_extent_deg
from .reduce.samples import sweep_samples
from .scan import peak_block
from .scan.detector_space import Frame
from .scan.plan import Plan, PlanError, validate
from .scan.standard import (FINDER_HALF_WIDTH_DEG, dark_plan, lag_calibration_plan, reference_finder_plan,
                            reference_plan)
from .scan.strategy import Incidence, Strategy
from .storage.raw import RawRun, RawWriter


class Operator:
    """The person at the rig.  On a simulated rig the simulator's operator does the same
    (the host never imports the simulator: it uses what the bus offers): in-process the
    bus's rig.operator; behind `gonio-sim serve` (a socketcand URI) the endpoint's
    "< gonio_sim operator ... >" command, sent on a second connection of its own.  A real
    socketcand gateway refuses that command ("< error ... >", no frame on the CAN bus), and
    then, as on every other bus, a person is asked."""

    ENDPOINT_TIMEOUT_S = 5.0

    def __init__(self, device: Device, say=print, ask=input):
        rig = device.simulated_rig
        self.hands = getattr(rig, "operator", None) if rig is not None else None
        self.say, self.ask = say, ask
        kw = device.spec.kwargs
        self.endpoint = ((kw["host"], int(kw["port"])) if self.hands is None and kw.get("interface") == "socketcand"
                         else None)   # (host, port) while it may be a simulator's live endpoint
        self.served = False           # the endpoint has answered as a simulator's

    def _endpoint_hands(self, action: str) -> bool:
        """Asks a `gonio-sim serve` endpoint to do `action`; False when it is not one (a
        gateway next to a real rig), after which a person is asked."""
        if self.endpoint is None:
            return False
        import socket

        def reply(sock) -> str:
            buf = b""
            while b">" not in buf:
                chunk = sock.recv(256)
                if not chunk:
                    break
                buf += chunk
            return buf.decode("ascii", errors="replace").split(">", 1)[0].strip("< ")

        try:
            with socket.create_connection(self.endpoint, timeout=self.ENDPOINT_TIMEOUT_S) as sock:
                reply(sock)                                    # the greeting, "< hi >"
                sock.sendall(f"< gonio_sim operator {action} >".encode())
                words = reply(sock).split()
        except OSError as e:
            if self.served:   # it was the simulator a moment ago: the run cannot go on unseen
                raise DeviceError(f"the simulated rig at {self.endpoint[0]}:{self.endpoint[1]} did not answer "
                                  f"the operator's {action.replace('_', ' ')}: {e}") from e
            words = []
        if words[:2] == ["gonio_sim", "error"]:
            raise DeviceError(f"the simulated rig at {self.endpoint[0]}:{self.endpoint[1]} could not "
                              f"{action.replace('_', ' ')}: {' '.join(words[2:])}")
        if words[:2] != ["gonio_sim", "ok"]:
            if self.served:
                raise DeviceError(f"the simulated rig at {self.endpoint[0]}:{self.endpoint[1]} answered the "
                                  f"operator's {action.replace('_', ' ')} with {' '.join(words) or 'nothing'}")
            self.endpoint = None
            return False
        self.served = True
        return True

    def remove_sample(self) -> None:
        if self.hands is not None:
            self.hands.remove_sample()
            self.say("operator (simulated): sample holder emptied")
        elif self._endpoint_hands("remove_sample"):
            self.say(f"operator (simulated, at the live endpoint {self.endpoint[0]}:{self.endpoint[1]}): "
                     f"sample holder emptied")
        else:
            self.ask("Remove the sample (empty holder) and press Enter ")

    def insert_sample(self, name: str) -> None:
        if self.hands is not None:
            self.hands.insert_sample()
            self.say(f"operator (simulated): sample '{name}' inserted")
        elif self._endpoint_hands("insert_sample"):
            self.say(f"operator (simulated, at the live endpoint {self.endpoint[0]}:{self.endpoint[1]}): "
                     f"sample '{name}' inserted")
        else:
            self.ask(f"Insert the sample '{name}' and press Enter ")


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
        "electronics": {"transimpedance_v_a": [dev.read(0x2121, k) for k in range(1, 9)],
                        "time_constant_us": [dev.read(0x2122, k) for k in range(1, 9)],
                        "settling_time_us": [dev.read(0x2123, k) for k in range(1, 9)],
                        "adc_full_scale_v": dev.read(0x2124, 0)},
    }


def _calibrate_live(run: RawRun) -> Calibration:
    from .reduce.pipeline import calibrate
    return calibrate(run)


def _reference_raster(ex: Executor, writer: RawWriter, out_path, plan: Plan, scales: dict, say, what: str) -> None:
    """The reference raster with its flank line before and after it (scan/standard.py),
    run again while the two passes disagree: an arc jump inside the raster moves the beam
    between its lines, and Sigma would then be the integral of two beams.  Superseded
    attempts stay in the file, listed in the reference group's `superseded` attribute,
    which the reduction reads."""
    with RawRun(out_path) as run:
        superseded = list(json.loads(run.f["reference"].attrs.get("superseded", "[]")))
    for attempt in range(1, peak_block.MAX_ATTEMPTS + 1):
        names = ex.run(plan)
        with RawRun(out_path) as run:
            electronics = Electronics.from_metadata(run.attr("electronics"))
            dark = dark_from_sweeps(run.sweeps("dark"))
            by_name = {g.name: g for g in run.sweeps("reference")}
            r0 = float(np.mean(by_name[names[0]]["reference_raw"][()])) - dark.reference_offset_counts
            first, last = (sweep_samples(by_name[n], electronics, dark, scales, r0) for n in (names[0], names[-1]))
        try:
            check = peak_block.check_sweeps(first, last, rel=peak_block.CHECK_REL_REFERENCE)
        except ValueError as e:
            writer.add_event({"warning": f"{what}: {e}; the raster is used unchecked"})
            return
        say(f"  {what} check line: {100 * check.change_rel:+.3f} %, {1e3 * check.shift_deg:+.2f} mdeg -> "
            f"{'steady' if check.stable else 'the beam moved during the raster'}")
        if check.stable:
            return
        if attempt < peak_block.MAX_ATTEMPTS:   # run it again; the last attempt is used regardless
            superseded += names
            writer.set_attrs("reference", superseded=superseded)
    writer.add_event({"warning": f"{what}: the beam moved in each of {peak_block.MAX_ATTEMPTS} rasters; "
                                 f"the last one is used"})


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


def _measure_peak_block(ex: Executor, writer: RawWriter, out_path, cal: Calibration, group: str,
                        inc: Incidence, options: MeasureOptions, say) -> None:
    """The incidence's delta-like peak, if it has one, measured again as one short block
    until its check line agrees with itself (scan/peak_block.py); the accepted block is
    recorded in the group's `peak_block` attribute, which the reduction reads."""
    with RawRun(out_path) as run:
        look = quick_look(run, cal, group)
    box = peak_block.find_peak_box(look, Frame(inc))
    if box is None:
        return
    record = {"box": box.to_dict(), "attempts": []}
    for attempt in range(1, peak_block.MAX_ATTEMPTS + 1):
        pos = ex.positions_deg()
        plan = peak_block.block_plan(look, inc, box, attempt, start_deg=(pos[3], pos[4]),
                                     max_rate_hz=options.rate_hz)
        if plan is None:
            return
        names = ex.run(plan, group_of=lambda s, g=group: g)
        with RawRun(out_path) as run:
            look_now = quick_look(run, cal, group)
            order = [g.name for g in run.sweeps(group)]
        first, last = order.index(names[0]), order.index(names[-1])
        try:
            check = peak_block.check_block(look_now, first, last)
        except ValueError as e:
            # the check line has too few usable samples (saturated, settling): the block
            # cannot be verified; its sweeps stay as ordinary data beside the strategy's
            writer.add_event({"incidence": group, "warning": f"peak block {attempt}: {e}; not used"})
            return
        record["attempts"].append({"sweeps": names, "check": check.to_dict()})
        say(f"  peak block {attempt}: {len(names)} sweeps over u {box.u_deg[0]:+.2f}..{box.u_deg[1]:+.2f}, "
            f"e {box.e_deg[0]:+.2f}..{box.e_deg[1]:+.2f} deg; check line {100 * check.change_rel:+.3f} %, "
            f"{1e3 * check.shift_deg:+.2f} mdeg -> {'steady' if check.stable else 'the beam moved: again'}")
        if check.stable:
            break
    else:
        writer.add_event({"incidence": group, "warning": f"peak block: the beam moved in each of "
                          f"{peak_block.MAX_ATTEMPTS} attempts; the last one is used"})
    record["accepted"] = record["attempts"][-1]["sweeps"]
    writer.set_attrs(group, peak_block=record)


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
        if e.code != 0x0000:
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

    def run(self, plan, group_of=lambda s: s.kind):
        with self.dev.listener.cond:
            first_emcy = len(self.dev.listener.emergencies)
        names = super().run(plan, group_of)
        windows = tuple(tuple(json.loads(self.writer.f[n].attrs["rig_time_s"])) for n in names)
        note_emergencies(self.dev, self.writer, first_emcy, f"positioning and set-up ({plan.strategy or 'plan'})",
                         self.say, windows)
        for name in names:
            a = self.writer.f[name].attrs
            lost, kept, missing = int(a["lost"]), int(a["kept"]), int(a["missing"])
            if lost <= 0:
                continue
            self.lost[name] = lost
            sweep = json.loads(a["sweep"])
            msg = (f"{name}: {lost} of {kept} samples lost in sequence gaps ({missing} missing in all; "
                   f"{sweep.get('tag') or sweep.get('kind')}, axis {a['axis']})")
            self.writer.add_event({"sweep_group": name, "warning": msg, "lost": lost, "rig_time_s":
                                   json.loads(a["rig_time_s"])[-1]})
            self.say(f"  warning: {msg}")
        return names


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

    def plans(self, inc: Incidence):
        yield Plan(self.sweeps_of(inc.index), [(inc.theta_in_deg, inc.phi_in_deg)], self.plan.strategy,
                   self.plan.parameters)


def planned(strategy: Strategy, options: MeasureOptions) -> Plan:
    """The run's plan as known before it starts: a replayed plan whole, else each
    incidence's first stage (adaptive strategies refine from the data; a copy of the
    strategy is asked, so the run's own keeps no trace of it)."""
    incidences = [(t, options.phi_in_deg) for t in options.theta_in_deg]
    if isinstance(strategy, Replay):
        return Plan([s for s in strategy.plan.sweeps if s.kind == "measure"], incidences, strategy.plan.strategy,
                    strategy.plan.parameters)
    probe, sweeps, params = copy.deepcopy(strategy), [], {}
    for k, (t, p) in enumerate(incidences):
        rot, swivel = axes_for_incidence(t, p)
        first = next(probe.plans(Incidence(k, t, p, rot, swivel)))
        sweeps += first.sweeps
        params = first.parameters
    return Plan(sweeps, incidences, strategy.name, params)


def measure(dev: Device, out_path, options: MeasureOptions, strategy: Strategy, progress=None, say=print,
            operator: Operator | None = None) -> str:
    """Runs a whole measurement on a connected device; returns the raw file's path."""
    bus_max = max_sample_rate_hz(dev)
    asked = getattr(strategy, "rate_hz", None)
    if asked is not None and asked > bus_max:
        raise DeviceError(f"the {strategy.name} strategy samples at {asked} Hz, more than the bus carries "
                          f"({bus_max} Hz); choose --rate {bus_max} or less")
    if options.rate_hz > bus_max:   # a slow bus: the calibration plans at what it carries
        say(f"calibration plans at {bus_max} samples/s (the bus carries no more; asked {options.rate_hz})")
        options = dataclasses.replace(options, rate_hz=bus_max)
    for t in options.theta_in_deg:
        axes_for_incidence(t, options.phi_in_deg)  # bad incidences fail before anything moves
    operator = operator or Operator(dev, say)
    axes = all_axes(dev)
    if isinstance(strategy, Replay):   # the saved plan against this rig, before anything moves
        strategy.check({n: a.kinematics() for n, a in axes.items()}, max_sample_rate_hz(dev))
    start_plan = planned(strategy, options)
    meta = device_metadata(dev) | {"sample_name": options.sample_name, "operator_notes": options.notes,
                                   "strategy": strategy.name, "theta_in_deg": options.theta_in_deg,
                                   "phi_in_deg": options.phi_in_deg, "rate_hz": options.rate_hz}
    if isinstance(strategy, Replay):
        meta["replayed_plan"] = strategy.source
    writer = RawWriter(out_path, meta)
    try:
        # the plan as known now, so that an interrupted run has it; replaced by the plan
        # as executed at the end (plan_status says which the file holds)
        writer.set_attrs(None, plan=json.loads(start_plan.to_json()), plan_status="planned")
        ex = ReportingExecutor(dev, writer, progress, say)
        writer.set_attrs(None, kinematics={n: dataclasses.asdict(k) | {"increments_per_degree": str(
            k.increments_per_degree)} for n, k in ex.kinematics.items()})
        with dev.listener.cond:
            first_emcy = len(dev.listener.emergencies)
        for n, a in axes.items():
            a.enable()
            say(f"axis {n} ({a.name}) homed at {a.to_degrees(a.home()):.4f} deg")
            first_emcy = note_emergencies(dev, writer, first_emcy, f"enabling and homing axis {n}", say)

        say("dark: shutter closed, 8 gain stages at 2 detector positions")
        ex.run(dark_plan(options.rate_hz))

        operator.remove_sample()
        say("reference beam: finding it, then a raster over it")
        ex.run(reference_finder_plan(options.rate_hz))
        writer.f.flush()
        with RawRun(out_path) as run:  # a second reader of the flushed file
            electronics = Electronics.from_metadata(run.attr("electronics"))
            scales = {n: float(s) for n, s in dev.scales.items()}
            dark = dark_from_sweeps(run.sweeps("dark"))
            finder = [sweep_samples(g, electronics, dark, scales, None) for g in run.sweeps("reference")]
        caz, cel, peak = beam_center(finder)
        half_width = raster_half_width_deg(beam_extent_deg(finder, caz, cel), writer, say)
        say(f"beam found at azimuth {caz:.3f}, elevation {cel:.3f} deg, peak {peak:.3e} A; "
            f"raster +-{half_width:.2f} deg")
        _reference_raster(ex, writer, out_path, reference_plan(caz, cel, options.rate_hz, half_width_deg=half_width),
                          scales, say, "reference")
        if options.lag_calibration:
            ex.run(lag_calibration_plan(caz, cel, rate_hz=options.rate_hz))
        with RawRun(out_path) as run:
            cal = _calibrate_live(run)
        writer.set_attrs("reference", **{"summary": cal.summary()})
        say(f"reference: Sigma = {cal.reference.sigma_a_sr:.4e} A sr (+- {100 * cal.reference.sigma_rel_uncertainty:.3f} %),"
            f" detector offsets az {cal.offsets.azimuth_deg:+.4f} el {cal.offsets.elevation_deg:+.4f} deg")
        for c in cal.lag_checks:
            say(f"  registration at {c.velocity_deg_s:g} deg/s: up-down {c.offset_raw_deg * 1e3:+.2f} mdeg raw, "
                f"{c.offset_deg * 1e3:+.2f} mdeg compensated (stages {list(c.stages)})")

        operator.insert_sample(options.sample_name)
        for k, theta in enumerate(options.theta_in_deg):
            rot, swivel = axes_for_incidence(theta, options.phi_in_deg)
            inc = Incidence(k, theta, options.phi_in_deg, rot, swivel)
            group = writer.incidence_group(k)
            writer.set_attrs(group, theta_in_deg=theta, phi_in_deg=options.phi_in_deg, rotation_deg=rot,
                             swivel_deg=swivel)
            say(f"incidence {k}: theta_in {theta:g} deg, phi_in {options.phi_in_deg:g} deg "
                f"(rotation {rot:g}, swivel {swivel:g})")
            gen = strategy.plans(inc)
            plan = next(gen)
            while plan is not None:
                ex.run(plan, group_of=lambda s, g=group: g)
                with RawRun(out_path) as run:
                    look = quick_look(run, cal, group)
                try:
                    plan = gen.send(look)
                except StopIteration:
                    plan = None
            if options.peak_block:
                _measure_peak_block(ex, writer, out_path, cal, group, inc, options, say)

        if options.closing_reference:
            operator.remove_sample()
            closing = reference_plan(caz, cel, options.rate_hz, half_width_deg=half_width, spacing_deg=0.2)
            closing.sweeps = [dataclasses.replace(s, tag="closing:" + s.tag) for s in closing.sweeps]
            _reference_raster(ex, writer, out_path, closing, scales, say, "closing reference")
        executed = Plan(ex.executed, [(t, options.phi_in_deg) for t in options.theta_in_deg], strategy.name)
        writer.set_attrs(None, plan=json.loads(executed.to_json()), plan_status="executed",
                         rig_time_s=dev.rig_time_s())
        set_shutter(dev, False)
        say(f"done: {len(ex.executed)} sweeps, {dev.rig_time_s():.1f} s of rig time"
            + (f"; {sum(ex.lost.values())} samples lost in {len(ex.lost)} sweeps (events in the raw file)"
               if ex.lost else ""))
    finally:
        writer.close()
    return str(out_path)
