"""The angle a one-dimensional building block (cosine powers, polynomials) is written in.

The split of [5.1]: BRTF = BRTF_1(theta_in, theta_scatter) + BRTF_2(theta_in, theta_out),
a part about the forward direction and a part about the normal.  A block therefore takes
either the angle to the outgoing hemisphere's normal ('normal') or the angle to the
forward (or mirror) direction ('scatter').
"""
from __future__ import annotations

import numpy as np

from .directions import SideFrame

VARIABLES = ("normal", "scatter")


def check_variable(variable: str) -> str:
    if variable not in VARIABLES:
        raise ValueError(f"angle variable must be one of {VARIABLES}, got {variable!r}")
    return variable


def cosine(frame: SideFrame, variable: str) -> np.ndarray:
    """Cosine of the chosen angle (clipped to [-1, 1])."""
    c = frame.oc if variable == "normal" else frame.cos_scatter
    return np.clip(c, -1.0, 1.0)


def cal_cosine(variable: str) -> str:
    """The same cosine in .cal syntax, from the arguments th, o1, oc."""
    if variable == "normal":
        return "gonio_clip1(oc)"
    return "gonio_clip1(-sin(th)*o1 + cos(th)*oc)"


def suffix(variable: str) -> str:
    """Spec suffix: '' for the normal, '_scatter' for the forward direction."""
    return "" if variable == "normal" else "_scatter"
