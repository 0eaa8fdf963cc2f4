"""pab-opto files: Radiance's pabopto2bsdf and bsdf2klems turn ours into a BSDF whose
transmittances agree with ours; import of foreign files names file, line and what was
expected when they are malformed."""
import numpy as np
import pytest

from gonio.brtf import IncidenceBRTF, ReducedRun
from gonio.export.pabopto import PabOptoFormatError, read_pabopto, write_pabopto
from gonio.export.radiance_tools import check_bsdf, direct_hemispherical, run_tool
from gonio.fit.conservation import hemispherical
from gonio.fit.synthetic import synthetic_run
from gonio.models.examples import aerogel_like, two_stage_from


SMOOTH = two_stage_from("lambert+gauss", {"lambert.r_hh": [0.3], "gauss.amplitude": [1.0],
                                           "gauss.width_deg": [10.0], "gauss.tilt_deg": [0.0]})


# tau_dh through Radiance, theta_in 0 .. 60 deg (rerun with -s to print the table; the
# numbers are in docs/exports.md section 3):
#   Klems: our own Klems export read by Radiance's BSDF library / the model's tau_dh.
#     A Klems element is the model averaged over its incident and outgoing patches, so
#     the only difference is tau_dh averaged over the incident patch (10-15 deg wide; the
#     normal patch 0-5 deg): <= 1.5 % here (0.986 at normal incidence for aerogel-like,
#     whose lobe makes tau_dh fall fastest there).  Asserted at 1.5 %.
#   pab-opto: pabopto2bsdf -t on our pab-opto files, then bsdf2klems, / our Klems export
#     (the same basis, so its discretisation cancels): what Radiance's radial-basis fit of
#     the points keeps.  It loses 4-10 % for aerogel-like and 0-3 % for lambert+gauss.
#     That loss is pabopto2bsdf's, not the basis's: it changes with the points' layout
#     (the same model on a 5-deg grid loses 1.4 %, on a 2.5-deg grid 4.4 %) and with
#     -g A it turns into a 3-5 % gain.  Asserted as a loss of at most the measured one
#     plus 2 % (12 % and 5 %) and a gain of at most 2 % (lambert+gauss gains 0.8 % at
#     10 deg); a frame, side or DSF/BSDF mistake of ours would be off by tens of percent.
PABOPTO_CASES = [
    ("aerogel-like", aerogel_like(), 0.12),
    ("lambert+gauss", SMOOTH, 0.05),
]
KLEMS_DISCRETISATION = 0.015


@pytest.mark.slow
@pytest.mark.parametrize("name, model, max_loss", PABOPTO_CASES)
def test_pabopto2bsdf_and_bsdf2klems_reproduce_our_transmittances(tmp_path, name, model, max_loss):
    from gonio.export.klems_xml import write_klems_xml
    run = synthetic_run(model.brtf, [0, 15, 30, 45, 60, 75], rng=5, azimuth_step_deg=5.0)
    out = write_pabopto(run, tmp_path / "pab", sides=("transmission",))
    assert not [w for w in out.warnings if "theta_in = 0" in w]
    sir = tmp_path / "t.sir"
    # -t: our measured front faces the outside (pabopto2bsdf assumes the room otherwise)
    sir.write_bytes(run_tool("pabopto2bsdf", ["-t", "-n", "2", *out.paths], binary_output=True).stdout)
    xml = tmp_path / "klems.xml"
    xml.write_text(run_tool("bsdf2klems", ["-p", "-n", "128", str(sir)]).stdout)
    report = check_bsdf(xml)
    assert report["type"] == "Klems_Full"
    ours_xml = write_klems_xml(model, tmp_path / "ours_klems.xml").path
    thetas = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0)
    directions = [(180.0 - t, 0.0) for t in thetas]
    via_pabopto = direct_hemispherical(xml, directions)
    klems = direct_hemispherical(ours_xml, directions)
    taus = [hemispherical(model, "transmission", t)[0] for t in thetas]
    rows = [f"{t:4.0f}  {tau:.4f}  {k:.4f} ({k / tau:.3f})  {v:.4f} ({v / k:.3f})"
            for t, tau, k, v in zip(thetas, taus, klems, via_pabopto)]
    table = f"{name}: theta_in  tau_dh  our Klems (/tau_dh)  pab-opto route (/our Klems)\n" + "\n".join(rows)
    print(table)
    for tau, k, v in zip(taus, klems, via_pabopto):
        assert k == pytest.approx(tau, rel=KLEMS_DISCRETISATION), table
        assert 1.0 - max_loss <= v / k <= 1.02, table


def test_written_files_read_back_to_the_same_points(tmp_path):
    rng = np.random.default_rng(0)
    n = 300
    t = np.concatenate([rng.uniform(0.5, 89.5, n), rng.uniform(90.5, 179.5, n)])
    p = rng.uniform(0, 360, 2 * n)
    inc = IncidenceBRTF(25.0, 40.0, t, p, rng.uniform(0.01, 2.0, 2 * n), np.full(2 * n, 0.01))
    run = ReducedRun("sample A", [inc, IncidenceBRTF(0.0, 0.0, t, p, inc.brtf, inc.sigma)])
    for fmt in ("BSDF", "DSF"):
        out = write_pabopto(run, tmp_path / fmt, value_format=fmt)
        assert len(out.paths) == 4
        back = read_pabopto(out.paths)
        assert back.sample_name == "sample A" and len(back.incidences) == 2
        b = next(i for i in back.incidences if i.theta_in_deg == 25.0)
        assert b.phi_in_deg == pytest.approx(40.0)
        order = np.lexsort((b.phi_out_deg, b.theta_out_deg))
        ref = np.lexsort((inc.phi_out_deg, inc.theta_out_deg))
        assert np.allclose(b.theta_out_deg[order], inc.theta_out_deg[ref], atol=1e-9)
        assert np.allclose(b.brtf[order], inc.brtf[ref], rtol=1e-8)
        assert np.all(b.sigma > 0) and "assumed" in back.metadata["sigma_model"]


def write(tmp_path, text, name="m.dat"):
    path = tmp_path / name
    path.write_text(text)
    return path


GOOD_HEADER = '#sample_name "x"\n#format: theta phi BSDF\n#intheta 30\n#inphi 0\n'


@pytest.mark.parametrize("text, line, match", [
    ('#sample_name "x"\n#intheta 30\n#inphi 0\n120 0 0.1\n', None, "no '#format"),
    ('#format theta phi DSF\n#intheta 30\n', 1, "needs a colon"),
    ('#format: theta phi LUX\n#intheta 30\n', 1, "DSF|BSDF"),
    (GOOD_HEADER + "120 0 0.1\n121 0\n", 6, "three numbers"),
    (GOOD_HEADER + "120 0 abc\n", 5, "three numbers"),
    (GOOD_HEADER + "120 0 0.1\n#upphi 90\n", 6, "after the data"),
    (GOOD_HEADER + "190 0 0.1\n", 5, r"outside \[0, 180\]"),
    ('#format: theta phi BSDF\n#colorimetry: CIE-XYZ\n#intheta 0\n120 0 1 2 3\n', 2, "CIE-XYZ"),
    ('#format: theta phi BSDF\n120 0 0.1\n', None, "no incident angle"),
    ('#format: theta phi BSDF\n#intheta thirty\n', 2, "#intheta <degrees>"),
    (GOOD_HEADER, None, "no data lines"),
    ('#sample_name x\n#format: theta phi BSDF\n#intheta 0\n120 0 1\n', 1, "double-quoted"),
])
def test_malformed_files_name_the_file_the_line_and_what_was_expected(tmp_path, text, line, match):
    path = write(tmp_path, text)
    with pytest.raises(PabOptoFormatError, match=match) as err:
        read_pabopto(path)
    assert err.value.path == path and err.value.line == line
    assert str(path) in str(err.value)


def test_dsf_upphi_and_incident_angle_headers_are_interpreted(tmp_path):
    a = write(tmp_path, '#format: theta phi DSF\n#incident_angle 20 10\n#upphi 0\n120 30 0.25\n150 80 0.5\n',
              "a.dat")
    run = read_pabopto(a, sigma_relative=0.1, sigma_floor=1e-3)
    inc = run.incidences[0]
    assert inc.theta_in_deg == 20 and inc.phi_in_deg == pytest.approx(100.0)     # up at phi 0 -> 90
    assert np.allclose(inc.phi_out_deg, [120.0, 170.0])
    assert np.allclose(inc.brtf, [0.25 / np.cos(np.radians(60)), 0.5 / np.cos(np.radians(30))])
    assert np.allclose(inc.sigma, np.sqrt((0.1 * inc.brtf) ** 2 + 1e-6))


def test_transmission_and_reflection_files_of_one_incidence_merge(tmp_path):
    t = write(tmp_path, GOOD_HEADER + "120 0 0.1\n130 10 0.2\n", "t.dat")
    r = write(tmp_path, GOOD_HEADER + "20 0 0.05\n", "r.dat")
    run = read_pabopto([t, r])
    assert len(run.incidences) == 1 and run.incidences[0].brtf.size == 3


def _laminate_run(faces=("front", "back"), thetas=(0.0, 30.0)):
    """Points of the simulator's two-faced laminate, each incidence in its lit face's frame."""
    from gonio_sim import truth
    th = np.concatenate([np.arange(0.75, 89.5, 3.0), np.arange(91.5, 179.5, 3.0)])
    tt, pp = (a.ravel() for a in np.meshgrid(th, np.arange(0.0, 360.0, 10.0), indexing="ij"))
    incs = []
    for face in faces:
        for t_in in thetas:
            f = truth.brtf("laminate", t_in, 0.0, tt, pp, face=face)
            incs.append(IncidenceBRTF(t_in, 0.0, tt, pp, f, 0.01 * f, face=face))
    return ReducedRun("laminate", incs)


def test_a_back_face_incidence_is_written_from_behind_in_the_front_frame_and_read_back(tmp_path):
    run = _laminate_run(thetas=(30.0,))
    out = write_pabopto(run, tmp_path / "pab")
    back_files = [p for p in out.paths if "_back_" in p.name]
    assert len(back_files) == 2 and len(out.paths) == 4
    text = back_files[0].read_text()
    # pab-opto's frame is the front's: the back face's (30, 0) is lit from (150, 180)
    assert "#intheta 150\n#inphi 180\n" in text and "#face back" in text
    front_t = next(p for p in out.paths if "_T_theta" in p.name).read_text()
    assert "#intheta 30\n#inphi 0\n" in front_t
    assert any("one face at a time" in w for w in out.warnings)
    again = read_pabopto(out.paths)
    assert [(i.face, i.theta_in_deg, i.phi_in_deg) for i in again.incidences] == [("front", 30.0, 0.0),
                                                                                   ("back", 30.0, 0.0)]
    for inc, orig in zip(again.incidences, run.incidences):
        order = np.lexsort((np.round(inc.phi_out_deg, 6), np.round(inc.theta_out_deg, 6)))
        ref = np.lexsort((np.round(orig.phi_out_deg, 6), np.round(orig.theta_out_deg, 6)))
        assert np.allclose(inc.theta_out_deg[order], orig.theta_out_deg[ref], atol=1e-7)
        assert np.allclose(inc.brtf[order], orig.brtf[ref], rtol=1e-8)


def test_radiance_reads_our_back_face_files_as_lit_from_behind(tmp_path):
    """pabopto2bsdf takes theta_in > 90 as incidence from behind (bsdfrep.c: input_orient
    = 1 - 2 (theta_in > 90)): our back face's transmission files alone give a BSDF lit
    from -z into +z, and the two faces' files together are refused."""
    from gonio.export.radiance_tools import RadianceToolError
    out = write_pabopto(_laminate_run(), tmp_path / "pab", sides=("transmission",))
    back = [p for p in out.paths if "_back_" in p.name]
    front = [p for p in out.paths if "_back_" not in p.name]
    header = lambda files: run_tool("pabopto2bsdf", ["-n", "1", *files], binary_output=True).stdout[:400]  # noqa: E731
    assert b"IO_SIDES= -1 1\n" in header(back)
    assert b"IO_SIDES= 1 -1\n" in header(front)
    with pytest.raises(RadianceToolError, match="both sides"):
        run_tool("pabopto2bsdf", ["-n", "1", *out.paths], binary_output=True)
