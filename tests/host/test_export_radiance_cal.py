"""The exported function file, evaluated by Radiance's rcalc on dense direction sets,
agrees with the Python model to 1e-6 relative -- in the sample frame, in Radiance's
BSDF frame and for BRTDfunc's (l, D, N) interface."""
import numpy as np
import pytest

from gonio.export.radiance_cal import write_radiance_cal
from gonio.export.radiance_tools import run_tool
from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models import make_model
from gonio.models.examples import aerogel_like, two_stage_from
from gonio.models.two_stage import ParameterCurve, SideModel


def random_dirs(n, rng, theta_lo=0.0, theta_hi=180.0):
    z = rng.uniform(np.cos(np.radians(theta_hi)), np.cos(np.radians(theta_lo)), n)
    return unit_vectors_from_angles_deg(np.degrees(np.arccos(z)), rng.uniform(0, 360, n))


def rcalc(cal, expr, rows):
    text = "".join(" ".join(f"{v:.17g}" for v in r) + "\n" for r in rows)
    proc = run_tool("rcalc", ["-f", str(cal), "-e", expr], input_text=text)
    assert "error" not in proc.stderr.lower(), proc.stderr
    return np.array(proc.stdout.split(), dtype=float)


def assert_relative(radiance, python, rel=1e-6):
    assert radiance.shape == python.shape
    bad = np.abs(radiance - python) > rel * np.maximum(np.abs(python), 1e-300)
    assert not np.any(bad), (radiance[bad][:5], python[bad][:5])


def models():
    with_reflection = two_stage_from("lambert+gauss", {"lambert.r_hh": [0.3, -0.1], "gauss.amplitude": [2.0, 1.0],
                                                      "gauss.width_deg": [4.0, 2.0], "gauss.tilt_deg": [0.0, -20.0]})
    with_reflection.reflection = SideModel(make_model("cospow2+gauss", "reflection"), [
        ParameterCurve(n, c) for n, c in zip(make_model("cospow2+gauss", "reflection").param_names,
                                             ([0.02], [0.01, 0.01], [0.0, 0.02], [0.5, 1.5], [3.0], [0.0]))])
    trans = two_stage_from("trans", {"a5": [0.1, 0.05], "a6": [0.8, -0.1], "a7": [0.4, 0.2]},
                           theta_in_range_deg=(0.0, 60.0))
    poly = two_stage_from("polyflat3+cospowreal_scatter", {"polyflat3.a0": [0.1], "polyflat3.a2": [-0.02],
                                                           "polyflat3.a3": [0.003], "cospowreal_scatter.b1": [0.3],
                                                           "cospowreal_scatter.b2": [5.0, 10.0],
                                                           "cospowreal_scatter.b3": [0.1], "cospowreal_scatter.b4": [80.0]})
    # parameters as piecewise cubics through fitted values (fit/two_stage.py 'pchip')
    from gonio.fit.two_stage import fit_parameter_curve
    thetas = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0]
    piecewise = aerogel_like()
    piecewise.transmission = SideModel(piecewise.transmission.model, [
        fit_parameter_curve(c.name, thetas, c(np.array(thetas)) * (1.0 + 0.05 * np.sin(np.arange(6.0))),
                            [0.01] * 6, degree="pchip") for c in piecewise.transmission.curves])
    return {"cosgauss": aerogel_like(), "lambert+gauss/cospow2+gauss": with_reflection, "trans": trans,
            "polyflat3+cospowreal_scatter": poly, "cosgauss piecewise": piecewise}


@pytest.mark.parametrize("name", list(models()))
def test_rcalc_evaluates_the_function_file_like_the_python_model(tmp_path, name):
    model = models()[name]
    cal = write_radiance_cal(model, tmp_path / "model.cal")
    rng = np.random.default_rng(3)
    n = 20000
    x_in = np.concatenate([random_dirs(n // 2, rng, 0, 89.9), random_dirs(n // 2, rng, 90.1, 180)])
    x_out = random_dirs(n, rng)
    rows = np.concatenate([x_in, x_out], axis=1)
    got = rcalc(cal, "$1=gonio_brtf($1,$2,$3,$4,$5,$6)", rows)
    want = model.brtf(x_in, x_out)
    assert np.count_nonzero(want) > n // 3
    assert_relative(got, want)
    print(f"{name}: rcalc vs Python on {n} direction pairs, max relative difference "
          f"{np.max(np.abs(got - want) / np.maximum(np.abs(want), 1e-300)):.2e}")
    # Radiance's BSDF frame: sample front = Radiance back, sample vector = (-x, y, -z)
    flip = np.array([-1.0, 1.0, -1.0])
    got = rcalc(cal, "$1=gonio_bsdf($1,$2,$3,$4,$5,$6)", rows)
    assert_relative(got, np.maximum(model.brtf(x_in * flip, x_out * flip), 0.0))


def test_brtdfunc_interface_sees_the_light_direction_the_view_ray_and_the_normal(tmp_path):
    model = aerogel_like()
    cal = write_radiance_cal(model, tmp_path / "model.cal")
    rng = np.random.default_rng(4)
    n = 5000
    # a surface in an arbitrary orientation: N points into the room, the sample front away from it
    N = np.array([0.3, -0.5, 0.8])
    N /= np.linalg.norm(N)
    x_in_s = random_dirs(n, rng, 0.0, 89.0)        # sample frame
    x_out_s = random_dirs(n, rng, 0.0, 180.0)
    # a rotation taking the sample z axis to -N
    z = -N
    a = np.cross([1.0, 0.0, 0.0], z)
    a /= np.linalg.norm(a)
    b = np.cross(z, a)
    R = np.stack([a, b, z], axis=1)                   # columns: sample x, y, z in world
    light = x_in_s @ R.T
    D = -(x_out_s @ R.T)                              # the view ray travels toward the surface
    rows = np.concatenate([light, D], axis=1)
    got = rcalc(cal, f"Nx={N[0]:.17g};Ny={N[1]:.17g};Nz={N[2]:.17g};Dx=$4;Dy=$5;Dz=$6;$1=gonio_brtd($1,$2,$3)", rows)
    want = np.maximum(model.brtf(x_in_s, x_out_s), 0.0)
    assert_relative(got, want, rel=1e-6)


def test_function_file_says_what_generated_it_and_holds_only_finite_numbers(tmp_path):
    import re
    cal = write_radiance_cal(aerogel_like(), tmp_path / "model.cal", source="fit.json")
    text = cal.read_text()
    assert text.startswith("{ Generated by gonio") and "fit.json" in text
    code = re.sub(r"\{[^}]*\}", "", text)            # comments out
    assert not re.search(r"\b(nan|inf|infinity)\b", code, re.IGNORECASE)


SCENE_TAIL = """
void light sunlight
0
0
3 1000 1000 1000
sunlight source sun
0
0
4 {x:.17g} {y:.17g} {z:.17g} {angle}
"""
WINDOW = """
{mat} polygon window
0
0
12  -0.5 -0.5 0   0.5 -0.5 0   0.5 0.5 0   -0.5 0.5 0
"""


def render_through_window(tmp_path, material_text, x_in, outs, angle=0.5):
    """rtrace a window (normal +z toward the room) lit by a small distant source outside;
    returns the radiance of each view direction divided by L cos(theta_in) Omega -- the
    BTDF Radiance applies.  Sample frame -> world: (-x, y, -z)."""
    flip = np.array([-1.0, 1.0, -1.0])
    src = x_in * flip
    scene = material_text + WINDOW.format(mat="sample_mat") + SCENE_TAIL.format(x=src[0], y=src[1], z=src[2], angle=angle)
    (tmp_path / "scene.rad").write_text(scene)
    oct_path = tmp_path / "scene.oct"
    oct_path.write_bytes(run_tool("oconv", ["scene.rad"], cwd=tmp_path, binary_output=True).stdout)
    rays = []
    for d in outs:
        w = d * flip
        rays.append(f"{2 * w[0]:.17g} {2 * w[1]:.17g} {2 * w[2]:.17g} {-w[0]:.17g} {-w[1]:.17g} {-w[2]:.17g}")
    proc = run_tool("rtrace", ["-h", "-ab", "0", "-ds", "0", "-dj", "0", "-ss", "0", "-lw", "1e-9", "-ov",
                               str(oct_path)], input_text="\n".join(rays) + "\n", cwd=tmp_path)
    L = np.array(proc.stdout.split(), dtype=float).reshape(-1, 3)[:, 1]
    omega = 2 * np.pi * (1 - np.cos(np.radians(angle / 2)))
    return L / (1000.0 * x_in[2] * omega), proc.stderr


def test_brtdfunc_scene_renders_the_model_through_rtrace(tmp_path):
    model = aerogel_like()
    write_radiance_cal(model, tmp_path / "model.cal")
    material = ("void BRTDfunc sample_mat\n10 0 0 0 0 0 0 gonio_brtd gonio_brtd gonio_brtd model.cal\n0\n"
                "9 0 0 0 0 0 0 0 0 0\n")
    x_in = unit_vectors_from_angles_deg(40.0, 30.0)
    outs = unit_vectors_from_angles_deg([170.0, 150.0, 135.0, 120.0, 100.0], [200.0, 215.0, 210.0, 250.0, 190.0])
    got, stderr = render_through_window(tmp_path, material, x_in, outs)
    want = model.brtf(x_in, outs)
    print("BRTDfunc through rtrace / model:", np.round(got / want, 7))
    assert np.allclose(got, want, rtol=1e-5)
