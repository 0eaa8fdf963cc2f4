"""The fitted slab model as a Klems BSDF file (export/slab_klems.py): Radiance's own
library reads back the slab's total transmittance and reflectance (diffuse from the
source-function integration plus the collimated parts), computed by the solver's own
hemispherical quadrature -- an integration independent of the patch averaging."""
from __future__ import annotations

import json

import numpy as np
import pytest

from gonio.export import klems_basis as kb
from gonio.export.radiance_tools import check_bsdf, direct_hemispherical
from gonio.export.slab_klems import SlabBSDF, incident_thetas, read_slab_fit
from gonio.models.slab.phase import HenyeyGreenstein
from gonio.models.slab.solver import SlabSpec, solve_slab

from ..cli_in_process import gonio

PARAMS = {"n": 1.0, "omega": 0.9, "tau": 2.0, "g": 0.6}


def slab_fit_file(path, model="slab:hg", params=PARAMS, **extra):
    """A fit.json as gonio fit --model slab writes it (the fields the export reads)."""
    path.write_text(json.dumps({"format": "gonio-slab-fit", "version": 1, "model": model, "params": params,
                                "undetermined": [], **extra}))
    return path


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("slab-klems")
    fit = slab_fit_file(d / "slab_fit.json")
    out = d / "slab_klems.xml"
    r = gonio("export", str(fit), "--format", "klems-xml", "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr
    return out, json.loads(r.stdout)


def test_radiance_reads_back_the_slabs_total_transmittance_and_reflectance(exported):
    path, res = exported
    spec = SlabSpec(1.0, 0.9, 2.0, HenyeyGreenstein(0.6))
    P = kb.patches()
    # one incident patch per ring at its nominal theta (Radiance's back side: -b)
    rings = [int(np.flatnonzero(P["ring"] == r)[0]) for r in range(len(kb.RING_THETA_DEG))]
    dirs = [(180.0 - P["theta_deg"][i], (P["phi_deg"][i] + 180.0) % 360.0) for i in rings]
    t_rad = direct_hemispherical(path, dirs, "transmission")
    r_rad = direct_hemispherical(path, dirs, "reflection")
    for ring, (i, t, r) in enumerate(zip(rings, t_rad, r_rad)):
        # a column is the incident patch's average (3 Gauss nodes in sin^2 theta), of the
        # totals the solver integrates on its own 96-node quadrature
        thetas, w = incident_thetas(ring, 3)
        sols = [solve_slab(spec, float(th)) for th in thetas]
        assert t == pytest.approx(np.dot(w, [s.total_transmittance for s in sols]), rel=2e-3), P["theta_deg"][i]
        assert r == pytest.approx(np.dot(w, [s.total_reflectance for s in sols]), rel=2e-3), P["theta_deg"][i]
        if ring < 8:      # within a ring of 10 deg the average is the centre's to 1 %
            assert t == pytest.approx(solve_slab(spec, float(P["theta_deg"][i])).total_transmittance, rel=0.01)
    report = check_bsdf(path)
    assert report["type"] == "Klems_Full"
    assert "Ext->Int Trans" in report["components"] and "Exterior Refl" in report["components"]
    # the collimated parts sit on the diagonal: at normal incidence the straight-through
    # patch holds the unscattered beam
    thetas, w = incident_thetas(0, 3)
    direct = res["collimated_per_ring"]["Transmission Front"][0]
    assert direct == pytest.approx(np.dot(w, [solve_slab(spec, float(t)).direct_transmittance for t in thetas]),
                                   rel=1e-12)
    assert direct == pytest.approx(solve_slab(spec, 0.0).direct_transmittance, rel=0.01)


def test_the_diffuse_brtf_is_the_solvers_at_each_direction_pair():
    spec = SlabSpec(1.2, 0.8, 1.0, HenyeyGreenstein(0.3))
    bsdf = SlabBSDF(spec)
    t_in, p_in = np.radians(40.0), np.radians(30.0)
    x_in = np.array([np.sin(t_in) * np.cos(p_in), np.sin(t_in) * np.sin(p_in), np.cos(t_in)])
    # forward transmission along the beam's travel (dphi = 0) and back-scattering (dphi = pi)
    for theta_out, dphi, mu in ((150.0, 0.0, np.cos(np.radians(150.0))), (30.0, np.pi, np.cos(np.radians(30.0)))):
        travel = p_in + np.pi
        phi_out = travel + dphi
        s = np.sin(np.radians(theta_out))
        x_out = np.array([s * np.cos(phi_out), s * np.sin(phi_out), np.cos(np.radians(theta_out))])
        ours = float(bsdf.brtf(x_in[None], x_out[None])[0])
        theirs = float(solve_slab(spec, 40.0).brtf(np.array([mu]), np.array([dphi]))[0])
        assert ours == pytest.approx(theirs, rel=1e-9)


def test_a_two_stage_only_format_refuses_a_slab_fit_by_name(tmp_path):
    fit = slab_fit_file(tmp_path / "slab_fit.json")
    r = gonio("export", str(fit), "--format", "radiance-cal", "-o", str(tmp_path / "x.cal"))
    assert r.returncode == 2 and "slab fit" in r.stderr and "klems-xml" in r.stderr and "Traceback" not in r.stderr


def test_a_slab_fit_with_missing_parameters_is_named(tmp_path):
    fit = slab_fit_file(tmp_path / "slab_fit.json", params={"n": 1.0, "omega": 0.9})
    with pytest.raises(ValueError, match="incomplete"):
        read_slab_fit(fit)
    r = gonio("export", str(fit), "--format", "klems-xml", "-o", str(tmp_path / "x.xml"))
    assert r.returncode == 2 and "incomplete" in r.stderr and not (tmp_path / "x.xml").exists()
