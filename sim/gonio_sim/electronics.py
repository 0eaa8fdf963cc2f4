"""Detector and reference electronics: transimpedance amplifiers and the 24-bit ADC.

Detector amplifier: 8 stages, nominally 1e3..1e10 V/A (protocol/gonio.eds 0x2121),
each a first-order low pass with the dictionary's time constants
[2, 3, 5, 20, 80, 300, 1200, 4000] us (0x2122).  Per stage, drawn once from the seed
(datasheet-class values for a FET-input op-amp and thin-film feedback resistors):
  true gain     nominal x (1 + N(0, 0.25 %)), clipped to +-0.6 %;
  true tau      nominal x (1 + N(0, 2 %)), clipped to +-5 %;
  offset        V_os N(0, 20 uV) common to all stages + bias current N(0, 1.5 pA) x gain
                + switch charge N(0, 10 uV) per stage (so the high-gain offsets are
                millivolts, as with a real electrometer front end);
  noise         white input current noise, Johnson noise of the feedback resistor
                sqrt(4 k T / R) and the op-amp's 0.6 fA/rtHz, plus the photocurrent's shot
                noise sqrt(2 q I); through the stage's low pass.
The output saturates at the rails (+-4 V); the firmware switches stages between
conversions and the output voltage is continuous across a switch (it then settles with
the new stage's time constant).  The cell's dark current is 20 fA plus a 10 fA pick-up
that varies with the detector's elevation (cable), so zero offsets depend a little on
position, as they did in 1995 (measured at two detector positions).

ADC: delta-sigma, +-2.5 V, 24 bit; each conversion is the mean of its input over the
conversion period ending at the data-ready instant, plus 1.0 uV rms white noise, a gain
error N(0, 0.01 %) and an offset N(0, 3 uV) per channel; counts = round(V / 2.5 * 2^23)
clipped to the 24-bit range.

Between two conversions the input current is taken as linear in time (the axes move
at constant velocity over 0.5 ms), which the first-order filter integrates exactly:
for input u(t) = G i(t) linear from u0 to u1 over T, output v0 at the start,
    v(T) = u1 - m tau + (v0 - u0 + m tau) E,
    mean = (u0 + u1)/2 - m tau + (v0 - u0 + m tau) (tau/T)(1 - E),   m = (u1 - u0)/T, E = e^(-T/tau).
The filtered noise is an Ornstein-Uhlenbeck process sampled exactly: its end value and
its mean over the period are drawn jointly from their Gaussian distribution.

Reference: a fixed-gain amplifier, 2.5e3 V/A (true gain +-0.1 %), 20 us, its own offset,
on the same ADC at the same instant.

`ideal`: nominal gains and time constants, no offsets, no noise, no dark current, exact
ADC (quantisation and saturation remain: they are what an ADC is).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .plant import ADC_COUNTS, ADC_FULL_SCALE_V

NOMINAL_GAIN_V_PER_A = tuple(10.0 ** (3 + k) for k in range(8))
NOMINAL_TAU_US = (2, 3, 5, 20, 80, 300, 1200, 4000)
ADC_SCALE = 2**23 / ADC_FULL_SCALE_V
ADC_MAX, ADC_MIN = ADC_COUNTS, -ADC_COUNTS - 1
RAIL_V = 4.0
KT4 = 4.0 * 1.380649e-23 * 296.0
Q_E = 1.602176634e-19
OPAMP_CURRENT_NOISE = 0.6e-15
ADC_NOISE_V = 1.0e-6
REFERENCE_GAIN_V_PER_A = 2.5e3
REFERENCE_TAU_US = 20.0
DARK_CURRENT_A = 20e-15
PICKUP_CURRENT_A = 10e-15


@dataclasses.dataclass(frozen=True)
class Stage:
    gain_v_per_a: float
    tau_s: float
    offset_v: float
    noise_a_rthz: float     # input-referred white current noise (without shot noise)


def make_stages(rng: np.random.Generator, ideal: bool) -> list[Stage]:
    if ideal:
        return [Stage(g, t * 1e-6, 0.0, 0.0) for g, t in zip(NOMINAL_GAIN_V_PER_A, NOMINAL_TAU_US)]
    v_os = rng.normal(0.0, 20e-6)
    i_bias = rng.normal(0.0, 1.5e-12)
    out = []
    for g, t in zip(NOMINAL_GAIN_V_PER_A, NOMINAL_TAU_US):
        gain = g * (1.0 + float(np.clip(rng.normal(0.0, 0.0025), -0.006, 0.006)))
        tau = t * 1e-6 * (1.0 + float(np.clip(rng.normal(0.0, 0.02), -0.05, 0.05)))
        offset = v_os + i_bias * gain + rng.normal(0.0, 10e-6)
        noise = math.sqrt(KT4 / g + OPAMP_CURRENT_NOISE**2)
        out.append(Stage(gain, tau, float(offset), noise))
    return out


class AdcChannel:
    """Gain error, offset and white noise of one ADC channel, and the quantiser."""

    def __init__(self, rng: np.random.Generator, ideal: bool):
        self.gain = 1.0 if ideal else 1.0 + float(rng.normal(0.0, 1e-4))
        self.offset_v = 0.0 if ideal else float(rng.normal(0.0, 3e-6))
        self.noise_v = 0.0 if ideal else ADC_NOISE_V


def quantise(v: float) -> int:
    """ADC counts for an input of v volts."""
    c = round(v * ADC_SCALE)
    return ADC_MAX if c > ADC_MAX else ADC_MIN if c < ADC_MIN else c


def _ou_coefficients(tau: float, period: float):
    """Per unit variance of an OU process: (E, A, c11, c21, c22) with the end value
    x1 = E x0 + c11 z1 and the period mean xm = A x0 + c21 z1 + c22 z2."""
    e = math.exp(-period / tau)
    a = tau / period * (1.0 - e)
    v1 = 1.0 - e * e
    v2 = 2.0 * tau / period**2 * (period - 2.0 * tau * (1.0 - e) + 0.5 * tau * (1.0 - e * e))
    cov = tau * (1.0 - e) ** 2 / period
    c11 = math.sqrt(v1)
    c21 = cov / c11 if c11 > 0 else 0.0
    c22 = math.sqrt(max(v2 - c21 * c21, 0.0))
    return e, a, c11, c21, c22


class Amplifier:
    """One transimpedance amplifier (list of stages) feeding one ADC channel; holds the
    output's state between conversions."""

    def __init__(self, stages: list[Stage], adc: AdcChannel, noise: bool):
        self.stages = stages
        self.adc = adc
        self.noise = noise
        self.v = 0.0         # noiseless output at the last conversion, volts
        self.x = 0.0         # filtered noise at the output, volts
        self._coef: dict[tuple[int, int], tuple] = {}

    def coefficients(self, stage: int, period_us: int):
        key = (stage, period_us)
        c = self._coef.get(key)
        if c is None:
            st = self.stages[stage]
            c = _ou_coefficients(st.tau_s, period_us * 1e-6) + (st.tau_s / (period_us * 1e-6),)
            self._coef[key] = c
        return c

    def settle(self, i_a: float, stage: int) -> None:
        """The output after a long pause with current i_a (no memory of the past)."""
        self.v = max(-RAIL_V, min(RAIL_V, self.stages[stage].gain_v_per_a * i_a))
        self.x = 0.0

    def convert(self, i0_a: float, i1_a: float, stage: int, period_us: int, z1: float, z2: float, z3: float) -> float:
        """Volts at the ADC input averaged over the period in which the input went
        linearly from i0 to i1 amperes, and the ADC's own error; z1..z3 standard normals."""
        st = self.stages[stage]
        e, a, c11, c21, c22, k = self.coefficients(stage, period_us)
        g = st.gain_v_per_a
        u0, u1 = g * i0_a, g * i1_a
        slope_tau = (u1 - u0) * k
        start = self.v - u0 + slope_tau
        mean = 0.5 * (u0 + u1) - slope_tau + start * a
        v1 = u1 - slope_tau + start * e
        self.v = RAIL_V if v1 > RAIL_V else -RAIL_V if v1 < -RAIL_V else v1
        if mean > RAIL_V:
            mean = RAIL_V
        elif mean < -RAIL_V:
            mean = -RAIL_V
        if self.noise:
            # output rms of the filtered white current noise: G e_n / (2 sqrt(tau))
            sigma = g * math.sqrt(st.noise_a_rthz**2 + 2.0 * Q_E * abs(i1_a)) / (2.0 * math.sqrt(st.tau_s))
            x0 = self.x
            self.x = e * x0 + sigma * c11 * z1
            mean += a * x0 + sigma * (c21 * z1 + c22 * z2)
            mean += self.adc.noise_v * z3
        return (mean + st.offset_v) * self.adc.gain + self.adc.offset_v
