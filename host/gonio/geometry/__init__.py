"""Axis positions <-> directions in the sample frame (DESIGN.md 3), the host's own
implementation: the simulator has its own, so each checks the other."""

from .frames import (  # noqa: F401
    DetectorOffsets, axes_for_incidence, detector_direction_lab, detector_for_exit, exit_direction,
    incidence_direction, sample_orientation, theta_phi_deg, unit_from_theta_phi_deg)
