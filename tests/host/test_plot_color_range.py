"""The static mountain plots choose their colour range and zoom from the data: on the simulated
honeycomb at theta_in 5 the log scale covers its thin ring and straight-through peak in
transmission and its diffuse base (the Lambertian wall tops) in reflection, without spending
decades below the flux, and a second panel zooms onto the ring; a smooth sample gets no zoom."""
import numpy as np
import pytest

from gonio.fit.synthetic import synthetic_incidence
from gonio.models.examples import aerogel_like
from gonio.plot.color_range import flux_log_range
from gonio.plot.mountain import mountain_color_norm, mountain_figure
from gonio_sim.samples import get_sample
from gonio_sim.samples.base import incidence

from .truth_runs import truth_incidence


@pytest.fixture(scope="module")
def honeycomb5():
    return truth_incidence("honeycomb", 5.0)


def flux_quantile(values, flux, q):
    """The value below which the share q of the flux lies."""
    o = np.argsort(values)
    return values[o][np.searchsorted(np.cumsum(flux[o]), q * flux.sum())]


def test_the_log_range_covers_the_honeycombs_ring_and_peak_in_transmission(honeycomb5):
    inc = honeycomb5
    sample = get_sample("honeycomb")
    (ring,) = sample.rings(incidence(5.0, 0.0))
    ring_theta = np.degrees(ring.theta_rad)
    norm = mountain_color_norm(inc=inc, side="transmission")
    t = inc.theta_out_deg
    on_ring = (np.abs(t - ring_theta) < 1.0) & (inc.brtf > 0)
    flux = inc.brtf * np.abs(np.cos(np.radians(t))) * inc.solid_angle_sr
    # 95 % of the ring's flux lies at values inside the colour range, the peak sets its top
    assert norm.vmin <= flux_quantile(inc.brtf[on_ring], flux[on_ring], 0.05)
    assert norm.vmax == pytest.approx(inc.brtf[t > 90].max())
    # and no colour is spent far below the flux: the old scale's four decades were mostly empty
    assert norm.vmax / norm.vmin <= 1e2


def test_the_log_range_covers_the_diffuse_base_in_reflection(honeycomb5):
    sample = get_sample("honeycomb")
    base = (1.0 - sample.f_open) * sample.rho_top / np.pi        # Lambertian wall tops, 1/sr
    norm = mountain_color_norm(inc=honeycomb5, side="reflection")
    assert norm.vmin < base <= norm.vmax * (1 + 1e-9)
    assert norm.vmax == pytest.approx(base)


def test_a_flat_brtf_still_gets_a_decade_and_zero_flux_is_refused():
    vmin, vmax = flux_log_range(np.full(10, 2.0), np.ones(10))
    assert (vmin, vmax) == pytest.approx((0.2, 2.0))
    with pytest.raises(ValueError, match="positive"):
        flux_log_range(np.zeros(5), np.ones(5))


def test_the_honeycomb_mountain_zooms_onto_its_ring_and_a_smooth_sample_has_no_zoom(honeycomb5):
    fig = mountain_figure(inc=honeycomb5, side="transmission")
    main, zoom = fig.axes[:2]
    x0, x1 = zoom.get_xlim()
    y0, y1 = zoom.get_ylim()
    # the ring at radius 5 deg about the normal and the straight-through peak at radius 5 too
    assert x0 <= -5.0 and x1 >= 5.0 and y0 <= -5.0 and y1 >= 5.0 and x1 - x0 <= 30.0
    assert "zoom" in zoom.get_title()
    smooth = synthetic_incidence(aerogel_like().brtf, 20.0, rng=2, azimuth_step_deg=30.0)
    assert len(mountain_figure(inc=smooth, side="transmission").axes) == 2      # the map and its colour bar
