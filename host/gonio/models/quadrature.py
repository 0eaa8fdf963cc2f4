"""Hemispherical integrals of a model, e.g. tau_dh = integral BRTF cos(theta_out) dOmega [2.59].

The nodes are Gauss-Legendre in the polar angle about an axis of our choice (the lobe
axis of a peaked model; two panels split at 90 deg from it) times the trapezoid rule in its azimuth, over the whole
sphere; the integrand carries the factor max(cos, 0) to the outgoing hemisphere's
normal, which vanishes at the equator, so the cut costs only a kink.  Nodes cluster
quadratically at the axis, where a narrow lobe lives.  The level is doubled until two
successive results agree to the requested tolerance; their difference is returned as
the error estimate.  This module is independent of the sphere-numerics package.
"""
from __future__ import annotations

import functools

import numpy as np

from ..geometry.directions import check_side
from .directions import normalise


@functools.lru_cache(maxsize=16)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return x, w


def _basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Right-handed orthonormal (u, v, axis)."""
    a = normalise(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = normalise(np.cross(helper, a))
    v = np.cross(a, u)
    return u, v, a


def sphere_nodes(n_theta: int, n_phi: int, axis=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Directions (N, 3) and solid-angle weights (N,) over the whole sphere (sum 4 pi),
    polar angle measured from `axis`."""
    if n_theta < 2 or n_phi < 3:
        raise ValueError(f"need n_theta >= 2 and n_phi >= 3, got {n_theta}, {n_phi}")
    # two Gauss-Legendre panels, [0, pi/2] and [pi/2, pi]: a model cut off at 90 deg from
    # its axis (cosgauss's if(1 - t, ...)) then jumps on a panel boundary, not inside one
    x, w = _gauss_legendre(max(1, int(n_theta) // 2))
    t = np.concatenate([0.25 * np.pi * (x + 1.0), 0.25 * np.pi * (x + 3.0)])
    wt = np.concatenate([w, w]) * 0.25 * np.pi * np.sin(t)
    p = (np.arange(n_phi) + 0.5) * (2.0 * np.pi / n_phi)
    u, v, a = _basis(np.asarray(axis, dtype=float))
    st, ct = np.sin(t)[:, None, None], np.cos(t)[:, None, None]
    dirs = st * (np.cos(p)[None, :, None] * u + np.sin(p)[None, :, None] * v) + ct * a
    weights = wt[:, None] * np.full(n_phi, 2.0 * np.pi / n_phi)[None, :]
    return dirs.reshape(-1, 3), weights.reshape(-1)


def side_normal(side: str) -> np.ndarray:
    """Outward normal of an outgoing hemisphere in the sample frame."""
    return np.array([0.0, 0.0, -1.0]) if check_side(side) == "transmission" else np.array([0.0, 0.0, 1.0])


def projected_nodes(side: str, n_theta: int, n_phi: int, axis=None) -> tuple[np.ndarray, np.ndarray]:
    """Nodes inside one hemisphere with weights cos(angle to its normal) dOmega; sum pi."""
    normal = side_normal(side)
    dirs, w = sphere_nodes(n_theta, n_phi, normal if axis is None else axis)
    c = dirs @ normal
    keep = c > 0.0
    return dirs[keep], (w * c)[keep]


def integrate_projected(func, side: str, axis=None, rtol: float = 1e-6, atol: float = 1e-10,
                        n_start: tuple[int, int] = (64, 128), max_level: int = 4) -> tuple[float, float]:
    """integral of func(x_out) cos dOmega over one hemisphere, with an error estimate.

    func maps (N, 3) directions to (N,) values (or (N, K): then arrays of K integrals).
    """
    nt, nph = n_start
    previous = None
    for level in range(max_level + 1):
        dirs, w = projected_nodes(side, nt << level, nph << level, axis)
        values = np.asarray(func(dirs), dtype=float)
        if values.shape[0] != w.shape[0]:
            raise ValueError(f"func returned {values.shape[0]} values for {w.shape[0]} directions")
        if not np.all(np.isfinite(values)):
            raise FloatingPointError("integrand is not finite")
        current = np.tensordot(w, values, axes=(0, 0))
        if previous is not None:
            err = np.abs(current - previous)
            if np.all(err <= atol + rtol * np.abs(current)):
                return _out(current), _out(err)
        previous = current
    return _out(current), _out(err)


def _out(x):
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


def model_hemispherical(model, params, x_in, **kwargs) -> tuple[float, float]:
    """Directional-hemispherical integral of a per-incidence model for front incidence
    x_in (3,): tau_dh for a transmission model, rho_dh for a reflection model, and its
    quadrature error estimate.  Nodes are centred on the model's lobe axis."""
    x_in = normalise(np.asarray(x_in, dtype=float))
    parts = getattr(model, "parts", None)
    if parts is not None:          # a sum: each term about its own axis (the integral is linear)
        params = np.asarray(params, dtype=float)
        total, err = 0.0, 0.0
        for part, sl in zip(parts, model._slices):
            v, e = model_hemispherical(part, params[sl], x_in, **kwargs)
            total, err = total + v, err + e
        return total, err
    axis = model.lobe_axis(params, x_in)
    return integrate_projected(lambda d: model.brtf(params, x_in, d), model.side, axis=axis, **kwargs)
