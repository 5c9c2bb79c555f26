"""Through-thickness actuation gradient: natural curvature bbar of the target, its exact derivatives,
and a free strip curling at the closed-form curvature -l'/l."""

import numpy as np
import pytest
from shapely.geometry import box
from shell_patterns import disc

from fabkit.lce.field import DirectorField
from fabkit.parameters import ParameterError
from fabkit.shell import energy as en
from fabkit.shell import measure
from fabkit.shell.mesh import triangulate
from fabkit.shell.predict import predict
from fabkit.shell.solver import Assembler


def _uniform(psi0: float, w: float, length: float) -> DirectorField:
    return DirectorField(box(0, 0, length, w), lambda x, y: np.full(np.broadcast(x, y).shape, psi0))


def test_natural_curvature_closed_form_and_default_flat():
    """Uniform director psi0: bbar = -(l_par l_par' n n + l_perp l_perp' m m), l' = g (l - 1) / t; no
    gradient leaves the target flat (bb None, the same energy as before)."""
    psi0, la, lp, t, g = 0.3, 0.7, 1.4, 0.25, 0.4
    f = _uniform(psi0, 2.0, 3.0)
    m = triangulate(f.domain, 0.7)
    mod = en.build_model(m.points, m.triangles, f.angle)
    assert en.target(mod, la, lp, t, 1.0).bb is None
    mod.actuation_gradient = g
    bb = en.target(mod, la, lp, t, 1.0).bb
    n, q = np.array([np.cos(psi0), np.sin(psi0)]), np.array([-np.sin(psi0), np.cos(psi0)])
    B = -(la * g * (la - 1) / t * np.outer(n, n) + lp * g * (lp - 1) / t * np.outer(q, q))
    assert np.allclose(bb, [B[0, 0], B[0, 1], B[1, 1]], rtol=0, atol=1e-12)


def test_derivatives_with_natural_curvature_match_finite_differences():
    f = disc("azimuthal", 1.2)
    m = triangulate(f.domain, 0.6)
    mod = en.build_model(m.points, m.triangles, f.angle)
    mod.actuation_gradient = 0.5
    rng = np.random.default_rng(3)
    P = m.points
    X = np.column_stack([1.05 * P, 0.3 * P[:, 0] ** 2 - 0.2 * P[:, 0] * P[:, 1]])
    X += 0.02 * rng.standard_normal((len(P), 3))
    tg = en.target(mod, 0.8, 1.3, 0.3, 1.0)
    assert tg.bb is not None and np.abs(tg.bb).max() > 0.1
    E, g, Hs, Hb = en.derivatives(mod, tg, X, exact=True)
    assert E == pytest.approx(en.energy(mod, tg, X), rel=1e-12)
    assert np.allclose(en.gradient(mod, tg, X)[1], g, rtol=0, atol=1e-12 * np.abs(g).max())
    h, x0 = 1e-6, X.ravel()
    gfd, Hfd = np.empty_like(x0), np.empty((len(x0), len(x0)))
    for k in range(len(x0)):
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        Xp, Xm = xp.reshape(-1, 3), xm.reshape(-1, 3)
        gfd[k] = (en.energy(mod, tg, Xp) - en.energy(mod, tg, Xm)) / (2 * h)
        Hfd[:, k] = (en.gradient(mod, tg, Xp)[1] - en.gradient(mod, tg, Xm)[1]).ravel() / (2 * h)
    assert np.abs(gfd - g.ravel()).max() < 1e-6 * np.abs(g).max()
    H = Assembler(mod).matrix(Hs, Hb, 0.0).toarray()
    assert np.abs(H - Hfd).max() < 1e-6 * np.abs(H).max()


@pytest.mark.parametrize("g", [0.2, -0.2])
def test_free_strip_curls_at_the_closed_form(g):
    """Director along a strip, l_perp = 1: bbar = diag(-l l', 0), met exactly by a cylinder of curvature
    -l'/l = -g (l - 1) / (t l) (no stretch, no bend energy), centre on the side that shrinks more."""
    length, w, t, lam = 10.0, 2.0, 0.2, 0.8
    p = predict(_uniform(0.0, w, length), lam, 1.0, t, 1.0, mesh_size=1.0, actuation_gradient=g)
    assert p.result.success
    P, X = p.mesh.points, p.result.X
    centre, R, _, _ = measure.fit_circle(X[np.abs(P[:, 1] - w / 2) < 0.5])
    kappa = -g * (lam - 1) / (t * lam)
    assert 1 / R == pytest.approx(abs(kappa), rel=0.01)
    assert np.sign(centre[2] - X[:, 2].mean()) == np.sign(kappa)


def test_a_face_stretch_must_stay_positive():
    with pytest.raises(ParameterError) as e:
        predict(_uniform(0.0, 1.0, 3.0), 0.5, 1.3, 0.2, 1.0, mesh_size=1.0, actuation_gradient=2.5)
    assert e.value.name == "actuation_gradient"


def test_gripper_arms_curl_to_the_more_actuated_face_whatever_the_start():
    """The thermal gripper (2 mm mesh, centre pinned): without a gradient the start perturbation's sign
    picks the side the arms hang to (the solve is mirror symmetric); with the bottom face 0.2 more
    actuated all four arms hang down from either start: a claw."""
    from shell_patterns import gripper

    from fabkit.shell.predict import Actions

    def heights(g, start):
        a = Actions(pin=(0.0, 0.0, 1.5))
        p = predict(
            gripper(0.5, 1.33),
            0.5,
            1.33,
            0.4,
            1.0,
            mesh_size=2.0,
            actions=a,
            actuation_gradient=g,
            perturbation=start,
            max_newton=400,
        )
        assert p.result.success
        P, X = p.mesh.points, p.result.X
        c = X[np.hypot(*P.T) < 1.5, 2].mean()
        arms = [(np.abs(P[:, 1 - ax]) < 6.0) & (sgn * P[:, ax] >= 8.0) for ax in (0, 1) for sgn in (1, -1)]
        return np.array([X[arm, 2].mean() - c for arm in arms])

    up, down = heights(0.0, -1e-2), heights(0.0, 1e-2)
    assert np.allclose(up, -down, atol=1e-6)
    for start in (1e-2, -1e-2):
        assert np.all(heights(-0.2, start) < -1.0)
