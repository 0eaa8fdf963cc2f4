"""The peak block (gonio.scan.peak_block): which features it re-measures, what it
measures, how its check tells a moved beam from a steady one, and how the reduction
takes the box from the accepted block alone.  Synthetic lines with a known peak; the
same on the simulated rig with real arc jumps is tests/integration/test_peak_block_on_rig.py."""
import types

import numpy as np
import pytest

from gonio.geometry.frames import exit_direction
from gonio.reduce.pipeline import keep_peak_block
from gonio.scan import peak_block
from gonio.scan.detector_space import Frame
from gonio.scan.strategy import Incidence, Look

INC = Incidence(0, 0.0, 0.0, 0.0, 0.0)   # theta_in 0: the straight-through direction at azimuth 180, elevation 0
WIDTH_DEG = 0.25                         # the instrument-averaged beam's sigma


def gauss_peak(az, el, shift=(0.0, 0.0), width=WIDTH_DEG, floor=0.0):
    """A delta seen through the instrument: a Gaussian about azimuth 180, elevation 0 (1/sr)."""
    du = np.mod(np.asarray(az) - 180.0 - shift[0] + 180.0, 360.0) - 180.0
    de = np.asarray(el) - shift[1]
    return 1e4 * np.exp(-0.5 * (du**2 + de**2) / width**2) + floor


def raster_look(azimuths, brtf_of=gauss_peak, half_deg=3.0, step_deg=0.01, extra=()):
    """Elevation lines at the given azimuths (one sweep each), plus extra (az, el) sweeps."""
    az, el, sw = [], [], []
    for k, a in enumerate(azimuths):
        e = np.arange(-half_deg, half_deg + 1e-9, step_deg)
        az.append(np.full(len(e), a))
        el.append(e)
        sw.append(np.full(len(e), k))
    for k, (a, e) in enumerate(extra, start=len(azimuths)):
        az.append(np.asarray(a, float))
        el.append(np.asarray(e, float))
        sw.append(np.full(len(a), k))
    az, el, sw = np.concatenate(az), np.concatenate(el), np.concatenate(sw)
    x = exit_direction(INC.rotation_deg, INC.swivel_deg, az, el)
    f = brtf_of(az, el)
    return Look(az, el, x, f, 1e-3 * f + 1e-3, sw)


RASTER = 180.0 + np.arange(-1.0, 1.0 + 1e-9, 0.1)


def test_a_delta_like_peak_gets_a_box_around_it_and_broad_light_none():
    box = peak_block.find_peak_box(raster_look(RASTER), Frame(INC))
    assert box is not None
    assert box.contains(180.0, 0.0) and box.contains(-179.9, 0.1)      # across the azimuth seam
    assert not box.contains(175.0, 0.0) and not box.contains(180.0, 5.0)
    # the lit samples (>= 1e-4 of the top: 4.3 sigma = 1.07 deg) plus the margin
    assert 1.0 < box.e_deg[1] < 2.2 and -2.2 < box.e_deg[0] < -1.0
    hemisphere = np.r_[np.arange(95.0, 180.0, 15.0), np.arange(-180.0, -90.0, 15.0)]   # pre-scan meridians
    lambert = raster_look(hemisphere, brtf_of=lambda a, e: np.full(np.shape(a), 1 / np.pi), half_deg=85.0,
                          step_deg=0.1)
    assert peak_block.find_peak_box(lambert, Frame(INC)) is None
    lobe = raster_look(180.0 + np.arange(-20, 21, 2.0), brtf_of=lambda a, e: gauss_peak(a, e, width=5.0),
                       half_deg=30.0, step_deg=0.1)
    assert peak_block.find_peak_box(lobe, Frame(INC)) is None


def test_a_second_feature_far_away_does_not_widen_the_box():
    band = (np.full(400, 150.0), np.linspace(-20, 20, 400))
    look = raster_look(RASTER, brtf_of=lambda a, e: gauss_peak(a, e) + np.where(np.abs(a - 150) < 1, 50.0, 0.0),
                       extra=[band])
    box = peak_block.find_peak_box(look, Frame(INC))
    assert box is not None and box.u_deg[1] - box.u_deg[0] < 4.0


def test_the_block_rasters_the_box_evenly_with_its_check_line_first_and_last():
    # the strategy's lines are uneven (a refined pair near the flank): the block's are not
    look = raster_look(np.r_[RASTER, 180.25, 180.32])
    box = peak_block.find_peak_box(look, Frame(INC))
    plan = peak_block.block_plan(look, INC, box, attempt=2, start_deg=(179.0, 0.0))
    first, last = plan.sweeps[0], plan.sweeps[-1]
    assert (first.axis, first.start_deg, first.end_deg, first.fixed_deg, first.velocity_deg_s, first.rate_hz) == \
        (last.axis, last.start_deg, last.end_deg, last.fixed_deg, last.velocity_deg_s, last.rate_hz)
    assert first.tag == "block2:check" and last.tag == "block2:check-again"
    # elevation lines evenly spaced across the whole box, each once (the check line twice)
    assert all(s.axis == 4 for s in plan.sweeps)
    u = np.sort([np.mod(s.fixed[3] - 180.0 + 180.0, 360.0) - 180.0 for s in plan.sweeps[:-1]])
    assert np.allclose(np.diff(u), peak_block.BLOCK_SPACING_DEG)
    assert box.u_deg[0] <= u[0] < box.u_deg[0] + peak_block.BLOCK_SPACING_DEG
    assert box.u_deg[1] - peak_block.BLOCK_SPACING_DEG < u[-1] <= box.u_deg[1]
    assert np.isclose(0.5 * (u[0] + u[-1]), 0.5 * (box.u_deg[0] + box.u_deg[1]))
    assert all(s.start_deg == box.e_deg[0] or s.end_deg == box.e_deg[0] for s in plan.sweeps)
    assert all(box.e_deg[0] - 1e-9 <= min(s.start_deg, s.end_deg) and max(s.start_deg, s.end_deg)
               <= box.e_deg[1] + 1e-9 for s in plan.sweeps)
    # sampled along the lines as densely as the reference raster (its 5 deg/s at 2000/s)
    assert all(s.velocity_deg_s / s.rate_hz <= peak_block.ALONG_DEG * 1.01 for s in plan.sweeps)
    # the check line is a flank line (where a shift across shows most), not the centre
    assert 0.1 <= abs(np.mod(first.fixed[3], 360.0) - 180.0) <= 0.5


def test_a_box_wider_than_the_block_can_raster_gets_no_block():
    look = raster_look(RASTER)
    wide = peak_block.PeakBox(180.0, (-4.5, 4.5), (-2.0, 2.0))      # 91 lines at 0.1 deg
    assert len(peak_block.grid_lines(wide)) > peak_block.MAX_LINES
    assert peak_block.block_plan(look, INC, wide) is None


def check_of(shift=(0.0, 0.0), gain=1.0):
    """The block's check on two passes of the line at azimuth 180.2: the second one after
    the beam moved by shift (deg, across and along) and its power changed by gain."""
    first = raster_look([180.2])
    second = raster_look([180.2], brtf_of=lambda a, e: gain * gauss_peak(a, e, shift=shift))
    both = Look(*(np.concatenate([getattr(first, k), getattr(second, k)]) for k in
                  ("azimuth_deg", "elevation_deg", "x_out", "brtf", "sigma")),
                np.concatenate([first.sweep, second.sweep + 1]))
    return peak_block.check_block(both, 0, 1)


def test_the_check_passes_a_steady_beam_and_catches_a_moved_one():
    steady = check_of()
    assert steady.stable and steady.change_rel == 0.0 and steady.shift_deg == 0.0
    across = check_of(shift=(0.02, 0.0))     # an arc jump's typical shift, across the line
    assert not across.stable
    # the flank line at 0.8 sigma: d ln I / d c = 0.2 / 0.25^2 per deg
    assert across.change_rel == pytest.approx(np.expm1(-0.5 * ((0.18 / WIDTH_DEG) ** 2 - (0.2 / WIDTH_DEG) ** 2)),
                                              rel=1e-3)
    along = check_of(shift=(0.0, 0.01))      # along the line: the integral stays, the centroid moves
    assert abs(along.change_rel) < 1e-6 and along.shift_deg == pytest.approx(0.01, abs=2e-4)
    assert not along.stable
    assert not check_of(gain=1.01).stable    # a power step the reference cell failed to take out


def test_the_check_needs_samples():
    look = raster_look([180.2])
    with pytest.raises(ValueError, match="sweep 3 has 0 usable samples"):
        peak_block.check_block(look, 0, 3)


def test_the_reduction_takes_the_box_from_the_accepted_block_only():
    box = peak_block.PeakBox(180.0, (-1.5, 1.5), (-1.5, 1.5))

    def samples(az):
        el = np.linspace(-3, 3, 61)
        return types.SimpleNamespace(angles_deg={3: np.full(61, az), 4: el}, usable=np.ones(61, bool))

    groups = [types.SimpleNamespace(name=f"/incidence_00/sweep_{k:04d}") for k in range(3)]
    ss = [samples(180.0), samples(-179.5), samples(170.0)]
    record = {"box": box.to_dict(), "accepted": ["/incidence_00/sweep_0001"]}
    dropped = keep_peak_block(ss, groups, record)
    assert dropped == 31                                    # sweep 0's samples with |e| <= 1.5
    assert ss[0].usable.sum() == 30 and ss[1].usable.all() and ss[2].usable.all()
    assert keep_peak_block(ss, groups, None) == 0
