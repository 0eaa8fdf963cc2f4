"""Gaussian lobe about the (tilted) forward direction, in the angle to its axis:

    BRTF = A exp(-beta^2 / (2 w^2)),    beta = angle between x_out and the lobe axis

The axis is the forward direction (straight through, or the mirror direction in
reflection) tilted by `tilt_deg` in the plane of incidence, away from the normal for
positive tilt.  Tilting within the plane keeps the parameters regular for a lobe at the
normal (no azimuth of the axis that would be undetermined there).
"""
from __future__ import annotations

import numpy as np

from .base import Model, Parameter, weighted_linear_solve
from .calsyntax import cal_args
from .directions import SideFrame, forward_direction

_PARAMETERS = (
    Parameter("amplitude", "1/sr", 0.0, 1e7, "peak value of the lobe"),
    Parameter("width_deg", "deg", 0.01, 90.0, "standard deviation of the angle to the axis"),
    Parameter("tilt_deg", "deg", -90.0, 90.0, "tilt of the axis from the forward direction in the plane "
              "of incidence (positive away from the normal)"),
)


class GaussianLobe(Model):
    """Gaussian in the angle to the tilted forward direction."""

    kind = "gauss"

    @property
    def parameters(self):
        return _PARAMETERS

    @property
    def amplitude_of(self):
        return {"width_deg": "amplitude", "tilt_deg": "amplitude"}

    def evaluate(self, p, frame: SideFrame):
        amplitude, width_deg, tilt_deg = p
        beta = np.arccos(np.clip(frame.cos_to_axis(np.radians(tilt_deg)), -1.0, 1.0))
        w = np.radians(width_deg)
        return amplitude * np.exp(-0.5 * (beta / w) ** 2)

    def lobe_axis(self, params, x_in):
        return forward_direction(x_in, self.side, np.radians(float(np.asarray(params)[2])))

    def initial_guesses(self, frame, values, sigma):
        i_max = int(np.argmax(values))
        theta_peak = np.arctan2(-frame.o1[i_max], frame.oc[i_max])
        tilt = float(np.clip(np.degrees(theta_peak - frame.theta_in_rad[i_max]), -89.0, 89.0))
        candidates = []
        for t in (0.0, tilt):
            for w in (0.5, 2.0, 8.0, 25.0):
                col = self.brtf_frame([1.0, w, t], frame)[:, None]
                (a,), chi2 = weighted_linear_solve(col, values, sigma)
                candidates.append((chi2, self.clip_to_bounds([max(a, 1e-9), w, t])))
        candidates.sort(key=lambda c: c[0])
        return [c[1] for c in candidates]

    def cal_definitions(self, fname):
        return (
            f"{{ Gaussian lobe: p1 amplitude, p2 width (deg), p3 tilt (deg) }}\n"
            f"{fname}(th, o1, o2, oc, {cal_args(3)}) = p1*exp(-0.5*gonio_sq({fname}_b(th, o1, oc, p3)/(p2*PI/180)));\n"
            f"{fname}_b(th, o1, oc, p3) = gonio_acos(-sin(th + p3*PI/180)*o1 + cos(th + p3*PI/180)*oc);\n"
        )
