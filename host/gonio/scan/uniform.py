"""The uniform strategy: a fixed grid of elevation sweeps at evenly spaced detector
azimuths over each hemisphere scanned (`sides`: transmission by default, reflection or
both), serpentine, one plan.  Lines stop short of the detector's shadow about the lamp
(detector_space.line_sweeps)."""
from __future__ import annotations

import dataclasses

from ..geometry.directions import TRANSMISSION
from .detector_space import Frame, Line, line_sweeps, reach_elevation_deg, wrap_deg
from .plan import Plan
from .retro_shadow import RETRO_EXCLUSION_DEG, check_radius_deg
from .strategy import Incidence, Strategy, hemisphere_u_deg, sides_name, sides_of


class Uniform(Strategy):
    name = "uniform"

    def __init__(self, spacing_deg: float = 2.0, velocity_deg_s: float = 20.0, rate_hz: int = 500,
                 sides="transmission", retro_exclusion_deg: float = RETRO_EXCLUSION_DEG):
        if not 0.05 <= spacing_deg <= 30.0:
            raise ValueError(f"uniform spacing {spacing_deg} deg: expected 0.05..30")
        self.spacing_deg, self.velocity_deg_s, self.rate_hz = spacing_deg, velocity_deg_s, rate_hz
        self.sides, self.retro_exclusion_deg = sides_of(sides), check_radius_deg(retro_exclusion_deg)

    def parameters(self) -> dict:
        return {"spacing_deg": self.spacing_deg, "velocity_deg_s": self.velocity_deg_s, "rate_hz": self.rate_hz,
                "sides": sides_name(self.sides), "retro_exclusion_deg": self.retro_exclusion_deg}

    def plan(self, inc: Incidence) -> Plan:
        sweeps = []
        hi = reach_elevation_deg(self.velocity_deg_s)
        k = 0
        for side in self.sides:
            frame = Frame(inc, side, self.retro_exclusion_deg)
            prefix = "uniform" if side == TRANSMISSION else "uniform-reflection"
            for j, u in enumerate(hemisphere_u_deg(self.spacing_deg)):
                parts = line_sweeps(frame, Line("E", float(u), -hi, hi), self.velocity_deg_s,
                                    self.velocity_deg_s / self.rate_hz, f"{prefix}:{j}", self.rate_hz)
                # of a line's alternatives (either side of the seam) the one in (-180, 180]
                line = [min(alts, key=lambda s: abs(s.fixed[3] - wrap_deg(s.fixed[3]))) for alts in parts]
                if k % 2:   # serpentine: every other line runs down
                    line = [dataclasses.replace(s, start_deg=s.end_deg, end_deg=s.start_deg) for s in line[::-1]]
                sweeps += line
                k += 1 if line else 0
        return Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, self.parameters())

    def plans(self, inc: Incidence):
        yield self.plan(inc)
