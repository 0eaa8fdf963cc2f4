"""The detector head in the beam: near the retro-reflection direction the detector sits
between the lamp and the sample and shadows the incident beam.

The head is a disk of radius 20 mm (the cell's housing behind the 9 mm aperture) at
r = 1 m on the lamp's side; the beam there is the Gaussian cross-section widened by the
source's divergence over that metre.  The fraction of the beam that still reaches the
sample is one minus the Gaussian's mass on the disk (Rice distribution).  It multiplies
the whole optical signal; only detector directions with a component toward the lamp can
shadow.  The truth API (truth.py) describes the sample, not the rig, and leaves it out.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from .beam import Beam

HEAD_RADIUS_M = 20e-3


def unblocked_fraction(d_lab, beam: Beam) -> np.ndarray:
    """Fraction of the beam not shadowed by the detector head at lab directions d_lab (J, 3)."""
    d = np.atleast_2d(d_lab)
    out = np.ones(len(d))
    r = beam.distance_m
    sigma = math.hypot(beam.footprint_sigma_m, 0.5 * beam.source_radius_rad * r)
    cy = d[:, 1] * r - beam.footprint_offset_m[0]
    cz = d[:, 2] * r - beam.footprint_offset_m[1]
    mu = np.hypot(cy, cz)
    near = (d[:, 0] > 0) & (mu < HEAD_RADIUS_M + 8.0 * sigma)
    if np.any(near):
        out[near] = stats.ncx2.sf((HEAD_RADIUS_M / sigma) ** 2, 2, (mu[near] / sigma) ** 2)
    return out
