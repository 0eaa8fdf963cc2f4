"""Klems BSDF XML: Radiance's checkBSDF and BSDF library read it, its hemispherical
values are our tau_dh within the basis's discretisation, and a scene with Radiance's
BSDF material renders the matrix values through rtrace."""
import re

import numpy as np
import pytest

from gonio.export import klems_basis as kb
from gonio.export.klems_xml import model_hemispherical_at_patches, write_klems_xml
from gonio.export.radiance_tools import check_bsdf, direct_hemispherical
from gonio.fit.conservation import hemispherical
from gonio.geometry import unit_vectors_from_angles_deg
from gonio.models.examples import aerogel_like

from .test_export_radiance_cal import render_through_window

RING_CENTRES = kb.RING_THETA_DEG


@pytest.fixture(scope="module")
def klems(tmp_path_factory):
    path = tmp_path_factory.mktemp("klems") / "aerogel.xml"
    model = aerogel_like()
    return model, path, write_klems_xml(model, path, include_back_transmission=True)


def test_klems_basis_projected_solid_angles_sum_to_pi():
    lam = kb.patches()["projected_solid_angle"]
    assert lam.size == 145 and lam.sum() == pytest.approx(np.pi, rel=1e-14)


def test_checkbsdf_reads_it_and_its_maximum_is_ours(klems):
    model, path, result = klems
    report = check_bsdf(path)
    assert report["type"] == "Klems_Full"
    ours = result.hemispherical["Transmission Front"]
    radiance = report["components"]["Ext->Int Trans"]["max_hemispherical_percent"] / 100
    tau_normal = hemispherical(model, "transmission", 0.0)[0]
    print(f"checkBSDF max Ext->Int transmission {radiance:.3f}; ours {ours.max():.4f} "
          f"(patch-averaged), model tau_dh at normal incidence {tau_normal:.4f}")
    assert radiance == pytest.approx(ours.max(), abs=0.0006)        # checkBSDF prints 0.1 %
    # the normal patch averages tau_dh over 0..5 deg, where it falls by 0.2 % per degree
    assert ours.max() == pytest.approx(tau_normal, rel=0.02)
    assert report["reciprocity_percent"]["Transmission"][1] < 1.0


def test_radiance_library_hemispherical_values_agree_with_our_tau(klems):
    model, path, result = klems
    ours = result.hemispherical["Transmission Front"]
    # incidence from outside: Radiance's back side, theta_R = 180 - theta
    values = direct_hemispherical(path, [(180.0 - t, 0.0) for t in RING_CENTRES])
    starts = np.concatenate([[0], np.cumsum(kb.RING_NPHI)[:-1]])
    rows = []
    for ring, theta in enumerate(RING_CENTRES):
        radiance = values[ring]
        tau = hemispherical(model, "transmission", theta)[0]
        rows.append((theta, radiance, ours[starts[ring]], tau))
        assert radiance == pytest.approx(ours[starts[ring]], rel=1e-5)
        assert radiance == pytest.approx(tau, rel=0.03)            # the basis discretisation
    print("theta_in  Radiance  ours(patch)  tau_dh(model)")
    for r in rows:
        print("%6.1f  %.5f  %.5f  %.5f" % r)


def test_matrix_is_the_patch_average_of_the_model(klems):
    model, path, result = klems
    text = path.read_text()
    blocks = re.findall(r"<WavelengthDataDirection>(.*?)</WavelengthDataDirection>.*?<ScatteringData>(.*?)"
                        r"</ScatteringData>", text, re.S)
    assert [b[0] for b in blocks] == ["Transmission Front", "Transmission Back"]
    m = np.array(blocks[0][1].replace(",", " ").split(), dtype=float).reshape(145, 145)
    assert np.allclose(m, result.matrices["Transmission Front"], rtol=1e-6, atol=0)
    assert "<IncidentDataStructure>Columns</IncidentDataStructure>" in text
    assert text.count("<AngleBasisBlock>") == 9
    # straight-through transmission is on the diagonal: for a forward-peaked model the
    # largest element of each column at small theta_in is near it
    for i in range(1, 9):
        assert abs(int(np.argmax(m[:, i])) - i) <= 1 or m[i, i] > 0.9 * m[:, i].max()


def test_bsdf_material_renders_the_matrix_through_rtrace(klems, tmp_path):
    model, path, result = klems
    material = f"void BSDF sample_mat\n6 0 {path} 0 1 0 .\n0\n0\n"
    x_in = unit_vectors_from_angles_deg(40.0, 30.0)
    outs = unit_vectors_from_angles_deg([170.0, 150.0, 135.0, 120.0, 100.0], [200.0, 215.0, 210.0, 250.0, 190.0])
    got, stderr = render_through_window(tmp_path, material, x_in, outs)
    # the matrix element of the patches the directions fall in (incident: basis b = x_in (1,-1,1))
    def patch(b):
        P = kb.patches()
        t = np.degrees(np.arccos(np.clip(b[2], -1, 1)))
        p = np.degrees(np.arctan2(b[1], b[0])) % 360
        for j in range(145):
            d = (p - P["phi_deg"][j] + 180) % 360 - 180
            if P["theta_lo_deg"][j] <= t < P["theta_hi_deg"][j] and abs(d) <= P["phi_half_deg"][j]:
                return j
    i = patch(x_in * np.array([1.0, -1.0, 1.0]))
    want = np.array([result.matrices["Transmission Front"][patch(o * np.array([-1.0, 1.0, -1.0])), i] for o in outs])
    print("BSDF (Klems) through rtrace / matrix:", np.round(got / want, 5))
    assert np.allclose(got, want, rtol=5e-3)          # source sampling near patch edges
    # and the patch values follow the model within the patch's variation
    assert np.allclose(want, model.brtf(x_in, outs), rtol=0.15)


def test_klems_export_of_a_negative_model_clips_and_reports():
    from gonio.models.examples import AEROGEL_1995, two_stage_from
    m = two_stage_from("cosgauss1995", {n: [v] for n, v in zip(("a1", "a2", "a3", "a4", "a5", "a6"), AEROGEL_1995[0.0])})
    result = write_klems_xml(m, None, n_sub=8, n_incident=1)
    assert result.clipped_fraction["Transmission Front"] > 0
    assert np.all(result.matrices["Transmission Front"] >= 0)
