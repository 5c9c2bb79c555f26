"""Shell Newton solver internals: the symmetric assembly from element halves and the sparse Cholesky
factorisation (positive definiteness from its pivots, symbolic analysis reused while the pattern stays),
the kept gradient and the secant start of a load step."""

import numpy as np
import pytest
import scipy.sparse as sp
from shell_patterns import disc

from fabkit.shell import energy as en
from fabkit.shell.mesh import triangulate
from fabkit.shell.solver import Assembler, _Cholesky, _Newton, _secant_start


@pytest.fixture(scope="module")
def hessians():
    f = disc("azimuthal", 1.5)
    m = triangulate(f.domain, 0.6)
    mod = en.build_model(m.points, m.triangles, f.angle)
    rng = np.random.default_rng(3)
    P = m.points
    X = np.column_stack([1.05 * P, 0.3 * P[:, 0] ** 2]) + 0.02 * rng.standard_normal((len(P), 3))
    tg = en.target(mod, 0.9, 1.3, 0.1, 1.0)
    return mod, tg, X


@pytest.mark.parametrize("exact", [True, False])
def test_symmetric_assembly_from_halves_is_the_full_hessian(hessians, exact):
    mod, tg, X = hessians
    asm = Assembler(mod)
    _, g, Hs, Hb = en.derivatives(mod, tg, X, exact)
    _, g2, Ys, Yb = en.derivatives(mod, tg, X, exact, halves=True)
    assert np.array_equal(g, g2)
    H = asm.matrix(Hs, Hb, 0.5).toarray()
    Hh = asm.symmetric(Ys, Yb, 0.5)
    assert np.array_equal(Hh.toarray(), Hh.toarray().T)  # exactly symmetric
    assert np.abs(Hh.toarray() - H).max() <= 1e-12 * np.abs(H).max()


def test_cholesky_solves_detects_indefinite_and_reuses_the_analysis(hessians):
    mod, tg, X = hessians
    asm = Assembler(mod)
    _, _, Ys, Yb = en.derivatives(mod, tg, X, False, halves=True)
    H = asm.symmetric(Ys, Yb, 1e-6)
    scale = float(np.abs(H.diagonal()).max())
    ldl = _Cholesky(asm.n)
    f1 = ldl.factor(H, 1e-3 * scale)
    assert f1 is not None
    b = np.linspace(-1.0, 1.0, asm.n)
    A = (H + 1e-3 * scale * sp.identity(asm.n)).toarray()
    assert np.allclose(A @ f1.solve(b), b, rtol=0, atol=1e-9 * np.abs(b).max())
    # same pattern, new values: the same solver object and symbolic analysis, refactorised
    analysis = ldl.symbolic
    assert ldl.factor(2.0 * H, 1e-3 * scale) is f1 and ldl.symbolic is analysis
    assert np.allclose(2 * H.toarray() @ f1.solve(b) + 1e-3 * scale * f1.solve(b), b, atol=1e-9)
    # indefinite (a negative shift larger than the smallest eigenvalue): no factorisation
    assert ldl.factor(H - 0.5 * scale * sp.identity(asm.n, format="csr"), 0.0) is None
    # and after that failure the same analysis factorises a definite matrix again
    assert ldl.factor(H, 1e-3 * scale) is f1 and np.allclose(A @ f1.solve(b), b, rtol=0, atol=1e-9)
    # a pattern without some diagonal entries still takes a shift
    D = sp.csr_matrix(np.diag(np.r_[np.zeros(3), np.ones(asm.n - 3)]))
    D.eliminate_zeros()
    f3 = ldl.factor(D, 1.0)
    assert f3 is not None and np.allclose(
        f3.solve(np.ones(asm.n)), np.r_[np.ones(3), 0.5 * np.ones(asm.n - 3)]
    )


def test_hessians_without_the_gradient_are_the_same(hessians):
    mod, tg, X = hessians
    E, g, Ys, Yb = en.derivatives(mod, tg, X, True, halves=True)
    E2, g2, Ys2, Yb2 = en.derivatives(mod, tg, X, True, halves=True, gradient=False)
    assert g2 is None and E2 == E and np.array_equal(Ys2, Ys) and np.array_equal(Yb2, Yb)


def _newton(mod):
    return _Newton(mod, Assembler(mod), 1.0, switch=0.1, corrections=2, max_newton=10)


def test_gradient_kept_for_the_same_positions_only(hessians):
    mod, tg, X = hessians
    newton = _newton(mod)
    first = newton.gradient(tg, X)
    assert newton.gradient(tg, X)[1] is first[1]  # the same positions array: kept
    E, g = newton.gradient(tg, X.copy())  # equal positions in another array: evaluated again
    assert E == first[0] and np.array_equal(g, first[1])
    Y = X + 1e-3
    assert not np.array_equal(newton.gradient(tg, Y)[1], first[1])


def test_secant_start_taken_only_where_it_lowers_the_energy(hessians):
    mod, tg, X = hessians
    newton = _newton(mod)
    _, g = newton.gradient(tg, X)
    step = -1e-3 * g / np.abs(g).max()  # a short descent step
    assert _secant_start(newton, tg, X, None) is X  # first load step: no prediction
    Y = _secant_start(newton, tg, X, X - step)  # prediction X + step lowers the energy
    assert np.array_equal(Y, X + step) and newton.energy(tg, Y) < newton.energy(tg, X)
    assert _secant_start(newton, tg, X, X + step) is X  # X - step raises it
    newton.extra = object()  # contact or loads: never predicted
    assert _secant_start(newton, tg, X, X - step) is X


def test_contact_candidates_kept_only_for_the_same_positions():
    from fabkit.shell.contact import Contact

    f = disc("azimuthal", 1.5)
    m = triangulate(f.domain, 0.6)
    # the disc folded over itself: the upper half mirrored onto the lower one, 0.1 above it
    X = np.column_stack([m.points, np.zeros(len(m.points))])
    up = X[:, 1] > 0
    X[up, 1], X[up, 2] = -X[up, 1], 0.1
    c = Contact(m.points, m.triangles, 0.2, 1.0, exclusion=0.3)
    fresh = Contact(m.points, m.triangles, 0.2, 1.0, exclusion=0.3)
    assert len(c._pairs(X)[0]) > 0
    Y = X + np.array([0.0, 0.0, 0.05]) * up[:, None]
    c._pairs(Y)
    for Z, (vz, tz) in ((X, c._pairs(X)), (Y, c._pairs(Y))):
        vf, tf = fresh._candidates(Z)
        assert set(zip(vz.tolist(), tz.tolist())) == set(zip(vf.tolist(), tf.tolist()))
