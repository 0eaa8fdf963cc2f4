"""Radiance's Shirley-Chiu maps between the unit square and the unit disk
(src/common/disk2square.c), vectorised: the tensor tree's cells are squares of this map,
a disk point (x, y) being the hemisphere direction (x, y, +-sqrt(1 - x^2 - y^2)), so
equal squares hold equal projected solid angle."""
from __future__ import annotations

import math

import numpy as np

_SC = 0.9999999999999             # disk2square.c's prophylactic factor


def square_to_disk(sx, sy) -> tuple[np.ndarray, np.ndarray]:
    """Point of the unit disk for (sx, sy) in [0, 1]^2 (Radiance's square2disk)."""
    a = 2.0 * np.asarray(sx, dtype=float) - 1.0
    b = 2.0 * np.asarray(sy, dtype=float) - 1.0
    a, b = np.broadcast_arrays(a, b)
    r = np.empty(a.shape)
    phi = np.zeros(a.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        r12 = a > -b
        m1 = r12 & (a > b)
        m2 = r12 & ~(a > b)
        m3 = ~r12 & (a < b)
        m4 = ~r12 & ~(a < b)
        r[m1] = a[m1]
        phi[m1] = (math.pi / 4) * (b[m1] / a[m1])
        r[m2] = b[m2]
        phi[m2] = (math.pi / 4) * (2.0 - a[m2] / b[m2])
        r[m3] = -a[m3]
        phi[m3] = (math.pi / 4) * (4.0 + b[m3] / a[m3])
        r[m4] = -b[m4]
        nz = m4 & (b != 0.0)
        phi[nz] = (math.pi / 4) * (6.0 - a[nz] / b[nz])
    r = r * _SC
    return r * np.cos(phi), r * np.sin(phi)


def disk_to_square(dx, dy) -> tuple[np.ndarray, np.ndarray]:
    """(sx, sy) in [0, 1]^2 of a point of the unit disk (Radiance's disk2square)."""
    dx, dy = np.broadcast_arrays(np.asarray(dx, dtype=float), np.asarray(dy, dtype=float))
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx)
    phi = np.where(phi < -math.pi / 4, phi + 2 * math.pi, phi)
    a = np.empty(r.shape)
    b = np.empty(r.shape)
    m1 = phi < math.pi / 4
    m2 = ~m1 & (phi < 3 * math.pi / 4)
    m3 = ~m1 & ~m2 & (phi < 5 * math.pi / 4)
    m4 = ~m1 & ~m2 & ~m3
    a[m1] = r[m1]
    b[m1] = phi[m1] * a[m1] / (math.pi / 4)
    b[m2] = r[m2]
    a[m2] = -(phi[m2] - math.pi / 2) * b[m2] / (math.pi / 4)
    a[m3] = -r[m3]
    b[m3] = (phi[m3] - math.pi) * a[m3] / (math.pi / 4)
    b[m4] = -r[m4]
    a[m4] = -(phi[m4] - 3 * math.pi / 2) * b[m4] / (math.pi / 4)
    return a * (0.5 / _SC) + 0.5, b * (0.5 / _SC) + 0.5
