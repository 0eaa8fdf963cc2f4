"""Directions in the sample frame (DESIGN.md 3): (theta, phi) <-> unit vectors
(directions.py) and axis positions <-> directions (frames.py), the host's own
implementation: the simulator has its own, so each checks the other."""

from .directions import (  # noqa: F401
    REFLECTION, SIDES, TRANSMISSION, angles_deg_from_unit_vectors, check_side, unit_vectors_from_angles_deg)
from .frames import (  # noqa: F401
    DetectorOffsets, axes_for_incidence, detector_direction_lab, detector_for_exit, exit_direction,
    incidence_direction, sample_orientation)
