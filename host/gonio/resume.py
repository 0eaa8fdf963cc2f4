"""gonio measure --resume run.h5: an interrupted run continued from its last complete sweep.

Every sweep in the raw file is complete (a sweep is stored only once it has ended), so
the run goes on from the file as it is; nothing in it is touched.  Its steps:

    the run's options and strategy    from the file (measure_options, plan parameters)
    the axes homed again              an interruption may have lost their position
    dark, reference                   reused: the dark is the amplifier's offsets, which
                                      homing does not change; Sigma is the beam's
                                      integral, whose intensity changes the reference
                                      detector follows anyway (R(t)/R0) -- but its shape
                                      is checked: one raster line measured again and
                                      compared with the opening raster's; a beam that
                                      moved is said (event, warning), and the closing
                                      reference then measures the lamp's change
    the incidences                    the complete ones (attribute `complete`) kept; the
                                      first incomplete one continued: its strategy asked
                                      for its plans as before, and their sweeps taken
                                      from the file as far as it has them
    closing reference, finish         as in an uninterrupted run; the plan as executed
                                      lists the sweeps of both sessions

A run that stopped before its calibration was complete has nothing to continue from
(without Sigma no incidence can be reduced): the message says to start it again.
"""
from __future__ import annotations

import inspect
import json

from .driver.device import Device
from .execute import ExecutedSweep
from .measure import (INTERRUPTED, Measurement, MeasureOptions, MeasureResult, Replay, raster_half_width_deg,
                      run_incidences)
from .reduce.dark import dark_from_sweeps
from .reduce.reference import beam_center, beam_extent_deg
from .reduce.samples import sweep_samples
from .scan import peak_block
from .scan.plan import Plan, Sweep
from .scan.standard import dark_plan, reference_finder_plan, reference_plan
from .storage.raw import RawFileError, RawWriter

RESUME_CHECK_GROUP = "resume_check"   # the raster line measured again; no reader takes it as reference


class ResumeError(ValueError):
    """A raw file that cannot be continued, and why."""


def options_of(writer: RawWriter) -> MeasureOptions:
    a = writer.f.attrs
    if "measure_options" not in a:
        raise ResumeError(f"{writer.path} has no measure_options attribute (written by an older gonio): it cannot "
                          f"be resumed; measure it again")
    d = json.loads(a["measure_options"])
    d["faces"] = tuple(d["faces"])
    return MeasureOptions(**d)


def strategy_of(writer: RawWriter):
    """The run's strategy as it was made: a replayed plan whole, else the strategy by
    name with the parameters its plan recorded."""
    from .scan.strategies import _STRATEGIES
    name, plan = str(writer.f.attrs["strategy"]), Plan.from_json(writer.f.attrs["plan"])
    if name.startswith("replay:"):
        return Replay(plan, str(writer.f.attrs.get("replayed_plan", "plan")))
    if name not in _STRATEGIES:
        raise ResumeError(f"{writer.path}: strategy {name!r} is not one this gonio knows")
    cls = _STRATEGIES[name]
    known = inspect.signature(cls).parameters
    return cls(**{k: v for k, v in plan.parameters.items() if k in known})


def check_resumable(writer: RawWriter, options: MeasureOptions) -> None:
    status = str(writer.f.attrs.get("plan_status", ""))
    if status == "executed":
        raise ResumeError(f"{writer.path} is a finished run (plan_status executed): nothing to resume")
    if status not in (INTERRUPTED, "planned"):    # "planned": the host died before it could say so
        raise ResumeError(f"{writer.path}: plan_status {status!r}; expected {INTERRUPTED} or planned")
    if options.incidence_tolerance is not None:
        raise ResumeError(f"{writer.path} chose its incidences as it went (--theta-in auto); such a run cannot be "
                          f"resumed yet: measure it again")
    f = writer.f
    n_dark = len(dark_plan(options.rate_hz).sweeps)
    if len(f.get("dark", {})) < n_dark or "reference" not in f or "summary" not in f["reference"].attrs:
        raise ResumeError(f"{writer.path} stopped before its dark and reference beam were complete: there is "
                          f"nothing to continue from; start the run again (a new file)")


def check_device(dev: Device, writer: RawWriter) -> None:
    have, want = dev.identity.dictionary_digest.hex(), str(writer.f.attrs.get("eds_sha256"))
    if have != want:
        raise ResumeError(f"{writer.path} was measured with a controller whose dictionary is sha256 {want[:12]}; "
                          f"this one's is {have[:12]}: resume on the same rig")


def stored(writer: RawWriter, group: str) -> list[ExecutedSweep]:
    """The sweeps of a group as an ExecutedSweep list (the file's groups read like records)."""
    g = writer.f.get(group)
    if g is None:
        return []
    return [ExecutedSweep(group, Sweep.from_dict(json.loads(g[k].attrs["sweep"])), None, g[k])
            for k in sorted(g) if k.startswith("sweep_")]


def _restore_calibration(m: Measurement) -> None:
    """What the steps dark() and reference() left in a Measurement, from the file."""
    w = m.writer
    m.dark_sweeps = stored(w, "dark")
    m.dark_level = dark_from_sweeps([e.record for e in m.dark_sweeps])
    n_finder = len(reference_finder_plan(m.options.rate_hz).sweeps)
    finder = [sweep_samples(e.record, m.electronics, m.dark_level, m.scales, None)
              for e in stored(w, "reference")[:n_finder]]
    caz, cel, _ = beam_center(finder)
    m.beam_deg = (caz, cel)
    m.half_width_deg = raster_half_width_deg(beam_extent_deg(finder, caz, cel), _Silent(), lambda *a: None)
    m._superseded = json.loads(w.f["reference"].attrs.get("superseded", "[]"))
    m.cal = m._calibration()


class _Silent:
    """A writer that records nothing (the half width is recomputed, its warning was recorded then)."""

    def add_event(self, event):
        pass


def _check_beam(m: Measurement) -> dict:
    """The opening raster's first line measured again with the holder empty; compared
    with the stored one (peak_block.check_sweeps).  Returns the check as recorded."""
    caz, cel = m.beam_deg
    line = reference_plan(caz, cel, m.options.rate_hz, half_width_deg=m.half_width_deg).sweeps[0]
    tag = line.tag
    first = next(e for e in stored(m.writer, "reference")
                 if e.sweep.tag == tag and e.name not in set(m._superseded))
    m.operator.remove_sample()
    m._holding(None)
    (again,) = m.ex.run(Plan([line], [], "resume check"), group_of=lambda s: RESUME_CHECK_GROUP)
    r0 = m.cal.reference.r0_counts
    a, b = (sweep_samples(e.record, m.electronics, m.dark_level, m.scales, r0) for e in (first, again))
    try:
        check = peak_block.check_sweeps(a, b, rel=peak_block.CHECK_REL_REFERENCE)
    except ValueError as e:
        return {"resume_check": f"the beam could not be compared: {e}"}
    record = {"resume_check": "steady" if check.stable else "the beam changed while the run was interrupted",
              "change_rel": check.change_rel, "shift_deg": check.shift_deg, "sweep_group": again.name}
    m.say(f"  beam check after the interruption: {100 * check.change_rel:+.3f} %, {1e3 * check.shift_deg:+.2f} mdeg"
          f" -> {'steady: the reference is reused' if check.stable else 'the beam changed'}")
    if not check.stable:
        record["warning"] = ("the beam changed while the run was interrupted: the incidences after it are "
                             "referred to the opening raster; the closing reference measures the change")
        m.say(f"  warning: {record['warning']}")
    return record


def _first_incomplete(writer: RawWriter, options: MeasureOptions) -> int:
    n = len(run_incidences(options))
    for k in range(n):
        g = writer.f.get(writer.incidence_group(k))
        if g is None or not g.attrs.get("complete", 0):
            return k
    return n


def resume(dev: Device, path, progress=None, say=print, operator=None) -> MeasureResult:
    """Continues the interrupted run in `path` on a connected device (module docstring)."""
    try:
        writer = RawWriter.reopened(path)
    except OSError as e:
        raise ResumeError(f"{path} cannot be opened to continue it: {e}") from e
    except RawFileError as e:
        raise ResumeError(str(e)) from e
    try:
        options = options_of(writer)
        check_resumable(writer, options)
        check_device(dev, writer)
        strategy = strategy_of(writer)
        before = [Sweep.from_dict(json.loads(writer.f[g][k].attrs["sweep"]))
                  for g, k in _file_sweeps(writer)]
        m = Measurement(dev, path, options, strategy, progress, say, operator, writer=writer)
    except BaseException:
        writer.close()
        raise
    with m:
        with m.stops_told():
            k = _first_incomplete(writer, options)
            writer.add_event({"resumed": f"from incidence {k}, after {len(before)} stored sweeps",
                              "rig_time_s": dev.rig_time_s()})
            say(f"resuming {path}: {len(before)} sweeps kept; incidence {k} of {len(run_incidences(options))} next")
            m.home_axes()
            _restore_calibration(m)
            writer.add_event(_check_beam(m))
            if k < len(run_incidences(options)):
                face = run_incidences(options)[k][0]
                m.insert_sample()
                if face != m.face:
                    m.turn_sample()
                m.incidence(k, stored=stored(writer, writer.incidence_group(k)))
                m.incidences_from(k + 1)
            if options.closing_reference:
                closing = [e.name for e in stored(writer, "reference") if e.sweep.tag.startswith("closing:")]
                if closing:   # an interrupted closing raster is measured again whole
                    m._superseded += closing
                    writer.set_attrs("reference", superseded=m._superseded)
                m.closing_reference()
            m.ex.executed[:0] = before
            return m.finish()


def _file_sweeps(writer: RawWriter) -> list[tuple[str, str]]:
    """(group, sweep) of every sweep in the file, dark, reference, calibration, then the incidences."""
    f = writer.f
    groups = [g for g in ("dark", "reference", "calibration") if g in f] + sorted(
        g for g in f if g.startswith("incidence_"))
    return [(g, k) for g in groups for k in sorted(f[g]) if k.startswith("sweep_")]

