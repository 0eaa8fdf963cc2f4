"""Plug-in samples for test_plugins.py, loaded by module name as a user's are:
`tests.sim_physics.plugin_samples:NAME`."""
import math

import numpy as np


class GaussLobe:
    """A transmitting Gaussian lobe about the normal with a known tau_dh: BRTF =
    A exp(-(1 - |cos theta_out|) / w) behind the sample, nothing in front."""

    name = "gauss-lobe"
    A, W = 2.0, 0.02

    def brtf(self, x_in, x_out):
        z = np.asarray(x_out)[..., 2]
        shape = np.broadcast_shapes(np.shape(x_in)[:-1], z.shape)
        return np.broadcast_to(np.where(z < 0, self.A * np.exp(-(1 + z) / self.W), 0.0), shape)

    def tau_dh(self, x_in):
        # 2 pi A integral_0^1 exp(-(1 - c)/w) c dc
        w = self.W
        return 2 * math.pi * self.A * (w - w * w + w * w * math.exp(-1 / w))


def brtf_function_object():
    class F:
        def brtf(self, x_in, x_out):
            return np.full(np.broadcast_shapes(np.shape(x_in)[:-1], np.shape(x_out)[:-1]), 0.1)
    return F()


constant = brtf_function_object()


class WrongShape:
    def brtf(self, x_in, x_out):
        return 1.0


class Negative:
    def brtf(self, x_in, x_out):
        return -np.ones(np.shape(x_out)[:-1])


class Raises:
    def brtf(self, x_in, x_out):
        raise RuntimeError("broken on purpose")


class NoBrtf:
    pass


class BadTau(GaussLobe):
    def tau_dh(self, x_in):
        return 1.7
