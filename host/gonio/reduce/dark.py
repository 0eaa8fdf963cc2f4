"""Dark offsets and noise per gain stage, from the sweeps with the shutter closed."""
from __future__ import annotations

import dataclasses
import json

import numpy as np

from ..scan.plan import Sweep
from ..stream import FLAG_BITS


@dataclasses.dataclass(frozen=True)
class Dark:
    offset_counts: np.ndarray      # (8,) detector offset per stage
    noise_counts: np.ndarray       # (8,) its standard deviation per stage
    n_samples: np.ndarray          # (8,)
    reference_offset_counts: float
    reference_noise_counts: float
    positions_seen: int            # detector positions the dark was taken at

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> "Dark":
        return cls(*(np.asarray(d[k]) if isinstance(d[k], list) else d[k] for k in
                     ("offset_counts", "noise_counts", "n_samples", "reference_offset_counts",
                      "reference_noise_counts", "positions_seen")))


def dark_from_sweeps(sweeps) -> Dark:
    """sweeps: raw-file sweep groups (h5py, or storage.raw.SweepRecord) taken with the shutter closed."""
    det = {s: [] for s in range(8)}
    ref, positions = [], set()
    for g in sweeps:
        sw = Sweep.from_dict(json.loads(g.attrs["sweep"]))
        flags = g["flags"][()]
        ok = (flags & (FLAG_BITS["settling"] | FLAG_BITS["saturated"])) == 0
        stage = g["gain_stage"][()]
        for s in range(8):
            m = ok & (stage == s)
            det[s].append(g["detector_raw"][()][m])
        ref.append(g["reference_raw"][()][ok])
        positions.add(tuple(sorted(sw.fixed.items())))
    off, noise, n = np.zeros(8), np.zeros(8), np.zeros(8, dtype=int)
    for s in range(8):
        x = np.concatenate(det[s]) if det[s] else np.zeros(0)
        if x.size < 10:
            raise ValueError(f"the dark has {x.size} usable samples at gain stage {s}; at least 10 are needed")
        off[s], noise[s], n[s] = x.mean(), x.std(ddof=1), x.size
    r = np.concatenate(ref)
    return Dark(off, noise, n, float(r.mean()), float(r.std(ddof=1)), len(positions))
