"""The measurement plan of the uncertainty study: uniform elevation sweeps over the
transmission hemisphere plus a fine raster over the straight-through direction.

A uniform grid alone misses the straight-through peak of clear glass, the honeycomb
and the lamella (their delta is narrower than the sweep spacing, and the uniform
azimuths straddle 180 deg), which would make tau_dh wrong for reasons the budget cannot
know about.  The raster is the reference beam's (0.1 deg apart over +-1.5 deg, 5 deg/s,
2000 samples/s), centred on -x_in: where that peak sits for every sample.  It is a plain
Strategy from the outside (gonio.scan is not changed); a study names it and its
parameters.
"""
from __future__ import annotations

from gonio.scan.detector_space import reach_elevation_deg
from gonio.scan.plan import Plan, Sweep
from gonio.scan.strategy import Incidence, Strategy, transmission_azimuths_deg


class UniformWithPeakRaster(Strategy):
    name = "uniform+peak-raster"

    def __init__(self, spacing_deg: float = 10.0, velocity_deg_s: float = 30.0, rate_hz: int = 200,
                 raster_half_width_deg: float = 1.5, raster_spacing_deg: float = 0.1,
                 raster_velocity_deg_s: float = 5.0, raster_rate_hz: int = 2000):
        self.spacing_deg, self.velocity_deg_s, self.rate_hz = spacing_deg, velocity_deg_s, rate_hz
        self.half, self.step = raster_half_width_deg, raster_spacing_deg
        self.v_raster, self.rate_raster = raster_velocity_deg_s, raster_rate_hz

    def parameters(self) -> dict:
        return {"spacing_deg": self.spacing_deg, "velocity_deg_s": self.velocity_deg_s, "rate_hz": self.rate_hz,
                "raster_half_width_deg": self.half, "raster_spacing_deg": self.step,
                "raster_velocity_deg_s": self.v_raster, "raster_rate_hz": self.rate_raster}

    def plan(self, inc: Incidence) -> Plan:
        fixed = ((1, inc.rotation_deg), (2, inc.swivel_deg))
        sweeps = []
        hi = reach_elevation_deg(self.velocity_deg_s)
        for k, az in enumerate(transmission_azimuths_deg(inc.swivel_deg, self.spacing_deg)):
            start, end = (-hi, hi) if k % 2 == 0 else (hi, -hi)
            sweeps.append(Sweep(4, start, end, self.velocity_deg_s, self.rate_hz, "measure",
                                fixed + ((3, float(az)),), incidence=inc.index, tag=f"uniform:{k}"))
        # -x_in is at detector azimuth 180 deg, elevation 0 for every incidence (the beam's own direction)
        n = int(round(2 * self.half / self.step))
        for k in range(n + 1):
            az = 180.0 - self.half + k * self.step
            start, end = (-self.half, self.half) if k % 2 == 0 else (self.half, -self.half)
            sweeps.append(Sweep(4, start, end, self.v_raster, self.rate_raster, "measure", fixed + ((3, az),),
                                incidence=inc.index, tag=f"peak-raster:{k}"))
        return Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, self.parameters())

    def plans(self, inc: Incidence):
        yield self.plan(inc)
