"""The gain term of a hemisphere's budget, the stages weighted by their share of its integral.

The calibrated gain ratios (gain.py) scale every sample measured at a stage alike, so a
result's relative uncertainty from them is that of its mix of stages (GainCalibration.
rel_uncertainty_of_mix).  Weighted by the summed currents of the samples
(Calibration.gain_rel_uncertainty), a densely sampled raster counts thousands of times
over what it holds of the integral: a peak block samples 0.0025 deg along lines 0.1 deg
apart, the pre-scan 0.06 deg along lines 15 deg apart.  With a specular peak (stages 0-2,
calibrated to 1e-5) beside diffuse reflection (stages 4-6, to 2e-4), the current's mix
gave rho_dh of the simulated aerogel a gain term of 8e-6 relative against a measured
bias of 2.5e-4 of its diffuse part; weighting each point by f |cos theta| times its
Voronoi cell, its share of the integral, gives each stage what it holds.
"""
from __future__ import annotations

import numpy as np

from ..geometry import exit_direction
from .samples import SweepSamples


def point_stages(samples: list[SweepSamples], cal, grazing_cos: float) -> np.ndarray:
    """The gain stage of every point brtf_points keeps (usable, off grazing), in its order."""
    out = []
    for s in samples:
        m = s.usable
        x = exit_direction(s.angles_deg[1][m], s.angles_deg[2][m], s.angles_deg[3][m], s.angles_deg[4][m],
                           cal.offsets)
        out.append(s.stage[m][np.abs(x[:, 2]) > grazing_cos])
    return np.concatenate(out) if out else np.zeros(0, dtype=np.intp)


def flux_shares(stage: np.ndarray, flux: np.ndarray) -> np.ndarray:
    """(8,) each stage's share of the positive flux of the points."""
    w = np.bincount(np.asarray(stage, dtype=np.intp), weights=np.clip(flux, 0.0, None), minlength=8)[:8]
    return w / w.sum() if w.sum() > 0 else w
