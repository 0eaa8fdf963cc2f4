"""Ground truth of the simulated samples, in the units people use (degrees, 1/sr).

    from gonio_sim import truth
    truth.tau_dh("aerogel", 30)                      # exact direct-hemispherical transmittance
    truth.rho_dh("clear", 60)
    truth.brtf("polymer", 0, 0, [180, 175], [0, 0])  # the finite BRTF at directions
    truth.instrument_brtf("clear", 0, 0, 180, 0)     # what a perfect host measures (eq. 3.3)
    truth.tau_dh("laminate", 30, face="back")        # lit on its back face, angles in that face's frame

instrument_brtf is the BRTF seen through the rig's kernel (source disk, footprint,
aperture; instrument.py) for an aligned rig with the default lamp state: the value a host
that applies eq. 3.3 to noise-free, drift-free signals recovers.  A sample is a name,
a 'module:attr' plug-in, 'pabopto:FILES' or a Sample object (samples.get_sample).
"""
from __future__ import annotations

import math

import numpy as np

from . import instrument
from .beam import Beam
from .geometry import TURN_OVER, direction, theta_phi
from .samples import Sample, get_sample
from .samples.base import incidence


FACES = ("front", "back")


def _sample(s) -> Sample:
    return s if isinstance(s, Sample) else get_sample(s)


def front_frame_deg(theta_deg, phi_deg, face: str = "front"):
    """(theta, phi) in degrees in the sample's front frame of a direction given in the
    frame of `face`: the back face's frame is the front frame turned 180 deg about y,
    (x, y, z)_back = (-x, y, -z)_front, so theta -> 180 - theta, phi -> 180 - phi."""
    if face not in FACES:
        raise ValueError(f"face {face!r}: expected one of {', '.join(FACES)}")
    if face == "front":
        return theta_deg, phi_deg
    return 180.0 - np.asarray(theta_deg, dtype=float), np.mod(180.0 - np.asarray(phi_deg, dtype=float), 360.0)


def tau_dh(sample, theta_in_deg: float, phi_in_deg: float = 0.0, face: str = "front") -> float:
    """Exact direct-hemispherical transmittance of the incidence (theta_in, phi_in) on
    `face`, in that face's frame."""
    t, p = front_frame_deg(theta_in_deg, phi_in_deg, face)
    return _sample(sample).tau_dh(float(t), float(p))


def rho_dh(sample, theta_in_deg: float, phi_in_deg: float = 0.0, face: str = "front") -> float:
    t, p = front_frame_deg(theta_in_deg, phi_in_deg, face)
    return _sample(sample).rho_dh(float(t), float(p))


def _directions(theta_out_deg, phi_out_deg):
    t = np.atleast_1d(np.asarray(theta_out_deg, dtype=float))
    p = np.atleast_1d(np.asarray(phi_out_deg, dtype=float))
    t, p = np.broadcast_arrays(t, p)
    if np.any((t < 0) | (t > 180)):
        raise ValueError(f"theta_out {t.tolist()} deg: expected 0..180")
    return direction(np.deg2rad(t), np.deg2rad(p))


def brtf(sample, theta_in_deg: float, phi_in_deg: float, theta_out_deg, phi_out_deg,
         face: str = "front") -> np.ndarray:
    """The finite part of the BRTF (1/sr) at the given outgoing directions; on `face`,
    every angle in that face's frame."""
    s = _sample(sample)
    t_in, p_in = front_frame_deg(theta_in_deg, phi_in_deg, face)
    x_out = _directions(*front_frame_deg(np.asarray(theta_out_deg, dtype=float),
                                         np.asarray(phi_out_deg, dtype=float), face))
    return s.brtf(np.broadcast_to(incidence(float(t_in), float(p_in)), x_out.shape), x_out)


def instrument_signal(sample, theta_in_deg: float, phi_in_deg: float, theta_out_deg, phi_out_deg,
                      beam: Beam | None = None, beam_diameter_mm: float = 10.0, face: str = "front") -> np.ndarray:
    """I / Sigma (1/sr): the detector current relative to the empty-holder beam's
    solid-angle integral, at the given detector directions; on `face`, every angle in
    that face's frame (the rig posed for the incidence on the turned sample)."""
    front_frame_deg(0.0, 0.0, face)                 # the face checked
    s = _sample(sample)
    beam = beam or Beam(diameter_m=beam_diameter_mm * 1e-3)
    x_out = _directions(theta_out_deg, phi_out_deg)
    x_in, eb, ab = instrument.canonical_frames(math.radians(theta_in_deg), math.radians(phi_in_deg), x_out)
    if face == "back":      # the sample turned over: its model sees every vector in its front frame
        x_in, x_out, eb, ab = (v @ TURN_OVER for v in (x_in, x_out, eb, ab))
    return instrument.signal(s, x_in, x_out, beam, eb, ab)


def instrument_brtf(sample, theta_in_deg: float, phi_in_deg: float, theta_out_deg, phi_out_deg,
                    beam: Beam | None = None, beam_diameter_mm: float = 10.0, face: str = "front") -> np.ndarray:
    """The instrument-averaged BRTF (1/sr), eq. 3.3 applied to the ideal signal:
    I / (|cos theta_out| Sigma); on `face`, angles in that face's frame."""
    x_out = _directions(theta_out_deg, phi_out_deg)
    c = np.abs(x_out[:, 2])
    if np.any(c < 1e-9):
        raise ValueError("theta_out = 90 deg: eq. 3.3 divides by cos(theta_out); expected a direction off the plane")
    return instrument_signal(sample, theta_in_deg, phi_in_deg, theta_out_deg, phi_out_deg, beam,
                             beam_diameter_mm, face) / c


def singular_parts(sample, theta_in_deg: float, phi_in_deg: float = 0.0) -> list[dict]:
    """The deltas, rings and bands of one incidence, described in degrees."""
    s = _sample(sample)
    x = incidence(theta_in_deg, phi_in_deg)
    out = []
    for d in s.deltas(x):
        t, p = theta_phi(d.direction)
        out.append({"kind": "delta", "theta_out_deg": math.degrees(t), "phi_out_deg": math.degrees(p),
                    "weight": d.weight})
    for r in s.rings(x):
        out.append({"kind": "ring", "theta_out_deg": math.degrees(r.theta_rad), "weight": float(np.sum(r.weights))})
    for b in s.bands(x):
        out.append({"kind": "band", "eta_deg": [math.degrees(v) for v in b.eta_rad],
                    "beta_deg": [math.degrees(v) for v in b.beta_rad], "brtf_sr": b.value, "weight": b.flux})
    return out
