"""Phase functions of the slab, each given by its Legendre moments chi_l:
p(cos Theta) = sum_l (2l + 1) chi_l P_l(cos Theta), normalised so that its mean over the
sphere is 1 (chi_0 = 1); chi_1 is the asymmetry g.

Rayleigh and Henyey-Greenstein have closed-form moments; the aerogel mixture of
REFERENCE.md 4 and tabulated functions are projected numerically with Gauss nodes in the
angle Theta (not in cos Theta), which resolve a narrow forward peak at Theta = 0.
"""
from __future__ import annotations

import abc
import dataclasses
import functools

import numpy as np
from scipy.special import roots_legendre

_PROJECTION_NODES = 2000     # Gauss nodes in Theta on [0, pi]; a 0.05 rad peak has ~30 of them


@functools.lru_cache(maxsize=4)
def _theta_nodes(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = roots_legendre(n)      # scipy's is O(n) where numpy's leggauss solves an n x n eigenproblem
    theta = 0.5 * np.pi * (x + 1.0)
    return theta, 0.5 * np.pi * w * np.sin(theta)     # weights of d(cos Theta)


def legendre_table(l_max: int, x) -> np.ndarray:
    """P_l(x) for l = 0..l_max, shape (l_max + 1, *x.shape)."""
    x = np.asarray(x, dtype=float)
    out = np.empty((l_max + 1,) + x.shape)
    out[0] = 1.0
    if l_max >= 1:
        out[1] = x
    for l in range(2, l_max + 1):
        out[l] = ((2 * l - 1) * x * out[l - 1] - (l - 1) * out[l - 2]) / l
    return out


def project_moments(values_at_nodes: np.ndarray, l_max: int) -> np.ndarray:
    """chi_l, l = 0..l_max, of a phase function given at the projection nodes; normalised
    to chi_0 = 1 (so an unnormalised table may be passed)."""
    theta, w = _theta_nodes(_PROJECTION_NODES)
    p_l = legendre_table(l_max, np.cos(theta))
    raw = 0.5 * (p_l * (w * values_at_nodes)).sum(axis=1)
    if not raw[0] > 0.0:
        raise ValueError(f"phase function has a non-positive integral ({raw[0]:g}); expected a "
                         f"scattering distribution with positive total")
    return raw / raw[0]


def evaluate_moments(chi: np.ndarray, cos_theta) -> np.ndarray:
    """p(cos Theta) from its moments (the truncated series)."""
    l = np.arange(chi.size)
    return np.tensordot((2 * l + 1) * chi, legendre_table(chi.size - 1, cos_theta), axes=1)


class PhaseFunction(abc.ABC):
    """A normalised phase function: moments(l_max) -> chi_0..chi_l_max."""

    @abc.abstractmethod
    def moments(self, l_max: int) -> np.ndarray:
        """The Legendre moments chi_0..chi_l_max (chi_0 = 1)."""

    @abc.abstractmethod
    def value(self, cos_theta) -> np.ndarray:
        """p(cos Theta) itself (mean over the sphere 1)."""


@dataclasses.dataclass(frozen=True)
class Isotropic(PhaseFunction):
    def moments(self, l_max):
        chi = np.zeros(l_max + 1)
        chi[0] = 1.0
        return chi

    def value(self, cos_theta):
        return np.ones_like(np.asarray(cos_theta, dtype=float))


@dataclasses.dataclass(frozen=True)
class Rayleigh(PhaseFunction):
    """3/4 (1 + cos^2 Theta): chi_2 = 1/10, all others but chi_0 zero."""

    def moments(self, l_max):
        chi = np.zeros(l_max + 1)
        chi[0] = 1.0
        if l_max >= 2:
            chi[2] = 0.1
        return chi

    def value(self, cos_theta):
        c = np.asarray(cos_theta, dtype=float)
        return 0.75 * (1.0 + c * c)


@dataclasses.dataclass(frozen=True)
class HenyeyGreenstein(PhaseFunction):
    """(1 - g^2) / (1 + g^2 - 2 g cos Theta)^(3/2): chi_l = g^l."""

    g: float

    def __post_init__(self):
        if not -1.0 < self.g < 1.0:
            raise ValueError(f"Henyey-Greenstein asymmetry g must lie in (-1, 1), got {self.g}")

    def moments(self, l_max):
        return self.g ** np.arange(l_max + 1, dtype=float)

    def value(self, cos_theta):
        c = np.asarray(cos_theta, dtype=float)
        return (1.0 - self.g ** 2) / (1.0 + self.g ** 2 - 2.0 * self.g * c) ** 1.5


@dataclasses.dataclass(frozen=True)
class TwoTermHG(PhaseFunction):
    """f HG(g1) + (1 - f) HG(g2): a forward lobe plus a backward one (g2 < 0)."""

    f: float
    g1: float
    g2: float

    def __post_init__(self):
        HenyeyGreenstein(self.g1), HenyeyGreenstein(self.g2)
        if not 0.0 <= self.f <= 1.0:
            raise ValueError(f"two-term HG weight f must lie in [0, 1], got {self.f}")

    def moments(self, l_max):
        l = np.arange(l_max + 1, dtype=float)
        return self.f * self.g1 ** l + (1.0 - self.f) * self.g2 ** l

    def value(self, cos_theta):
        return (self.f * HenyeyGreenstein(self.g1).value(cos_theta)
                + (1.0 - self.f) * HenyeyGreenstein(self.g2).value(cos_theta))


def _geometric_optics_lobe(n_particle: float, theta: np.ndarray) -> np.ndarray:
    """Unnormalised 16 (n-1)^2 / (4 (n-1)^2 + Theta^2)^2 of REFERENCE.md 4 (Theta in rad)."""
    a = 4.0 * (n_particle - 1.0) ** 2
    return 4.0 * a / (a + theta ** 2) ** 2


@dataclasses.dataclass(frozen=True)
class AerogelMixture(PhaseFunction):
    """f_g times the geometric-optics lobe of particles of index n_particle plus (1 - f_g)
    times Rayleigh, both normalised (REFERENCE.md 4).  f_g > 1 (the dissertation's fit)
    is accepted as long as the mixture stays non-negative."""

    n_particle: float
    f_g: float

    def __post_init__(self):
        if not self.n_particle > 1.0:
            raise ValueError(f"aerogel mixture: particle index must exceed 1, got {self.n_particle}")
        theta, _ = _theta_nodes(_PROJECTION_NODES)
        if np.min(self._at_theta(theta)) < -1e-12:
            raise ValueError(f"aerogel mixture with f_g = {self.f_g} and n = {self.n_particle} is negative "
                             f"at some angles; expected a non-negative phase function")

    @functools.cached_property
    def _lobe_norm(self) -> float:
        theta, w = _theta_nodes(_PROJECTION_NODES)
        return 0.5 * float(np.sum(w * _geometric_optics_lobe(self.n_particle, theta)))

    def _at_theta(self, theta):
        lobe = _geometric_optics_lobe(self.n_particle, theta) / self._lobe_norm
        c = np.cos(theta)
        return self.f_g * lobe + (1.0 - self.f_g) * 0.75 * (1.0 + c * c)

    def moments(self, l_max):
        theta, _ = _theta_nodes(_PROJECTION_NODES)
        return project_moments(self._at_theta(theta), l_max)

    def value(self, cos_theta):
        return self._at_theta(np.arccos(np.clip(cos_theta, -1.0, 1.0)))


@dataclasses.dataclass(frozen=True, eq=False)
class Tabulated(PhaseFunction):
    """A measured or computed phase function p(Theta) on a grid of scattering angles
    (degrees, 0..180, ascending), linearly interpolated and normalised here."""

    theta_deg: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.theta_deg, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.shape != v.shape or t.size < 2:
            raise ValueError(f"tabulated phase function needs two 1-d arrays of equal length >= 2, "
                             f"got shapes {t.shape} and {v.shape}")
        if t[0] != 0.0 or t[-1] != 180.0 or np.any(np.diff(t) <= 0):
            raise ValueError("tabulated phase function: angles must ascend strictly from 0 to 180 deg")
        if np.any(v < 0) or not np.all(np.isfinite(v)):
            raise ValueError("tabulated phase function: values must be finite and non-negative")
        object.__setattr__(self, "theta_deg", t)
        theta, w = _theta_nodes(_PROJECTION_NODES)
        norm = 0.5 * np.sum(w * np.interp(np.degrees(theta), t, v))
        if not norm > 0:
            raise ValueError("tabulated phase function integrates to zero")
        object.__setattr__(self, "values", v / norm)

    def moments(self, l_max):
        theta, _ = _theta_nodes(_PROJECTION_NODES)
        return project_moments(np.interp(np.degrees(theta), self.theta_deg, self.values), l_max)

    def value(self, cos_theta):
        return np.interp(np.degrees(np.arccos(np.clip(cos_theta, -1.0, 1.0))), self.theta_deg, self.values)
