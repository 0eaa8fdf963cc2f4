"""tau_dh's value is the trapezoid rule corrected by the quadratic (P2) rule's estimate
of its error (gonio.sphere.quadratic, gonio.sphere.integrate).  The correction is
linear in the values, so its weights give the estimator's statistical sigma: checked
here against the direct form and by Monte Carlo; and on smooth lobes the corrected
value must be several times closer to the analytic integral than the trapezoid rule,
while the stated sigma still covers it."""
import numpy as np
import pytest

from . import sphere_patterns as pat
from gonio import sphere
from gonio.sphere.hemisphere import prepare_hemisphere
from gonio.sphere.quadratic import quadratic_correction, quadratic_correction_weights


def _hemi(t, p, f, s):
    return prepare_hemisphere(t, p, f, s, "transmission")


@pytest.mark.parametrize("pattern", ["rig", "fibonacci"])
def test_the_weights_reproduce_the_direct_form_with_and_without_an_excluded_region(pattern):
    t, p = pat.rig_sweeps(4.0, 4.0) if pattern == "rig" else pat.fibonacci_hemisphere(1500)
    rng = np.random.default_rng(3)
    f = pat.cos_lobe(t, 6) + 0.05 * rng.normal(size=len(t))
    hemi = _hemi(t, p, f, np.zeros_like(f))
    tri, fv = hemi.require_triangulation(), hemi.merged.values
    direct = quadratic_correction(tri, fv)
    assert quadratic_correction_weights(tri) @ fv == pytest.approx(direct, rel=1e-10, abs=1e-15)
    near_pole = tri.vertices[:, 2] > 0.95
    assert near_pole.sum() > 5
    ex_direct = quadratic_correction(tri, fv, exclude=near_pole)
    assert ex_direct != pytest.approx(direct, rel=1e-3)     # the exclusion removes triangles
    assert quadratic_correction_weights(tri, exclude=near_pole) @ fv == pytest.approx(ex_direct, rel=1e-10, abs=1e-15)
    with pytest.raises(ValueError, match="exclude has shape"):
        quadratic_correction_weights(tri, exclude=near_pole[:-1])


@pytest.mark.parametrize("n_cos", [2, 8])
def test_the_corrected_value_beats_the_trapezoid_on_resolved_lobes_and_stays_within_its_sigma(n_cos):
    for h in (6.0, 3.0):
        t, p = pat.rig_sweeps(h, h)
        f = pat.cos_lobe(t, n_cos)                 # integrates to 1 over the hemisphere
        b = sphere.hemisphere_integral(t, p, f, np.zeros_like(f), "transmission").budget
        err_t = b.value_trapezoid + b.missing_estimate - 1.0
        err = b.value - 1.0
        assert abs(err) < abs(err_t) / 3.0, (h, err, err_t)
        assert abs(err) <= 2.0 * b.sigma


def test_the_statistical_sigma_is_that_of_the_corrected_estimator():
    t, p = pat.rig_sweeps(5.0, 5.0)
    f = pat.cos_lobe(t, 4)
    s = 0.02 * f + 1e-3
    hemi = _hemi(t, p, f, s)
    ref = sphere.integrate_hemisphere(hemi)
    rng = np.random.default_rng(8)
    values = []
    import dataclasses
    for _ in range(400):
        noisy = hemi.merged.values + hemi.merged.sigmas * rng.normal(size=len(hemi.merged.values))
        m = dataclasses.replace(hemi.merged, values=noisy)
        values.append(sphere.integrate_hemisphere(dataclasses.replace(hemi, merged=m)).budget.value)
    # 400 draws: the sample sigma to ~ +-3.5 %
    assert np.std(values, ddof=1) == pytest.approx(ref.budget.sigma_statistical, rel=0.12)


def test_the_value_alone_is_the_budget_value():
    # sphere.hemisphere_value is what the benchmarks' fast scoring path uses (bench/scoring.py)
    t, p = pat.rig_sweeps(5.0, 5.0)
    keep = t < 178.0                                   # a hole at the pole and a missing band
    t, p = t[keep], p[keep]
    f = pat.cos_lobe(t, 5)
    hemi = _hemi(t, p, f, 0.01 * f)
    b = sphere.integrate_hemisphere(hemi).budget
    assert sphere.hemisphere_value(hemi) == b.value
    assert b.value != b.value_trapezoid + b.missing_estimate
