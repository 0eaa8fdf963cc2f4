"""The project's strategy, "refine": spend rig time where the estimate of tau_dh and the
interpolation of the BRTF are worst, until the estimated error is small.

1. Pre-scan: coarse elevation sweeps over the transmission hemisphere, plus a cross
   (an elevation and an azimuth sweep) through the straight-through direction -- the
   one place where the physics says a narrow feature may sit for any sample.
2. Error map: over the measured points the Voronoi midpoint rule and the Delaunay
   trapezoid rule give each point a weight; where the two disagree, the data do not
   resolve the integrand.  |f_i (cos_i Psi_i - w_i)| is that point's share of the
   discretisation error (it sums to |Voronoi - trapezoid| at most).
3. Regions: the points holding most of the error, gathered on a grid of cells in
   detector angles, connected cells joined.
4. Each region is rastered at half its present spacing, sweeping along its direction
   of strongest variation (azimuth sweeps where the integrand changes more from one
   elevation sweep to the next than along them -- a feature running along the
   elevation lines), in serpentine order.
5. Repeat until the error estimate is below `target` of tau (or the spacing limit or
   the pass limit is reached).
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage

from .. import sphere
from ..geometry import detector_for_exit, theta_phi_deg
from .plan import Plan, Sweep
from .strategy import Incidence, Look, Strategy, max_elevation_deg, transmission_azimuths_deg

AZIMUTH_LIMIT_DEG = 184.0   # the detector arm's software limits are +-185 deg, with run-up room


def error_map(look: Look):
    """Per measured sample: its share of the discretisation error of tau, and tau."""
    theta, phi = theta_phi_deg(look.x_out)
    hemi = sphere.prepare_hemisphere(theta, phi, look.brtf, look.sigma, "transmission")
    res = sphere.integrate_hemisphere(hemi)
    merged = hemi.merged
    cos = np.abs(merged.vectors[:, 2])
    d = np.abs(merged.values * (cos * res.voronoi_cells_sr - res.trapezoid_weights_sr))
    per_sample = np.zeros(len(look.brtf))
    per_sample[hemi.source_index] = d[merged.inverse] / np.maximum(merged.counts[merged.inverse], 1)
    return per_sample, res.budget.value, res


class Refine(Strategy):
    name = "refine"
    adaptive = True

    def __init__(self, prescan_spacing_deg: float = 6.0, target: float = 1e-3, min_spacing_deg: float = 0.05,
                 max_passes: int = 8, cell_deg: float = 2.0, prescan_velocity_deg_s: float = 30.0,
                 fine_velocity_deg_s: float = 15.0, rate_hz: int = 500, fine_rate_hz: int = 2000,
                 spacing_deg: float | None = None, share: float = 0.8):
        self.spacing = spacing_deg or prescan_spacing_deg
        self.target, self.min_spacing, self.max_passes = target, min_spacing_deg, max_passes
        self.cell, self.share = cell_deg, share
        self.v_pre, self.v_fine = prescan_velocity_deg_s, fine_velocity_deg_s
        self.rate_hz, self.fine_rate_hz = rate_hz, max(rate_hz, fine_rate_hz)

    def parameters(self) -> dict:
        return {"prescan_spacing_deg": self.spacing, "target": self.target, "min_spacing_deg": self.min_spacing,
                "max_passes": self.max_passes, "cell_deg": self.cell, "rate_hz": self.rate_hz}

    def prescan(self, inc: Incidence) -> list[Sweep]:
        hi = max_elevation_deg(self.v_pre)
        lo = -hi
        out = []
        for k, az in enumerate(transmission_azimuths_deg(inc.swivel_deg, self.spacing)):
            out.append(Sweep(4, *((lo, hi) if k % 2 == 0 else (hi, lo)), self.v_pre, self.rate_hz, "measure",
                             ((1, inc.rotation_deg), (2, inc.swivel_deg), (3, float(az))),
                             incidence=inc.index, tag=f"prescan:{k}"))
        # the cross through the straight-through direction (-x_in): alpha 180, epsilon 0
        w = self.spacing
        out.append(Sweep(4, -2 * w, 2 * w, self.v_fine, self.fine_rate_hz, "measure",
                         ((1, inc.rotation_deg), (2, inc.swivel_deg), (3, 180.0)), incidence=inc.index,
                         tag="cross:elevation"))
        out.append(Sweep(3, 180.0 - 2 * w, min(180.0 + 2 * w, AZIMUTH_LIMIT_DEG - 4.0), self.v_fine,
                         self.fine_rate_hz, "measure", ((1, inc.rotation_deg), (2, inc.swivel_deg), (4, 0.0)),
                         incidence=inc.index, tag="cross:azimuth"))
        return out

    def regions(self, look: Look, err: np.ndarray):
        """Boxes (az0, az1, el0, el1) around the cells that hold `share` of the error."""
        order = np.argsort(err)[::-1]
        cum = np.cumsum(err[order])
        if cum[-1] <= 0:
            return []
        hot = order[:int(np.searchsorted(cum, self.share * cum[-1])) + 1]
        az, el = look.azimuth_deg[hot], look.elevation_deg[hot]
        ia, ie = np.floor(az / self.cell).astype(int), np.floor(el / self.cell).astype(int)
        a0, e0 = ia.min(), ie.min()
        grid = np.zeros((ia.max() - a0 + 1, ie.max() - e0 + 1), dtype=bool)
        grid[ia - a0, ie - e0] = True
        labels, n = ndimage.label(grid, structure=np.ones((3, 3)))
        boxes = []
        for r in range(1, n + 1):
            cells = np.argwhere(labels == r)
            lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
            boxes.append(((lo[0] + a0) * self.cell, (hi[0] + a0) * self.cell,
                          (lo[1] + e0) * self.cell, (hi[1] + e0) * self.cell))
        return boxes

    def _variation(self, look: Look, f: np.ndarray, box) -> tuple[float, float]:
        """RMS change of the integrand along the elevation sweeps and across them, per degree."""
        a0, a1, e0, e1 = box
        m = (look.azimuth_deg >= a0) & (look.azimuth_deg <= a1) & (look.elevation_deg >= e0) & \
            (look.elevation_deg <= e1)
        along, profiles = [], {}
        for k in np.unique(look.sweep[m]):
            mk = m & (look.sweep == k)
            e, v = look.elevation_deg[mk], f[mk]
            if np.ptp(e) < 1e-6 or len(e) < 3:
                continue  # an azimuth sweep: its profile is along the azimuth
            o = np.argsort(e)
            along.append(np.gradient(v[o], e[o]))
            profiles[float(np.median(look.azimuth_deg[mk]))] = (e[o], v[o])
        across = []
        azs = sorted(profiles)
        grid = np.linspace(e0, e1, 64)
        for x, y in zip(azs[:-1], azs[1:]):
            if y - x > 0:
                across.append((np.interp(grid, *profiles[y]) - np.interp(grid, *profiles[x])) / (y - x))
        rms = lambda parts: float(np.sqrt(np.mean(np.concatenate(parts) ** 2))) if parts else 0.0  # noqa: E731
        return rms(along), rms(across)

    @staticmethod
    def _sweep_lines(look: Look, box):
        """(azimuths of the elevation sweeps, elevations of the azimuth sweeps) crossing a box."""
        a0, a1, e0, e1 = box
        in_box = (look.azimuth_deg >= a0) & (look.azimuth_deg <= a1) & (look.elevation_deg >= e0) & \
            (look.elevation_deg <= e1)
        az_lines, el_lines = [], []
        for k in np.unique(look.sweep[in_box]):
            m = look.sweep == k
            if np.ptp(look.elevation_deg[m]) >= np.ptp(look.azimuth_deg[m]):
                az_lines.append(float(np.median(look.azimuth_deg[m])))
            else:
                el_lines.append(float(np.median(look.elevation_deg[m])))
        return np.unique(np.round(az_lines, 4)), np.unique(np.round(el_lines, 4))

    def _between(self, present: np.ndarray, lo: float, hi: float, spacing: float) -> np.ndarray:
        """New lines halving the gaps between the present ones (and the box's ends) in [lo, hi]."""
        cuts = np.unique(np.concatenate([[lo], present[(present > lo) & (present < hi)], [hi]]))
        mids = (cuts[:-1] + cuts[1:]) / 2
        gaps = np.diff(cuts)
        return mids[gaps >= 2 * self.min_spacing]

    def refinement(self, inc: Incidence, look: Look, f: np.ndarray, boxes, spacing: float) -> list[Sweep]:
        sweeps = []
        rot_sw = ((1, inc.rotation_deg), (2, inc.swivel_deg))
        for b, (a0, a1, e0, e1) in enumerate(boxes):
            pad = spacing / 2
            a0, a1 = max(a0 - pad, -AZIMUTH_LIMIT_DEG + 5), min(a1 + pad, AZIMUTH_LIMIT_DEG - 5)
            reach = max_elevation_deg(self.v_fine)
            e0, e1 = max(e0 - pad, -reach), min(e1 + pad, reach)
            if a1 - a0 < 0.05 or e1 - e0 < 0.05:
                continue
            az_lines, el_lines = self._sweep_lines(look, (a0, a1, e0, e1))
            along, across = self._variation(look, f, (a0, a1, e0, e1))
            if across > along:  # the integrand changes across the elevation sweeps: sweep the azimuth
                for j, el in enumerate(self._between(el_lines, e0, e1, spacing)):
                    start, end = (a0, a1) if j % 2 == 0 else (a1, a0)
                    sweeps.append(Sweep(3, start, end, self.v_fine, self.fine_rate_hz, "measure",
                                        rot_sw + ((4, float(el)),), incidence=inc.index, tag=f"refine:az:{b}:{j}"))
            else:  # elevation sweeps halving the azimuth gaps
                for j, az in enumerate(self._between(az_lines, a0, a1, spacing)):
                    start, end = (e0, e1) if j % 2 == 0 else (e1, e0)
                    sweeps.append(Sweep(4, start, end, self.v_fine, self.fine_rate_hz, "measure",
                                        rot_sw + ((3, float(az)),), incidence=inc.index, tag=f"refine:el:{b}:{j}"))
        return sweeps

    def plans(self, inc: Incidence):
        look: Look = yield Plan(self.prescan(inc), [(inc.theta_in_deg, inc.phi_in_deg)], self.name,
                                self.parameters())
        spacing = self.spacing
        for _ in range(self.max_passes):
            err, tau, _ = error_map(look)
            if tau == 0 or err.sum() <= self.target * abs(tau) or spacing / 2 < self.min_spacing:
                return
            f = look.brtf * np.abs(look.x_out[:, 2])
            sweeps = self.refinement(inc, look, f, self.regions(look, err), spacing)
            if not sweeps:
                return
            look = yield Plan(sweeps, [(inc.theta_in_deg, inc.phi_in_deg)], self.name, self.parameters())
            spacing /= 2
