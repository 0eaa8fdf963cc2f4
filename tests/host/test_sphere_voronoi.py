"""Hemisphere Voronoi solid angles: the cells tile the hemisphere (sum 2 pi) for every
pattern the rig produces, degenerate ones included, and both constructions agree."""
import numpy as np
import pytest

from . import sphere_patterns as pat
from gonio import sphere
from gonio.sphere.polygons import triangle_solid_angle_sr


def _local(theta, phi, side="transmission"):
    v = sphere.unit_vectors_from_angles_deg(theta, phi)
    v = v[sphere.hemisphere_mask(v, side)]
    loc = sphere.to_hemisphere_frame(v, side)
    return sphere.merge_directions(loc, np.zeros(len(loc)), np.zeros(len(loc))).vectors


def _uneven():
    """5-deg pre-scan with 0.1-deg fine strips and a 0.05-deg cap: densities 1:10^4."""
    t, p = pat.ring_grid(5.0)
    t2, p2 = pat.rig_sweeps(0.1, 0.5, azim_range_deg=(170, 175), elev_range_deg=(-20, 20))
    t3, p3 = pat.cap_around(150.0, 40.0, 1.0, 0.05)
    return np.concatenate([t, t2, t3]), np.concatenate([p, p2, p3])


PATTERNS = {
    "ring grid 5 deg with pole and equator": pat.ring_grid(5.0),
    "rig sweeps 2 deg x 5 deg": pat.rig_sweeps(2.0, 5.0),
    "fibonacci 3000": pat.fibonacci_hemisphere(3000),
    "very uneven densities": _uneven(),
    "data to 85 deg only": pat.ring_grid(5.0, 85.0),
    "random 2000, reflection side": pat.vectors_to_angles(np.abs(np.random.default_rng(4).normal(size=(2000, 3)))),
}


@pytest.mark.parametrize("name", list(PATTERNS))
@pytest.mark.parametrize("method", ["hull", "scipy"])
def test_voronoi_cells_sum_to_2pi_to_round_off(name, method):
    t, p = PATTERNS[name]
    side = "reflection" if "reflection" in name else "transmission"
    cells = sphere.hemisphere_solid_angles_sr(_local(t, p, side), method=method)
    assert np.all(cells > 0)
    assert abs(cells.sum() - 2 * np.pi) < 1e-12


@pytest.mark.parametrize("name", list(PATTERNS))
def test_hull_and_scipy_constructions_give_the_same_cells(name):
    t, p = PATTERNS[name]
    side = "reflection" if "reflection" in name else "transmission"
    loc = _local(t, p, side)
    a = sphere.hemisphere_solid_angles_sr(loc, method="hull")
    b = sphere.hemisphere_solid_angles_sr(loc, method="scipy")
    assert np.max(np.abs(a - b)) < 1e-12


def test_pole_cell_of_a_ring_is_the_regular_polygon_of_the_bisectors():
    # pole + n points at alpha: the pole's cell is a regular n-gon with inradius alpha/2;
    # Napier: its 2n right triangles have the angle B with cos B = cos(alpha/2) sin(pi/n).
    n, alpha = 12, np.radians(30.0)
    t = np.concatenate([[180.0], np.full(n, 180.0 - 30.0), np.full(n, 120.0)])
    p = np.concatenate([[0.0], np.arange(n) * 360.0 / n, np.arange(n) * 360.0 / n + 15])
    cells = sphere.hemisphere_solid_angles_sr(_local(t, p))
    b = np.arccos(np.cos(alpha / 2) * np.sin(np.pi / n))
    assert abs(cells[0] - (2 * np.pi + 2 * n * b - n * np.pi)) < 1e-13


def test_points_on_the_equator_own_half_of_their_cell():
    # 4 points on the equator + the pole: by symmetry each equator cell is 1/4 of what the
    # pole leaves; the pole's cell is the cap above 45 deg -> a square of inradius 45 deg.
    t = [180.0, 90.0, 90.0, 90.0, 90.0]
    p = [0.0, 0.0, 90.0, 180.0, 270.0]
    cells = sphere.hemisphere_solid_angles_sr(_local(t, p), method="hull")
    b = np.arccos(np.cos(np.pi / 4) * np.sin(np.pi / 4))
    pole = 2 * np.pi + 8 * b - 4 * np.pi
    assert abs(cells[0] - pole) < 1e-13
    np.testing.assert_allclose(cells[1:], (2 * np.pi - pole) / 4, atol=1e-13)


@pytest.mark.parametrize("case", ["meridian sweep through the pole", "tilted single rig sweep", "equator ring",
                                  "small-circle ring at 40 deg", "small circle in a vertical plane", "one point",
                                  "one point on the equator", "two points", "three points"])
@pytest.mark.parametrize("method", ["hull", "scipy"])
def test_degenerate_sets_on_one_circle_or_tiny_still_tile_the_hemisphere(case, method):
    if case == "meridian sweep through the pole":  # theta_in = 0 style single sweep, mirrors onto itself
        a = np.arange(0.0, 90.01, 0.5)
        t = np.concatenate([180 - a, 180 - a[1:]])
        p = np.concatenate([np.full(len(a), 30.0), np.full(len(a) - 1, 210.0)])
    elif case == "tilted single rig sweep":  # one elevation sweep at lab azimuth 150: a great circle
        t, p = pat.rig_sweeps(0.5, 1.0, azim_range_deg=(150.0, 150.0))
    elif case == "small-circle ring at 40 deg":  # coplanar, its mirror image is a second circle
        p = np.arange(0.0, 360.0, 9.0)
        t = np.full(len(p), 140.0)
    elif case == "small circle in a vertical plane":  # mirrors onto itself: one circle, lunes
        ang = np.radians(np.arange(-85.0, 85.01, 5.0))
        x = np.full(len(ang), 0.5)
        v = np.stack([x, np.sqrt(0.75) * np.sin(ang), -np.sqrt(0.75) * np.cos(ang)], axis=1)
        t, p = pat.vectors_to_angles(v)
    elif case == "equator ring":
        p = np.arange(0.0, 360.0, 7.0)
        t = np.full(len(p), 90.0)
    elif case == "one point":
        t, p = [150.0], [10.0]
    elif case == "one point on the equator":
        t, p = [90.0], [10.0]
    elif case == "two points":
        t, p = [150.0, 100.0], [10.0, 200.0]
    else:
        t, p = [150.0, 100.0, 120.0], [10.0, 200.0, 300.0]
    cells = sphere.hemisphere_solid_angles_sr(_local(t, p), method=method)
    assert np.all(cells > 0)
    assert abs(cells.sum() - 2 * np.pi) < 1e-12


def test_meridian_sweep_cells_are_lunes_of_the_angular_spacing():
    # points every 1 deg along the great circle phi = 0/180 through the pole: each interior
    # point's cell is a lune of dihedral angle 1 deg, area 2 * 1 deg.
    a = np.arange(-89.0, 89.01, 1.0)
    t = 180.0 - np.abs(a)
    p = np.where(a >= 0, 0.0, 180.0)
    cells = sphere.hemisphere_solid_angles_sr(_local(t, p))
    np.testing.assert_allclose(cells, 2 * np.radians(1.0) * np.r_[1.5, np.ones(len(a) - 2), 1.5], rtol=1e-10)


def test_measured_region_cells_sum_to_the_region_and_stop_at_its_edge():
    t, p = pat.ring_grid(5.0, 85.0)
    tri = sphere.triangulate_hemisphere(_local(t, p))
    cells = sphere.voronoi_solid_angles_sr(tri, "measured")
    v, tr = tri.vertices, tri.triangles
    region = triangle_solid_angle_sr(v[tr[:, 0]], v[tr[:, 1]], v[tr[:, 2]]).sum()
    assert abs(cells.sum() - region) < 1e-12
    # region: the cap inside the 85-deg ring (chords cut it by a little)
    assert 0 < 2 * np.pi * (1 - np.cos(np.radians(85))) - region < 2e-3
    full = sphere.voronoi_solid_angles_sr(tri, "hemisphere")
    outer = np.isclose(np.degrees(np.arccos(v[:, 2])), 85.0)
    assert np.all(cells[outer] < full[outer]) and np.allclose(cells[~outer], full[~outer], atol=1e-14)


def test_voronoi_refuses_empty_duplicate_unnormalised_and_below_equator_input():
    with pytest.raises(ValueError, match="empty"):
        sphere.hemisphere_solid_angles_sr(np.zeros((0, 3)))
    v = _local(*pat.ring_grid(10.0))
    with pytest.raises(ValueError, match="merge repeated directions first"):
        sphere.hemisphere_solid_angles_sr(np.vstack([v, v[:1]]))
    with pytest.raises(ValueError, match="norm"):
        sphere.hemisphere_solid_angles_sr(v * 1.001)
    with pytest.raises(ValueError, match="hemisphere frame"):
        sphere.hemisphere_solid_angles_sr(v * np.array([1, 1, -1]))
    with pytest.raises(ValueError, match="expected one of"):
        sphere.hemisphere_solid_angles_sr(v, method="qhull")


def test_measured_region_bounded_by_sweeps_and_read_from_text_is_clipped_to_its_area():
    # sweeps of 0.06-deg steps bounded by two of them (great circles of data: Qhull's
    # slivers make the boundary zig-zag along them, its edges pointing both ways), and the
    # same angles after a pab-opto file (9 decimals of a degree): the short boundary
    # edges' normals scatter by ~1e-8, and the edges of one sweep must still be one plane
    # (with every edge its own plane the clipping's candidate pairs grow to 23 GB on a
    # 95,000-point file, and the cells sum to 3.54 sr of a 3.93-sr region)
    t, p = pat.rig_sweeps(0.06, 5.0, azim_range_deg=(120.0, 240.0), elev_range_deg=(-60.0, 60.0))
    for tt, pp in ((t, p), (np.round(t, 9), np.round(p, 9))):
        tri = sphere.triangulate_hemisphere(_local(tt, pp))
        cells = sphere.voronoi_solid_angles_sr(tri, "measured")
        v, tr = tri.vertices, tri.triangles
        region = triangle_solid_angle_sr(v[tr[:, 0]], v[tr[:, 1]], v[tr[:, 2]]).sum()
        assert abs(cells.sum() - region) < 1e-7, (cells.sum(), region)   # planes merged at 1e-7
        assert cells.min() >= 0.0
