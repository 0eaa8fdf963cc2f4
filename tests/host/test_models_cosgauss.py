"""cosgauss1995 is the model of the 1995 function file: Radiance's rcalc evaluating that very
file (dissertation appendix B.2, run the way appendix B.3 runs it) agrees with ours;
cosgauss is the same with its diffuse part kept non-negative (as the simulator's aerogel)."""
import numpy as np
import pytest

from gonio.export.radiance_tools import run_tool
from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models import make_model

# appendix B.2, verbatim apart from the RCS header comment
B2_FUNCTION_FILE = """
PIh= PI*0.5;
Dsin(x) = sin( x*PI/180.0 );
Dcos(x) = cos( x*PI/180.0 );
DAcos(x)= Acos(x)*180.0/PI;
xpol(theta,phi)= Dsin(theta)*Dcos(phi);
ypol(theta,phi)= Dsin(theta)*Dsin(phi);
zpol(theta,phi)= Dcos(theta);
{ aus: fit-cosgauss-interpane+aerogel+hor-30.mpc.gpi }
a1(x)=-0.0565344;
a2(x)=0.141663;
a3(x)=0.339184;
a4(x)=0.0539735;
a5(x)=0.559945;
a6(x)=0.210011;
pow(a,b)= exp(b*log(a));
a6r(x)= a6(x)*PI/18.0;
lsx(x,y,z,a) = sin(Acos(z)+a) * cos(atan2(y,x)); { shift peak to surface normal }
lsy(x,y,z,a) = sin(Acos(z)+a) * sin(atan2(y,x));
lsz(x,y,z,a) = cos(Acos(z)+a);
m1( c , in) = a1(in) + a2(in)*pow(c,a3(in));
m3( t3, in) = if( 1.0-t3, a4(in)*exp( -t3*t3*a5(in)*10.0 ) , 0.0 );
aerogel_model( c, t3, in_angle ) = m1( Rdot, in_angle ) + m3( t3, in_angle );
aerogel(lx,ly,lz)= aerogel_model(
Rdot, { cos(theta) }
Acos( lsx(lx,ly,lz,a6r(45))*Dx + { `normiertes` theta_3 }
lsy(lx,ly,lz,a6r(45))*Dy +
lsz(lx,ly,lz,a6r(45))*Dz )/PIh,
DAcos(-(lx*Nx+ly*Ny+lz*Nz)) { theta_in in deg }
);
"""
B2_PARAMS = [-0.0565344, 0.141663, 0.339184, 0.0539735, 0.559945, 0.210011]


def rcalc_b2(tmp_path, theta_in_deg, theta_out_deg, phi_out_deg):
    cal = tmp_path / "aerogel.cal"
    cal.write_text(B2_FUNCTION_FILE)
    lines = "".join(f"{t:.12f} {p:.12f}\n" for t, p in zip(theta_out_deg, phi_out_deg))
    proc = run_tool("rcalc", [
        "-e", f"$1=aerogel(Dsin({theta_in_deg!r}), 0, Dcos({theta_in_deg!r}));",
        "-e", "Dx=-xpol($1,$2);Dy=-ypol($1,$2);Dz=-zpol($1,$2);",
        "-e", "Rdot=-zpol($1,$2);", "-e", "Nx=0;Ny=0;Nz=-1;",
        "-f", "rayinit.cal", "-f", str(cal)], input_text=lines, cwd=tmp_path)
    return np.array([float(v) for v in proc.stdout.split()])


@pytest.mark.parametrize("theta_in_deg", [0.0, 30.0, 55.0, 80.0])
def test_cosgauss_equals_the_1995_function_file_evaluated_by_rcalc(tmp_path, theta_in_deg):
    rng = np.random.default_rng(int(theta_in_deg))
    theta_out = 90.0 + 90.0 * np.sqrt(rng.uniform(0.0001, 1.0, 3000))
    phi_out = rng.uniform(0.0, 360.0, 3000)
    radiance = rcalc_b2(tmp_path, theta_in_deg, theta_out, phi_out)
    ours = make_model("cosgauss1995").brtf_deg(B2_PARAMS, theta_in_deg, 0.0, theta_out, phi_out)
    assert radiance.shape == ours.shape
    scale = np.maximum(np.abs(radiance), 1e-3)
    assert np.max(np.abs(ours - radiance) / scale) < 1e-6
    # the comparison covers the lobe and the cut-off beyond 90 deg from its axis
    assert np.ptp(ours) > 0.1 and np.any(ours < B2_PARAMS[0] + B2_PARAMS[1] * 0.5)
    # cosgauss: the file's diffuse part m1 = a1 + a2 c^a3 where it is >= 0, and 0 (lobe only) below
    clipped = make_model("cosgauss").brtf_deg(B2_PARAMS, theta_in_deg, 0.0, theta_out, phi_out)
    c = np.abs(np.cos(np.radians(theta_out)))
    m1 = B2_PARAMS[0] + B2_PARAMS[1] * c ** B2_PARAMS[2]
    assert np.any(m1 < 0)
    assert np.allclose(clipped, ours - np.minimum(m1, 0.0), rtol=1e-12, atol=1e-15)
    assert np.all(clipped >= 0.0)


def test_cosgauss_lobe_axis_is_tilted_by_ten_times_a6_degrees_in_the_plane_of_incidence():
    m = make_model("cosgauss")
    p = [0.0, 0.0, 1.0, 1.0, 50.0, -1.5]          # pure lobe, tilted 15 deg toward the normal
    theta_in = 40.0
    t = np.linspace(91.0, 179.0, 8801)
    f_plane = m.brtf_deg(p, theta_in, 0.0, t, 180.0)   # the forward direction is at phi = 180
    assert 180.0 - t[np.argmax(f_plane)] == pytest.approx(theta_in - 15.0, abs=0.02)
    assert np.max(f_plane) == pytest.approx(1.0, abs=1e-6)


def test_cosgauss_lobe_is_cut_off_at_ninety_degrees_from_its_axis():
    m = make_model("cosgauss")
    p = [0.0, 0.0, 1.0, 1.0, 1e-4, -1.5]          # a nearly flat lobe shows the cut
    axis = unit_vectors_from_angles_deg(180.0 - 25.0, 180.0)   # theta_in 40 tilted by -15 deg
    perp = np.cross(axis, [0.0, 1.0, 0.0])
    perp /= np.linalg.norm(perp)
    x_in = unit_vectors_from_angles_deg(40.0, 0.0)
    for angle, expected in ((89.9, np.exp(-1e-3 * (89.9 / 90) ** 2)), (90.1, 0.0)):
        a = np.radians(angle)
        d = np.cos(a) * axis + np.sin(a) * perp
        d = d if d[2] < 0 else np.cos(a) * axis - np.sin(a) * perp
        assert d[2] < 0
        assert m.brtf(p, x_in, d[None, :])[0] == pytest.approx(expected, abs=1e-12)


def test_cosgauss_matches_the_simulated_aerogel_near_grazing_where_the_file_turns_negative():
    # the simulator's aerogel (sim/gonio_sim/samples/aerogel.py) is max(0, m1) + m3 with these
    # parameters at 30 deg; the verbatim file is -a1 = 0.0565 1/sr below it at grazing
    theta_out = np.array([90.5, 91.0, 92.0, 93.0, 95.0])
    file_ = make_model("cosgauss1995").brtf_deg(B2_PARAMS, 30.0, 0.0, theta_out, 0.0)
    ours = make_model("cosgauss").brtf_deg(B2_PARAMS, 30.0, 0.0, theta_out, 0.0)
    assert np.all(file_[:3] < 0.0) and np.all(ours >= 0.0)
    lobe = make_model("cosgauss").brtf_deg([0.0, 0.0, 1.0] + B2_PARAMS[3:], 30.0, 0.0, theta_out, 0.0)
    assert ours[:3] == pytest.approx(lobe[:3], rel=1e-12)


def test_cosgauss_is_zero_on_the_other_side_and_finite_at_grazing():
    m = make_model("cosgauss")
    p = [0.01, 0.2, 0.7, 0.06, 1.8, 0.01]
    f = m.brtf_deg(p, 20.0, 0.0, [0.0, 45.0, 89.9, 90.0, 135.0, 180.0], 0.0)
    assert np.all(f[:4] == 0.0) and np.all(np.isfinite(f))
    # grazing toward the forward side: c^a3 -> 0, the lobe at 69.9 deg from its axis
    graze = m.brtf_deg(p, 20.0, 0.0, 90.0 + 1e-12, 180.0)
    assert graze == pytest.approx(p[0] + p[3] * np.exp(-10 * p[4] * ((90 - 20 - 0.1) / 90) ** 2), rel=1e-6)
