"""The "cosgauss" model of the 1995 dissertation [5.2] as its Radiance function file
(appendix B.2, "fit-cosgauss-interpane+aerogel+hor-30") evaluates it, with one change:
its diffuse part is kept non-negative.

    BRTF = max(0, m1) + m3                           ("cosgauss"; the file: m1 + m3)
    m1   = a1 + a2 * pow(c, a3)                      pow(a, b) = exp(b log a)
    m3   = if(1 - t, a4 * exp(-t*t * a5 * 10), 0)
    c    = Rdot = |cos(theta_out)|                   (cosine to the outgoing hemisphere's normal)
    t    = Acos(ls . D) / (PI/2)                     D = -x_out
    ls   = direction at polar angle theta_in + a6*PI/18 and azimuth atan2(y_in, x_in)

so t is the angle between x_out and the forward direction tilted by 10*a6 degrees in
the plane of incidence (away from the normal for a6 > 0; the negative a6 of aerogel at
large theta_in moves the peak toward the normal), divided by 90 degrees, and the lobe is
cut off beyond 90 degrees from that axis.  The file takes a3's power through exp/log;
here pow(0, a3) is 0 (the grazing limit), where Radiance's log(0) would give -inf.
On the reflection side the same formula is written about the mirror direction.

Why max(0, m1): with a1 < 0 (aerogel) the file's m1 turns negative within a few degrees
of grazing (below theta_out = 93 deg at theta_in = 0, 98 deg at 60 deg), where a real
sample -- and the simulator's aerogel, which clips it the same way -- transmits only the
lobe.  Fitting the unclipped formula to such data puts thousands of points near grazing
tens of thousands of sigma off (the measured BRTF is ~0 there, the model -a1); even the
robust loss lets them pull the exponent and the lobe, and the outlier step then
discards good points too (the demo's aerogel fit: chi^2/dof 25 / 1463 / 335841 at
0 / 30 / 60 deg, 6-13 thousand points discarded).  With the clip the kink at
c0 = (-a1/a2)^(1/a3) is a fitted feature.  "cosgauss1995" is the file verbatim (negative
near grazing, which the checks report), for reproducing the 1995 numbers.

Aerogel (1.8 cm granulate between float glass) at theta_in = 0: a1 = -0.0281151,
a2 = 0.21526, a3 = 0.688977, a4 = 0.0626942, a5 = 1.83586, a6 = 0.0120551.
"""
from __future__ import annotations

import numpy as np

from .base import Model, Parameter, weighted_linear_solve
from .calsyntax import cal_args
from .directions import SideFrame, forward_direction

_PARAMETERS = (
    Parameter("a1", "1/sr", -10.0, 1e3, "constant part of the BRTF (may be negative, as for aerogel)"),
    Parameter("a2", "1/sr", 0.0, 1e4, "amplitude of the cosine-power (multiply scattered) part"),
    Parameter("a3", "1", 0.0, 100.0, "exponent of |cos theta_out| in the cosine-power part"),
    Parameter("a4", "1/sr", 0.0, 1e6, "amplitude of the Gaussian forward lobe"),
    Parameter("a5", "1", 1e-4, 1e6, "lobe sharpness: exp(-10 a5 t^2), t = angle to the lobe axis / 90 deg"),
    Parameter("a6", "10 deg", -9.0, 9.0, "tilt of the lobe axis from the forward direction in the plane "
              "of incidence, in units of 10 deg (positive away from the normal)"),
)


class CosGauss(Model):
    """Cosine power about the normal plus a Gaussian lobe about the tilted forward direction."""

    kind = "cosgauss"

    def __init__(self, side: str = "transmission", clip_diffuse: bool = True):
        super().__init__(side)
        self.clip_diffuse = bool(clip_diffuse)
        if not self.clip_diffuse:
            self.kind = "cosgauss1995"

    @property
    def parameters(self):
        return _PARAMETERS

    @property
    def amplitude_of(self):
        return {"a3": "a2", "a5": "a4", "a6": "a4"}

    def evaluate(self, p, frame: SideFrame):
        a1, a2, a3, a4, a5, a6 = p
        c = frame.oc
        m1 = a1 + a2 * np.where(c > 0.0, np.exp(a3 * np.log(np.where(c > 0.0, c, 1.0))), 0.0)
        if self.clip_diffuse:
            m1 = np.maximum(m1, 0.0)
        t = np.arccos(np.clip(frame.cos_to_axis(a6 * np.pi / 18.0), -1.0, 1.0)) / (np.pi / 2.0)
        m3 = np.where(1.0 - t > 0.0, a4 * np.exp(-t * t * a5 * 10.0), 0.0)
        return m1 + m3

    def lobe_axis(self, params, x_in):
        return forward_direction(x_in, self.side, float(np.asarray(params)[5]) * np.pi / 18.0)

    def smooth_variant(self):
        return CosGauss(self.side, clip_diffuse=False) if self.clip_diffuse else None

    def initial_guesses(self, frame, values, sigma):
        # the peak's in-plane angle from the normal gives the tilt; the linear amplitudes
        # a1, a2, a4 follow by weighted least squares for a grid of a3, a5
        i_max = int(np.argmax(values))
        theta_peak = np.arctan2(-frame.o1[i_max], frame.oc[i_max])
        tilt = np.clip(np.degrees(theta_peak - frame.theta_in_rad[i_max]) / 10.0, -8.9, 8.9)
        candidates = []
        for a6 in (0.0, float(tilt)):
            for a3 in (0.5, 1.0, 3.0):
                for a5 in (0.3, 2.0, 10.0, 60.0):
                    probe = np.array([0.0, 1.0, a3, 1.0, a5, a6])
                    cols = np.stack([np.ones_like(values),
                                     self.brtf_frame([0, 1, a3, 0, a5, a6], frame),
                                     self.brtf_frame([0, 0, a3, 1, a5, a6], frame)], axis=-1)
                    coef, chi2 = weighted_linear_solve(cols, values, sigma)
                    probe[[0, 1, 3]] = coef
                    candidates.append((chi2, self.clip_to_bounds(probe)))
        candidates.sort(key=lambda c: c[0])
        return [c[1] for c in candidates]

    def cal_definitions(self, fname):
        args = cal_args(6)
        if self.clip_diffuse:
            head = (f"{{ cosgauss [5.2]: max(0, m1) + m3 (the 1995 function file's m1 + m3, its diffuse part "
                    f"kept non-negative) }}\n"
                    f"{fname}(th, o1, o2, oc, {args}) = gonio_pos(p1 + p2*gonio_pow(oc, p3))\n")
        else:
            head = (f"{{ cosgauss [5.2] as the 1995 function file: m1 + m3 }}\n"
                    f"{fname}(th, o1, o2, oc, {args}) = p1 + p2*gonio_pow(oc, p3)\n")
        return (
            head +
            f"    + {fname}_m3(gonio_acos(-sin(th + p6*PI/18)*o1 + cos(th + p6*PI/18)*oc)/(PI/2), p4, p5);\n"
            f"{fname}_m3(t3, p4, p5) = if(1 - t3, p4*exp(-t3*t3*p5*10), 0);\n"
        )
