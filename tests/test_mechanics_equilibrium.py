"""Shape selection: every closed form against direct numerical minimisation of the total energy."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from fabkit import fold as foldmod
from fabkit import spec
from fabkit.errors import SpecError
from fabkit.geometry import kinematics as kin
from fabkit.mechanics import energy as en
from fabkit.mechanics import equilibrium as eq
from fabkit.parameters import ParameterError
from fabkit.stages.base import recipe_keys

LCE = en.Material(1.3, 3000.0, 0.3, lce=True)
PAPER = en.Material(1.3, 3000.0, 0.3, lce=False)
CLASSES = {
    "origami": (0.1, -0.1),
    "S+": (0.1, 0.1),
    "S-": (-0.1, -0.1),
    "A+": (0.0, 0.1),
    "A-": (0.0, -0.1),
    "general": (0.05, 0.12),
    "general-mixed": (0.12, -0.05),
    "tiny-kg": (1e-9, 0.08),
    "tiny-S": (0.08, -0.08 + 1e-7),
}
SPRUNG = [{"angle": g, "stiffness": k} for g in (0.5, 2.0, 4.5) for k in (1e-4, 1e-1)]


def _hinge(hinge):
    """(model, keyword arguments) of a test hinge: a model name or a sprung hinge's angle and stiffness."""
    if isinstance(hinge, str):
        return hinge, {}
    return "sprung", {"hinge_angle": hinge["angle"], "hinge_stiffness": hinge["stiffness"]}


def _homogeneous(kg1, kg2, w1, w2, hinge, t, mat):
    model, kw = _hinge(hinge)
    return eq.homogeneous(kg1, kg2, w1, w2, model, t, mat, **kw)


def _numeric_min(kg1, kg2, w1, w2, hinge, t, mat):
    """Independent reference: dense log scan of rho(kappa) on [bound, 1e8 bound], then bounded Brent."""
    b = max(abs(kg1), abs(kg2))
    model, kw = _hinge(hinge)

    def f(k):
        return float(eq.total_energy_homogeneous(k, kg1, kg2, w1, w2, model, t, mat, **kw))

    ks = b * np.concatenate([[1.0], 1 + np.geomspace(1e-10, 1e8, 6000)])
    e = eq.total_energy_homogeneous(ks, kg1, kg2, w1, w2, model, t, mat, **kw)
    i = int(np.argmin(e))
    lo, hi = ks[max(i - 1, 0)], ks[min(i + 1, len(ks) - 1)]
    r = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-14 * hi})
    return min((r.x, lo), key=f), f


@pytest.mark.parametrize("cls", list(CLASSES))
@pytest.mark.parametrize("widths", [(3.0, 5.0), (0.05, 8.0), ("edge", 0.2)])
def test_homogeneous_matches_numerical_minimisation(cls, widths):
    kg1, kg2 = CLASSES[cls]
    w1, w2 = widths
    if w1 == "edge":  # kappa_g w -> 1 (or a wide flank of negative / zero kappa_g)
        w1 = 0.999 / kg1 if kg1 > 1e-6 else 10.0
    worst = 0.0
    for hinge in ["free", "lce", *SPRUNG]:
        for t in (1e-3, 0.05, 1.0):
            mat = PAPER if isinstance(hinge, dict) else LCE
            r = _homogeneous(kg1, kg2, w1, w2, hinge, t, mat)
            kref, f = _numeric_min(kg1, kg2, w1, w2, hinge, t, mat)
            assert r.success and math.isfinite(r.kappa) and all(map(math.isfinite, r.alpha))
            assert r.kappa >= kin.kappa_bound(kg1, kg2)
            # energies agree to round-off; kappa to the flatness of the minimum
            assert f(r.kappa) <= f(kref) * (1 + 1e-11) + 1e-300
            worst = max(worst, abs(r.kappa / kref - 1))
            assert r.energy_density == pytest.approx(f(r.kappa), rel=1e-12)
            a1, a2 = kin.alphas(kg1, kg2, r.kappa)
            assert r.alpha == pytest.approx((float(a1), float(a2)))
    assert worst < 2e-6


def test_free_hinge_sits_at_the_bound_for_every_class():
    for kg1, kg2 in CLASSES.values():
        r = eq.homogeneous(kg1, kg2, 4.0, 6.0, "free", 0.3, PAPER)
        assert r.kappa == max(abs(kg1), abs(kg2)) and r.at_bound


def test_lce_closed_form_law_and_exponent():
    kg, w = 0.02, 0.5
    # narrow symmetric limit (27/32)^(1/7) kg^(4/7) t^(-1/7) w^(-2/7), approached as O(kg w)
    for t in (1e-3, 1e-2):
        k = float(eq.lce_kappa(kg, kg, w, w, t))
        narrow = (27 / 32) ** (1 / 7) * kg ** (4 / 7) * t ** (-1 / 7) * w ** (-2 / 7)
        assert abs(k / narrow - 1) < kg * w
    ts = np.geomspace(1e-4, 1e-2, 9)
    ks = np.array([eq.homogeneous(0.1, 0.1, 3.0, 3.0, "lce", t, LCE).kappa for t in ts])
    slope = np.polyfit(np.log(ts), np.log(ks), 1)[0]
    assert slope == pytest.approx(-1 / 7, rel=1e-10)
    # sign of the bracket: a wider flank (larger ell) curves less, S- curves like |S|
    assert eq.lce_kappa(0.1, 0.1, 3.0, 3.0, 0.01) > eq.lce_kappa(0.1, 0.1, 6.0, 6.0, 0.01)
    assert float(eq.lce_kappa(-0.1, -0.1, 3.0, 3.0, 0.01)) > 0


def test_lce_clips_to_the_bound_when_thick():
    r = eq.homogeneous(0.1, 0.1, 9.0, 9.0, "lce", 50.0, LCE)
    assert r.kappa_unconstrained < 0.1 and r.kappa == 0.1 and r.at_bound
    kref, _ = _numeric_min(0.1, 0.1, 9.0, 9.0, "lce", 50.0, LCE)
    assert kref == pytest.approx(0.1, rel=1e-9)
    o = eq.homogeneous(0.1, -0.1, 2.0, 2.0, "lce", 0.01, LCE)  # origami: no ridge energy
    assert o.kappa == 0.1 and o.alpha == pytest.approx((0.0, math.pi))


def test_bad_input_names_the_parameter_and_the_recipe_key():
    with pytest.raises(ParameterError) as e:
        eq.homogeneous(0.1, 0.05, 10.0, 2.0, "free", 0.1, LCE)
    assert e.value.name == "w1"
    # as the recipe's equilibrium reports them
    with pytest.raises(SpecError, match=r"fold.flanks.0.width"), recipe_keys(foldmod.EQUILIBRIUM_KEYS):
        eq.homogeneous(0.1, 0.05, 10.0, 2.0, "free", 0.1, LCE)
    with pytest.raises(SpecError, match="straight"), recipe_keys(foldmod.EQUILIBRIUM_KEYS):
        eq.homogeneous(0.0, 0.0, 1.0, 2.0, "lce", 0.1, LCE)
    with pytest.raises(SpecError, match="hinge"), recipe_keys(foldmod.EQUILIBRIUM_KEYS):
        eq.homogeneous(0.1, 0.1, 1.0, 2.0, "glue", 0.1, LCE)
    with pytest.raises(SpecError, match="end_fold_angles"), recipe_keys(foldmod.EQUILIBRIUM_KEYS):
        eq.inhomogeneous(0.1, 0.1, 1.0, 1.0, 10.0, "free", 0.1, LCE, n=11, bc="fold_angle", end_angles=(0.1,))
    # a sheet without thickness is a recipe error (the physics takes t > 0 as given)
    recipe = Path(__file__).resolve().parents[1] / "recipes" / "lce_s_plus.yaml"
    with pytest.raises(SpecError, match="thickness"):
        spec.load_recipe(recipe, overrides=["fold.thickness=0"])


@pytest.mark.parametrize("hinge", ["lce", SPRUNG[3], "free"])
@pytest.mark.parametrize("cls", ["S+", "S-", "A+", "A-", "general-mixed", "origami"])
def test_inhomogeneous_solver_reproduces_homogeneous_closed_forms(hinge, cls):
    kg1, kg2 = CLASSES[cls]
    mat = PAPER if isinstance(hinge, dict) else LCE
    h = _homogeneous(kg1, kg2, 3.0, 5.0, hinge, 0.05, mat)
    model, kw = _hinge(hinge)
    r = eq.inhomogeneous(kg1, kg2, 3.0, 5.0, 20.0, model, 0.05, mat, n=31, kappa0=1.7 * h.kappa, **kw)
    assert r.success, r.message
    np.testing.assert_allclose(r.kappa, h.kappa, rtol=1e-5)
    # torsion-free: an energy minimum fixes kappa to about sqrt(eps) of itself, and tau, its
    # derivative along the seam, to a few 1e-7 (L-BFGS-B stops where the energy stops falling)
    assert np.max(np.abs(r.tau)) < 1e-6 * h.kappa
    np.testing.assert_allclose(
        r.energy / 20.0,
        h.energy_density,
        rtol=1e-6,
        atol=1e-12 * en.bending_stiffness(mat, 0.05) * h.kappa**2,
    )


def _torsion_fold(n, hinge="lce", bc="free", ends=None, sym=False):
    """The paper's torsion example: a strip of non-uniform kappa_g joined to one of uniform kappa_g."""
    L = 60.0
    kg1 = lambda l: 0.02 + 0.03 * l / L  # noqa: E731
    kg2 = kg1 if sym else 0.05
    return eq.inhomogeneous(kg1, kg2, 10.0, 10.0, L, hinge, 0.1, LCE, n=n, bc=bc, end_angles=ends)


def test_inhomogeneous_asymmetric_fold_has_torsion_symmetric_none():
    ends = (math.radians(120), math.radians(80))
    for hinge, bc, e in (("lce", "free", None), ("free", "fold_angle", ends), ("lce", "fold_angle", ends)):
        a = _torsion_fold(81, hinge, bc, e)
        s = _torsion_fold(81, hinge, bc, e, sym=True)
        assert a.success and s.success
        assert np.max(np.abs(a.tau)) > 0.01 * np.mean(a.kappa)
        assert np.max(np.abs(s.tau)) == 0.0
        for r in (a, s):
            assert (
                np.all(np.isfinite(r.kappa))
                and np.all(np.isfinite(r.tau))
                and np.all(np.isfinite(r.energy_density))
            )
            assert np.all(r.kappa >= r.kappa_bound * (1 - 1e-12))
        if bc == "fold_angle":
            fa = a.alpha[0] - a.alpha[1]
            assert fa[0] == pytest.approx(ends[0], abs=1e-9) and fa[-1] == pytest.approx(ends[1], abs=1e-9)


def test_inhomogeneous_converges_under_refinement():
    coarse, fine = _torsion_fold(61), _torsion_fold(241)
    mid_c, mid_f = np.interp(30.0, coarse.l, coarse.kappa), np.interp(30.0, fine.l, fine.kappa)
    assert abs(mid_c / mid_f - 1) < 1e-3
    assert coarse.energy == pytest.approx(fine.energy, rel=1e-3)
    assert np.interp(30.0, coarse.l, coarse.tau) == pytest.approx(np.interp(30.0, fine.l, fine.tau), rel=2e-2)


def test_inhomogeneous_is_a_local_minimum_of_the_discrete_energy():
    """Perturbing kappa at the solution never lowers the energy (evaluated by re-solving with kappa fixed)."""
    r = _torsion_fold(41)
    base = r.energy
    rng = np.random.default_rng(1)
    for _ in range(5):
        k = r.kappa * (1 + 1e-3 * rng.standard_normal(r.kappa.shape))
        k = np.maximum(k, r.kappa_bound)
        p = eq.inhomogeneous(
            lambda l: 0.02 + 0.03 * l / 60.0,
            0.05,
            10.0,
            10.0,
            60.0,
            "lce",
            0.1,
            LCE,
            n=41,
            kappa0=k,
            maxiter=0,
        )
        assert p.energy >= base * (1 - 1e-12)
