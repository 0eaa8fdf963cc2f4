"""The xenon lamp over time: slow drift, arc jumps, flicker, and what the reference
detector sees of it.

The 1995 lamp drifted "in the order of minutes" (stripes between sweeps, fig. 6.20) and
its arc jumped ("Springen des Lichtbogens", 3.2.3.1), which changes the power and the
beam's cross-section; the reference detector on the 10 % beam splitter samples only part
of that cross-section, so dividing by R(t)/R0 removes drift and flicker but not all of a
jump.  Model, all relative to the nominal beam:

  drift(t)   sum of 4 sinusoids, periods log-uniform in 90..1200 s, amplitudes summing
             to drift_pct (so |drift| <= drift_pct % always), random phases;
  jumps      a Poisson process, mean interval jump_interval_s; at each jump the power
             level, the source's angular centre, the footprint's centre and its width
             take new values, mean-reverting (new = 0.6 old + N(0, s)) with
             s = jump_pct % (power), 0.01 deg (angle), 0.3 mm (centre), 0.5 % (width),
             each clipped to 3 s;
  flicker    white, flicker_pct % rms per conversion, common to detector and reference
             (it reaches both through the same beam at the same instant).

P(t) / P0 = (1 + drift(t)) (1 + level(t)) (1 + flicker): the slow part stays within
(1 +- drift_pct %)(1 +- 3 jump_pct %).  drift and jumps are functions of time only (jump
times are drawn in time order from their own random stream), so they do not depend on
when the firmware happens to sample.  `ideal` turns all of it off.

Reference detector: on the 10 % branch, behind a 24 mm field stop 0.5 mm off the beam's
nominal axis; the splitter's ratio varies by 2 % per cm across the beam.  Its share of
the beam is the Gaussian cross-section's mass inside the stop (Rice distribution) times
the splitter's ratio at the beam's centre, recomputed per lamp state: a jump that moves
or widens the beam changes it by up to a few 0.1 % for the widest beams, ~0.05 % for the
default 10 mm beam, while the detector's signal of a peaked sample changes with the
beam's shape and direction.
"""
from __future__ import annotations

import bisect
import dataclasses
import math

import numpy as np
from scipy import stats

from .beam import Beam

SPLIT_FRACTION = 0.10
REFERENCE_CELL_RADIUS_M = 12.0e-3
REFERENCE_CELL_OFFSET_M = (0.5e-3, 0.0)
SPLITTER_GRADIENT_PER_M = 2.0          # the split ratio changes by 2 % per cm across the beam
REVERSION = 0.6


@dataclasses.dataclass(frozen=True)
class LampState:
    """The beam between two arc jumps."""
    level: float = 0.0                                  # relative power change
    source_offset_rad: tuple[float, float] = (0.0, 0.0)
    footprint_offset_m: tuple[float, float] = (0.0, 0.0)
    width_scale: float = 1.0


def reference_share(beam: Beam) -> float:
    """Share of the split beam's power that the reference cell measures: the Gaussian
    cross-section's mass inside the cell's field stop, weighted by the splitter's
    gradient at the beam's centre."""
    sigma = beam.footprint_sigma_m
    mu = math.hypot(beam.footprint_offset_m[0] - REFERENCE_CELL_OFFSET_M[0],
                    beam.footprint_offset_m[1] - REFERENCE_CELL_OFFSET_M[1])
    inside = float(stats.ncx2.cdf((REFERENCE_CELL_RADIUS_M / sigma) ** 2, 2, (mu / sigma) ** 2))
    return inside * (1.0 + SPLITTER_GRADIENT_PER_M * beam.footprint_offset_m[0])


class Lamp:
    def __init__(self, seed: int = 0, ideal: bool = False, drift_pct: float = 2.0, jump_interval_s: float = 300.0,
                 jump_pct: float = 1.0, flicker_pct: float = 0.05):
        if drift_pct < 0 or jump_pct < 0 or flicker_pct < 0 or jump_interval_s <= 0:
            raise ValueError("lamp: expected drift_pct, jump_pct, flicker_pct >= 0 and jump_interval_s > 0")
        self.ideal = bool(ideal)
        self.drift_pct, self.jump_pct = (0.0, 0.0) if ideal else (float(drift_pct), float(jump_pct))
        self.flicker = 0.0 if ideal else float(flicker_pct) / 100.0
        self.jump_interval_s = float(jump_interval_s)
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), 0x1A4D])))
        periods = np.exp(rng.uniform(math.log(90.0), math.log(1200.0), 4))
        share = rng.uniform(0.5, 1.0, 4)
        self._amp = tuple(float(a) for a in self.drift_pct / 100.0 * share / share.sum())
        self._omega = tuple(float(2.0 * math.pi / p * 1e-6) for p in periods)   # rad per us
        self._phase = tuple(float(p) for p in rng.uniform(0.0, 2.0 * math.pi, 4))
        self._jump_rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), 0x1A4E])))
        self._jump_t_us: list[int] = []
        self._states: list[LampState] = [LampState()]
        self._horizon_us = 0
        self._next_us = self._draw_gap()

    @property
    def bound(self) -> tuple[float, float]:
        """The documented range of the slow factor (drift and jumps, without flicker)."""
        a, j = self.drift_pct / 100.0, 3.0 * self.jump_pct / 100.0
        return (1.0 - a) * (1.0 - j), (1.0 + a) * (1.0 + j)

    # -- jumps ---------------------------------------------------------------------------
    def _draw_gap(self) -> int:
        if self.ideal:
            return 2**62
        return self._horizon_us + max(1, int(self._jump_rng.exponential(self.jump_interval_s) * 1e6))

    def _extend(self, t_us: int) -> None:
        """Draws jumps (in time order) until the first one after t_us."""
        while self._next_us <= t_us:
            s = self._states[-1]
            r = self._jump_rng
            sd = (self.jump_pct / 100.0, math.radians(0.01), 0.3e-3, 0.005)

            def new(old, sigma):
                return float(np.clip(REVERSION * old + r.normal(0.0, sigma), -3 * sigma, 3 * sigma))

            self._states.append(LampState(
                level=new(s.level, sd[0]),
                source_offset_rad=(new(s.source_offset_rad[0], sd[1]), new(s.source_offset_rad[1], sd[1])),
                footprint_offset_m=(new(s.footprint_offset_m[0], sd[2]), new(s.footprint_offset_m[1], sd[2])),
                width_scale=1.0 + new(s.width_scale - 1.0, sd[3])))
            self._jump_t_us.append(self._next_us)
            self._horizon_us = self._next_us
            self._next_us = self._draw_gap()

    def epoch(self, t_us: int) -> int:
        """Number of arc jumps up to t_us."""
        self._extend(t_us)
        return bisect.bisect_right(self._jump_t_us, t_us)

    def state(self, epoch: int) -> LampState:
        return self._states[epoch]

    def end_of_epoch_us(self, epoch: int) -> int:
        """Time of the arc jump that ends this epoch."""
        while len(self._jump_t_us) <= epoch and self._next_us < 2**62:
            self._extend(self._next_us)
        return self._jump_t_us[epoch] if epoch < len(self._jump_t_us) else 2**62

    # -- power ---------------------------------------------------------------------------
    def drift(self, t_us: int) -> float:
        a, w, p = self._amp, self._omega, self._phase
        return (a[0] * math.sin(w[0] * t_us + p[0]) + a[1] * math.sin(w[1] * t_us + p[1])
                + a[2] * math.sin(w[2] * t_us + p[2]) + a[3] * math.sin(w[3] * t_us + p[3]))

    def slow_factor(self, t_us: int) -> float:
        """P(t) / P0 without flicker."""
        return (1.0 + self.drift(t_us)) * (1.0 + self._states[self.epoch(t_us)].level)
