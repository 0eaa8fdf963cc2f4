"""The uniform strategy: a fixed grid of elevation sweeps at evenly spaced detector
azimuths over the transmission hemisphere, serpentine, one plan."""
from __future__ import annotations

from .detector_space import reach_elevation_deg
from .plan import Plan, Sweep
from .strategy import Incidence, Strategy, transmission_azimuths_deg



class Uniform(Strategy):
    name = "uniform"

    def __init__(self, spacing_deg: float = 2.0, velocity_deg_s: float = 20.0, rate_hz: int = 500):
        if not 0.05 <= spacing_deg <= 30.0:
            raise ValueError(f"uniform spacing {spacing_deg} deg: expected 0.05..30")
        self.spacing_deg, self.velocity_deg_s, self.rate_hz = spacing_deg, velocity_deg_s, rate_hz

    def plan(self, inc: Incidence) -> Plan:
        sweeps = []
        for k, az in enumerate(transmission_azimuths_deg(inc.swivel_deg, self.spacing_deg)):
            hi = reach_elevation_deg(self.velocity_deg_s)
            lo = -hi
            start, end = (lo, hi) if k % 2 == 0 else (hi, lo)
            sweeps.append(Sweep(4, start, end, self.velocity_deg_s, self.rate_hz, "measure",
                                ((1, inc.rotation_deg), (2, inc.swivel_deg), (3, float(az))),
                                incidence=inc.index, tag=f"uniform:{k}"))
        return Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name,
                    {"spacing_deg": self.spacing_deg, "velocity_deg_s": self.velocity_deg_s, "rate_hz": self.rate_hz})

    def plans(self, inc: Incidence):
        yield self.plan(inc)
