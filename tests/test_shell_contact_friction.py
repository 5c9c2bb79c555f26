"""Lagged smoothed Coulomb friction between the sheet and a moved sphere (contact.Friction)."""

import numpy as np
import pytest
from shapely.geometry import box

from fabkit.lce.field import DirectorField
from fabkit.shell.contact import Friction, Sphere
from fabkit.shell.experiments import Ramp, pressing_force, run_ramp
from fabkit.shell.predict import Actions, predict


def test_friction_terms_match_finite_differences_and_saturate():
    rng = np.random.default_rng(0)
    n = rng.standard_normal((6, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    P = np.eye(3) - n[:, :, None] * n[:, None, :]
    fr = Friction(Sphere(np.zeros(3), 1.0), 0.4, 0.05, np.arange(6), rng.uniform(0.5, 2, 6), P, n)
    for scale in (0.01, 1.0):  # static (slip < eps) and sliding
        X = n + scale * rng.standard_normal((6, 3))
        _, e, g, H = fr.terms(X)
        h = 1e-6
        for k in range(3):
            d = np.zeros(3)
            d[k] = h
            ep, gp = fr.terms(X + d)[1:3]
            em, gm = fr.terms(X - d)[1:3]
            assert np.allclose((ep - em) / (2 * h), g[:, k], rtol=1e-6, atol=1e-9)
            assert np.allclose((gp - gm) / (2 * h), H[:, :, k], rtol=1e-5, atol=1e-7)
        assert np.linalg.eigvalsh(H).min() > -1e-12
    # sliding: the force is mu lam, tangential
    X = n + np.cross(n, [0.0, 0.0, 1.0])
    _, _, g, _ = fr.terms(X)
    assert np.allclose(np.linalg.norm(g, axis=1), 0.4 * fr.lam)
    assert np.allclose(np.einsum("ij,ij->i", g, n), 0.0, atol=1e-12)


def test_sphere_sliding_under_a_pressed_cantilever_drags_mu_times_the_normal_force():
    """The sphere pressed up under a clamped strip's free end (as in test_shell_loads), then moved 0.1 mm
    along the strip towards the clamp (the sheet slides on it: the strip is stiff along its length): the
    force along the motion gains the sliding friction -mu N over the frictionless one (the normal force's
    own component along the strip, its contact node being off the sphere's top), N the normal force."""
    L, W, t, R, mu = 20.0, 2.0, 0.2, 2.0, 0.5
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    a = Actions(sphere=(L - 1.0, 0.0, -(R + 0.5 * t + 0.01), R))
    p = predict(f, 1.0, 1.0, t, 1.0, mesh_size=0.7, perturbation=1e-6, actions=a)
    hold = (-20.0, 0.0, 21.0)
    up = run_ramp(p, 1.0, 1.0, 1.0, Ramp("sphere", 0.5, steps=1, hold=hold, direction=(0, 0, 1)), p.external)
    assert up.success
    p.result.X = up.X
    ball = p.external.contact.obstacles[0]
    pressed = ball.centre.copy()
    force = {}
    for m in (0.0, mu):
        ball.centre = pressed.copy()
        c = run_ramp(
            p, 1.0, 1.0, 1.0, Ramp("sphere", -0.1, 2, hold=hold, direction=(1, 0, 0), friction=m), p.external
        )
        assert c.success and c.contacts[-1] >= 1
        force[m] = c.force[-1]
    N = pressing_force(p.external.contact, c.X, ball)
    assert force[mu] - force[0.0] == pytest.approx(-mu * N, rel=0.03)
    assert p.external.contact.friction is None  # cleared when the ramp ends
