"""The plans every run needs (gonio.scan.standard): the reference raster and its check line."""
import numpy as np

from gonio.scan.standard import CHECK_FLANK_DEG, reference_plan


def test_the_reference_raster_is_bracketed_by_its_flank_line():
    plan = reference_plan(180.02, -0.01, rate_hz=2000)
    tags = [s.tag for s in plan.sweeps]
    raster = [s for s in plan.sweeps if s.tag.startswith("raster:")]
    assert tags[0] == "check:first" and tags[-1] == "check:last" and len(tags) == len(raster) + 2
    first, last = plan.sweeps[0], plan.sweeps[-1]
    # the same line, the same way: the two passes differ only if the beam moved in between
    assert (first.axis, first.start_deg, first.end_deg, first.fixed_deg, first.velocity_deg_s, first.rate_hz) == \
        (last.axis, last.start_deg, last.end_deg, last.fixed_deg, last.velocity_deg_s, last.rate_hz)
    # on a flank of the beam, at one of the raster's own azimuths
    az = first.fixed[3]
    assert abs(az - 180.02 - CHECK_FLANK_DEG) < 0.051
    assert np.min(np.abs([s.fixed[3] - az for s in raster])) < 1e-9
    # 0.1 deg apart over +-1.5 deg: 31 lines, serpentine
    assert len(raster) == 31 and raster[0].start_deg < raster[0].end_deg and raster[1].start_deg > raster[1].end_deg
    assert [s.tag for s in reference_plan(180.0, 0.0, check=False).sweeps] == [s.tag for s in raster]
