"""Klems BSDF XML written from the measured data (gonio.bsdf.klems, MeasuredBSDF), checked
against the simulator's truth and against Radiance's own reading of the file.

Runs come from the truth directly (tests/host/truth_runs.py: sample.brtf on scan-like
points, deltas and rings through a narrow beam kernel, integrated with gonio.sphere)
and from one short simulated measurement."""
from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from gonio.bsdf import klems as kd
from gonio.bsdf.measured import MeasuredBSDF
from gonio.export import klems_basis as kb
from gonio.export.klems_xml import klems_document
from gonio.export.radiance_tools import check_bsdf, direct_hemispherical, environment, run_tool
from gonio_sim import truth

from .truth_runs import truth_run

SAMPLES = ("aerogel", "polymer", "lambert", "honeycomb", "lamella", "clear")
MEASURED = (0.0, 30.0, 60.0)
UNMEASURED = (5.0, 10.0, 20.0, 45.0, 70.0, 80.0)
RING_START = np.concatenate([[0], np.cumsum(kb.RING_NPHI)[:-1]])
_cache: dict = {}


def exported(sample, tmp_path_factory, thetas=MEASURED, assume_symmetric=False):
    key = (sample, thetas, assume_symmetric)
    if key not in _cache:
        run = truth_run(sample, thetas)
        bsdf = MeasuredBSDF.from_run(run, assume_symmetric=assume_symmetric)
        path = tmp_path_factory.mktemp("klems-data") / f"{sample}.xml"
        _cache[key] = run, bsdf, kd.write_klems_data_xml(bsdf, path), path
    return _cache[key]


def patch_of_incidence(theta_deg, ring=None):
    """The first patch (phi 0) of the ring whose centre is theta_deg."""
    r = int(np.flatnonzero(np.isclose(kb.RING_THETA_DEG, theta_deg))[0]) if ring is None else ring
    return int(RING_START[r])


@pytest.mark.parametrize("sample", SAMPLES)
def test_column_sums_are_the_measured_tau_and_rho_and_radiance_reads_them(sample, tmp_path_factory):
    run, bsdf, res, path = exported(sample, tmp_path_factory)
    assert set(res.components) == {"Transmission Front", "Reflection Front", "Transmission Back"}
    assert res.components["Transmission Back"] == "reciprocity from Transmission Front"
    assert any("Reflection Back absent" in n for n in res.notes)
    assert any("isotropic" in n for n in res.notes)
    for comp, budget in (("Transmission Front", "tau"), ("Reflection Front", "rho")):
        sums = res.hemispherical[comp]
        for inc in run.incidences:
            measured = getattr(inc, budget).value
            i = patch_of_incidence(inc.theta_in_deg)
            true = (truth.tau_dh if budget == "tau" else truth.rho_dh)(sample, inc.theta_in_deg)
            print(f"{sample} {comp} theta_in {inc.theta_in_deg:4.0f}: column sum {sums[i]:.5f}, measured "
                  f"{measured:.5f}, truth {true:.5f}")
            assert sums[i] == pytest.approx(measured, rel=0.01, abs=1e-6), (comp, inc.theta_in_deg)
        rows = res.measured[comp]
        assert all(r["on_patch_centre"] and (abs(r["relative_difference"]) < 0.01 if r["relative_difference"] is not None
                                         else abs(r["column_sum"]) < 1e-9) for r in rows), rows
    # Radiance's own library on the file: the directional-hemispherical value at every
    # incident patch centre is our column sum (incidence from outside = Radiance's back
    # side: the Radiance vector is -b, theta_R = 180 - theta, phi_R = phi + 180)
    P = kb.patches()
    dirs = [(180.0 - t, (p + 180.0) % 360.0) for t, p in zip(P["theta_deg"], P["phi_deg"])]
    radiance = np.array(direct_hemispherical(path, dirs, "transmission"))
    ours = res.hemispherical["Transmission Front"]
    assert np.allclose(radiance, ours, rtol=2e-4, atol=2e-6), np.max(np.abs(radiance / ours - 1))
    # reflection: Radiance's loader takes each matrix's minimum as a Lambertian part and
    # drops what is left if its largest hemispherical value is <= 0.001 (common/bsdf.c,
    # "remove any insignificant components"): a nearly Lambertian rho of 0.025 whose
    # patches scatter by +-3 % reads as its minimum, up to 0.001 below our sum
    radiance_r = np.array(direct_hemispherical(path, dirs, "reflection"))
    ours_r = res.hemispherical["Reflection Front"]
    assert np.all(radiance_r <= ours_r * (1 + 2e-4) + 2e-6) and np.all(ours_r - radiance_r <= 1e-3 + 2e-4 * ours_r)
    report = check_bsdf(path)
    assert report["type"] == "Klems_Full"
    assert {"Ext->Int Trans", "Int->Ext Trans", "Exterior Refl"} <= set(report["components"]), report["text"]
    ours_max = report["components"]["Ext->Int Trans"]["max_hemispherical_percent"] / 100
    assert ours_max == pytest.approx(ours.max(), abs=6e-4)          # checkBSDF prints 0.1 %
    proc = run_tool("checkBSDF", [str(path)])
    assert proc.returncode == 0 and proc.stderr.strip() == "", proc.stderr          # runs clean
    print(f"{sample}: checkBSDF reciprocity error (min avg max %) {report['reciprocity_percent']}")


def test_clear_glass_delta_sits_in_its_straight_through_and_mirror_patches(tmp_path_factory):
    run, bsdf, res, path = exported("clear", tmp_path_factory)
    lam = kb.patches()["projected_solid_angle"]
    for comp in ("Transmission Front", "Reflection Front"):
        flux = res.matrices[comp] * lam[:, None]           # [outgoing, incident] flux fractions
        # every column, measured or not: the delta lands on the diagonal (straight
        # through and mirror reflection are on it in the Klems basis)
        share = np.diag(flux) / flux.sum(axis=0)
        print(f"clear {comp}: smallest diagonal share {share.min():.6f}")
        assert share.min() > 0.999


def test_honeycomb_ring_stays_in_the_ring_of_its_polar_angle(tmp_path_factory):
    """At theta_in 30 and 60 the honeycomb sends its light into a ring at theta_out =
    180 - theta_in: the column's flux in the outgoing Klems ring of that polar angle."""
    run, bsdf, res, path = exported("honeycomb", tmp_path_factory)
    lam = kb.patches()["projected_solid_angle"]
    ring = kb.patches()["ring"]
    flux = res.matrices["Transmission Front"] * lam[:, None]
    for theta in (30.0, 60.0):
        i = patch_of_incidence(theta)
        r = int(np.flatnonzero(np.isclose(kb.RING_THETA_DEG, theta))[0])
        in_ring = flux[ring == r, i].sum() / flux[:, i].sum()
        # the wall tops' diffuse part (rho only) and the ring's kernel reach past the ring
        print(f"honeycomb theta_in {theta:g}: {in_ring:.4f} of the column in outgoing ring {r}")
        assert in_ring > 0.97
    i0 = patch_of_incidence(0.0)
    assert flux[0, i0] / flux[:, i0].sum() > 0.999           # normal incidence: the open cells' delta


def test_transmission_back_by_reciprocity_is_what_radiance_reads_as_the_reciprocal(tmp_path_factory):
    """The transposed matrix (module docstring of gonio.bsdf.klems) read by Radiance:
    f(a -> b) from the back equals f(b -> a) from the front for pairs of directions on
    both sides, on an anisotropic sample (the lamella) where a wrong patch map shows."""
    run, bsdf, res, path = exported("lamella", tmp_path_factory)
    rng = np.random.default_rng(4)
    P = kb.patches()
    tf = res.matrices["Transmission Front"]
    lit = np.argwhere(tf > 1e-3 * tf.max())
    # pairs of patch centres where light goes: the incident Radiance vector of Tf is -b
    # (the outside, Radiance's back side), the exiting one b (klems_basis)
    pairs = [(180.0 - P["theta_deg"][i], (P["phi_deg"][i] + 180.0) % 360.0, P["theta_deg"][o], P["phi_deg"][o])
             for o, i in lit[rng.choice(len(lit), 80, replace=False)]]
    script = ("import json,sys\nimport pyradiance.bsdf as b\nsd=b.load_file(sys.argv[1])\n"
              "q=json.loads(sys.argv[2])\nprint(json.dumps([[float(b.query(sd,*p)[1]),"
              "float(b.query(sd,p[2],p[3],p[0],p[1])[1])] for p in q]))")
    out = subprocess.run([sys.executable, "-c", script, str(path), json.dumps(pairs)], capture_output=True,
                         text=True, env=environment(), timeout=300, check=True)
    vals = np.array(json.loads(out.stdout))
    assert np.all(vals.max(axis=1) > 0)
    assert np.allclose(vals[:, 0], vals[:, 1], rtol=1e-3, atol=1e-6), vals[~np.isclose(vals[:, 0], vals[:, 1])]
    # and the transpose differs from the untransposed matrix (the check has teeth)
    tf, tb = res.matrices["Transmission Front"], res.matrices["Transmission Back"]
    assert not np.allclose(tf, tb, rtol=0.05)
    # Radiance's own reciprocity: given Tf alone, its reader answers a query from the
    # other side with Tf's swapped vectors (common/bsdf_m.c, "try reciprocity"), and its
    # directional-hemispherical value from inside is the reciprocal integral of Tf; our
    # transposed Tb gives the same column sums
    tf_only = path.with_name("lamella_tf_only.xml")
    tf_only.write_text(klems_document("lamella", {"Transmission Front": tf}, "Tf alone"))
    P = kb.patches()
    # from inside (Radiance's front side): the incident Radiance vector of Tb is (-b_x, -b_y, b_z)
    inside = [(t, (p + 180.0) % 360.0) for t, p in zip(P["theta_deg"], P["phi_deg"])]
    radiance = np.array(direct_hemispherical(tf_only, inside, "transmission"))
    ours = res.hemispherical["Transmission Back"]
    print(f"lamella Tb column sums: ours {ours[RING_START]} Radiance's reciprocity of Tf {radiance[RING_START]}")
    assert np.allclose(radiance, ours, rtol=2e-4, atol=2e-6), np.max(np.abs(radiance - ours))
    # and MeasuredBSDF's pointwise reciprocity (coarse cells) agrees with the patch-averaged column
    bsdf.reciprocity_grid_deg = 6.0
    t_in, p_in = kd.incidence_of_patch("Transmission Back", 0)
    value, _ = bsdf.hemispherical("Transmission Back", t_in, p_in)
    print(f"lamella Tb at normal incidence: column sum {ours[0]:.4f}, pointwise reciprocity {value:.4f}")
    assert ours[0] == pytest.approx(value, rel=0.03)


def test_assume_symmetric_writes_reflection_back_from_the_front(tmp_path_factory):
    run, bsdf, res, path = exported("aerogel", tmp_path_factory, assume_symmetric=True)
    assert res.components["Reflection Back"].startswith("assumed symmetric")
    assert np.allclose(res.hemispherical["Reflection Back"], res.hemispherical["Reflection Front"], rtol=1e-9)
    text = path.read_text()
    assert re.findall(r"<WavelengthDataDirection>(.*?)</WavelengthDataDirection>", text) == \
        ["Transmission Front", "Reflection Front", "Transmission Back", "Reflection Back"]


def test_back_face_incidences_make_the_back_matrices(tmp_path_factory):
    """A run with back-face incidences (face = "back", directions in the back face's
    frame): Tb and Rb are measured, not derived, and their column sums are the back
    face's measured values; Radiance reads them from the inside."""
    run = truth_run("aerogel", MEASURED, faces=("front", "back"))
    bsdf = MeasuredBSDF.from_run(run)
    assert bsdf.components["Transmission Back"] == "measured"
    assert bsdf.components["Reflection Back"] == "measured"
    res = kd.write_klems_data_xml(bsdf, tmp_path_factory.mktemp("klems-back") / "aerogel.xml")
    for inc in run.incidences:
        if inc.face != "back":
            continue
        i = int(np.flatnonzero(np.isclose(kb.patches()["theta_deg"], inc.theta_in_deg))[0])
        assert res.hemispherical["Transmission Back"][i] == pytest.approx(inc.tau.value, rel=0.01)
        assert res.hemispherical["Reflection Back"][i] == pytest.approx(inc.rho.value, rel=0.01)
    P = kb.patches()
    dirs = [(t, (p + 180.0) % 360.0) for t, p in zip(P["theta_deg"], P["phi_deg"])]   # from inside
    radiance = np.array(direct_hemispherical(res.path, dirs, "transmission"))
    assert np.allclose(radiance, res.hemispherical["Transmission Back"], rtol=2e-4, atol=2e-6)
    # the simulator's samples are front/back symmetric: the back face lit behaves as the
    # front face lit, in each face's own frame
    assert np.allclose(res.hemispherical["Transmission Back"], res.hemispherical["Transmission Front"], rtol=0.01)
    assert np.allclose(res.hemispherical["Reflection Back"], res.hemispherical["Reflection Front"], rtol=0.01)
    # what reciprocity would have made of Tf instead: the simulated aerogel is not
    # reciprocal (f(0 -> 30 deg) = 0.175, f(30 -> 0 deg) = 0.112 1/sr), so a Tb derived from
    # Tf is far from the measured back face -- the reason to measure it
    recip = kd.transmission_back_by_reciprocity(res.matrices["Transmission Front"])
    rel = kd.hemispherical_sums(recip)[RING_START] / res.hemispherical["Transmission Back"][RING_START] - 1
    print("aerogel: Tb by reciprocity of Tf against the measured Tb, per ring:", np.round(rel, 3))
    assert np.max(np.abs(rel)) > 0.1


@pytest.mark.parametrize("sample", SAMPLES)
def test_unmeasured_incidences_against_the_truth(sample, tmp_path_factory):
    """tau_dh between the measured incidences 0, 30, 60 (the theta_in rule) and beyond them,
    against the simulator's truth: the truth within twice the stated sigma; the figures
    are printed (docs/exports.md's table).  Where a Klems ring centre is unmeasured (10,
    20, 70, 80 deg), the file's column sum is the rule's value."""
    run, bsdf, res, path = exported(sample, tmp_path_factory)
    # the rule's error, apart from the measurement's own (the scan-like points of the
    # lamella's sharp bands integrate 0.9 % high at 0 deg)
    measurement_error = max(abs(inc.tau.value - truth.tau_dh(sample, inc.theta_in_deg)) for inc in run.incidences)
    rows = []
    for theta in UNMEASURED:
        value, sigma = bsdf.hemispherical("Transmission Front", theta, 0.0)
        true = truth.tau_dh(sample, theta)
        rows.append((theta, value, sigma, true))
        print(f"{sample} theta_in {theta:4.0f}: tau {value:.4f} +- {sigma:.4f}, truth {true:.4f} "
              f"({100 * (value / true - 1):+.1f} %)")
        assert abs(value - true) <= 2 * sigma + measurement_error + 1e-4, (sample, theta, value, sigma, true)
        if np.any(np.isclose(kb.RING_THETA_DEG, theta)):
            i = patch_of_incidence(theta)
            assert res.hemispherical["Transmission Front"][i] == pytest.approx(value, rel=1e-3)


@pytest.mark.parametrize("sample", ("aerogel", "polymer", "lambert", "clear"))
def test_smooth_samples_between_dense_incidences_within_one_percent(sample, tmp_path_factory):
    """With incidences 10 to 15 deg apart, closer toward grazing where tau_dh falls fast
    (0, 15, 30, 40, 50, 60, 65, 75, 85), the rule gives tau_dh within 1 % of the truth at
    the unmeasured incidences up to 70 deg for the smooth samples (15 deg apart above
    60 deg, 60 and 75: -2.1, -1.8, -1.1 % at 70 deg for the aerogel, polymer and clear
    glass); at 80 deg, between 75 and 85, within twice the stated sigma."""
    thetas = (0.0, 15.0, 30.0, 40.0, 50.0, 60.0, 65.0, 75.0, 85.0)
    run = truth_run(sample, thetas)
    bsdf = MeasuredBSDF.from_run(run)
    for theta in UNMEASURED:
        value, sigma = bsdf.hemispherical("Transmission Front", theta, 0.0)
        true = truth.tau_dh(sample, theta)
        print(f"{sample} (dense) theta_in {theta:4.0f}: tau {value:.4f} +- {sigma:.4f}, truth {true:.4f} "
              f"({100 * (value / true - 1):+.2f} %)")
        if theta < 75.0:
            assert value == pytest.approx(true, rel=0.01), (sample, theta)
        else:       # between 75 and 85, where tau_dh falls fastest: +4.0 % aerogel, +4.6 % polymer
            # + round-off: a Lambertian's rule is exact, its sigma 0 and its value 1 + 4e-16
            assert abs(value - true) <= 2 * sigma + 1e-12, (sample, theta, value, sigma, true)


def test_gonio_export_klems_data_of_a_short_simulated_measurement(tmp_path):
    """The whole path on the simulated rig: one incidence of the aerogel measured and
    reduced by the host, `gonio export reduced.h5 --format klems-data`, its summary,
    and Radiance reading the file: the normal-incidence column sums to the measured
    tau_dh, and that is the simulator's truth within the measurement's sigma."""
    from gonio.driver.bus_uri import parse_bus_uri
    from gonio.driver.device import Device
    from gonio.measure import MeasureOptions, measure
    from gonio.reduce.pipeline import reduce_run
    from gonio.scan.uniform import Uniform
    from gonio.storage.reduced import write_reduced

    from ..cli_in_process import gonio

    raw, red, out = tmp_path / "raw.h5", tmp_path / "reduced.h5", tmp_path / "aerogel_data.xml"
    with Device(parse_bus_uri("sim?sample=aerogel&seed=5")) as dev:
        measure(dev, raw, MeasureOptions("aerogel", [0.0], lag_calibration=False, closing_reference=False),
                Uniform(spacing_deg=20.0), say=lambda *a, **k: None)
    run, _ = reduce_run(raw)
    write_reduced(red, run)
    r = gonio("export", str(red), "--format", "klems-data", "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr[-3000:]
    summary = json.loads(r.stdout)
    assert summary["format"] == "klems-data" and summary["written_from"] == "run"
    assert summary["components"]["Transmission Front"] == "measured"
    assert summary["components"]["Transmission Back"] == "reciprocity from Transmission Front"
    row = summary["measured_incidences"]["Transmission Front"][0]
    tau = run.incidences[0].tau
    assert row["on_patch_centre"] and row["patch"] == 0
    assert row["column_sum"] == pytest.approx(tau.value, rel=0.01)
    true = truth.tau_dh("aerogel", 0.0)
    print(f"simulated aerogel at 0 deg: column sum {row['column_sum']:.5f}, measured {tau.value:.5f} +- "
          f"{tau.sigma:.5f}, truth {true:.5f}")
    assert abs(row["column_sum"] - true) < 3 * tau.sigma + 0.01 * true
    radiance = direct_hemispherical(out, [(180.0, 0.0)], "transmission")[0]
    assert radiance == pytest.approx(row["column_sum"], rel=2e-4)
    assert "isotropic" in out.read_text()          # one phi_in, one theta_in: the file says what it assumed


def test_a_lambertian_gives_flat_patches_everywhere(tmp_path_factory):
    """Every element of a Lambertian's matrices is tau/pi (rho/pi): each point's flux
    spread over its cell, the horizon wedge a move uncovers filled, the unmeasured band
    given its estimate -- within 4 % (3.5 % seen; rms 1.5 % at the measured incidences, whose
    1.5-deg cells straddle the patch edges; 1 % over all columns, which blend two)."""
    from gonio_sim.samples import get_sample
    run = truth_run(get_sample("lambert", tau=0.5, rho=0.3), MEASURED)
    res = kd.write_klems_data_xml(MeasuredBSDF.from_run(run), None)
    measured_cols = [patch_of_incidence(t) for t in MEASURED]
    for comp, value in (("Transmission Front", 0.5), ("Reflection Front", 0.3)):
        rel = res.matrices[comp] * np.pi / value - 1.0
        rms_measured = float(np.sqrt(np.mean(rel[:, measured_cols] ** 2)))
        print(f"lambert {comp}: within {np.abs(rel).max():.4f}, rms {np.sqrt(np.mean(rel ** 2)):.4f} "
              f"(measured columns: rms {rms_measured:.4f})")
        assert np.abs(rel).max() < 0.04
        assert rms_measured < 0.02 and np.sqrt(np.mean(rel ** 2)) < 0.015


def truth_flux_per_patch(sample, theta_in_deg, component="Transmission Front", step_deg=0.5):
    """(145,) the simulator's truth per outgoing patch at an incidence: the finite BRTF on
    step_deg cells, each delta and ring point whole in its patch."""
    from gonio.bsdf.measured import FluxPoints, _ring_cells
    from gonio_sim.samples import get_sample
    from gonio_sim.samples.base import incidence
    s = get_sample(sample)
    x_in = incidence(theta_in_deg, 0.0)
    local, sr = _ring_cells(0.0, step_deg)
    x = local * [1.0, 1.0, -1.0]                       # the transmitted hemisphere
    f = np.asarray(s.brtf(np.broadcast_to(x_in, x.shape), x), float)
    xs, fl = [x], [f * np.abs(x[:, 2]) * sr]
    for d in s.deltas(x_in):
        xs.append(d.direction[None])
        fl.append(np.array([d.weight]))
    for r in s.rings(x_in):
        xs.append(r.directions)
        fl.append(np.asarray(r.weights, float))
    x, fl = np.concatenate(xs), np.concatenate(fl)
    keep = x[:, 2] < 0
    sr_all = np.concatenate([sr, np.full(len(x) - len(sr), 1e-14)])   # singular points: no disc
    return kd.bin_fluxes(component, FluxPoints(x[keep], fl[keep], sr_all[keep], []))


def misplaced(ours, true):
    """Half the L1 distance of two per-patch flux columns, each normalised: the share of
    the flux in the wrong patches."""
    return float(0.5 * np.abs(ours / ours.sum() - true / true.sum()).sum())


def our_flux_per_patch(bsdf, theta_in_deg):
    return kd.bin_fluxes("Transmission Front", bsdf.flux_points("Transmission Front", theta_in_deg, 0.0))


def test_honeycomb_ring_between_measured_incidences_by_the_polar_warp():
    """The honeycomb's ring keeps its polar angle about the normal; the data pick the polar
    warp for both intervals (0-30, 30-60), and between the measured incidences the ring
    lands where the truth has it.  The wrong-patch share left at 20 deg is the ring's
    azimuthal density (the truth's patches from 0.33 to 1.38 times the ring's mean,
    peaked opposite to the 30-deg ring's), which no move of the neighbours gives."""
    run = truth_run("honeycomb", MEASURED)
    bsdf = MeasuredBSDF.from_run(run)
    turned = MeasuredBSDF.from_run(run, move="turn")
    rows = bsdf.moves["Transmission Front"]
    assert [(r["theta_in_deg"], r["move"]) for r in rows] == [([0.0, 30.0], "warp"), ([30.0, 60.0], "warp")]
    assert all(r["misplaced_share"]["warp"] < r["misplaced_share"]["turn"] for r in rows)
    assert any("0 and 30 deg" in n and "polar warp" in n for n in bsdf.notes)
    ring = kb.patches()["ring"]
    for theta, bound in ((10.0, 0.12), (20.0, 0.25), (45.0, 0.12)):
        true = truth_flux_per_patch("honeycomb", theta)
        ours = our_flux_per_patch(bsdf, theta)
        was = our_flux_per_patch(turned, theta)
        print(f"honeycomb theta_in {theta:g}: wrong-patch share {misplaced(ours, true):.3f} (turned: "
              f"{misplaced(was, true):.3f})")
        assert misplaced(ours, true) < bound
        assert misplaced(was, true) > 0.5                  # the turn misplaces the ring
        if theta in (10.0, 20.0):
            assert np.argmax(np.bincount(ring, weights=ours)) == np.argmax(np.bincount(ring, weights=true))
    # 45 deg is a patch-ring edge (the truth splits 0.5 / 0.5): the ring's polar angle itself
    from gonio_sim.samples import get_sample
    from gonio_sim.samples.base import incidence
    ring_theta = np.degrees(get_sample("honeycomb").ring_polar_angles(incidence(45.0, 0.0))[0])
    fp = bsdf.flux_points("Transmission Front", 45.0, 0.0)
    theta_out = np.degrees(np.arccos(fp.x_out[:, 2]))
    near = np.abs(theta_out - ring_theta) < 3.0
    centre = float(np.sum(theta_out[near] * fp.flux[near]) / fp.flux[near].sum())
    print(f"honeycomb theta_in 45: ring at theta_out {centre:.2f} deg, truth {ring_theta:.2f}")
    assert abs(centre - ring_theta) < 0.3
    assert fp.flux[near].sum() / fp.total() > 0.9


@pytest.mark.parametrize("sample", ("aerogel", "polymer", "lamella", "clear"))
def test_samples_without_a_ring_are_no_worse_for_the_choice_of_move(sample):
    """The choice is the data's: the move with the lower cross-validation share in each
    interval, and the samples without a ring keep their wrong-patch shares at the
    unmeasured ring centres within 0.01 of the turn's (the lamella's data pick the warp
    between 30 and 60 deg: its 40 and 50 deg columns)."""
    run = truth_run(sample, MEASURED)
    bsdf = MeasuredBSDF.from_run(run)
    turned = MeasuredBSDF.from_run(run, move="turn")
    for comp, rows in bsdf.moves.items():
        for r in rows:
            s = r["misplaced_share"]
            assert r["move"] == ("warp" if s["warp"] < s["turn"] - 1e-9 else "turn"), (comp, r)
            print(f"{sample} {comp} {r['theta_in_deg']}: {r['move']} (turn {s['turn']:.3f}, warp {s['warp']:.3f})")
    for theta in (10.0, 20.0, 40.0, 50.0, 70.0):
        true = truth_flux_per_patch(sample, theta)
        now, was = misplaced(our_flux_per_patch(bsdf, theta), true), misplaced(our_flux_per_patch(turned, theta), true)
        print(f"{sample} theta_in {theta:g}: wrong-patch share {now:.4f} (turned: {was:.4f})")
        assert now <= was + 0.01


def test_the_move_the_cross_validation_picks_is_the_better_one_against_the_truth():
    """For the aerogel (a lobe, no ring) and the honeycomb (a ring) in each interval: the
    move the data pick misplaces less of the truth's flux between the measured incidences
    than the other one does."""
    for sample in ("aerogel", "honeycomb"):
        run = truth_run(sample, MEASURED)
        auto = MeasuredBSDF.from_run(run)
        forced = {k: MeasuredBSDF.from_run(run, move=k) for k in ("turn", "warp")}
        for r, theta in zip(auto.moves["Transmission Front"], (20.0, 45.0)):
            true = truth_flux_per_patch(sample, theta)
            share = {k: misplaced(our_flux_per_patch(b, theta), true) for k, b in forced.items()}
            print(f"{sample} {r['theta_in_deg']}: picked {r['move']}; at {theta:g} deg turn {share['turn']:.3f}, "
                  f"warp {share['warp']:.3f}")
            other = "turn" if r["move"] == "warp" else "warp"
            assert share[r["move"]] < share[other]
