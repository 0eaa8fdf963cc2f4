"""The plans every run needs: dark (shutter closed, every gain stage, two detector
positions), the reference beam (empty holder, a raster over the straight-through
direction) and the lag calibration (the beam swept up and down at several speeds)."""
from __future__ import annotations

from .plan import Plan, Sweep

DARK_POSITIONS = ((-160.0, -20.0), (160.0, 25.0))  # (azimuth, elevation) away from the beam


def dark_plan(rate_hz: int = 2000, seconds: float = 0.25, positions=DARK_POSITIONS) -> Plan:
    """Shutter closed; per position and stage a slow, short elevation sweep (its duration,
    and so its sample count, is fixed by the plan, which keeps the run deterministic)."""
    sweeps = []
    v = 1.0
    for az, el in positions:
        for stage in range(8):
            sweeps.append(Sweep(4, el, el + v * seconds, v, rate_hz, "dark", ((1, 0.0), (2, 0.0), (3, az)),
                                gain_stage=stage, shutter_open=False, tag=f"dark@stage{stage}"))
    return Plan(sweeps, strategy="dark", parameters={"rate_hz": rate_hz, "seconds": seconds,
                                                       "positions": [list(p) for p in positions]})


FINDER_HALF_WIDTH_DEG = 3.0


def reference_finder_plan(rate_hz: int = 2000, half_width_deg: float = FINDER_HALF_WIDTH_DEG,
                          velocity_deg_s: float = 10.0) -> Plan:
    """Two crossing passes through the nominal straight-through direction (azimuth 180,
    elevation 0) to find the beam before the fine raster."""
    fixed = ((1, 0.0), (2, 0.0))
    return Plan([Sweep(4, -half_width_deg, half_width_deg, velocity_deg_s, rate_hz, "reference", fixed + ((3, 180.0),),
                       tag="find:elevation"),
                 Sweep(3, 180.0 - half_width_deg, 180.0 + half_width_deg, velocity_deg_s, rate_hz, "reference",
                       fixed + ((4, 0.0),), tag="find:azimuth")], strategy="reference-finder")


# The raster's check line: a flank of the beam, where the line integral changes fastest
# with a shift of the beam across the lines (the beam kernel's sigma is ~0.25 deg).
CHECK_FLANK_DEG = 0.3


def reference_plan(center_az_deg: float, center_el_deg: float, rate_hz: int = 2000, half_width_deg: float = 1.5,
                   spacing_deg: float = 0.1, velocity_deg_s: float = 5.0, check: bool = True) -> Plan:
    """A raster of serpentine elevation sweeps around the beam: Sigma and R0 come from it.
    check: the flank line also measured before and after the raster (tags `check:first`,
    `check:last`): an arc jump of the lamp during the raster moves the beam between its
    lines, and the two passes of the flank line then disagree (scan/peak_block.py)."""
    n = int(round(2 * half_width_deg / spacing_deg))
    sweeps = []
    lo, hi = center_el_deg - half_width_deg, center_el_deg + half_width_deg
    fixed = lambda az: ((1, 0.0), (2, 0.0), (3, az))  # noqa: E731
    for k in range(n + 1):
        az = center_az_deg - half_width_deg + k * spacing_deg
        start, end = (lo, hi) if k % 2 == 0 else (hi, lo)
        sweeps.append(Sweep(4, start, end, velocity_deg_s, rate_hz, "reference", fixed(az), tag=f"raster:{k}"))
    if check:
        k = int(round((half_width_deg + CHECK_FLANK_DEG) / spacing_deg))
        az = center_az_deg - half_width_deg + k * spacing_deg
        first = Sweep(4, lo, hi, velocity_deg_s, rate_hz, "reference", fixed(az), tag="check:first")
        sweeps = [first] + sweeps + [Sweep(4, lo, hi, velocity_deg_s, rate_hz, "reference", fixed(az),
                                           tag="check:last")]
    return Plan(sweeps, strategy="reference", parameters={"center_deg": [center_az_deg, center_el_deg],
                                                           "half_width_deg": half_width_deg,
                                                           "spacing_deg": spacing_deg,
                                                           "velocity_deg_s": velocity_deg_s, "check": check})


def lag_calibration_plan(center_az_deg: float, center_el_deg: float, speeds_deg_s=(5.0, 10.0, 20.0, 30.0),
                         rate_hz: int = 2000, half_width_deg: float = 2.0) -> Plan:
    """The beam swept up and down at each speed: the offset between the two peak positions
    is twice the registration error (REFERENCE.md 2, fig. 3.5)."""
    sweeps = []
    fixed = ((1, 0.0), (2, 0.0), (3, center_az_deg))
    lo, hi = center_el_deg - half_width_deg, center_el_deg + half_width_deg
    for v in speeds_deg_s:
        sweeps.append(Sweep(4, lo, hi, v, rate_hz, "calibration", fixed, tag=f"lag:up:{v:g}"))
        sweeps.append(Sweep(4, hi, lo, v, rate_hz, "calibration", fixed, tag=f"lag:down:{v:g}"))
    return Plan(sweeps, strategy="lag-calibration", parameters={"speeds_deg_s": list(speeds_deg_s)})
