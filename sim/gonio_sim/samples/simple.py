"""The samples with closed-form truth: the empty holder, the Lambertian diffuser and
clear float glass."""
from __future__ import annotations

import numpy as np

from .. import fresnel
from .base import Delta, Sample

_FLIP = np.array([1.0, 1.0, -1.0])


class Empty(Sample):
    """No sample: the beam goes straight on.  Its signal is the reference beam whose
    integral Sigma calibrates eq. 3.3."""

    name = "empty"
    has_smooth = False

    def _deltas_front(self, x_in):
        return [Delta(-np.asarray(x_in, dtype=float), 1.0)]

    def _flux_front(self, x_in):
        return 1.0, 0.0


class Lambert(Sample):
    """Ideal diffuser [2.67]: BRTF = tau_hh / pi behind, rho_hh / pi in front, so
    tau_dh = tau_hh and rho_dh = rho_hh for every incidence.  The default (tau 1, rho 0)
    is the ideal transmitting diffuser, the "average = 1/pi" test object."""

    name = "lambert"

    def __init__(self, tau: float = 1.0, rho: float = 0.0):
        if tau < 0 or rho < 0 or tau + rho > 1.0 + 1e-12:
            raise ValueError(f"lambert tau={tau}, rho={rho}: expected tau, rho >= 0 and tau + rho <= 1")
        self.tau, self.rho = float(tau), float(rho)

    def _smooth_front(self, x_in, x_out):
        z = np.asarray(x_out)[..., 2]
        shape = np.broadcast_shapes(np.shape(x_in)[:-1], z.shape)
        return np.broadcast_to(np.where(z < 0, self.tau, self.rho) / np.pi, shape)

    def _flux_front(self, x_in):
        return self.tau, self.rho


class Clear(Sample):
    """Clear float glass, one pane (two surfaces, incoherent multiple reflections, no
    absorption; n = 1.52): a Fresnel-weighted straight-through delta and a mirror
    delta [2.61, 2.63].  The pane is thin: the beam's lateral displacement is ignored."""

    name = "clear"
    has_smooth = False

    def __init__(self, n: float = fresnel.FLOAT_GLASS_N):
        if not 1.0 < n < 3.0:
            raise ValueError(f"clear n={n}: expected a refractive index between 1 and 3")
        self.n = float(n)

    def _deltas_front(self, x_in):
        x_in = np.asarray(x_in, dtype=float)
        r, t = fresnel.pane(x_in[2], self.n)
        return [Delta(-x_in, float(t)), Delta(-x_in * _FLIP, float(r))]

    def _flux_front(self, x_in):
        r, t = fresnel.pane(np.asarray(x_in)[2], self.n)
        return float(t), float(r)
