"""The physical plant: optics, lamp and electronics behind the firmware's ADC.

Per conversion (Plant.convert, called from inside the firmware's event loop):
  1. the optical current at the latched motor positions, from the tables of optics.py,
     at the nominal lamp power: I = I_beam * Omega_det * s(d), where s = I / Sigma is the
     instrument-averaged signal of instrument.py and I_beam the current the detector
     would give if it caught the whole beam;
  2. times the lamp's power P(t)/P0 (drift, arc jumps, flicker) and the shutter's
     transmission (a 10 ms mechanical ramp), plus the cell's dark current;
  3. through the selected amplifier stage and the ADC (electronics.py), the input taken
     as linear in time since the previous conversion;
  4. the reference channel: 10 % of the beam, the reference cell's share of it, its own
     amplifier, the same instant.

Signal level: the beam's current density on axis is 40 A/m^2 (a V(lambda)-filtered
silicon cell in a ~200 W/m^2 xenon beam), so I_beam = 40 A/m^2 * 2 pi sigma^2; with the
default 10 mm beam I_beam = 1.6 mA and the empty-holder peak 0.95 mA, diffuse samples
give ~1e-8 A and their grazing tails 1e-10 A: the 1995 rig's 1e-10..1e-3 A (3.2.4.1).

Determinism: every random quantity comes from numpy PCG64 streams seeded by (seed,
purpose), drawn in conversion order; the optical tables are pure functions of position.
The same seed and the same firmware commands therefore give bit-identical counts.
"""
from __future__ import annotations

import math

import numpy as np

from . import electronics as el
from .beam import Beam
from .geometry import RigGeometry
from .lamp import SPLIT_FRACTION, Lamp, reference_share
from .optics import Optics
from .options import parse
from .plant import Plant
from .samples import get_sample

BEAM_CURRENT_DENSITY_A_PER_M2 = 40.0
SHUTTER_RAMP_US = 10_000
NOISE_BLOCK = 8192


class PhysicalPlant(Plant):
    def __init__(self, sample, seed: int = 0, ideal: bool = False, beam_diameter_mm: float = 10.0,
                 misalign_az_deg: float = 0.0, misalign_el_deg: float = 0.0, tilt_deg: float = 0.0,
                 tilt_azimuth_deg: float = 0.0, lamp_drift_pct: float = 2.0, arc_jump_interval_s: float = 300.0,
                 arc_jump_pct: float = 1.0, flicker_pct: float = 0.05, lag: bool = True):
        self.sample = sample
        self.seed = int(seed)
        self.ideal = bool(ideal)
        self.geometry = RigGeometry(misalign_az_deg, misalign_el_deg, tilt_deg, tilt_azimuth_deg, self.axes)
        self.beam_nominal = Beam(diameter_m=beam_diameter_mm * 1e-3)
        sigma = self.beam_nominal.footprint_sigma_m
        self.beam_current_a = BEAM_CURRENT_DENSITY_A_PER_M2 * 2.0 * math.pi * sigma**2
        self.lamp = Lamp(seed, ideal, lamp_drift_pct, arc_jump_interval_s, arc_jump_pct, flicker_pct)
        self.optics = Optics(sample, self.geometry, self.beam_nominal,
                             self.beam_current_a * self.beam_nominal.detector_solid_angle_sr)
        self._lamp_on = True                # a lamp failure puts it out (faults: lamp_failure)
        self.lamp_supply = None             # the lab's supply (lamp_supply.py) once a lab switches it
        self._sample_optics = self.optics   # what the holder holds when the sample is in
        self._face_optics = {"front": self.optics}   # the sample by the face that meets the beam
        self.face = "front"
        self._empty_optics: Optics | None = None
        self._beam = self.beam_nominal

        def stream(k):
            return np.random.Generator(np.random.PCG64(np.random.SeedSequence([self.seed, k])))

        params = stream(1)
        stages = el.make_stages(params, ideal)
        if not lag:  # no bandwidth limit: tau -> ~0 (for tests of the static transfer)
            stages = [el.Stage(s.gain_v_per_a, 1e-9, s.offset_v, s.noise_a_rthz) for s in stages]
        self.detector = el.Amplifier(stages, el.AdcChannel(params, ideal), noise=not ideal)
        ref_gain = el.REFERENCE_GAIN_V_PER_A * (1.0 if ideal else 1.0 + float(np.clip(params.normal(0, 1e-3), -3e-3, 3e-3)))
        ref_offset = 0.0 if ideal else float(params.normal(0.0, 30e-6))
        ref_noise = 0.0 if ideal else math.sqrt(el.KT4 / el.REFERENCE_GAIN_V_PER_A + el.OPAMP_CURRENT_NOISE**2)
        self.reference = el.Amplifier([el.Stage(ref_gain, el.REFERENCE_TAU_US * 1e-6 if lag else 1e-9, ref_offset, ref_noise)],
                                      el.AdcChannel(params, ideal), noise=not ideal)
        self.dark_a = 0.0 if ideal else el.DARK_CURRENT_A * (1.0 + 0.3 * float(params.normal()))
        self.pickup_a = 0.0 if ideal else el.PICKUP_CURRENT_A
        self._el_rad_per_step = float(self.geometry.rad_per_step[3])
        self._noise = stream(2)
        self._z: list[float] = []
        self._zi = 0
        self._rig = None
        # conversion-to-conversion state
        self._t_prev: int | None = None
        self._period = 0
        self._i_prev = 0.0
        self._r_prev = 0.0
        self._shutter_state = False
        self._shutter_t = -(10**12)
        self._epoch = 0
        self._epoch_end = self.lamp.end_of_epoch_us(0)
        self._level = 1.0
        self._ref_share = reference_share(self.beam_nominal)
        self.conversions = 0

    # -- Plant interface -------------------------------------------------------------------
    def attach(self, rig) -> None:
        super().attach(rig)
        self._rig = rig

    # -- faults (gonio_sim.faults) -----------------------------------------------------------
    def inject(self, kind: str) -> None:
        """lamp_failure: the arc goes out (no light on either detector); lamp_restore: it strikes again."""
        if kind == "lamp_failure":
            self._lamp_on = False
            self._rig.set_inputs(lamp_ready=False)
        elif kind == "lamp_restore":
            self._lamp_on = True
            self._rig.set_inputs(lamp_ready=True)
        else:
            raise ValueError(f"the physical plant has no fault {kind!r}")

    # -- the operator's hands (gonio_sim.rig.Operator) --------------------------------------
    def remove_sample(self) -> None:
        """Empties the holder: the detector then sees the beam itself (the reference)."""
        if self._empty_optics is None:
            self._empty_optics = Optics(get_sample("empty"), self.geometry, self.beam_nominal, self.optics.scale)
        self._empty_optics.set_beam(self._beam)
        self.optics = self._empty_optics

    def insert_sample(self) -> None:
        """Puts the rig's sample (back) into the holder."""
        self._sample_optics.set_beam(self._beam)
        self.optics = self._sample_optics

    def turn_sample(self) -> str:
        """Turns the sample in the holder over (180 deg about its own y axis,
        RigGeometry.turned): the other face then meets the beam, and the sample is
        evaluated with every direction mapped into its front frame.  Returns the face
        that now meets the beam; ValueError when the holder is empty."""
        if self.optics is not self._sample_optics:
            raise ValueError("the sample holder is empty: insert the sample before turning it over")
        self.face = "back" if self.face == "front" else "front"
        optics = self._face_optics.get(self.face)
        if optics is None:
            optics = self._face_optics[self.face] = Optics(self.sample, self.geometry.turned(), self.beam_nominal,
                                                           self.optics.scale)
        self._sample_optics = optics
        self.insert_sample()
        return self.face

    def _normals(self) -> list:
        self._z = self._noise.standard_normal(NOISE_BLOCK).tolist()
        self._zi = 0
        return self._z

    def _lamp_state_change(self, t_us: int) -> None:
        self._epoch = self.lamp.epoch(t_us)
        self._epoch_end = self.lamp.end_of_epoch_us(self._epoch)
        st = self.lamp.state(self._epoch)
        self._level = 1.0 + st.level
        beam = self.beam_nominal.with_state(width_scale=st.width_scale, source_offset_rad=st.source_offset_rad,
                                            footprint_offset_m=st.footprint_offset_m)
        self._beam = beam
        self.optics.set_beam(beam)
        self._ref_share = reference_share(beam)

    def _period_us(self, t_us: int) -> tuple[int, bool]:
        """The conversion period, and whether this conversion continues the previous one."""
        if self._t_prev is not None and t_us - self._t_prev == self._period:
            return self._period, True
        period = self._rig.sil.outputs().adc_period_us if self._rig is not None else 0
        if period <= 0:
            period = (t_us - self._t_prev) if self._t_prev is not None else 500
        return period, self._t_prev is not None and t_us - self._t_prev == period

    def _shutter(self, t_us: int, shutter_open: bool, continuing: bool, period: int) -> float:
        if shutter_open != self._shutter_state:
            self._shutter_state = shutter_open
            # seen moving during acquisition: it moved in the last period; else long ago
            self._shutter_t = t_us - period // 2 if continuing else -(10**12)
        f = (t_us - self._shutter_t) / SHUTTER_RAMP_US
        f = 1.0 if f >= 1.0 else (f if f > 0.0 else 0.0)
        return f if shutter_open else 1.0 - f

    def convert(self, t_us, steps, gain_stage, shutter_open):
        period, continuing = self._period_us(t_us)
        if t_us >= self._epoch_end:
            self._lamp_state_change(t_us)
        transmission = self._shutter(t_us, shutter_open, continuing, period)
        z = self._z
        zi = self._zi
        if zi + 7 > len(z):
            z = self._normals()
            zi = 0
        self._zi = zi + 7
        power = (1.0 + self.lamp.drift(t_us)) * self._level * (1.0 + self.lamp.flicker * z[zi])
        if not self._lamp_on:
            power = 0.0
        elif self.lamp_supply is not None:   # off, striking or warming up
            power *= self.lamp_supply.factor(t_us)
        beam_on = transmission * power
        optical = self.optics.current(steps) * beam_on if beam_on > 0.0 else 0.0
        i_det = optical + self.dark_a + self.pickup_a * math.sin(steps[3] * self._el_rad_per_step)
        i_ref = SPLIT_FRACTION * self.beam_current_a * self._ref_share * beam_on
        if not continuing:
            self.detector.settle(i_det, gain_stage)
            self.reference.settle(i_ref, 0)
            self._i_prev, self._r_prev = i_det, i_ref
        v_det = self.detector.convert(self._i_prev, i_det, gain_stage, period, z[zi + 1], z[zi + 2], z[zi + 3])
        v_ref = self.reference.convert(self._r_prev, i_ref, 0, period, z[zi + 4], z[zi + 5], z[zi + 6])
        self._i_prev, self._r_prev = i_det, i_ref
        self._t_prev, self._period = t_us, period
        self.conversions += 1
        return el.quantise(v_det), el.quantise(v_ref)


def make_plant(sample=None, seed=0, **options) -> PhysicalPlant:
    """The physical plant for `sample` (default: the empty holder) with the rig options
    of options.OPTIONS; options may be strings (from a URI query).  registry.make_rig()
    calls it with the bus's options."""
    opts = parse({"seed": seed, **options})
    return PhysicalPlant(get_sample(sample), **opts)
