"""Tensor tree via Radiance's bsdf2ttree on our function file: checkBSDF reads it as an
isotropic tensor tree and its transmittances are our tau_dh; the depth comes from the
adaptive discretisation."""
import numpy as np
import pytest

from gonio.export.radiance_tools import check_bsdf, direct_hemispherical
from gonio.export.tensor_tree import depth_for, write_tensor_tree
from gonio.fit.conservation import hemispherical
from gonio.models.examples import aerogel_like, two_stage_from


@pytest.fixture(scope="module")
def ttree(tmp_path_factory):
    path = tmp_path_factory.mktemp("ttree") / "aerogel_tt.xml"
    model = aerogel_like()
    return model, write_tensor_tree(model, path)


def test_checkbsdf_reads_an_isotropic_tensor_tree(ttree):
    model, result = ttree
    report = check_bsdf(result.path)
    assert report["type"] == "Isotropic_Tensor_Tree"
    radiance = report["components"]["Ext->Int Trans"]["max_hemispherical_percent"] / 100
    tau = hemispherical(model, "transmission", 0.0)[0]
    print(f"tensor tree (depth {result.depth}): checkBSDF max transmission {radiance:.3f}, model tau_dh(0) {tau:.4f}")
    assert radiance == pytest.approx(tau, rel=0.01)


def test_tensor_tree_transmittances_follow_the_model(ttree):
    model, result = ttree
    thetas = (0.0, 20.0, 40.0, 60.0, 75.0)
    values = direct_hemispherical(result.path, [(180.0 - t, 0.0) for t in thetas])
    for theta, radiance in zip(thetas, values):
        tau = hemispherical(model, "transmission", theta)[0]
        print(f"theta_in {theta:4.1f}: tensor tree {radiance:.4f}, model {tau:.4f}")
        assert radiance == pytest.approx(tau, rel=0.03)     # depth-7 tree, 90 % culled


def test_depth_follows_the_adaptive_discretisation():
    smooth = two_stage_from("cospow2", {"a0": [0.05], "a1": [0.05], "a2": [0.05]})
    peaked = two_stage_from("lambert+gauss", {"lambert.r_hh": [0.2], "gauss.amplitude": [5.0],
                                             "gauss.width_deg": [1.5], "gauss.tilt_deg": [0.0]})
    smooth_warnings, peaked_warnings = [], []
    d_smooth, _ = depth_for(smooth, 0.02, warnings=smooth_warnings)
    d_peaked, why = depth_for(peaked, 0.02, warnings=peaked_warnings)
    assert d_smooth < d_peaked and "directions" in why
    # a 1.5-deg lobe needs finer cells than the depth-7 cap: said, not clipped silently
    assert d_peaked == 7 and not smooth_warnings
    assert peaked_warnings and all("capped at 7" in why for _ in peaked_warnings)
    assert all("need tensor-tree depth" in w and "at the cap 7" in w for w in peaked_warnings)
