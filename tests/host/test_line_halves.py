"""The discretisation sigma of tau_dh's P2 value from the same rule on every other line
(gonio.reduce.line_halves, gonio.sphere.halving_sigma): which lines go to which half,
and that on smooth lobes measured along meridian lines the estimate is of the size of
the actual error against the analytic integral -- neither far below it (a sigma that
does not cover) nor far above it (|Q - T|, the size of the correction, a bound ~4x the error)."""
import numpy as np
import pytest

from . import sphere_patterns as pat
from gonio import sphere
from gonio.brtf import IncidenceBRTF
from gonio.reduce.line_halves import line_halves


def _elevation_sweep(azimuth_deg, start=-86.0, end=86.0):
    return {"axis": 4, "start_deg": start, "end_deg": end, "fixed_deg": [[1, 0.0], [2, 0.0], [3, azimuth_deg]]}


def _azimuth_sweep(elevation_deg, start=90.5, end=180.0):
    return {"axis": 3, "start_deg": start, "end_deg": end, "fixed_deg": [[1, 0.0], [2, 0.0], [4, elevation_deg]]}


def test_alternate_lines_go_to_alternate_halves_and_the_outermost_to_both():
    sweeps = [_elevation_sweep(a) for a in (100.0, 110.0, 120.0, 130.0, 140.0)]
    a, b = line_halves(sweeps)
    assert a == {0, 2, 4} and b == {0, 1, 3, 4}


def test_a_line_leaves_a_half_only_where_its_neighbours_span_it():
    # refinement strips (+-30 deg) at 110 and 130 around a full line at 120: taking the
    # full line out of a half would open a hole beyond the strips' ends, so it stays in
    # both; the strips, whose neighbours span them, alternate; a line whose neighbour
    # falls short by less than 10 % of its extent still leaves
    sweeps = [_elevation_sweep(100.0), _elevation_sweep(110.0, -30.0, 30.0), _elevation_sweep(120.0),
              _elevation_sweep(130.0, 30.0, -30.0), _elevation_sweep(140.0)]
    a, b = line_halves(sweeps)
    assert {0, 2, 4} <= a and {0, 2, 4} <= b
    assert (1 in a) != (1 in b) and (3 in a) != (3 in b)
    a, b = line_halves([_elevation_sweep(100.0, -80.0, 80.0), _elevation_sweep(110.0), _elevation_sweep(120.0)])
    assert (1 in a) != (1 in b)                       # 160 of its 172 deg spanned on the short side


def test_a_line_swept_twice_is_one_line_and_the_order_is_by_angle_not_by_time():
    # a refinement line (115) measured after the others, and 120 swept again on the way back
    sweeps = [_elevation_sweep(a) for a in (100.0, 120.0, 140.0, 115.0, 120.0)]
    a, b = line_halves(sweeps)
    # lines by angle: 100 (end), 115, 120, 140 (end): 115 and 120 in different halves,
    # both sweeps of 120 in the same one
    assert {0, 2} <= a and {0, 2} <= b
    assert (3 in a) != (3 in b)
    assert (1 in a) == (4 in a) and (1 in b) == (4 in b) and (1 in a) != (3 in a)


def test_azimuth_sweeps_are_ordered_by_their_signed_elevation():
    sweeps = [_azimuth_sweep(e) for e in (-10.0, -5.0, 0.0, 5.0, 10.0)]
    a, b = line_halves(sweeps)
    assert a == {0, 2, 4} and b == {0, 1, 3, 4}


def test_azimuth_lines_across_the_seam_are_neighbours():
    # elevation sweeps at 340, 350, 0, 10, 20 deg: the span is 340..20, its ends 340 and 20
    sweeps = [_elevation_sweep(a) for a in (0.0, 10.0, 20.0, 340.0, 350.0)]
    a, b = line_halves(sweeps)
    assert {2, 3} <= a and {2, 3} <= b
    assert (4 in a) != (4 in b) and (0 in a) != (0 in b) and (4 in a) != (0 in a)


def test_the_peak_block_and_short_axes_stay_whole_and_too_few_lines_give_none():
    sweeps = [_elevation_sweep(a) for a in (100.0, 110.0, 120.0, 130.0)] + [_azimuth_sweep(5.0),
                                                                           _azimuth_sweep(-5.0)]
    a, b = line_halves(sweeps, in_both={1})
    assert {0, 1, 3, 4, 5} <= a and {0, 1, 3, 4, 5} <= b     # ends, the block's line, the 2-line axis
    assert (2 in a) != (2 in b)
    assert line_halves([_elevation_sweep(a) for a in (100.0, 110.0)] + [_azimuth_sweep(0.0)]) is None


def _meridian_lines(spacing_deg, step_deg=1.0):
    """Elevation sweeps at theta_in = 0 every spacing_deg of azimuth over the
    transmission hemisphere, step_deg between points along each."""
    azimuths = np.arange(90.0, 270.0 + 1e-9, spacing_deg)
    t, p, k = [], [], []
    for i, a in enumerate(azimuths):
        ti, pi = pat.rig_sweeps(step_deg, 1.0, azim_range_deg=(a, a))
        t.append(ti)
        p.append(pi)
        k.append(np.full(len(ti), i))
    return azimuths, np.concatenate(t), np.concatenate(p), np.concatenate(k)


def _pair(t, p, f):
    return sphere.incidence_values(IncidenceBRTF(0.0, 0.0, t, p, f, np.zeros_like(f)))["transmission"]


def _value(t, p, f):
    return sphere.incidence_values(IncidenceBRTF(0.0, 0.0, t, p, f, np.zeros_like(f)))["transmission"][0]


@pytest.mark.parametrize("n_cos", [1, 2, 20])
@pytest.mark.parametrize("spacing_deg", [10.0, 6.0, 3.0])
def test_on_smooth_lobes_the_halving_sigma_is_the_size_of_the_p2_values_error(n_cos, spacing_deg):
    azimuths, t, p, k = _meridian_lines(spacing_deg)
    f = pat.cos_lobe(t, n_cos)                        # integrates to 1 over the hemisphere
    halves = line_halves([_elevation_sweep(a) for a in azimuths])
    whole = _pair(t, p, f)
    halved = [_pair(t[np.isin(k, list(h))], p[np.isin(k, list(h))], f[np.isin(k, list(h))]) for h in halves]
    sigma = sphere.halving_sigma(whole[0], halved)
    error = abs(whole[0] - 1.0)
    assert error > 1e-6                               # there is an error to estimate
    assert 0.6 * error <= sigma <= 4.0 * error, (sigma, error)
    # the halves' trapezoid moves by ~3 |Q - T| where the lobe is resolved (reach ~1),
    # so the budget uses their spread; on a cos^20 lobe at 3 deg the correction runs
    # ahead of the trapezoid's error (reach 0.29) and the budget takes the halves' full
    # spread, 7x the error: a bound either way
    reach = sphere.halving_reach(whole[0], whole[1], halved)
    if n_cos < 20 or spacing_deg > 3.0:
        assert 0.8 <= reach <= 1.2, reach
    inc = IncidenceBRTF(0.0, 0.0, t, p, f, np.zeros_like(f))
    b = sphere.integrate_incidence(inc, sides=("transmission",), halves={"transmission": halved}).tau
    assert b.halving_reach == pytest.approx(reach)
    assert 0.6 * error <= b.sigma_discretisation <= 8.0 * error, (b.sigma_discretisation, error)


def test_a_lambertian_has_no_discretisation_to_speak_of():
    # BRTF 1/pi: the trapezoid rule is exact on the measured region; the halves differ
    # only by the missing band's estimate at the equator
    azimuths, t, p, k = _meridian_lines(6.0)
    f = np.full(len(t), 1.0 / np.pi)
    halves = line_halves([_elevation_sweep(a) for a in azimuths])
    whole = _value(t, p, f)
    halved = [_value(t[np.isin(k, list(h))], p[np.isin(k, list(h))], f[np.isin(k, list(h))]) for h in halves]
    assert whole == pytest.approx(1.0, abs=2e-5)
    assert sphere.halving_sigma(whole, halved) < 1e-5


def test_the_budget_takes_the_halves_and_refuses_a_half_missing():
    azimuths, t, p, k = _meridian_lines(6.0)
    f = pat.cos_lobe(t, 4)
    inc = IncidenceBRTF(0.0, 0.0, t, p, f, np.zeros_like(f))
    plain = sphere.integrate_incidence(inc, sides=("transmission",)).tau
    assert plain.value_half_a is None and plain.sigma_discretisation == pytest.approx(
        abs(plain.value_quadratic - plain.value_trapezoid))
    t = plain.value_trapezoid + plain.missing_estimate
    q_t = plain.value - t
    # halves whose trapezoid moved by the 3 |Q - T| the correction predicts: their spread counts
    seen = ((plain.value + 3e-4, t + 3.0 * q_t), (plain.value - 6e-4, t - 2.0 * q_t))
    halved = sphere.integrate_incidence(inc, sides=("transmission",), halves={"transmission": seen}).tau
    assert halved.value == plain.value
    assert halved.sigma_discretisation == pytest.approx(6e-4 / 3.0)
    assert halved.halving_reach == pytest.approx(1.0)
    assert (halved.value_half_a, halved.value_half_b) == (plain.value + 3e-4, plain.value - 6e-4)
    # halves that kept the curving lines in both: their trapezoid hardly moved, the order
    # is not verified, and the larger of their full spread and |Q - T| stands
    blind = ((plain.value + 1e-7, t + 0.1 * q_t), (plain.value, t))
    b = sphere.integrate_incidence(inc, sides=("transmission",), halves={"transmission": blind}).tau
    assert b.halving_reach == pytest.approx(0.1 / 3.0)
    assert b.sigma_discretisation == pytest.approx(abs(q_t))
    swinging = ((plain.value + 5.0 * abs(q_t), t + 0.1 * q_t), (plain.value, t))
    b = sphere.integrate_incidence(inc, sides=("transmission",), halves={"transmission": swinging}).tau
    assert b.sigma_discretisation == pytest.approx(5.0 * abs(q_t))
    with pytest.raises(ValueError, match="value, trapezoid"):
        sphere.integrate_incidence(inc, sides=("transmission",), halves={"transmission": (plain.value, plain.value)})
    with pytest.raises(ValueError, match="two finite"):
        sphere.integrate_incidence(inc, sides=("transmission",),
                                   halves={"transmission": ((plain.value, t), (float("nan"), t))})
