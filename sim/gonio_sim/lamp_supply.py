"""The xenon lamp's power supply: the relay that switches it, the strike, the warm-up.

A xenon short-arc lamp gives its light a moment after it strikes, then warms up for
minutes while the arc and the electrodes reach their working temperature; its output
creeps toward the steady level.  Model, relative to the steady beam:

  off                     0 (no light); lamp-ready is low
  on, t < strike_s        0 (the igniter is striking the arc); lamp-ready is low
  on, t >= strike_s       1 - deficit exp(-(t - strike_s) / tau_s); lamp-ready is high

with t the time since the relay closed.  The warm-up's drift rate is therefore
deficit / tau exp(-t'/tau) per second: with the defaults (deficit 15 %, tau 60 s) it falls
below 0.1 %/min about 4.6 min after the strike.  The lamp's own drift and arc jumps
(lamp.py) come on top, unchanged.

The supply starts on and warm (switched on long before the simulation began), so a rig
nobody switches behaves as before; the lab's lamp relay (lab.py) switches it.
"""
from __future__ import annotations

import math

STRIKE_S = 1.0
DEFICIT = 0.15
TAU_S = 60.0
WARM_SINCE_US = -(10**15)    # switched on "long ago": warm


class LampSupply:
    def __init__(self, strike_s: float = STRIKE_S, deficit: float = DEFICIT, tau_s: float = TAU_S):
        if strike_s < 0 or not 0 <= deficit < 1 or tau_s <= 0:
            raise ValueError("lamp supply: expected strike_s >= 0, 0 <= deficit < 1 and tau_s > 0")
        self.strike_us, self.deficit, self.tau_us = round(strike_s * 1e6), float(deficit), tau_s * 1e6
        self.on_since_us: int | None = WARM_SINCE_US   # None: the relay is open

    def switch(self, on: bool, t_us: int) -> None:
        """The relay closes (on) or opens at t_us; closing a closed relay changes nothing."""
        if not on:
            self.on_since_us = None
        elif self.on_since_us is None:
            self.on_since_us = int(t_us)

    def ready(self, t_us: int) -> bool:
        """The supply's lamp-ready signal: the arc has struck."""
        return self.on_since_us is not None and t_us - self.on_since_us >= self.strike_us

    def ready_at_us(self) -> int | None:
        """When lamp-ready goes (went) high, None while the relay is open."""
        return None if self.on_since_us is None else self.on_since_us + self.strike_us

    def factor(self, t_us: int) -> float:
        """The beam's power relative to the warm lamp at t_us."""
        if not self.ready(t_us):
            return 0.0
        return 1.0 - self.deficit * math.exp(-(t_us - self.on_since_us - self.strike_us) / self.tau_us)
