"""The raw HDF5 file of a measurement (docs/formats.md, format gonio-raw/2).

    /                       attrs: format, sample_name, operator_notes, created, rig, bus,
                            identity (JSON), eds_sha256, eds_version, node_id, scales (JSON),
                            kinematics (JSON), strategy, plan (JSON), plan_status,
                            replayed_plan (the plan file, for gonio measure --plan),
                            faces (JSON: the faces measured, in order), incidence_faces
                            (JSON: the face of each of the plan's incidences)
    /dark/sweep_NNNN        shutter closed, one gain stage per sweep
    /reference/sweep_NNNN   the empty holder: the beam itself
    /calibration/...        calibration sweeps (bidirectional passes through the beam)
    /incidence_KK           attrs: theta_in_deg, phi_in_deg, rotation_deg, swivel_deg, face
    /incidence_KK/sweep_NNNN
    /events                 attrs: JSON list of emergencies and warnings, in order

Each sweep group holds the decoded samples as datasets -- seq (u1), time_us (i8),
detector_raw, reference_raw, position (i4; the swept axis's latched increments),
gain_stage (u1), flags (u1: gain-and-flags byte of the stream) -- and as attributes the
sweep as planned (JSON), the command in increments, the rate and conversion period,
the positions of all axes before it, the counts kept/decoded/missing, the rig time, and
`face`, the sample's face toward the lamp, on the sweeps measured with the sample in the
holder (not on the dark's or the empty holder's).  An incidence's face is "front" or
"back" (gonio.brtf: the back face's frame is the front frame turned 180 deg about y, so
the same axis angles describe either face in its own frame).

gonio-raw/1 files, from before the sample could be turned over, are read as what they
are: every incidence on the front face (RawRun.face).
The file is flushed after every sweep, so an interrupted run keeps what was measured.
`plan` is written when the run starts, as planned (plan_status "planned": a replayed plan
whole, else each incidence's first stage), and replaced by the plan as executed -- dark,
reference and calibration sweeps included -- when it ends (plan_status "executed").  A run
that stops (a fault it cannot survive, a Ctrl-C) sets plan_status "interrupted" and adds a
"stopped" event; `gonio measure --resume` (gonio.resume) reopens such a file, keeps every
sweep in it, and needs the root attribute measure_options (JSON: the run's options) and
each incidence's `complete` attribute (1 once its sweeps and peak block are done); its
beam check after the interruption is in /resume_check, which no reduction reads.
"""
from __future__ import annotations

import dataclasses
import datetime
import json
from pathlib import Path

import h5py
import numpy as np

from .hdf5_open import open_hdf5

FORMAT = "gonio-raw/2"
FORMATS_READ = ("gonio-raw/1", FORMAT)
FACES = ("front", "back")
GROUPS = {"dark": "dark", "reference": "reference", "calibration": "calibration"}


class RawFileError(ValueError):
    """A file that is not a gonio raw file, or not the version this code reads."""


@dataclasses.dataclass(frozen=True)
class SweepRecord:
    """One sweep group as the writer stored it: its name in the file, its datasets and
    its attributes, the values the file holds.  It reads like the file's group
    (record["detector_raw"][()], record.attrs["axis"]), so the readers of a sweep
    (reduce.samples.sweep_samples, reduce.dark.dark_from_sweeps) take either, and a run
    reads what it has just measured from memory."""
    name: str
    datasets: dict
    attrs: dict

    def __getitem__(self, dataset: str) -> np.ndarray:
        return self.datasets[dataset]


class RawWriter:
    """The raw file of a run, written in place as it grows (an interrupted run keeps what
    it measured); an existing file is replaced only with overwrite (gonio measure
    --force), never opened over otherwise -- h5py's mode "w-" refuses it at the opening
    itself, so a file that appeared since the command checked its output is safe too."""

    def __init__(self, path, metadata: dict, overwrite: bool = False):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.f = h5py.File(self.path, "w" if overwrite else "w-")
        except FileExistsError as e:
            raise FileExistsError(f"{self.path} exists; give another name, or --force to replace it (nothing "
                                  f"already measured is overwritten unasked)") from e
        self.f.attrs["format"] = FORMAT
        self.f.attrs["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat()
        for k, v in metadata.items():
            self.f.attrs[k] = v if isinstance(v, (str, int, float)) else json.dumps(v)
        self.f.attrs["events"] = "[]"
        self.f.flush()
        self._counts: dict[str, int] = {}
        self.face: str | None = None    # the face toward the lamp while the sample is in the holder

    def set_attrs(self, group: str | None, **attrs) -> None:
        g = self.f if group is None else self.f.require_group(group)
        for k, v in attrs.items():
            g.attrs[k] = v if isinstance(v, (str, int, float)) else json.dumps(v)
        self.f.flush()

    def incidence_group(self, k: int) -> str:
        return f"incidence_{k:02d}"

    def add_event(self, event: dict) -> None:
        events = json.loads(self.f.attrs["events"])
        events.append(event)
        self.f.attrs["events"] = json.dumps(events)
        self.f.flush()

    def add_sweep(self, group: str, sweep_dict: dict, result) -> SweepRecord:
        """Stores one sweep (a driver.acquisition.SweepResult) and flushes; returns it as
        stored."""
        n = self._counts.get(group, 0)
        self._counts[group] = n + 1
        g = self.f.require_group(group).create_group(f"sweep_{n:04d}")
        s = result.stream
        datasets = {"seq": s.seq.astype(np.uint8),
                    "time_us": s.time_us.astype(np.int64),
                    "detector_raw": s.fields["detector_raw"].astype(np.int32),
                    "reference_raw": s.fields["reference_raw"].astype(np.int32),
                    "position": s.fields["latched_position"].astype(np.int32),
                    "gain_stage": s.flags["gain_stage"].astype(np.uint8),
                    "flags": s.fields["gain_and_flags"].astype(np.uint8)}
        attrs = {"sweep": json.dumps(sweep_dict),
                 "axis": result.axis, "start": result.start, "end": result.end, "velocity": result.velocity,
                 "rate_hz": result.rate_hz, "period_us": result.period_us, "counter": result.counter,
                 "kept": result.kept, "decoded": len(s), "missing": result.missing, "lost": s.lost,
                 "positions_before": json.dumps({str(k): int(v) for k, v in result.positions.items()}),
                 "rig_time_s": json.dumps(list(result.rig_time_s)),
                 "emergencies": json.dumps([e.describe() for e in result.emergencies])}
        if self.face is not None:
            attrs["face"] = self.face
        for k, v in datasets.items():
            v.flags.writeable = False   # the record is what the file holds: nobody changes it
            g.create_dataset(k, data=v)
        for k, v in attrs.items():
            g.attrs[k] = v
        self.f.flush()
        return SweepRecord(g.name, datasets, attrs)

    @classmethod
    def reopened(cls, path) -> "RawWriter":
        """The raw file of an interrupted run opened to go on writing it (gonio measure
        --resume): every sweep in it stays, new ones are numbered after them."""
        self = cls.__new__(cls)
        self.path = Path(path)
        self.f = h5py.File(self.path, "r+")
        if self.f.attrs.get("format") != FORMAT:
            fmt = self.f.attrs.get("format")
            self.f.close()
            raise RawFileError(f"{self.path} has format {fmt!r}; only a {FORMAT} raw file can be resumed")
        self._counts = {g: len([k for k in self.f[g] if k.startswith("sweep_")]) for g in self.f
                        if isinstance(self.f[g], h5py.Group)}
        self.face = None
        return self

    def sweep_count(self) -> int:
        """Sweeps stored so far, in every group."""
        return sum(self._counts.values())

    def close(self) -> None:
        if self.f:
            self.f.close()
            self.f = None


class RawRun:
    """Read access to a raw file."""

    def __init__(self, path):
        self.path = Path(path)
        self.f = open_hdf5(self.path, f"a raw file ({FORMAT})", RawFileError)
        fmt = self.f.attrs.get("format")
        if fmt not in FORMATS_READ:
            self.f.close()
            raise RawFileError(f"{self.path} has format {fmt!r}; this version reads {', '.join(FORMATS_READ)} "
                               f"(a reduced file? use `gonio integrate` or `gonio fit` on it)")
        self.format = str(fmt)

    def attr(self, name, default=None):
        v = self.f.attrs.get(name, default)
        if isinstance(v, str) and v.startswith(("[", "{")):
            return json.loads(v)
        return v

    def sweeps(self, group: str) -> list[h5py.Group]:
        if group not in self.f:
            return []
        return [self.f[group][k] for k in sorted(self.f[group]) if k.startswith("sweep_")]

    def incidences(self) -> list[str]:
        return sorted(k for k in self.f if k.startswith("incidence_"))

    def face(self, group: str) -> str:
        """The face of incidence `group` toward the lamp: its `face` attribute; "front" in
        a gonio-raw/1 file, whose runs never turned the sample."""
        g = self.f[group]
        if "face" not in g.attrs:
            if self.format == "gonio-raw/1":
                return "front"
            raise RawFileError(f"{self.path}:{group} has no face attribute; a {self.format} incidence names "
                               f"its face ({', '.join(FACES)})")
        face = str(g.attrs["face"])
        if face not in FACES:
            raise RawFileError(f"{self.path}:{group} has face {face!r}; expected one of {', '.join(FACES)}")
        return face

    def close(self) -> None:
        self.f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
