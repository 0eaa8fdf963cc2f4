"""BRTF models: vectorised evaluation on arrays of directions, named bounded parameters,
the two-stage model valid for every incidence, hemispherical integrals and the adaptive
discretisation.

    make_model(spec, side)          a per-incidence model ("cosgauss", "lambert+gauss", ...)
    TwoStageModel                   parameters as functions of theta_in; JSON round trip
    model_hemispherical(...)        tau_dh / rho_dh of a per-incidence model
    adapt(...), achieved_error(...) adaptive octahedron discretisation (adaptive.py)
"""
from .base import Model, Parameter
from .directions import side_frame
from .quadrature import integrate_projected, model_hemispherical
from .registry import MODEL_NAMES, make_model
from .two_stage import ParameterCurve, SideModel, TwoStageModel

__all__ = ["Model", "Parameter", "make_model", "MODEL_NAMES", "side_frame",
           "TwoStageModel", "SideModel", "ParameterCurve", "integrate_projected", "model_hemispherical"]
