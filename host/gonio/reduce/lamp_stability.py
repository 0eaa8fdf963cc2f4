"""How far the lamp normalisation can move between two reference rasters: a rig
constant from the rig's own history, and the Type-B term it gives each incidence.

A sample's BRTF is its detector current over the reference cell's (eq. 3.3), scaled to
the reference beam's integral Sigma measured at the opening raster.  Drift and flicker
reach both detectors alike and cancel; an arc jump does not: it moves and widens the
beam, and the reference cell behind its field stop sees a different share of it (the
1995 rig's "Springen des Lichtbogens").  The normalisation is therefore piecewise
constant, changing at jumps the host does not see, and a run with a closing raster
observes only the net change d between the two rasters.

One observed d is a poor measure of what happened in between: two jumps can return the
normalisation near its opening value while the incidence was measured in the state
between them (in one such run a budget from d alone says 7e-5 where the error is
8.4e-4).  The rig's history says what to expect: over many runs, the share of runs
whose two rasters agree gives the jump rate lambda (P(no jump in S) = exp(-lambda S)),
and the changes of the others give the rms change per jump s, under the model of
independent changes at Poisson times:

    E[d^2 | at least one jump in S] = s^2 lambda S / (1 - exp(-lambda S)).

For an incidence, pipeline.lamp_interpolation uses max(d^2, that expectation) as the
squared size of the change when the rasters disagree (a jump happened), d^2 when they
agree (no jump: nothing to add), and s^2 lambda (t - t_open) without a closing raster.

`gonio lamp-stability RAW...` estimates the constants from a rig's raw files
(lamp_stability_from_raw.py) and writes them to a JSON file that `gonio reduce
--lamp-stability FILE` uses.  DEFAULT is the
simulated rig's, from 269 runs of bench/tau_coverage.py (docs/measuring.md).
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np
from scipy import optimize

# The two rasters agree to this (relative) when no jump came between them: drift and
# flicker cancel, their noise is ~1e-8..1e-7 (ReferenceBeam.noise_rel; the raster
# spacing's part is the same for both and cancels).  Over 600 runs of the simulated rig
# the changes fall in two groups with nothing between: 251 runs below 1e-6, the others
# from 1.6e-5 up (the smallest share change of a jump).
AGREE_FLOOR_REL = 3.0e-6
AGREE_SIGMAS = 5.0


def rasters_agree(change: float, sigma_change: float = 0.0) -> bool:
    """Whether an observed normalisation change (closing Sigma / opening Sigma - 1) is
    consistent with no arc jump between the two rasters."""
    return abs(change) <= max(AGREE_FLOOR_REL, AGREE_SIGMAS * sigma_change)


@dataclasses.dataclass(frozen=True)
class LampStability:
    jump_rate_per_s: float      # lambda: arc jumps per second of rig time
    change_rms_rel: float       # s: rms relative change of the normalisation per jump
    runs: int = 0               # how many runs (opening and closing raster) it came from
    runs_with_jump: int = 0
    source: str = ""
    pointing_rms_deg: float = 0.0   # how far the beam's direction wanders: rms of the runs' beam centres (pointing.py)

    def __post_init__(self):
        for name in ("jump_rate_per_s", "change_rms_rel", "pointing_rms_deg"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"lamp stability: {name} = {v!r}, expected a finite number >= 0")

    def expected_change_sq(self, span_s: float) -> float:
        """E[d^2 | at least one jump within span_s]: the squared change a run whose rasters
        disagree should expect between them."""
        x = self.jump_rate_per_s * max(float(span_s), 0.0)
        if x <= 0.0:
            return self.change_rms_rel**2
        return self.change_rms_rel**2 * x / -math.expm1(-x)

    def open_ended_change_sq(self, elapsed_s: float) -> float:
        """E[d^2] after elapsed_s without a second raster to compare with."""
        return self.change_rms_rel**2 * self.jump_rate_per_s * max(float(elapsed_s), 0.0)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict, source: str = "") -> "LampStability":
        missing = {"jump_rate_per_s", "change_rms_rel"} - set(d)
        if missing:
            raise ValueError(f"lamp stability{' ' + source if source else ''}: missing {sorted(missing)}; "
                             f"expected jump_rate_per_s and change_rms_rel (as `gonio lamp-stability` writes)")
        return cls(float(d["jump_rate_per_s"]), float(d["change_rms_rel"]), int(d.get("runs", 0)),
                   int(d.get("runs_with_jump", 0)), str(d.get("source", source)),
                   float(d.get("pointing_rms_deg", 0.0)))

    @classmethod
    def load(cls, path) -> "LampStability":
        p = pathlib.Path(path)
        try:
            d = json.loads(p.read_text())
        except UnicodeDecodeError:
            raise ValueError(f"lamp stability file {p}: not a text file (a measurement? the file is what "
                             f"`gonio lamp-stability -o` writes)") from None
        except (OSError, json.JSONDecodeError) as e:
            raise ValueError(f"lamp stability file {p}: {e}") from None
        return cls.from_dict(d, str(p))


def estimate(spans_s, changes, sigma_changes=None, source: str = "") -> LampStability:
    """lambda and s from runs' raster spans S_i (s) and observed changes d_i.

    lambda maximises the likelihood of which runs saw a jump (P = 1 - exp(-lambda S));
    s^2 = sum d_i^2 / sum g(lambda S_i) over those runs, g(x) = x / (1 - exp(-x)), the
    moment estimate of the formula in the module docstring."""
    S = np.asarray(spans_s, dtype=float)
    d = np.asarray(changes, dtype=float)
    sd = np.zeros_like(d) if sigma_changes is None else np.asarray(sigma_changes, dtype=float)
    if S.shape != d.shape or sd.shape != d.shape or S.ndim != 1:
        raise ValueError(f"lamp stability: spans {S.shape}, changes {d.shape} and sigmas {sd.shape}: "
                         f"expected three equal 1-D arrays, one entry per run")
    if len(S) < 10:
        raise ValueError(f"lamp stability from {len(S)} runs: expected at least 10 runs with an opening "
                         f"and a closing raster (the jump rate is a count)")
    if not np.all(np.isfinite(S) & (S > 0)) or not np.all(np.isfinite(d)):
        raise ValueError("lamp stability: expected finite changes and spans > 0 s")
    jump = np.array([not rasters_agree(a, b) for a, b in zip(d, sd)])
    n_jump = int(jump.sum())
    if n_jump == 0:
        raise ValueError(f"lamp stability: none of the {len(S)} runs saw the normalisation change "
                         f"(|d| <= {AGREE_FLOOR_REL:g}): no jump rate can be estimated; measure over longer runs")
    if n_jump == len(S):
        raise ValueError(f"lamp stability: every one of the {len(S)} runs saw a change: the jump rate is "
                         f"unbounded from these; include shorter runs")

    def neg_log_likelihood(log_lam):
        x = np.exp(log_lam) * S
        return -(np.sum(np.log(-np.expm1(-x[jump]))) - np.sum(x[~jump]))

    guess = math.log(-math.log(1.0 - n_jump / len(S)) / float(np.mean(S)))
    res = optimize.minimize_scalar(neg_log_likelihood, bounds=(guess - 5.0, guess + 5.0), method="bounded")
    lam = float(np.exp(res.x))
    x = lam * S[jump]
    s2 = float(np.sum(d[jump] ** 2) / np.sum(x / -np.expm1(-x)))
    return LampStability(lam, math.sqrt(s2), len(S), n_jump, source)


# The simulated rig (default lamp: arc_jump_interval_s 300, arc_jump_pct 1, 10-mm beam):
# `gonio lamp-stability` over 269 raw files of `python -m bench.tau_coverage --keep-raw`
# (seeds 0-44 x six samples).  The simulator's own lamp has
# one jump per 300 s (estimated: 292 s) and moves the beam's footprint by 0.34 mm rms per
# jump across a splitter whose ratio changes by 2 % per cm (6.7e-4 of the share;
# estimated: 5.7e-4 of the normalisation, which the reference cell's field stop and the
# beam's width change also enter).
#   pointing_rms_deg: `gonio lamp-stability` over 90 of those files (honeycomb and lambert,
# seeds 0-44): 0.0068 deg.  The simulated lamp starts every run un-jumped, so its history
# wanders less than a lamp burning on would (the tilt's stationary spread is 0.0125 deg
# per axis), while a real rig's centres carry the parallax of lateral shifts as well.
DEFAULT = LampStability(jump_rate_per_s=0.0034275550657064347, change_rms_rel=0.0005733457565676429,
                        runs=269, runs_with_jump=153, source="simulated rig, bench/tau_coverage.py seeds 0-44",
                        pointing_rms_deg=0.006848240605287408)


def pointing_rms_deg(centers_deg) -> float:
    """How far the beam's direction wanders over a rig's runs: the rms, over both axes,
    of the opening rasters' beam centres about their median.  The runs must share one
    alignment of the detector (its zero is in every centre).  The centre moves with the
    beam's tilt and with the parallax of its lateral shift (0.3 mm at 1 m is 0.017 deg),
    which one detector distance cannot tell apart: as the spread of the incidence's tilt
    it counts the parallax too (pointing.py)."""
    c = np.asarray(centers_deg, dtype=float)
    if c.ndim != 2 or c.shape[1] != 2 or not np.all(np.isfinite(c)):
        raise ValueError(f"pointing: beam centres of shape {c.shape}, expected finite (runs, 2) (azimuth, elevation)")
    d = c - np.median(c, axis=0)
    return float(np.sqrt(np.mean(d * d)))
