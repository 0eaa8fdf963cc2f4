"""Ground truth of the simulated samples, in the units people use (degrees, 1/sr).

    from gonio_sim import truth
    truth.tau_dh("aerogel", 30)                      # exact direct-hemispherical transmittance
    truth.rho_dh("clear", 60)
    truth.brtf("polymer", 0, 0, [180, 175], [0, 0])  # the finite BRTF at directions
    truth.instrument_brtf("clear", 0, 0, 180, 0)     # what a perfect host measures (eq. 3.3)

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
from .geometry import direction, theta_phi
from .samples import Sample, get_sample
from .samples.base import incidence


def _sample(s) -> Sample:
    return s if isinstance(s, Sample) else get_sample(s)


def tau_dh(sample, theta_in_deg: float, phi_in_deg: float = 0.0) -> float:
    return _sample(sample).tau_dh(theta_in_deg, phi_in_deg)


def rho_dh(sample, theta_in_deg: float, phi_in_deg: float = 0.0) -> float:
    return _sample(sample).rho_dh(theta_in_deg, phi_in_deg)


def _directions(theta_out_deg, phi_out_deg):
    t = np.atleast_1d(np.asarray(theta_out_deg, dtype=float))
    p = np.atleast_1d(np.asarray(phi_out_deg, dtype=float))
    t, p = np.broadcast_arrays(t, p)
    if np.any((t < 0) | (t > 180)):
        raise ValueError(f"theta_out {t.tolist()} deg: expected 0..180")
    return direction(np.deg2rad(t), np.deg2rad(p))


def brtf(sample, theta_in_deg: float, phi_in_deg: float, theta_out_deg, phi_out_deg) -> np.ndarray:
    """The finite part of the BRTF (1/sr) at the given outgoing directions."""
    s = _sample(sample)
    x_out = _directions(theta_out_deg, phi_out_deg)
    return s.brtf(np.broadcast_to(incidence(theta_in_deg, phi_in_deg), x_out.shape), x_out)


def instrument_signal(sample, theta_in_deg: float, phi_in_deg: float, theta_out_deg, phi_out_deg,
                      beam: Beam | None = None, beam_diameter_mm: float = 10.0) -> np.ndarray:
    """I / Sigma (1/sr): the detector current relative to the empty-holder beam's
    solid-angle integral, at the given detector directions."""
    s = _sample(sample)
    beam = beam or Beam(diameter_m=beam_diameter_mm * 1e-3)
    x_out = _directions(theta_out_deg, phi_out_deg)
    x_in, eb, ab = instrument.canonical_frames(math.radians(theta_in_deg), math.radians(phi_in_deg), x_out)
    return instrument.signal(s, x_in, x_out, beam, eb, ab)


def instrument_brtf(sample, theta_in_deg: float, phi_in_deg: float, theta_out_deg, phi_out_deg,
                    beam: Beam | None = None, beam_diameter_mm: float = 10.0) -> np.ndarray:
    """The instrument-averaged BRTF (1/sr), eq. 3.3 applied to the ideal signal:
    I / (|cos theta_out| Sigma)."""
    x_out = _directions(theta_out_deg, phi_out_deg)
    c = np.abs(x_out[:, 2])
    if np.any(c < 1e-9):
        raise ValueError("theta_out = 90 deg: eq. 3.3 divides by cos(theta_out); expected a direction off the plane")
    return instrument_signal(sample, theta_in_deg, phi_in_deg, theta_out_deg, phi_out_deg, beam,
                             beam_diameter_mm) / c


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
