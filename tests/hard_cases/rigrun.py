"""A measurement on the simulated rig for the hard-case tests: the host's own path
(gonio.measure.measure through the bus URI, then gonio.reduce.pipeline), with small
plans, and the simulator's truth to compare with."""
from __future__ import annotations

import numpy as np

from gonio.driver.bus_uri import parse_bus_uri
from gonio.driver.device import Device
from gonio.measure import MeasureOptions, measure
from gonio.scan.plan import Plan, Sweep
from gonio.scan.strategy import Incidence, Strategy


def measure_run(path, sample: str, theta_in_deg: float, strategy: Strategy, seed: int = 1,
                closing_reference: bool = True, rate_hz: int = 2000, **sim) -> str:
    """Measures one incidence of `sample` into the raw file `path`; returns its path."""
    query = "&".join(f"{k}={v}" for k, v in ({"sample": sample, "seed": seed} | sim).items())
    with Device(parse_bus_uri("sim?" + query)) as dev:
        measure(dev, path, MeasureOptions(sample, [theta_in_deg], rate_hz=rate_hz, lag_calibration=False,
                                          closing_reference=closing_reference),
                strategy, say=lambda *a, **k: None)
    return str(path)


class SweepsThroughBeam(Strategy):
    """Detector elevation sweeps at the given azimuths, from -half to +half degrees of
    elevation, auto-ranging: through the straight-through direction (azimuth 180,
    elevation 0 for every incidence) when the azimuth is 180."""

    name = "sweeps-through-beam"

    def __init__(self, half_deg: float, velocity_deg_s: float, azimuths_deg=(180.0,), rate_hz: int = 2000):
        self.half, self.v, self.azimuths, self.rate = half_deg, velocity_deg_s, tuple(azimuths_deg), rate_hz

    def plans(self, inc: Incidence):
        fixed = ((1, inc.rotation_deg), (2, inc.swivel_deg))
        sweeps = []
        for k, az in enumerate(self.azimuths):
            lo, hi = (-self.half, self.half) if k % 2 == 0 else (self.half, -self.half)
            sweeps.append(Sweep(4, lo, hi, self.v, self.rate, "measure", fixed + ((3, float(az)),),
                                incidence=inc.index, tag=f"through-beam:{k}"))
        yield Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name)


def angle_deg(t1, p1, t2, p2):
    """Great-circle angle between directions (theta, phi) in degrees, accurate when small."""
    def v(t, p):
        t, p = np.radians(t), np.radians(p)
        return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)
    d = np.linalg.norm(v(t1, p1) - v(t2, p2), axis=-1)
    return np.degrees(2.0 * np.arcsin(np.clip(d / 2.0, 0.0, 1.0)))
