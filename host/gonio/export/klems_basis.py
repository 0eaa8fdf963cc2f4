"""The LBNL/Klems full angle basis (145 patches per hemisphere) and how its patches map
to directions in our sample frame.

Rings have lower polar bounds 0, 5, 15, 25, 35, 45, 55, 65, 75 deg (upper 90) and 1, 8,
16, 20, 24, 24, 24, 16, 12 azimuth divisions; patch k of a ring is centred on
phi = 360 k / n (so patch 0 straddles phi = 0); the projected solid angle of a patch is
pi (cos^2 lo - cos^2 hi) / n, summing to pi.  WINDOW's "Theta" of a ring is 0, 10, ...,
70, 82.5 deg.

Direction conventions follow Radiance's reader (common/bsdf_m.c): a basis direction
b(theta, phi) = (sin t cos p, sin t sin p, cos t) in Radiance's BSDF frame; for data
incident from the outside (WINDOW "Front", Radiance's back side) the incident vector is
-b and the exiting vector b (transmission) or (b_x, b_y, -b_z) (reflection), so straight
transmission and mirror reflection sit on the diagonal.  Our sample front faces the
outside and keeps "up": sample vector = (-x, y, -z) of the Radiance vector.
"""
from __future__ import annotations

import functools

import numpy as np

RING_LOWER_DEG = np.array([0.0, 5.0, 15.0, 25.0, 35.0, 45.0, 55.0, 65.0, 75.0])
RING_UPPER_DEG = np.array([5.0, 15.0, 25.0, 35.0, 45.0, 55.0, 65.0, 75.0, 90.0])
RING_THETA_DEG = np.array([0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 82.5])
RING_NPHI = np.array([1, 8, 16, 20, 24, 24, 24, 16, 12])
N_PATCHES = int(RING_NPHI.sum())
BASIS_NAME = "LBNL/Klems Full"

# sample-frame vector from a Radiance BSDF-frame vector (and back: the map is its own inverse)
RADIANCE_TO_SAMPLE = np.array([-1.0, 1.0, -1.0])

# component -> (incident map, exiting map) applied to the basis vector b, giving Radiance vectors
_COMPONENTS = {
    "Transmission Front": (np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])),
    "Reflection Front": (np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, -1.0])),
    "Transmission Back": (np.array([-1.0, -1.0, 1.0]), np.array([1.0, 1.0, -1.0])),
    "Reflection Back": (np.array([-1.0, -1.0, 1.0]), np.array([1.0, 1.0, 1.0])),
}
COMPONENTS = tuple(_COMPONENTS)


@functools.lru_cache(maxsize=1)
def patches() -> dict[str, np.ndarray]:
    """Per patch: ring, theta_lo/hi/centre (deg), phi centre and half width (deg),
    projected solid angle (sr)."""
    ring = np.repeat(np.arange(RING_NPHI.size), RING_NPHI)
    k = np.concatenate([np.arange(n) for n in RING_NPHI])
    n = RING_NPHI[ring]
    lo, hi = RING_LOWER_DEG[ring], RING_UPPER_DEG[ring]
    lam = np.pi * (np.cos(np.radians(lo)) ** 2 - np.cos(np.radians(hi)) ** 2) / n
    return {"ring": ring, "theta_lo_deg": lo, "theta_hi_deg": hi, "theta_deg": RING_THETA_DEG[ring],
            "phi_deg": 360.0 * k / n, "phi_half_deg": 180.0 / n, "projected_solid_angle": lam}


def basis_vectors(theta_deg, phi_deg) -> np.ndarray:
    t, p = np.radians(theta_deg), np.radians(phi_deg)
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)


def component_maps(component: str) -> tuple[np.ndarray, np.ndarray]:
    """(incident, exiting) sign maps from the basis vector to *sample-frame* vectors."""
    if component not in _COMPONENTS:
        raise ValueError(f"unknown Klems component {component!r}; known: {COMPONENTS}")
    inc, out = _COMPONENTS[component]
    return inc * RADIANCE_TO_SAMPLE, out * RADIANCE_TO_SAMPLE


def patch_nodes(n_sub: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes inside every patch: (patch index (M,), basis vectors (M, 3),
    weights (M,) summing to 1 within each patch, by projected solid angle)."""
    if n_sub < 1:
        raise ValueError(f"n_sub must be >= 1, got {n_sub}")
    P = patches()
    x, w = np.polynomial.legendre.leggauss(n_sub)
    idx, vecs, wts = [], [], []
    for j in range(N_PATCHES):
        s_lo = np.sin(np.radians(P["theta_lo_deg"][j])) ** 2      # sin^2 theta: uniform in projected solid angle
        s_hi = np.sin(np.radians(P["theta_hi_deg"][j])) ** 2
        s = s_lo + 0.5 * (x + 1.0) * (s_hi - s_lo)
        ph = P["phi_deg"][j] + P["phi_half_deg"][j] * x
        S, PH = np.meshgrid(s, ph, indexing="ij")
        W = np.outer(w, w) / 4.0
        theta = np.degrees(np.arcsin(np.sqrt(S)))
        idx.append(np.full(S.size, j))
        vecs.append(basis_vectors(theta.ravel(), PH.ravel()))
        wts.append(W.ravel())
    return np.concatenate(idx), np.concatenate(vecs), np.concatenate(wts)


def centre_vectors() -> np.ndarray:
    """(145, 3) basis vectors at WINDOW's nominal patch centres."""
    P = patches()
    return basis_vectors(P["theta_deg"], P["phi_deg"])


def patch_index(basis_vectors) -> np.ndarray:
    """Patch (N,) holding each basis vector (N, 3) of the hemisphere b_z >= 0 (a vector a
    rounding error below the equator counts as on it)."""
    b = np.atleast_2d(np.asarray(basis_vectors, dtype=float))
    theta = np.degrees(np.arctan2(np.hypot(b[:, 0], b[:, 1]), np.abs(b[:, 2])))
    ring = np.minimum(np.searchsorted(RING_UPPER_DEG, theta, side="right"), RING_NPHI.size - 1)
    n = RING_NPHI[ring]
    phi = np.degrees(np.arctan2(b[:, 1], b[:, 0])) % 360.0
    k = np.floor(phi * n / 360.0 + 0.5).astype(int) % n
    starts = np.concatenate([[0], np.cumsum(RING_NPHI)[:-1]])
    return starts[ring] + k
