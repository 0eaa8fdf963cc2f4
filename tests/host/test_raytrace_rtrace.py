"""The profile tracer against Radiance's rtrace (pyradiance wheel) as an independent
second tracer on the same geometry: tilted mirror slats with a bright top and a dark
underside (where the simulator's band model is only an approximation), a row of mirror
rods (Radiance cylinders, our arcs), lit in and out of the profile plane, and a square
honeycomb cell (four mirror polygons) traced in 3-D.  The same start
points and directions go to both; a surface of glow below the array gives each rtrace
ray the weight it carries through (mirror reflectances multiplied), the sky above gives
0 -- so rtrace's value per ray is our transmitted weight per ray."""
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from gonio.raytrace.profile import profile_from_dict
from gonio.raytrace.tracer import incident_direction, trace

PYRADIANCE = pathlib.Path(sys.prefix) / "lib" / "python3.11" / "site-packages" / "pyradiance"
BIN = PYRADIANCE / "bin"
ENV = {"RAYPATH": str(PYRADIANCE / "lib"), "PATH": str(BIN)}   # rtrace reads rayinit.cal from RAYPATH
HALF_LENGTH = 1.0e4           # mm along x: the slats are long against any path through them
COPIES = 40                   # periods on either side of the one the rays start in


def rad_mirror_slats(p, w, tilt_deg, r_top, r_bottom):
    """Each slat as two mirror polygons 1e-4 mm apart: the upper one (top face) with
    r_top, facing up, the lower one (underside) with r_bottom, facing down (a Radiance
    mirror is black from behind; its front is the right-hand normal of its vertices)."""
    g = np.radians(tilt_deg)
    along = np.array([-np.sin(g), -np.cos(g)])            # front edge to inner edge, (y, z)
    up = np.array([np.cos(g), -np.sin(g)])                 # the top face's normal
    lines = [f"void mirror top 0 0 3 {r_top} {r_top} {r_top}",
             f"void mirror under 0 0 3 {r_bottom} {r_bottom} {r_bottom}"]
    for k in range(-COPIES, COPIES + 1):
        for mat, off in (("top", 1e-4), ("under", -1e-4)):
            a = np.array([k * p, 0.0]) + off * up
            b = a + w * along
            pts = [(-HALF_LENGTH, *a), (HALF_LENGTH, *a), (HALF_LENGTH, *b), (-HALF_LENGTH, *b)]
            if mat == "under":
                pts.reverse()
            lines.append(f"{mat} polygon s_{k}_{mat} 0 0 12 " + " ".join(f"{c:.9g}" for q in pts for c in q))
    return lines


def rad_mirror_rods(p, centre, radius, r):
    lines = [f"void mirror rod 0 0 3 {r} {r} {r}"]
    for k in range(-COPIES, COPIES + 1):
        y, z = centre[0] + k * p, centre[1]
        lines.append(f"rod cylinder c_{k} 0 0 7 {-HALF_LENGTH} {y} {z} {HALF_LENGTH} {y} {z} {radius}")
    return lines


def rtrace_weights(tmp_path, scene_lines, origins, directions):
    glow = ["void glow below 0 0 4 1 1 1 0",
            "below polygon floor 0 0 12 -1e6 -1e6 -300  1e6 -1e6 -300  1e6 1e6 -300  -1e6 1e6 -300"]
    rad = tmp_path / "scene.rad"
    rad.write_text("\n".join(scene_lines + glow) + "\n")
    octree = tmp_path / "scene.oct"
    with octree.open("wb") as fh:
        subprocess.run([str(BIN / "oconv"), str(rad)], stdout=fh, check=True, env=ENV)
    rays = "\n".join(" ".join(f"{v:.12g}" for v in (*o, *d)) for o, d in zip(origins, directions))
    out = subprocess.run([str(BIN / "rtrace"), "-h-", "-ab", "0", "-dr", "0", "-ds", "0", "-lr", "1000",
                          "-lw", "1e-12", "-ov", str(octree)], input=rays, capture_output=True, text=True,
                         check=True, env=ENV).stdout
    return np.array([float(line.split()[0]) for line in out.splitlines() if line.strip()])


def compare(tmp_path, prof, scene, x_in, n=4000):
    res = trace(prof, x_in, n, seed=17)
    origins = np.stack([np.zeros(n), res.start_y, np.full(n, prof.z_top)], axis=1)
    directions = np.tile(-x_in, (n, 1))
    rad_w = rtrace_weights(tmp_path, scene, origins, directions)
    ours = np.where(res.side == "T", res.weight, 0.0)
    assert len(rad_w) == n
    return ours, rad_w


@pytest.mark.parametrize("tilt,theta,phi", [(5.0, 30.0, 90.0), (5.0, 60.0, 90.0), (-10.0, 45.0, 60.0),
                                            (10.0, 50.0, 250.0)])
def test_tilted_mirror_slats_agree_with_rtrace(tmp_path, tilt, theta, phi):
    p, w, rt, rb = 12.0, 15.0, 0.85, 0.10
    g = np.radians(tilt)
    prof = profile_from_dict({"period_mm": p, "elements": [
        {"type": "mirror", "polyline": [[0, 0], [-w * np.sin(g), -w * np.cos(g)]],
         "reflectance_left": rt, "reflectance_right": rb}]})
    ours, rad_w = compare(tmp_path, prof, rad_mirror_slats(p, w, tilt, rt, rb), incident_direction(theta, phi))
    # ray by ray: the same path, but for rays within the polygons' 1e-4 mm of an edge
    differ = np.abs(ours - rad_w) > 1e-4
    assert differ.mean() < 0.002
    assert ours.mean() == pytest.approx(rad_w.mean(), abs=1e-3)


@pytest.mark.parametrize("theta,phi", [(0.0, 0.0), (35.0, 90.0), (50.0, 20.0)])
def test_mirror_rods_agree_with_rtrace(tmp_path, theta, phi):
    p, centre, radius, r = 5.0, (2.0, -2.0), 1.5, 0.9
    prof = profile_from_dict({"period_mm": p, "elements": [
        {"type": "mirror", "arc": {"centre": list(centre), "radius": radius, "from_deg": 0, "to_deg": 360},
         "reflectance": r}]})
    ours, rad_w = compare(tmp_path, prof, rad_mirror_rods(p, centre, radius, r), incident_direction(theta, phi))
    differ = np.abs(ours - rad_w) > 1e-4
    assert differ.mean() < 0.002
    assert ours.mean() == pytest.approx(rad_w.mean(), abs=1e-3)


def rad_square_cell(a, h, r):
    """The cell's four walls as mirror polygons facing into the tube."""
    lines = [f"void mirror wall 0 0 3 {r} {r} {r}"]
    walls = [((0, 0), (0, a), (1, 0)), ((a, 0), (a, a), (-1, 0)), ((0, 0), (a, 0), (0, 1)), ((0, a), (a, a), (0, -1))]
    for i, (p0, p1, inward) in enumerate(walls):
        pts = np.array([(*p0, 0.0), (*p1, 0.0), (*p1, -h), (*p0, -h)])
        normal = np.cross(pts[1] - pts[0], pts[2] - pts[1])
        if normal @ np.array([*inward, 0.0]) < 0:
            pts = pts[::-1]
        lines.append(f"wall polygon w{i} 0 0 12 " + " ".join(f"{c:.9g}" for c in pts.ravel()))
    return lines


@pytest.mark.parametrize("theta,phi", [(25.0, 30.0), (55.0, 200.0)])
def test_square_honeycomb_cell_agrees_with_rtrace(tmp_path, theta, phi):
    from gonio.raytrace.cell import cell_from_dict, trace_cell
    a, h, r = 3.5, 35.0, 0.96
    cell = cell_from_dict({"depth_mm": h, "elements": [
        {"type": "mirror", "polyline": [[0, 0], [a, 0], [a, a], [0, a], [0, 0]], "reflectance": r}]})
    x_in = incident_direction(theta, phi)
    n = 3000
    res = trace_cell(cell, x_in, n, seed=19)
    # start just above the cell's mouth, on the same line as our ray
    start = np.stack([res.start_x, res.start_y, np.zeros(n)], axis=1) + 1e-6 * x_in / x_in[2]
    rad_w = rtrace_weights(tmp_path, rad_square_cell(a, h, r), start, np.tile(-x_in, (n, 1)))
    ours = res.weight
    differ = np.abs(ours - rad_w) > 1e-4
    assert differ.mean() < 0.002
    assert ours.mean() == pytest.approx(rad_w.mean(), abs=5e-4)


@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 80.0])
def test_clear_pane_against_rtrace_dielectric(tmp_path, theta):
    """A 4-mm pane of n 1.5 as Radiance dielectric polygons (rtrace follows both branches
    of every interface, so one ray gives the pane's tau).  Radiance averages s and p at
    each interface ((1 - R) / (1 + R) of the mean R); we keep each ray's polarisation, as
    the slab's s and p light do not mix: at normal incidence the two agree, at 60 deg
    ours is higher by exactly the difference of the two closed forms."""
    from .test_raytrace_tracer import pane, slab_fresnel
    n = 1.5
    scene = ["void dielectric glass 0 0 5 1 1 1 1.5 0",
             "glass polygon top 0 0 12 -1e4 -1e4 0  1e4 -1e4 0  1e4 1e4 0  -1e4 1e4 0",
             "glass polygon bottom 0 0 12 -1e4 -1e4 -4  -1e4 1e4 -4  1e4 1e4 -4  1e4 -1e4 -4"]
    x_in = incident_direction(theta, 90.0)
    rad_tau = rtrace_weights(tmp_path, scene, [[0.0, 0.0, 1.0]], [-x_in])[0]
    ci = np.cos(np.radians(theta))
    ct = np.sqrt(1 - (np.sin(np.radians(theta)) / n) ** 2)
    r_mean = 0.5 * (((ci - n * ct) / (ci + n * ct)) ** 2 + ((n * ci - ct) / (n * ci + ct)) ** 2)
    assert rad_tau == pytest.approx((1 - r_mean) / (1 + r_mean), abs=2e-6)    # rtrace's rule, its precision
    res = trace(pane(n), x_in, 60000, seed=23)
    tau = np.where(res.side == "T", res.weight, 0.0)
    sigma = tau.std() / np.sqrt(len(tau))
    expected_gap = slab_fresnel(theta, n)[0] - (1 - r_mean) / (1 + r_mean)
    assert abs(tau.mean() - rad_tau - expected_gap) < 4 * sigma + 1e-5
