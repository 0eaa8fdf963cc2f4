"""Example models with known parameters: inputs for synthetic data, tests, benchmarks and
the documentation (not measurements).

AEROGEL_1995: the cosgauss parameters the dissertation reports for aerogel (1.8 cm
granulate between float glass, sample "interpane+aerogel+hor") at theta_in = 0 and 30 deg.
Its a1 < 0 makes the verbatim 1995 formula (cosgauss1995) negative near grazing, which the
checks report; cosgauss keeps the diffuse part >= 0.

aerogel_like(): a two-stage cosgauss model shaped like fig. 6.15 (peak moving toward the
normal at large theta_in), but with a1 > 0 so that it is physical everywhere.
"""
from __future__ import annotations

from .registry import make_model
from .two_stage import LEGACY_VARIABLE, ParameterCurve, SideModel, TwoStageModel

AEROGEL_1995 = {
    0.0: (-0.0281151, 0.21526, 0.688977, 0.0626942, 1.83586, 0.0120551),
    30.0: (-0.0565344, 0.141663, 0.339184, 0.0539735, 0.559945, 0.210011),
}
AEROGEL_1995_SIGMA_0 = (0.00017, 0.00013, 0.0012, 9.5e-05, 0.0061, 0.0019)

AEROGEL_LIKE_COEFFICIENTS = {"a1": [0.01], "a2": [0.20, -0.12], "a3": [0.7, -0.4], "a4": [0.06, -0.01],
                             "a5": [1.8, -1.4], "a6": [0.01, 0.2, 0.0, -0.6]}


def two_stage_from(spec: str, coefficients: dict, side: str = "transmission",
                   theta_in_range_deg=(0.0, 89.0), sample_name: str = "example",
                   variable: str = LEGACY_VARIABLE) -> TwoStageModel:
    """A one-sided TwoStageModel from {parameter: polynomial coefficients in theta_in/90}
    (the examples were written in the dissertation's variable; variable="1-cos" for
    coefficients in the fitted models' 1 - cos(theta_in))."""
    m = make_model(spec, side)
    missing = set(m.param_names) - set(coefficients)
    if missing:
        raise ValueError(f"coefficients missing for {sorted(missing)} of {spec}")
    part = SideModel(m, [ParameterCurve(n, coefficients[n], variable=variable) for n in m.param_names])
    return TwoStageModel(theta_in_range_deg, sample_name=sample_name, **{side: part})


def aerogel_like() -> TwoStageModel:
    """The aerogel-like two-stage cosgauss model of the module docstring."""
    return two_stage_from("cosgauss", AEROGEL_LIKE_COEFFICIENTS, sample_name="aerogel-like")
