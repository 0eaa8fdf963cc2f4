"""The rig's lamp-stability constants (lamp_stability.py) from its raw files: each file
is calibrated on its own (pipeline.calibrate), its opening and closing reference rasters
give one run's span and normalisation change, and the runs together give the jump rate,
the change per jump and the pointing spread (`gonio lamp-stability RAW...`).

This is the batch side of lamp_stability.py, kept apart from it because it calibrates
whole raw files: the pipeline uses lamp_stability.py, and this module uses the pipeline.
"""
from __future__ import annotations

import dataclasses
from concurrent.futures import ProcessPoolExecutor

from ..storage.raw import RawRun
from .lamp_stability import LampStability, estimate, pointing_rms_deg
from .pipeline import calibrate


@dataclasses.dataclass(frozen=True)
class RasterPair:
    """What one raw file says about the lamp: its two rasters' span and change."""
    path: str
    span_s: float
    change: float
    sigma_change: float
    center_deg: tuple = (float("nan"), float("nan"))   # the opening raster's beam centre (azimuth, elevation)


def raster_pair(path) -> RasterPair | None:
    """The opening and closing rasters of a raw file (None when it has no closing one)."""
    with RawRun(path) as run:
        cal = calibrate(run)
    if not cal.has_closing_reference:
        return None
    t0, t1 = cal.reference_times_s
    return RasterPair(str(path), t1 - t0, cal.lamp_change, cal.lamp_change_sigma,
                      (cal.reference.center_azimuth_deg, cal.reference.center_elevation_deg))


def from_raw_files(paths, jobs: int = 1, progress=None) -> tuple[LampStability, list[RasterPair], dict]:
    """Estimates the rig's LampStability from its raw files.  Returns it, the pairs it
    used and {path: why it was left out} for files without a closing raster or that
    could not be calibrated (one bad file does not lose the others)."""
    paths = [str(p) for p in paths]
    pairs, skipped = [], {}

    def take(p, result):
        if isinstance(result, Exception):
            skipped[p] = f"{type(result).__name__}: {result}"
        elif result is None:
            skipped[p] = "no closing raster"
        else:
            pairs.append(result)
        if progress:
            progress(p)

    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            futures = {p: pool.submit(raster_pair, p) for p in paths}
            for p, f in futures.items():
                take(p, f.exception() or f.result())
    else:
        for p in paths:
            try:
                take(p, raster_pair(p))
            except (OSError, ValueError, KeyError) as e:
                take(p, e)
    try:
        st = estimate([q.span_s for q in pairs], [q.change for q in pairs], [q.sigma_change for q in pairs],
                      source=f"{len(pairs)} raw files")
    except ValueError as e:             # too few runs: say which files were left out, and why
        if not skipped:
            raise
        raise ValueError(f"{e}; left out: " + "; ".join(f"{p} ({why})" for p, why in skipped.items())) from e
    st = dataclasses.replace(st, pointing_rms_deg=pointing_rms_deg([q.center_deg for q in pairs]))
    return st, pairs, skipped
