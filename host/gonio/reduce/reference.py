"""The reference beam: where it is (the detector's zero offsets), how much it is
(Sigma = the solid-angle integral of its current, eq. 3.3) and the lamp level R0 at
that time."""
from __future__ import annotations

import dataclasses

import numpy as np

from ..geometry import DetectorOffsets


@dataclasses.dataclass(frozen=True)
class ReferenceBeam:
    center_azimuth_deg: float      # nominal detector angles of the beam's centroid
    center_elevation_deg: float
    sigma_a_sr: float              # Sigma, A sr (r = 1 m)
    sigma_rel_uncertainty: float   # relative one-sigma of Sigma (noise and raster spacing)
    r0_counts: float               # mean dark-subtracted reference counts during the raster
    r0_rel_uncertainty: float
    peak_a: float
    noise_rel: float = 0.0         # the noise part of sigma_rel_uncertainty alone

    @property
    def offsets(self) -> DetectorOffsets:
        """The beam is truly at azimuth 180, elevation 0: what the detector axes are off by."""
        return DetectorOffsets(180.0 - self.center_azimuth_deg, -self.center_elevation_deg)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def beam_center(samples) -> tuple[float, float, float]:
    """Current-weighted centroid (azimuth, elevation) over the samples above 10 % of the peak."""
    az = np.concatenate([s.angles_deg[3][s.usable] for s in samples])
    el = np.concatenate([s.angles_deg[4][s.usable] for s in samples])
    i = np.concatenate([s.current_a[s.usable] for s in samples])
    peak = i.max()
    m = i > 0.1 * peak
    w = i[m] - 0.1 * peak
    return float(np.sum(az[m] * w) / w.sum()), float(np.sum(el[m] * w) / w.sum()), float(peak)


def beam_extent_deg(samples, center_az_deg: float, center_el_deg: float, fraction: float = 1e-5) -> float:
    """How far from its centre (deg, along the finder's passes) the beam is still above
    `fraction` of its peak: what the raster must cover for Sigma to miss less than ~1e-7
    of the beam (a 25-mm beam reaches 1.9 deg at 1e-5, beyond a fixed 1.5-deg raster,
    which missed 2.9e-4 of it)."""
    peak = max(float(np.max(s.current_a[s.usable])) for s in samples if s.usable.any())
    extent = 0.0
    for s in samples:
        m = s.usable & (s.current_a > fraction * peak)
        if not m.any():
            continue
        d = np.hypot(s.angles_deg[3][m] - center_az_deg, s.angles_deg[4][m] - center_el_deg)
        extent = max(extent, float(d.max()))
    return extent


def _sweep_integral(s) -> tuple[float, float, float]:
    """Integral of I cos(e) de along one elevation sweep (rad), and its noise variance."""
    el = np.radians(s.angles_deg[4][s.usable])
    i = s.current_a[s.usable]
    sd = s.sigma_dark_a[s.usable]
    order = np.argsort(el)
    el, i, sd = el[order], i[order], sd[order]
    w = _trapezoid_weights(el)
    f = i * np.cos(el)
    return float(np.sum(w * f)), float(np.sum((w * sd * np.cos(el)) ** 2)), float(np.median(s.angles_deg[3]))


def _trapezoid_weights(x: np.ndarray) -> np.ndarray:
    w = np.zeros_like(x)
    d = np.diff(x)
    w[:-1] += d / 2
    w[1:] += d / 2
    return w


def raster_integral(samples, a0_deg: float = 180.0) -> tuple[float, float, float]:
    """Integral of I cos(e) de du over a raster of elevation sweeps (one azimuth each;
    A sr at r = 1 m), its noise, and its discretisation across the lines: the even and
    the odd lines alone (twice the spacing) should agree, and half their difference
    bounds what the trapezoid rule across lines misses.  Lines are ordered by
    u = azimuth - a0_deg, wrapped, so that a raster across the azimuth seam is one."""
    rows = [_sweep_integral(s) for s in samples]
    u = np.mod(np.array([r[2] for r in rows]) - a0_deg + 180.0, 360.0) - 180.0
    order = np.argsort(u)
    u = np.radians(u[order])
    f = np.array([rows[k][0] for k in order])
    var = np.array([rows[k][1] for k in order])
    wa = _trapezoid_weights(u)
    integral = float(np.sum(wa * f))
    noise = float(np.sqrt(np.sum(wa**2 * var)))
    halves = [np.sum(_trapezoid_weights(u[k::2]) * f[k::2]) for k in (0, 1)]
    return integral, noise, float(abs(halves[0] - halves[1]) / 2)


def reference_from_raster(samples, r0_counts: float, r0_sigma_counts: float) -> ReferenceBeam:
    """samples: SweepSamples of the raster's elevation sweeps (one azimuth each)."""
    sigma, noise, spacing = raster_integral(samples)
    rel = float(np.hypot(noise, spacing) / sigma) if sigma > 0 else float("inf")
    caz, cel, peak = beam_center(samples)
    return ReferenceBeam(caz, cel, sigma, rel, r0_counts, r0_sigma_counts / r0_counts if r0_counts else 0.0, peak,
                         noise / sigma if sigma > 0 else float("inf"))
