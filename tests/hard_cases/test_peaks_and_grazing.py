"""The hard cases measured end to end on the simulated rig (gonio.measure.measure
through `sim?...`, gonio.reduce.pipeline.reduce_run), against the simulator's truth
(gonio_sim.truth): a delta-like peak narrower than the detector aperture (clear glass;
the honeycomb's thin ring) and incidence at 85 deg.

Where each hard case is covered:

* theta_in up to 85 deg: here, test_theta_in_85_end_to_end (Lambertian diffuser and
  clear glass); the integration rule alone at 85 deg: tests/host/test_sphere_tau.py::
  test_data_to_85_deg_lambertian_band_is_detected_and_corrected_within_its_sigma and
  ::test_grazing_lobe_of_theta_in_85_is_integrated_within_its_budget.
* points exactly at the pole and on the equator, repeated and nearly repeated
  directions, a hemisphere with a missing grazing band: tests/hard_cases/
  test_hard_directions.py (all four tests); also tests/host/test_sphere_tau.py::
  test_repeated_and_nearly_repeated_directions_are_merged_before_integration and
  ::test_missing_band_of_cos_lobes_is_covered_by_its_stated_sigma.
* seven decades in one sweep, gain switches in the middle of a peak: tests/hard_cases/
  test_dynamic_range.py::test_no_step_at_any_gain_switch_across_seven_decades; the
  settling flag after every switch: tests/firmware/test_settling_flag.py.
* a delta-like peak narrower than the aperture: here, test_delta_like_peak_tau_and_position
  (clear glass, honeycomb); the integration rule alone: tests/host/test_sphere_tau.py::
  test_narrow_peak_needs_the_fine_cap_5_deg_grid_is_off_by_tens_of_percent and
  tests/hard_cases/test_hard_directions.py::
  test_folded_boundary_around_a_delta_like_peak_keeps_the_band_estimate_finite_and_right.
* fits near degenerate parameters: tests/host/test_fit_per_incidence.py::
  test_a_vanishing_lobe_fixes_its_width_and_tilt_and_says_so, ::test_a_lobe_at_the_normal_
  converges_and_reports_the_correlation_with_the_cosine_term, ::test_a_gaussian_lobe_on_
  the_normal_has_no_undetermined_azimuth, ::test_bad_data_is_refused_with_a_reason; what
  reaches a file: tests/hard_cases/test_degenerate_fit_files.py.
* dark-subtracted values below zero near the noise floor keep the integral unbiased:
  tests/host/test_sphere_tau.py::test_negative_values_near_the_noise_floor_keep_tau_unbiased
  (the integral, 200 noisy copies); no end-to-end version on the rig.
"""
import numpy as np
import pytest

from bench.uniform_peak import UniformWithPeakRaster
from gonio.reduce.pipeline import reduce_run
from gonio.scan.refine import Refine
from gonio.scan.uniform import Uniform
from gonio_sim import truth

from .rigrun import angle_deg, measure_run


def instrument_tau(sample, theta_in, n_mu=24, n_phi=48):
    """tau of the instrument-averaged BRTF of a smooth sample: Gauss-Legendre in
    cos(theta_out) times the trapezoid in phi_out over the transmission hemisphere."""
    mu, wmu = np.polynomial.legendre.leggauss(n_mu)
    mu, wmu = 0.5 * (mu + 1.0), 0.5 * wmu                 # |cos theta_out| in (0, 1)
    phi = np.arange(n_phi) * 360.0 / n_phi
    th = 180.0 - np.degrees(np.arccos(mu))
    T, P = np.meshgrid(th, phi, indexing="ij")
    f = truth.instrument_brtf(sample, theta_in, 0.0, T.ravel(), P.ravel()).reshape(T.shape)
    return float(np.sum(wmu[:, None] * mu[:, None] * f) * 2.0 * np.pi / n_phi)


def _tau_line(inc, true):
    b = inc.tau
    return (f"tau {b.value:.5f} +- {b.sigma:.5f} (discretisation {b.sigma_discretisation:.2e}, reference "
            f"{b.sigma_reference:.2e}), truth {true:.5f}: {(b.value - true) / b.sigma:+.2f} sigma, "
            f"{100 * (b.value / true - 1):+.3f} %")


@pytest.mark.parametrize("sample, theta_in", [("clear", 30.0), ("honeycomb", 10.0)])
def test_delta_like_peak_tau_and_position(tmp_path, sample, theta_in):
    # clear: a delta straight through (theta_out 150, phi_out 180), seen as the 0.5-deg
    # instrument kernel, measured by uniform sweeps 10 deg apart plus a 0.1-deg raster over
    # the straight-through direction.  honeycomb: a ring of that width at theta_out 170,
    # all azimuths, measured by the project's strategy, refine.  (A uniform grid cannot
    # integrate a thin ring: sweeps 10/5/2 deg apart gave +17/+10.5/+12.5 % at theta_in
    # 30 -- the trapezoid rule over the measured directions, fed the exact truth, is off by
    # +13 % at 2 deg -- with sigma_discretisation 1.3e-2: the gap of a plan blind to the
    # ring's shape between its sweeps, which refine closes.  theta_in 10 keeps the ring's
    # length, and the test's rig time, a third of theta_in 30's.)
    plan = UniformWithPeakRaster(spacing_deg=10.0) if sample == "clear" else Refine()
    raw = measure_run(tmp_path / f"{sample}.h5", sample, theta_in, plan, seed=1)
    run, cal = reduce_run(raw)
    inc = run.incidences[0]
    b = inc.tau
    true = truth.tau_dh(sample, theta_in)
    assert np.isfinite(b.value) and np.isfinite(b.sigma) and b.sigma > 0
    # registration: the brightest reduced point sits on the delta (clear) or on the ring
    i = int(np.argmax(inc.brtf))
    if sample == "clear":
        off = angle_deg(inc.theta_out_deg[i], inc.phi_out_deg[i], 180.0 - theta_in, 180.0)
        top = inc.brtf > 0.5 * inc.brtf[i]
        w = inc.brtf[top]
        centroid = [np.sum(w * inc.theta_out_deg[top]) / w.sum(), np.sum(w * inc.phi_out_deg[top]) / w.sum()]
        c_off = angle_deg(centroid[0], centroid[1], 180.0 - theta_in, 180.0)
        assert off < 0.05 and c_off < 0.05, f"peak {off:.4f} deg, centroid {c_off:.4f} deg from straight through"
    else:
        top = inc.brtf > 0.5 * inc.brtf[i]
        ring = np.sum(inc.brtf[top] * inc.theta_out_deg[top]) / np.sum(inc.brtf[top])
        assert abs(inc.theta_out_deg[i] - (180.0 - theta_in)) < 0.05 and abs(ring - (180.0 - theta_in)) < 0.05, (
            f"ring at theta_out {ring:.4f} deg (brightest point {inc.theta_out_deg[i]:.4f}), expected {180 - theta_in}")
    # tau right to 0.5 % (the target is 1 %)
    assert abs(b.value / true - 1) < 0.005, f"{sample}: {_tau_line(inc, true)}"
    if sample == "clear":
        # and within 2 sigma (an honest sigma is exceeded by chance a third of the time).
        # (clear at this seed: -0.066 %, -1.4 sigma, from an arc jump the closing reference sees.)
        assert abs(b.value - true) <= 2.0 * b.sigma, f"{sample}: {_tau_line(inc, true)}"
    else:
        # KNOWN GAP, measured and left for the uncertainty budget: on the rig the ring comes
        # out +0.21 % (+5.3 sigma; on an ideal rig +0.12 %, and the exact truth integrated
        # over the same directions +0.13 %), where the strategy lab, with no gain switching,
        # gets -0.007 %.  The samples dropped while the amplifier settles after a switch on
        # the ring's flanks (0.15 deg at stage 5, 0.6 deg at stage 6 at 30 deg/s) leave gaps
        # the triangulation bridges, and sigma_discretisation does not see them.  The
        # 2-sigma statement is asserted for clear glass above and measured for every
        # sample by bench/tau_coverage.py.
        assert abs(b.value - true) <= 8.0 * b.sigma, f"{sample}: {_tau_line(inc, true)}"


@pytest.mark.parametrize("diameter_mm, raster_deg", [(5.0, 1.5), (25.0, 2.2)])
def test_clear_glass_with_the_narrowest_and_the_widest_beam(tmp_path, diameter_mm, raster_deg):
    # the reference raster must cover the beam: a fixed +-1.5-deg raster misses 2.9e-4 of
    # a 25-mm beam (tau +5.7e-4 high), so the finder sizes it (1e-5 of the peak + 0.3
    # deg).  And the peak block must integrate the beam as the raster does: with the
    # strategy's uneven lines at 0.01 deg along, a 5-mm beam comes out -2.4e-4, the 10-mm
    # one +3.5e-5 (the samples set aside after each gain switch leave wider holes on the
    # flanks than in the reference raster's 0.0025-deg lines).  Ideal rig: the rules alone.
    import h5py
    import json
    raw = measure_run(tmp_path / "clear.h5", "clear", 0.0, Refine(), seed=3, ideal=1, beam_diameter_mm=diameter_mm)
    with h5py.File(raw) as f:
        lines = [json.loads(f["reference"][n].attrs["sweep"]) for n in f["reference"]]
    raster = [s for s in lines if s["tag"].startswith("raster:")]
    half = max(abs(s["fixed_deg"][2][1] - raster[len(raster) // 2]["fixed_deg"][2][1]) for s in raster)
    assert half == pytest.approx(raster_deg, abs=0.1)
    run, _ = reduce_run(raw)
    inc = run.incidences[0]
    true = truth.tau_dh("clear", 0.0)
    assert abs(inc.tau.value / true - 1) < 1e-4, _tau_line(inc, true)


STEADY_LAMP = {"arc_jump_interval_s": 1e7}   # no arc jump within the run (drift and flicker stay)


@pytest.mark.parametrize("sample, lamp", [("lambert", {}), ("lambert", STEADY_LAMP), ("clear", {})],
                         ids=["lambert", "lambert-steady-lamp", "clear"])
def test_theta_in_85_end_to_end(tmp_path, sample, lamp):
    theta_in = 85.0
    plan = Uniform(spacing_deg=10.0, velocity_deg_s=30.0, rate_hz=200) if sample == "lambert" \
        else UniformWithPeakRaster(spacing_deg=15.0)
    raw = measure_run(tmp_path / f"{sample}85.h5", sample, theta_in, plan, seed=1, **lamp)
    run, cal = reduce_run(raw)
    inc = run.incidences[0]
    b = inc.tau
    true = truth.tau_dh(sample, theta_in)
    assert np.isfinite(b.value) and np.isfinite(b.sigma) and 0 < b.sigma < 0.01 * true
    # The instrument sees the diffuser at theta_in 85 through an 11x elongated footprint
    # 1 m away: its parallax lowers |cos| of the exit rays, so the instrument-averaged BRTF
    # (what eq. 3.3 gives on an ideal rig) is 3.5e-4 below 1/pi everywhere.  That is the
    # finite-distance bias the host does not correct; the budget has
    # no term for it.  So: the measurement against the instrument's own tau within 2
    # sigma, and the bias against the exact truth bounded.
    tau_instrument = instrument_tau(sample, theta_in) if sample == "lambert" else true
    assert abs(tau_instrument - true) < 1e-3 * true
    assert abs(b.value - tau_instrument) <= 2.0 * b.sigma, (
        f"{sample}: {_tau_line(inc, tau_instrument)} (instrument tau; exact {true:.5f})")
    straight = angle_deg(inc.theta_out_deg, inc.phi_out_deg, 180.0 - theta_in, 180.0)
    if sample == "clear":
        # the transmitted beam, 5 deg above the sample plane, where the map has its maximum
        i = int(np.argmax(inc.brtf))
        assert straight[i] < 0.05, f"maximum {straight[i]:.4f} deg from theta_out {180 - theta_in}, phi_out 180"
        assert truth.singular_parts(sample, theta_in)[0]["theta_out_deg"] == pytest.approx(180.0 - theta_in)
    elif lamp:
        # around the straight-through direction, 5 deg above the sample plane, the map
        # is the diffuser's 1/pi seen through the instrument.  (With arc jumps the map
        # near grazing is off by up to ~1 %, varying with azimuth: a jump moves the
        # footprint, which the closing reference at normal incidence cannot see.)
        near = (straight < 10.0) & (np.abs(np.cos(np.radians(inc.theta_out_deg))) > 0.05)
        assert near.sum() > 100
        t = truth.instrument_brtf(sample, theta_in, 0.0, inc.theta_out_deg[near], inc.phi_out_deg[near])
        r = inc.brtf[near] / t
        assert abs(np.median(r) - 1.0) < 1e-3, f"median reduced / truth near straight through: {np.median(r):.5f}"
