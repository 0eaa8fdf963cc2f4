"""BRTF models: vectorised evaluation on arrays of directions, named bounded parameters,
the two-stage model valid for every incidence, and its integrals and checks.

    make_model(spec, side)        a per-incidence model ("cosgauss", "lambert+gauss", ...)
    TwoStageModel                 parameters as functions of theta_in, JSON round trip
"""
from .base import Model, Parameter
from .directions import side_frame, unit_vectors_deg, angles_deg
from .registry import MODEL_NAMES, make_model

__all__ = ["Model", "Parameter", "make_model", "MODEL_NAMES", "side_frame", "unit_vectors_deg", "angles_deg"]
