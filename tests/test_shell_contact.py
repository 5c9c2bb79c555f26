"""Self-contact, obstacles and loads of the shell predictor: exact derivatives, no interpenetration."""

from __future__ import annotations

import numpy as np
import pytest
from shell_patterns import gripper, intersecting_pairs, strip

from fabkit.shell.contact import Contact, closest_weights, distance_derivatives
from fabkit.shell.mesh import triangulate
from fabkit.shell.predict import Actions, predict


def test_point_triangle_distance_derivatives_match_finite_differences():
    rng = np.random.default_rng(1)
    y = np.concatenate([rng.normal(size=(200, 3)) * 1.5, rng.normal(size=(200, 9))], axis=1)

    def at(y):
        return distance_derivatives(y[:, :3], y[:, 3:6], y[:, 6:9], y[:, 9:12])

    f, g, H = at(y)
    eps = 1e-6
    for j in range(12):
        yp, ym = y.copy(), y.copy()
        yp[:, j] += eps
        ym[:, j] -= eps
        (fp, gp, _), (fm, gm, _) = at(yp), at(ym)
        assert np.allclose((fp - fm) / (2 * eps), g[:, j], atol=1e-6)
        assert np.allclose((gp - gm) / (2 * eps), H[:, :, j], atol=1e-5)
    # distance: never above a dense sampling of the triangle
    s = np.linspace(0, 1, 61)
    u, v = (a[a + b <= 1] for a, b in (np.meshgrid(s, s), np.meshgrid(s, s)[::-1]))
    x0, x1, x2 = y[:, 3:6], y[:, 6:9], y[:, 9:12]
    q = x0[:, None] + u[None, :, None] * (x1 - x0)[:, None] + v[None, :, None] * (x2 - x0)[:, None]
    assert np.all(f <= np.min(np.sum((q - y[:, None, :3]) ** 2, axis=2), axis=1) + 1e-12)


def test_closest_points_of_degenerate_and_distant_triangles_are_on_their_edges():
    """Collinear, collapsed and needle triangles, and points far away: no overflow, and the distance is
    the brute-force distance to the triangle's three edges (dense samples)."""
    a, b = np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    tris = [
        (a, b, 0.5 * (a + b)),  # collinear
        (a, a, a),  # a point
        (a, b, b),  # a segment
        (a, b, np.array([0.5, 1e-170, 0.0])),  # a needle of no representable area
    ]
    pts = np.array([[0.3, 0.4, 0.1], [2.0, -1.0, 0.0], [1e150, 1e150, -1e150], [0.5, 0.0, 0.0]])
    P = np.repeat(pts, len(tris), axis=0)
    T = np.array([t for _ in pts for t in tris])
    with np.errstate(all="raise"):
        w, _ = closest_weights(P, T[:, 0], T[:, 1], T[:, 2])
    assert np.all(np.isfinite(w)) and np.allclose(w.sum(axis=1), 1.0) and np.all(w >= 0)
    d = np.linalg.norm(P - np.einsum("ni,nij->nj", w, T), axis=1)
    s = np.linspace(0, 1, 2001)[:, None]
    for k in range(len(P)):
        edges = [T[k, i] + s * (T[k, j] - T[k, i]) for i, j in ((0, 1), (1, 2), (2, 0))]
        brute = min(np.linalg.norm(e - P[k], axis=1).min() for e in edges)
        assert d[k] == pytest.approx(brute, rel=1e-6, abs=1e-3)


def _all_pairs_within(c, X):
    """Every vertex-triangle pair closer than c.dc in space and farther than c.exclusion on the flat
    sheet, by closest points of all pairs (no culling)."""
    v, t = (a.ravel() for a in np.meshgrid(np.arange(c.n), np.arange(len(c.tri)), indexing="ij"))
    tr = c.tri[t]
    w, _ = closest_weights(X[v], X[tr[:, 0]], X[tr[:, 1]], X[tr[:, 2]])
    near = np.linalg.norm(X[v] - np.einsum("ni,nij->nj", w, X[tr]), axis=1) < c.dc
    far = c.reference_distance(v, t) > c.exclusion
    return set(zip(v[near & far].tolist(), t[near & far].tolist()))


@pytest.mark.parametrize("case", ["folded", "crumpled", "spread"])
def test_contact_pairs_are_the_brute_force_pairs(case):
    """The culled search finds exactly the pairs a check of all pairs finds: a strip folded onto itself,
    a randomly crumpled one (pairs at every distance and angle), and one with a vertex thrown far away."""
    f = strip("S+", 0.5, 1.33, w=2.0, length=6.0)
    m = triangulate(f.domain, 0.4)
    P = m.points
    rng = np.random.default_rng(3)
    if case == "folded":  # the right half laid back over the left, 0.15 above it
        X = np.column_stack([P, np.zeros(len(P))])
        right = X[:, 0] > 3.0
        X[right, 0], X[right, 2] = 6.0 - X[right, 0], 0.15
    else:
        X = np.column_stack([P * 0.3, np.zeros(len(P))]) + rng.normal(scale=0.4, size=(len(P), 3))
        if case == "spread":
            X[0] = [1e6, -1e6, 1e5]
    c = Contact(P, m.triangles, 0.3, 1.0, exclusion=0.6)
    v, t = c._candidates(X)
    expected = _all_pairs_within(c, X)
    assert len(expected) > 20
    assert set(zip(v.tolist(), t.tolist())) == expected
    assert np.all(np.diff(v * len(c.tri) + t) > 0)  # sorted, no repeats
    X[5, 1] = np.nan
    assert len(c._candidates(X)[0]) == 0


def test_intersection_check_sees_crossing_triangles():
    X = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.2, -0.5], [0.3, 0.2, 0.5], [0.2, 0.3, 0.5]], float)
    tri = np.array([[0, 1, 2], [3, 4, 5]])
    assert len(intersecting_pairs(X, tri)) == 1
    assert len(intersecting_pairs(X + np.array([[0, 0, 0]] * 3 + [[0, 0, 2]] * 3), tri)) == 0


def test_gripper_with_self_contact_has_no_interpenetrating_triangles():
    p = predict(gripper(0.5, 1.33), 0.5, 1.33, 0.4, 1.0, mesh_size=1.6, actions=Actions(self_contact=True))
    assert p.result.success
    assert len(intersecting_pairs(p.result.X, p.mesh.triangles)) == 0
    assert len(p.contact.pairs) > 0 and p.contact.gaps.min() > 0.25 * 0.4


def test_strip_resting_on_a_plane_under_gravity_stays_above_it():
    f = strip("S+", 0.9, 2.4, 5.0, 15.0)
    a = Actions(plane=(0, 0, -1.0, 0, 0, 1), density=1.2, pin=(0.0, 0.0, 1.0))
    p = predict(f, 0.9, 2.4, 0.4, 1.0, mesh_size=1.5, actions=a, perturbation=-1e-2)
    assert p.result.success
    assert p.result.X[:, 2].min() > -1.0 + 0.2 * (1 - 0.25) - 1e-9
    pinned = np.hypot(*p.mesh.points.T) <= 1.0
    assert np.all(np.abs(p.result.X[pinned, 2]) < 0.3)


@pytest.mark.parametrize(
    "key,value",
    [
        ("simulate.loads.pin", "[0, 0, 0]"),
        ("simulate.obstacles.sphere", "[0, 0, 0, -1]"),
        ("simulate.loads.density", "1.0"),
    ],
)
def test_bad_actions_are_one_line(tmp_path, key, value):
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "fabkit", "validate", "recipes/lce_s_plus.yaml", "--set", f"{key}={value}"],
        capture_output=True,
        text=True,
        cwd=str(__import__("pathlib").Path(__file__).resolve().parents[1]),
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "simulate" in r.stderr
