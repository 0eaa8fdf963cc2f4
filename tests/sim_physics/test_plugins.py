"""Plug-in samples (module:attr) and tabulated samples from pab-opto files."""
import math

import numpy as np
import pytest

from gonio_sim import truth
from gonio_sim.samples import PabOptoError, PluginError, get_sample
from gonio_sim.samples.base import incidence, numeric_flux

from . import plugin_samples

# the plug-ins are loaded by module name, as a user's are
PLUGINS = plugin_samples.__name__


def test_plugin_with_tau_uses_its_tau_and_integrates_rho():
    s = get_sample(f"{PLUGINS}:GaussLobe")
    w, a = 0.02, 2.0
    assert s.tau_dh(20.0) == pytest.approx(2 * math.pi * a * (w - w * w + w * w * math.exp(-1 / w)), rel=1e-15)
    assert s.rho_dh(20.0) == 0.0
    # its own tau agrees with the integral of its brtf
    assert numeric_flux(s, incidence(20.0), 400, 64)[0] == pytest.approx(s.tau_dh(20.0), rel=1e-9)
    assert s.name == "gauss-lobe"


def test_plugin_without_tau_is_integrated():
    s = get_sample(f"{PLUGINS}:constant")
    assert s.tau_dh(30.0) == pytest.approx(0.1 * math.pi, rel=1e-12)
    assert s.rho_dh(30.0) == pytest.approx(0.1 * math.pi, rel=1e-12)


def test_plugin_instrument_average_of_a_constant_is_the_constant():
    v = truth.instrument_brtf(f"{PLUGINS}:constant", 10.0, 0.0, [170.0, 20.0], [0.0, 90.0])
    assert np.allclose(v, 0.1, rtol=2e-4)


@pytest.mark.parametrize("spec,words", [
    (f"{PLUGINS}:WrongShape", ["shape", "expected"]),
    (f"{PLUGINS}:Negative", ["expected finite values >= 0"]),
    (f"{PLUGINS}:Raises", ["broken on purpose"]),
    (f"{PLUGINS}:NoBrtf", ["no callable brtf"]),
    (f"{PLUGINS}:Missing", ["has no attribute 'Missing'"]),
    ("no_such_module_xyz:Thing", ["cannot import module 'no_such_module_xyz'"]),
])
def test_broken_plugins_fail_with_a_message_naming_them(spec, words):
    with pytest.raises(PluginError) as e:
        get_sample(spec)
    msg = str(e.value)
    assert spec.split(":")[0] in msg
    for w in words:
        assert w in msg


def test_plugin_tau_outside_0_1_is_rejected():
    s = get_sample(f"{PLUGINS}:BadTau")
    with pytest.raises(PluginError, match="expected 0..1"):
        s.tau_dh(10.0)


def test_unknown_sample_names_the_choices():
    with pytest.raises(ValueError) as e:
        get_sample("aerogle")
    assert "aerogle" in str(e.value) and "aerogel" in str(e.value) and "module:attr" in str(e.value)


# -- pab-opto ----------------------------------------------------------------------------------
def write_pabopto(path, theta_in, rows, fmt="BSDF", header=None, phi_in=None):
    lines = header if header is not None else [f'#sample_name "test"', f"#format: theta phi {fmt}",
                                               f"#intheta {theta_in}", "#upphi 90"]
    if phi_in is not None:
        lines.append(f"#inphi {phi_in}")
    lines += [f"{t:g} {p:g} {v:.12g}" for t, p, v in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def grid(value, theta_from=91.0):
    rows = [(180.0, 0.0, value(180.0))]
    for t in np.arange(theta_from, 180.0, 3.0):
        for p in np.arange(0.0, 360.0, 10.0):
            rows.append((t, p, value(t)))
    return rows


def test_tabulated_lambertian_integrates_to_one(tmp_path):
    f = write_pabopto(tmp_path / "l0.dat", 0, grid(lambda t: 1 / math.pi))
    s = get_sample(f"pabopto:{f}")
    assert s.tau_dh(0.0) == pytest.approx(1.0, abs=1e-6)
    assert s.rho_dh(0.0) == 0.0
    assert s.name == "test"
    x = incidence(0.0)
    v = s.brtf(np.broadcast_to(x, (3, 3)), np.array([[0, 0, -1.0], [0.6, 0, -0.8], [0, 0, 1.0]]))
    assert np.allclose(v, [1 / math.pi, 1 / math.pi, 0.0], rtol=1e-12)


def test_dsf_and_bsdf_files_give_the_same_sample(tmp_path):
    f1 = write_pabopto(tmp_path / "b.dat", 20, grid(lambda t: 0.05 + 0.3 * abs(math.cos(math.radians(t))) ** 2))
    f2 = write_pabopto(tmp_path / "d.dat", 20, grid(lambda t: (0.05 + 0.3 * abs(math.cos(math.radians(t))) ** 2)
                                                    * abs(math.cos(math.radians(t)))), fmt="DSF")
    a, b = get_sample(f"pabopto:{f1}"), get_sample(f"pabopto:{f2}")
    assert a.tau_dh(20.0) == pytest.approx(b.tau_dh(20.0), rel=1e-9)
    # the interpolant integrates close to the function it samples: 2 pi (0.05/2 + 0.3/4)
    assert a.tau_dh(20.0) == pytest.approx(2 * math.pi * (0.05 / 2 + 0.3 / 4), rel=2e-3)


def test_tabulated_sample_reproduces_its_data_points(tmp_path):
    rows = grid(lambda t: 0.2 + 0.1 * math.sin(math.radians(t)))
    rows = [(t, p, v * (1 + 0.3 * math.cos(math.radians(p)))) for t, p, v in rows]
    f = write_pabopto(tmp_path / "x.dat", 0, rows)
    s = get_sample(f"pabopto:{f}")
    th = np.radians([r[0] for r in rows])
    ph = np.radians([r[1] for r in rows])
    x_out = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    v = s.brtf(np.broadcast_to(incidence(0.0), x_out.shape), x_out)
    assert np.allclose(v, [r[2] for r in rows], rtol=1e-9, atol=1e-12)


def test_tabulated_incidences_interpolate_linearly_in_theta_in(tmp_path):
    d = tmp_path / "set"
    d.mkdir()
    write_pabopto(d / "a.dat", 0, grid(lambda t: 0.10))
    write_pabopto(d / "b.dat", 40, grid(lambda t: 0.30))
    s = get_sample(f"pabopto:{d}")
    assert s.tau_dh(20.0) == pytest.approx(0.5 * (0.1 + 0.3) * math.pi, rel=1e-6)
    assert s.tau_dh(60.0) == pytest.approx(0.3 * math.pi, rel=1e-6)     # beyond: the nearest incidence


@pytest.mark.parametrize("header,rows,words", [
    (["#intheta 0"], None, ["no '#format"]),
    (["#format theta phi DSF", "#intheta 0"], None, ["needs its colon"]),
    (["#format: theta phi XYZ", "#intheta 0"], None, ["expected 'theta phi DSF' or 'theta phi BSDF'"]),
    (["#format: theta phi BSDF"], None, ["no incidence"]),
    (["#format: theta phi BSDF", "#intheta abc"], None, ["expected a number after #intheta"]),
    (["#format: theta phi BSDF", "#intheta 0"], [(100, 0, 1), (120, 0, 1)], ["2 data lines: expected at least 4"]),
    (["#format: theta phi BSDF", "#intheta 0"], "bad-line", [":3:", "expected three numbers"]),
    (["#format: theta phi BSDF", "#intheta 0"], "theta-range", [":3:", "theta_out in 0..180"]),
    (["#format: theta phi BSDF", "#intheta 95"], None, ["expected 0 <= theta_in < 90"]),
    (["#format: theta phi DSF", "#intheta 0"], "dsf-90", ["DSF values at theta_out = 90"]),
])
def test_malformed_pabopto_files_are_rejected_with_file_and_reason(tmp_path, header, rows, words):
    path = tmp_path / "bad.dat"
    if rows is None:
        body = grid(lambda t: 0.1)
    elif rows == "bad-line":
        body = None
        path.write_text("\n".join(header + ["120 30", "130 0 0.1"]) + "\n")
    elif rows == "theta-range":
        body = None
        path.write_text("\n".join(header + ["200 30 0.1"]) + "\n")
    elif rows == "dsf-90":
        body = grid(lambda t: 0.1, theta_from=90.0)
    else:
        body = rows
    if body is not None:
        write_pabopto(path, 0, body, header=header)
    with pytest.raises(PabOptoError) as e:
        get_sample(f"pabopto:{path}")
    assert str(path) in str(e.value)
    for w in words:
        assert w in str(e.value)


def test_missing_pabopto_paths_are_reported(tmp_path):
    with pytest.raises(PabOptoError, match="cannot read"):
        get_sample(f"pabopto:{tmp_path / 'nope.dat'}")
    with pytest.raises(PabOptoError, match="no \\*.dat"):
        get_sample(f"pabopto:{tmp_path}")
