"""The whole reduction of a raw file, and the quick look the adaptive strategies use
while a run is going on."""
from __future__ import annotations

import dataclasses
import json

import numpy as np

from .. import sphere
from ..brtf import IncidenceBRTF, ReducedRun
from ..geometry import DetectorOffsets, angles_deg_from_unit_vectors, exit_direction
from ..geometry.frames import incidence_direction
from ..scan.peak_block import RECORD_ATTRS, PeakBox
from ..scan.retro_shadow import RETRO_EXCLUSION_DEG, hole_radius_deg, specular_clear, within_deg
from ..scan.strategy import Look
from ..storage.raw import RawRun
from ..storage.reduced import write_reduced
from .dark import Dark, dark_from_sweeps
from .electronics import Electronics
from .gain import GainCalibration, calibrate_gains
from .lag import LagCheck, lag_check
from .lamp_stability import DEFAULT as DEFAULT_LAMP_STABILITY
from .lamp_stability import LampStability, rasters_agree
from .line_halves import line_halves
from .noise import proportional_noise
from .pointing import with_pointing_terms
from .reciprocity import check_reciprocity
from .reference import ReferenceBeam, raster_integral, reference_from_raster
from .result_checks import incidence_warnings, run_completeness
from .samples import SweepSamples, sweep_samples
from .gain_share import flux_shares, point_stages
from .shadowed_specular import SpecularSeen, with_shadowed_specular

# Exit directions closer than 1 deg to the sample plane are left to the missing-band
# estimate: there the detector's acceptance (the 0.26-deg aperture half-angle plus the
# beam's 0.25-deg divergence) straddles the horizon, eq. 3.3 divides the signal by a
# |cos theta_out| that changes by a factor of 2 across the cone, and one such value,
# carried by the trapezoid's linear interpolation over the big triangles that fan out
# from the sweeps' ends, moved a Lambertian's tau_dh by -1e-3 on an ideal rig (a point at
# 0.55 deg from grazing 27 % low; tau 0.99898 where the truth at the same directions
# gives 0.99999).
GRAZING_COS = 0.0175  # sin 1 deg


@dataclasses.dataclass
class Calibration:
    electronics: Electronics
    dark: Dark
    reference: ReferenceBeam
    offsets: DetectorOffsets
    scales: dict
    lag_checks: list[LagCheck] = dataclasses.field(default_factory=list)
    proportional_noise: float = 0.0
    lamp_rel_uncertainty: float = 0.0   # from a closing reference, when the run has one (|change| / sqrt 2)
    lamp_change: float = 0.0            # Sigma of the closing reference / Sigma - 1 (0 without one)
    lamp_change_sigma: float = 0.0      # its noise, from the two rasters' own sigmas
    reference_times_s: tuple = ()       # rig time (mid) of the opening and (if any) the closing raster
    gains: GainCalibration = dataclasses.field(default_factory=GainCalibration.nominal)
    lamp_stability: LampStability = DEFAULT_LAMP_STABILITY
    warnings: list[str] = dataclasses.field(default_factory=list)

    @property
    def has_closing_reference(self) -> bool:
        return len(self.reference_times_s) == 2 and self.reference_times_s[1] > self.reference_times_s[0]

    @property
    def lamp_jump_seen(self) -> bool | None:
        """Whether the closing raster disagrees with the opening one (an arc jump came
        between them); None without a closing raster."""
        return None if not self.has_closing_reference else not rasters_agree(self.lamp_change,
                                                                             self.lamp_change_sigma)

    def gain_rel_uncertainty(self, samples: list[SweepSamples]) -> float:
        """Relative uncertainty of a result made of these samples from the calibrated gain
        ratios: the stages weighted by their shares of the summed current, with the
        covariance of their calibration (gain.py: a chain of the same pairs links them)."""
        cur = np.zeros(8)
        for s in samples:
            m = s.usable & (s.current_a > 0)
            cur += np.bincount(s.stage[m], weights=s.current_a[m], minlength=8)[:8]
        if cur.sum() <= 0:
            return 0.0
        return self.gains.rel_uncertainty_of_mix(cur / cur.sum())

    def summary(self) -> dict:
        return {"reference": self.reference.to_dict(), "gain_ratios": self.gains.to_dict(),
                "detector_offsets_deg": dataclasses.asdict(self.offsets),
                "dark": self.dark.to_dict(), "proportional_noise": self.proportional_noise,
                "lamp_rel_uncertainty": self.lamp_rel_uncertainty, "lamp_change": self.lamp_change,
                "lamp_change_sigma": self.lamp_change_sigma, "lamp_jump_seen": self.lamp_jump_seen,
                "lamp_stability": self.lamp_stability.to_dict(), "warnings": list(self.warnings),
                "reference_times_s": list(self.reference_times_s),
                "lag_checks": [dict(dataclasses.asdict(c), offset_deg=c.offset_deg, offset_raw_deg=c.offset_raw_deg,
                                    measured_delay_s=c.measured_delay_s) for c in self.lag_checks]}


def run_scales(run: RawRun) -> dict:
    s = run.attr("scales")
    return {int(k): float(v[0]) / float(v[1]) for k, v in s.items()}


def _samples(run, group, electronics, dark, scales, r0, lag=True) -> list[SweepSamples]:
    return [sweep_samples(g, electronics, dark, scales, r0, lag) for g in run.sweeps(group)]


def _r0(run, group, dark) -> tuple[float, float]:
    ref = np.concatenate([g["reference_raw"][()] for g in run.sweeps(group)]).astype(float)
    ref -= dark.reference_offset_counts
    return float(ref.mean()), float(ref.std(ddof=1) / np.sqrt(len(ref)))


def calibrate(run: RawRun, lamp_stability: LampStability | None = None) -> Calibration:
    """Dark, reference beam and lag checks of a raw file.  lamp_stability: the rig's
    constants for the lamp term (lamp_stability.py; default the simulated rig's)."""
    electronics = Electronics.from_metadata(run.attr("electronics"))
    scales = run_scales(run)
    dark = dark_from_sweeps(run.sweeps("dark"))
    if not run.sweeps("reference"):
        raise ValueError(f"{run.path} has no reference-beam sweeps: BRTF needs Sigma (eq. 3.3)")
    r0, r0_sigma = _r0(run, "reference", dark)
    # the gain ratios first, from every switch of the run on the nominal gains (gain.py)
    lit = [g for g in ["reference", "calibration"] + run.incidences()]
    nominal = [s for g in lit for s in _samples(run, g, electronics, dark, scales, r0)]
    gains = calibrate_gains(nominal, electronics.time_constant_s)
    # the stages' time constants too: a nominal one 5 % off shifts a slope's samples by
    # 0.2 ms at stage 7, 0.15 % of the signal on a grazing flank at 20 deg/s (gain.py)
    electronics = electronics.with_gain_correction(gains.correction).with_lag_correction(gains.lag_correction_s)
    ref_samples = _samples(run, "reference", electronics, dark, scales, r0)
    groups = run.sweeps("reference")
    # an attempt whose flank-line check saw the beam move is superseded by the next (measure.py)
    superseded = set(json.loads(run.f["reference"].attrs.get("superseded", "[]")))
    tag_of = {g.name: json.loads(g.attrs["sweep"])["tag"] for g in groups}
    raster = [s for s, g in zip(ref_samples, groups) if tag_of[g.name].startswith("raster") and
              g.name not in superseded]
    if len(raster) < 3:
        raise ValueError(f"{run.path}: the reference raster has {len(raster)} sweeps; at least 3 are needed")
    reference = reference_from_raster(raster, r0, r0_sigma)
    cal = Calibration(electronics, dark, reference, reference.offsets, scales, gains=gains,
                      lamp_stability=lamp_stability or DEFAULT_LAMP_STABILITY,
                      reference_times_s=(_mid_time(groups, "raster", superseded),))
    if lamp_stability is None and run.attr("rig") != "simulated":
        cal.warnings.append(f"{run.path}: measured on a {run.attr('rig')} rig, but the lamp term uses the "
                            f"simulated rig's lamp constants (reduce/lamp_stability.py DEFAULT); measure your "
                            f"lamp's with `gonio lamp-stability RAW... -o lamp.json` and reduce with "
                            f"--lamp-stability lamp.json")
    lag_groups = run.sweeps("calibration")
    if lag_groups:
        comp = _samples(run, "calibration", electronics, dark, scales, r0, lag=True)
        raw = _samples(run, "calibration", electronics, dark, scales, r0, lag=False)
        tags = [json.loads(g.attrs["sweep"])["tag"] for g in lag_groups]
        for k in range(0, len(tags) - 1, 2):
            if tags[k].startswith("lag:up") and tags[k + 1].startswith("lag:down"):
                cal.lag_checks.append(lag_check(comp[k], comp[k + 1], raw[k], raw[k + 1]))
    closing = [s for s, g in zip(ref_samples, groups) if tag_of[g.name].startswith("closing:raster") and
               g.name not in superseded]
    if len(closing) >= 3:
        again = reference_from_raster(closing, r0, r0_sigma)
        cal.lamp_change = again.sigma_a_sr / reference.sigma_a_sr - 1.0
        # noise only: the spacing part is the same for two rasters of one beam and cancels
        cal.lamp_change_sigma = float(np.hypot(reference.noise_rel, again.noise_rel))
        cal.lamp_rel_uncertainty = abs(cal.lamp_change) / np.sqrt(2.0)
        cal.reference_times_s = (_mid_time(groups, "raster", superseded),
                                 _mid_time(groups, "closing:raster", superseded))
    return cal


def _mid_time(groups, tag: str, superseded=frozenset()) -> float:
    """Mean rig time of the sweeps whose tag starts with `tag` (less the superseded ones)."""
    t = [np.mean(json.loads(g.attrs["rig_time_s"])) for g in groups
         if json.loads(g.attrs["sweep"])["tag"].startswith(tag) and g.name not in superseded]
    return float(np.mean(t))


def lamp_interpolation(cal: Calibration, t_start_s: float, t_end_s: float) -> tuple[float, float]:
    """Scale of Sigma for an incidence measured from t_start to t_end, and its relative sigma.

    Between the opening and the closing reference the lamp normalisation (detector over
    reference cell) changed by d = `lamp_change`; arc jumps do that, at unknown instants.
    For one jump at a time uniform between the two references, the incidence's error is
    the change times the fraction of its samples taken after the jump: its mean is
    applied (Sigma interpolated in time), its spread is the uncertainty.  The change's
    size is d when the rasters agree (no jump), else the larger of d and what the rig's
    history says a jump run of this span sees (lamp_stability.py: several jumps can
    return near the opening value while the incidence was measured between them).
    Without a closing reference: no correction, and the rig's open-ended expectation for
    the time since the opening raster.
    """
    st = cal.lamp_stability
    if not cal.has_closing_reference:
        t0 = cal.reference_times_s[0] if cal.reference_times_s else t_start_s
        elapsed = 0.5 * (t_start_s + t_end_s) - t0
        return 1.0, float(np.sqrt(st.open_ended_change_sq(elapsed)))
    t0, t1 = cal.reference_times_s
    span = t1 - t0
    a = float(np.clip((t_start_s - t0) / span, 0.0, 1.0))
    b = float(np.clip((t_end_s - t0) / span, 0.0, 1.0)) - a
    mean = a + b / 2.0
    var = max(a + b / 3.0 - mean * mean, 0.0)
    d = cal.lamp_change
    size_sq = d * d if not cal.lamp_jump_seen else max(d * d, st.expected_change_sq(span))
    return 1.0 + mean * d, float(np.sqrt(size_sq * var)) / (1.0 + mean * d)


def brtf_points(samples: list[SweepSamples], cal: Calibration, c_rel: float):
    """Per usable sample: x_out, BRTF and sigma by eq. 3.3."""
    xs, b, sg, sweep_index, az, el = [], [], [], [], [], []
    for k, s in enumerate(samples):
        m = s.usable
        x = exit_direction(s.angles_deg[1][m], s.angles_deg[2][m], s.angles_deg[3][m], s.angles_deg[4][m], cal.offsets)
        c = np.abs(x[:, 2])
        keep = c > GRAZING_COS
        i = s.current_a[m][keep]
        sig_i = np.hypot(s.sigma_dark_a[m][keep], c_rel * i)
        denom = c[keep] * cal.reference.sigma_a_sr
        xs.append(x[keep])
        b.append(i / denom)
        sg.append(sig_i / denom)
        sweep_index.append(np.full(int(keep.sum()), k))
        az.append(s.angles_deg[3][m][keep])
        el.append(s.angles_deg[4][m][keep])
    cat = lambda v, d=None: np.concatenate(v) if v else np.zeros((0, 3) if d == 3 else 0)  # noqa: E731
    return cat(xs, 3), cat(b), cat(sg), cat(sweep_index), cat(az), cat(el)


def quick_look(run_or_samples, cal: Calibration, group: str | None = None) -> Look:
    """The BRTF estimate of one incidence's sweeps so far, for a strategy to refine on."""
    samples = run_or_samples if group is None else _samples(run_or_samples, group, cal.electronics, cal.dark,
                                                            cal.scales, cal.reference.r0_counts)
    x, b, s, k, az, el = brtf_points(samples, cal, cal.proportional_noise)
    return Look(az, el, x, b, s, k)


def keep_peak_block(samples: list[SweepSamples], groups, record: dict | None) -> int:
    """Inside the box of a re-measured peak (scan/peak_block.py) only the accepted block's
    samples count: the others, measured in other lamp states, are marked unusable.
    Returns how many samples were set aside."""
    if not record:
        return 0
    box = PeakBox.from_dict(record["box"])
    accepted = set(record["accepted"])
    dropped = 0
    for s, g in zip(samples, groups):
        if g.name in accepted:
            continue
        inside = s.usable & box.contains(s.angles_deg[3], s.angles_deg[4])
        dropped += int(inside.sum())
        s.usable = s.usable & ~inside
    return dropped


def block_raster(samples: list[SweepSamples], groups, record: dict | None, cal: Calibration):
    """The accepted peak block as a raster (scan/peak_block.py): its sweeps (the check
    line once) and the discretisation sigma of its integral in tau units (its halves,
    reference.raster_integral, over Sigma); None without an accepted block."""
    if not record or not record.get("accepted"):
        return None
    accepted = set(record["accepted"][:-1])       # the last sweep is the check line again
    lines = [s for s, g in zip(samples, groups) if g.name in accepted and s.usable.sum() >= 3]
    if len(lines) < 3:
        return None
    box = PeakBox.from_dict(record["box"])
    _, _, spacing = raster_integral(lines, box.a0_deg)
    return box, set(record["accepted"]), spacing / cal.reference.sigma_a_sr


def retro_exclusion_deg(run: RawRun) -> float:
    """The shadow radius about the lamp the run planned around (its raw file says; files
    from before it was recorded: the default, scan/retro_shadow.py)."""
    return float(run.attr("retro_exclusion_deg", RETRO_EXCLUSION_DEG))


def reduce_incidence(run: RawRun, group: str, cal: Calibration, c_rel: float,
                     specular: dict | None = None) -> IncidenceBRTF:
    """One incidence group reduced and integrated.  specular: a dict that receives
    "flux", the specular peak's share of rho_dh (its block's, 0 without one), or None
    where the peak reached into the shadow (reduce/shadowed_specular.py)."""
    g0 = run.f[group]
    samples = _samples(run, group, cal.electronics, cal.dark, cal.scales, cal.reference.r0_counts)
    groups = run.sweeps(group)
    # each side's re-measured peak (scan/peak_block.py): transmission's, reflection's specular
    records = {side: json.loads(g0.attrs[attr]) for side, attr in RECORD_ATTRS.items() if g0.attrs.get(attr)}
    for record in records.values():
        keep_peak_block(samples, groups, record)
    x, b, s, k, az, el = brtf_points(samples, cal, c_rel)
    # the detector's shadow about the lamp (and a specular peak reaching into it) is a hole,
    # never data: its samples saw part of the beam (scan/retro_shadow.py)
    x_in = incidence_direction(float(g0.attrs["rotation_deg"]), float(g0.attrs["swivel_deg"]))
    hole_deg = hole_radius_deg(float(g0.attrs["theta_in_deg"]), retro_exclusion_deg(run))
    lit = ~within_deg(x, x_in, hole_deg)
    x, b, s, k, az, el = x[lit], b[lit], s[lit], k[lit], az[lit], el[lit]
    stage = point_stages(samples, cal, GRAZING_COS)[lit]
    if len(b) == 0:
        raise ValueError(f"{run.path}:{group} has no usable samples")
    times = [json.loads(g.attrs["rig_time_s"]) for g in groups]
    scale, rel_lamp = lamp_interpolation(cal, min(t[0] for t in times), max(t[1] for t in times))
    b, s = b / scale, s / scale
    merged = sphere.merge_directions(x, b, s)
    theta, phi = angles_deg_from_unit_vectors(merged.vectors)
    # directions are in the frame of the face toward the lamp (the frame turns with the sample)
    inc = IncidenceBRTF(float(g0.attrs["theta_in_deg"]), float(g0.attrs["phi_in_deg"]), theta, phi,
                        merged.values, merged.sigmas, face=run.face(group))
    # each block's even raster has its own discretisation estimate (its halves), the rest
    # of the hemisphere the quadratic rule's (sphere/integrate.py)
    region, sigma_region, point_region, block_lines = None, {}, None, set()
    for side, record in records.items():
        raster = block_raster(samples, groups, record, cal)
        if raster is None:
            continue
        box, names, sigma_side = raster
        from_block = np.isin(k, [i for i, g in enumerate(groups) if g.name in names])
        in_box = from_block & box.contains(az, el)
        point_region = in_box if point_region is None else point_region | in_box
        region = np.zeros(len(merged.values), dtype=bool) if region is None else region
        np.logical_or.at(region, merged.inverse, in_box)
        sigma_region[side] = sigma_side / scale
        # the P2 value's own discretisation error: the same rule on every other line (line_halves.py)
        block_lines |= {i for i, g in enumerate(groups) if g.name in names}
    halves = line_halves([json.loads(g.attrs["sweep"]) for g in groups], block_lines)
    by_half = None if halves is None else [_half_values(x, b, s, k, h, point_region) for h in halves]
    halved = None if by_half is None else {
        side: (by_half[0][side], by_half[1][side]) for side in sphere.SIDES
        if by_half[0].get(side) is not None and by_half[1].get(side) is not None}
    # Sigma and the gain ratios scale every point alike: both go into the reference term.
    # R0's own uncertainty (ReferenceBeam.r0_rel_uncertainty) is not a term: the samples of
    # the raster that gives Sigma and of every incidence are divided by the same R0, so it
    # cancels in eq. 3.3; what does not cancel, the lamp's change between the raster and
    # the incidence, is the lamp term (lamp_interpolation)
    rel_scale = float(np.hypot(cal.reference.sigma_rel_uncertainty, cal.gain_rel_uncertainty(samples)))
    out = sphere.integrate_incidence(inc, rel_sigma_reference_beam=rel_scale, rel_sigma_lamp_reference=rel_lamp,
                                     raster_region=region, sigma_raster_region=sigma_region, halves=halved,
                                     holes={sphere.REFLECTION: (x_in, hole_deg)})
    out = _gain_by_flux(out, merged, x, b, stage, cal, rel_lamp)
    if specular is not None:
        clear = specular_clear(float(g0.attrs["theta_in_deg"]), retro_exclusion_deg(run))
        refl = records.get(sphere.REFLECTION)
        specular["flux"] = (None if not clear else 0.0 if refl is None or out.rho is None else
                            _specular_flux(x, b, s, az, el, PeakBox.from_dict(refl["box"]), out))
    return out


def _gain_by_flux(inc: IncidenceBRTF, merged, x, b, stage, cal: Calibration, rel_lamp: float) -> IncidenceBRTF:
    """Each side's reference term with the gain ratios' uncertainty of its own mix of
    stages, each point weighted by its share of the integral (gain_share.py)."""
    if inc.solid_angle_sr is None:
        return inc
    cell = inc.solid_angle_sr[merged.inverse] / merged.counts[merged.inverse]
    flux = b * np.abs(x[:, 2]) * cell
    out = {}
    for name, m in (("tau", x[:, 2] < 0), ("rho", x[:, 2] >= 0)):
        budget = getattr(inc, name)
        if budget is None:
            continue
        gain = cal.gains.rel_uncertainty_of_mix(flux_shares(stage[m], flux[m]))
        rel = float(np.hypot(np.hypot(cal.reference.sigma_rel_uncertainty, gain), rel_lamp))
        out[name] = dataclasses.replace(budget, sigma_reference=abs(budget.value) * rel)
    return dataclasses.replace(inc, **out)


def _specular_flux(x, b, s, az, el, box: PeakBox, inc: IncidenceBRTF) -> float:
    """The specular peak's share of rho_dh: rho_dh less the same rule over the points
    outside the peak's box (its triangles then carry the diffuse light across the box)."""
    rest = ~box.contains(az, el)
    merged = sphere.merge_directions(x[rest], b[rest], s[rest])
    theta, phi = angles_deg_from_unit_vectors(merged.vectors)
    without = sphere.incidence_values(IncidenceBRTF(0.0, 0.0, theta, phi, merged.values, merged.sigmas),
                                      sides=(sphere.REFLECTION,))[sphere.REFLECTION]
    return float(inc.rho.value - (without[0] if without is not None else 0.0))


def _half_values(x, b, s, sweep_index, half, point_region) -> dict:
    """{side: value} of the points of the sweeps in `half` alone, merged and integrated
    as the whole incidence is (reduce_incidence), the peak block's points excepted from
    the P2 correction as there."""
    m = np.isin(sweep_index, np.fromiter(half, dtype=int))
    merged = sphere.merge_directions(x[m], b[m], s[m])
    theta, phi = angles_deg_from_unit_vectors(merged.vectors)
    region = None
    if point_region is not None:
        region = np.zeros(len(merged.values), dtype=bool)
        np.logical_or.at(region, merged.inverse, point_region[m])
    inc = IncidenceBRTF(0.0, 0.0, theta, phi, merged.values, merged.sigmas)
    return sphere.incidence_values(inc, raster_region=region)


GRID_THETA_DEG = np.arange(0.0, 180.0 + 1e-9, 1.0)
GRID_PHI_DEG = np.arange(0.0, 360.0, 2.0)


def grid_of(inc: IncidenceBRTF, max_edge_deg: float = 12.0):
    """The BRTF on the regular 1 x 2 deg (theta, phi) grid of the reduced file, with the
    nodes the data support (no triangle longer than max_edge_deg is interpolated across)."""
    g = sphere.resample_to_grid(inc.theta_out_deg, inc.phi_out_deg, inc.brtf, GRID_THETA_DEG, GRID_PHI_DEG,
                                sigma=inc.sigma, max_edge_deg=max_edge_deg)
    return g.theta_deg, g.phi_deg, np.ma.filled(g.values, 0.0), g.supported


def write_reduction(path, run: ReducedRun, cal: Calibration) -> None:
    """The reduced file of `run`: its points, budgets and calibration summary, and each
    incidence resampled to the file's regular grid (grid_of)."""
    write_reduced(path, run, cal.summary(), grids={k: grid_of(inc) for k, inc in enumerate(run.incidences)})


def reduce_run(path, lamp_stability: LampStability | None = None) -> tuple[ReducedRun, Calibration]:
    """Reduces the raw file at `path`: every incidence's BRTF and tau/rho budgets, and the
    calibration they used.  lamp_stability: the rig's lamp constants (default the
    simulated rig's; `gonio lamp-stability` measures a real rig's).  A run that did not
    finish is reduced as far as it goes, its metadata saying what is missing ("incomplete");
    one that stopped too early to be reduced raises ValueError saying both."""
    with RawRun(path) as run:
        incomplete = run_completeness(run)
        try:
            return _reduce_open_run(run, path, lamp_stability, incomplete)
        except ValueError as e:
            if not incomplete:
                raise
            raise ValueError(f"{e} -- {incomplete[0]}") from e


def _reduce_open_run(run: RawRun, path, lamp_stability: LampStability | None,
                     incomplete: list[str]) -> tuple[ReducedRun, Calibration]:
    """reduce_run of the raw file open as `run`."""
    cal = calibrate(run, lamp_stability)
    # a run that stopped as an incidence began has its group without a sweep: left out
    # here, named in `incomplete`
    groups = [g for g in run.incidences() if run.sweeps(g) or not incomplete]
    measured = []
    for group in groups:
        measured += _samples(run, group, cal.electronics, cal.dark, cal.scales, cal.reference.r0_counts)
    cal.proportional_noise, _ = proportional_noise(measured)
    specular = [{} for _ in groups]
    incidences = [reduce_incidence(run, g, cal, cal.proportional_noise, sp) for g, sp in zip(groups, specular)]
    if sphere.REFLECTION in run.attr("sides", [sphere.TRANSMISSION]):
        # a specular peak in the detector's shadow: estimated from the run, and said so
        # (before the pointing term, whose slope in theta_in it is part of)
        seen = [SpecularSeen(i.theta_in_deg, i.phi_in_deg, i.face, sp["flux"])
                for i, sp in zip(incidences, specular)]
        holes = [hole_radius_deg(i.theta_in_deg, retro_exclusion_deg(run)) for i in incidences]
        incidences, notes = with_shadowed_specular(incidences, seen, holes)
        cal.warnings.extend(notes)
    incidences = with_pointing_terms(incidences, cal.lamp_stability.pointing_rms_deg)
    meta = {k: run.attr(k) for k in ("sample_name", "operator_notes", "rig", "strategy", "eds_sha256")}
    meta["raw_file"] = str(path)
    meta["incomplete"] = incomplete      # [] for a finished run (reduce/result_checks.py)
    reduced = ReducedRun(str(run.attr("sample_name", "")), incidences, meta)
    # Sigma scales every incidence alike and cancels between the two of a pair
    check = check_reciprocity(reduced, rel_sigma_common=cal.reference.sigma_rel_uncertainty)
    meta["reciprocity"] = check.to_dict() | {"warnings": check.warnings(reduced)}
    return reduced, cal


def reduction_warnings(reduced: ReducedRun, cal: Calibration) -> list[str]:
    """What a reduction warns about: a run that did not finish, the calibration's
    warnings, the incidences whose sigma leaves out the lamp-pointing term for want of a
    neighbouring incidence, and hemispherical values of low coverage or non-physical
    (reduce/result_checks.py)."""
    warnings = (list(reduced.metadata.get("incomplete", [])) + list(cal.warnings)
                + list(reduced.metadata.get("reciprocity", {}).get("warnings", [])))
    two_faced = any(inc.face != "front" for inc in reduced.incidences)
    lonely = [f"{inc.face} {inc.theta_in_deg:g}" if two_faced else f"{inc.theta_in_deg:g}"
              for inc in reduced.incidences if inc.tau is not None and inc.tau.sigma_pointing is None]
    if lonely and cal.lamp_stability.pointing_rms_deg > 0:
        # the pointing term is the slope of tau_dh in theta_in times the beam's wander: without
        # a neighbouring incidence the slope is unknown, and sigma leaves the term out
        warnings.append(f"theta_in {', '.join(lonely)} deg: no neighbouring incidence (same "
                        f"{'face and ' if two_faced else ''}phi_in), so sigma has no lamp-pointing term (|d tau_dh / d theta_in| x "
                        f"{cal.lamp_stability.pointing_rms_deg:.4f} deg rms); where tau_dh changes fast with "
                        f"theta_in (delta-like, banded samples: honeycomb 0.0084 per deg at the normal) measure "
                        f"a neighbouring incidence too")
    return warnings + [w for inc in reduced.incidences for w in incidence_warnings(inc)]
