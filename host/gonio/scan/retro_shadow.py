"""The directions around the lamp that the detector cannot measure.

Near the retro-reflection direction x_in (the lamp, azimuth 0 and elevation 0 for every
incidence: DESIGN.md 3) the detector head stands in the incident beam and shadows it:
a detector there sees the sample lit by part of the beam, and beyond the head's own
direction the lamp housing is in the way.  Those directions are neither planned nor
integrated as data: within `radius_deg` of x_in the reflection hemisphere is a hole, a
missing region with its own estimate (gonio.sphere.missing_hole).

The default radius covers the simulated rig and a rig like it: the head is a disk of
20 mm radius at r = 1 m (1.15 deg); it shadows where it overlaps the beam, whose radius
at the head is the footprint's (the largest beam, 25 mm, to three sigma of its
Gaussian profile: 18.75 mm) plus the source's divergence over that metre (4 mm): 42.75
mm, 2.45 deg, rounded up to 2.5 deg.  A rig with another head or beam states its own
(`gonio measure --retro-exclusion-deg`, recorded in the raw file).

A specular reflection (a delta at the mirror direction, 2 theta_in from x_in) is seen
through the beam kernel, which reaches SPECULAR_REACH_DEG from its centre (the source
disk's 0.23 deg, the aperture's 0.26 deg and three sigma of the footprint's 0.15-deg
blur): when any of that falls inside the shadow, the specular peak cannot be measured
whole, and the hole grows to hold all of it (hole_radius_deg), so that a clipped peak
is never integrated as if it were complete.
"""
from __future__ import annotations

import math

import numpy as np

LAMP_AZIMUTH_DEG = 0.0            # the lamp on +X_lab (DESIGN.md 3)
RETRO_EXCLUSION_DEG = 2.5         # default shadow radius about x_in (module docstring)
SPECULAR_REACH_DEG = 1.0          # the beam kernel's reach about a delta's direction


def check_radius_deg(radius_deg: float) -> float:
    r = float(radius_deg)
    if not 0.0 <= r < 30.0:
        raise ValueError(f"retro exclusion radius {radius_deg!r} deg: expected 0..30 deg about the lamp direction")
    return r


def specular_clear(theta_in_deg: float, radius_deg: float = RETRO_EXCLUSION_DEG) -> bool:
    """Whether the specular peak of incidence theta_in lies wholly outside the shadow."""
    return 2.0 * abs(float(theta_in_deg)) - SPECULAR_REACH_DEG >= radius_deg


def hole_radius_deg(theta_in_deg: float, radius_deg: float = RETRO_EXCLUSION_DEG) -> float:
    """Radius about x_in of the reflection hemisphere's hole: the shadow, or, when the
    specular peak reaches into it, as far as the peak reaches."""
    if specular_clear(theta_in_deg, radius_deg):
        return float(radius_deg)
    return max(float(radius_deg), 2.0 * abs(float(theta_in_deg)) + SPECULAR_REACH_DEG)


def excluded_half_width_deg(offset_deg: float, radius_deg: float) -> float:
    """Half-width, along a detector line, of its stretch within radius_deg of the lamp.
    A line of either family at offset_deg across from the lamp (an elevation line at
    azimuth offset_deg from it, an azimuth line at elevation offset_deg) meets the cap
    cos(gamma) = cos(e) cos(a) >= cos(radius) where |along| < acos(cos r / cos offset);
    0 where it passes beside it."""
    r, c = math.radians(radius_deg), math.radians(offset_deg)
    if abs(c) >= r:
        return 0.0
    return math.degrees(math.acos(min(1.0, math.cos(r) / math.cos(c))))


def within_deg(x_out, x_in, radius_deg: float) -> np.ndarray:
    """(N,) bool: sample-frame directions x_out (N, 3) within radius_deg of x_in (3,)."""
    x = np.asarray(x_out, dtype=float).reshape(-1, 3)
    return x @ np.asarray(x_in, dtype=float) > math.cos(math.radians(radius_deg))
