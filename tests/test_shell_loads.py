"""Load ramps on the actuated shell (fabkit.shell.experiments): reaction forces against a closed form,
force and displacement control agreeing, the tensile tests of the four fold classes, and the stage's
outputs (load_curve.csv/png, simulate.load_curve)."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import box

from fabkit.lce.field import DirectorField
from fabkit.shell.experiments import Ramp, run_ramp, summary
from fabkit.shell.predict import predict

LAM = (0.9, 1.2)  # a uniform director along x: the strip stays flat, lambda_par along it


def _flat_strip(L=30.0, W=2.0, h=0.7):
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    return predict(f, *LAM, 0.2, 1.0, mesh_size=h, perturbation=1e-6)


def _clamps(L=30.0, W=2.0):
    # discs centred beyond the ends: they take the end edges (the whole width) and little else
    r = float(np.hypot(20.0, W / 2)) + 1e-6
    return (-20.0, 0.0, r), (L + 20.0, 0.0, r)


def test_tension_of_a_flat_strip_matches_young_modulus_3_mu():
    p = _flat_strip()
    hold, grip = _clamps()
    c = run_ramp(p, *LAM, 1.0, Ramp("grip", 0.05, steps=2, hold=hold, grip=grip))
    assert c.success and len(c.force) == 3
    # small strain: F = Y w e, Y = 3 mu t, w and the length in the actuated metric
    strain = c.displacement[-1] / (LAM[0] * 30.0)
    expected = 3 * 1.0 * 0.2 * (LAM[1] * 2.0) * strain
    assert c.force[-1] == pytest.approx(expected, rel=0.05)
    assert c.force[1] == pytest.approx(0.5 * c.force[-1], rel=0.02)  # linear
    assert np.allclose(c.direction, [1, 0, 0], atol=1e-2)  # the chord of the actuated strip


def test_a_ramp_level_with_no_equilibrium_is_reported_without_a_force():
    p = _flat_strip()
    hold, grip = _clamps()
    c = run_ramp(p, *LAM, 1.0, Ramp("grip", 5.0, steps=1, hold=hold, grip=grip, max_newton=1, bisections=0))
    assert not c.success and "no equilibrium" in c.message
    assert list(c.converged) == [True, False] and np.isnan(c.force[-1]) and np.isfinite(c.force[0])
    assert np.array_equal(c.X, p.result.X)  # the last equilibrium, not the failed iterate
    s = summary(c)
    assert s["peak_displacement"] == 0.0 and s["final_force"] == c.force[0] and not s["success"]


def test_force_ramp_moves_the_grip_as_the_displacement_ramp_needs():
    p = _flat_strip()
    hold, grip = _clamps()
    c = run_ramp(p, *LAM, 1.0, Ramp("force", 0.01, steps=2, hold=hold, grip=grip))
    assert c.success
    k = c.force[-1] / c.displacement[-1]
    d = run_ramp(p, *LAM, 1.0, Ramp("grip", c.displacement[-1], steps=1, hold=hold, grip=grip))
    # a free grip under a shared force is softer than a clamped one; same order and linear
    assert 0.7 < k / d.stiffness() <= 1.0 + 1e-6
    s = summary(c)
    assert s["peak_force"] == pytest.approx(0.01) and s["move"] == "force"


def test_a_compressed_strip_leaves_the_flat_saddle_at_the_euler_load(monkeypatch):
    """Pushed end to end past its buckling load, the flat strip is a saddle; the ramp leaves it along the
    unstable mode at once and carries the Euler load pi^2 E I / L^2 of a strip pinned at both ends (the
    clamps hold one row of nodes: a hinge), E = 3 mu, L and the width in the actuated metric. Without the
    push (KICK = 0) the first state stays on the flat branch at ~4x that load."""
    from fabkit.shell import experiments as ex

    p = _flat_strip()
    hold, grip = _clamps()
    ramp = Ramp("grip", 0.015, steps=3, hold=hold, grip=grip, direction=(-1, 0, 0))
    euler = np.pi**2 * (3 * 1.0 * LAM[1] * 2.0 * 0.2**3 / 12) / (LAM[0] * 30.0) ** 2
    c = run_ramp(p, *LAM, 1.0, ramp)
    assert c.success and list(c.buckled) == [False, True, False, False]
    assert c.force[1:] == pytest.approx(euler, rel=0.02)
    assert np.abs(c.X[:, 2]).max() > 0.2  # bowed out of plane
    assert summary(c)["buckled_at"] == pytest.approx(0.005)
    monkeypatch.setattr(ex, "KICK", 0.0)
    flat = run_ramp(p, *LAM, 1.0, ramp)
    assert not flat.buckled.any() and flat.force[1] > 3 * euler


def test_tensile_tests_of_the_four_classes_order_as_found():
    """End-to-end pulls of the four LCE strips (toluene, w = 5 mm, L = 10 mm): positive folds, with the
    longer (stretched) fold line, take the most force once their slack is taken up, S+ above A+, and A+
    above A- as in the paper's tests on paper folds; S- actuates flat-folded (at its kinematic bound), the
    asymmetric and S+ folds above it. benchmarks/bench_shell.py --only tensile_classes prints the table."""
    from shell_patterns import strip

    from fabkit.shell.experiments import tensile, tensile_figures

    lam = (0.9, 2.4)
    figs = {}
    for cls in ("S+", "S-", "A+", "A-"):
        f = strip(cls, *lam, 5.0, 10.0)
        p = predict(f, *lam, 0.4, 1.0, mesh_size=1.2)
        curve, line = tensile(p, *lam, 1.0, steps=4)
        assert curve.success and np.all(np.diff(curve.force) > 0)
        figs[cls] = tensile_figures(curve, line, max(map(abs, f.fold_kappa_g)))
    end = {c: v["end_force"] for c, v in figs.items()}
    assert end["S+"] > end["A+"] > end["A-"] > end["S-"] > 0
    assert abs(figs["S-"]["kappa_over_bound"] - 1) < 0.05
    for c in ("S+", "A+"):  # curved beyond the bound: they unbend first, then lock and stretch
        assert figs[c]["kappa_over_bound"] > 1.2
        assert figs[c]["locked_stiffness"] > 5 * figs[c]["stiffness"]


def test_sphere_pressed_on_a_cantilever_strip_meets_beam_theory():
    """A sphere moved up under the free end of a flat strip clamped at x < 1 mm: the force that holds
    it (the contact penalty's reaction) is the cantilever's 3 E I delta / l^3, E = 3 mu, l = 18 mm."""
    from fabkit.shell.predict import Actions

    L, W, t, R = 20.0, 2.0, 0.2, 2.0
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    a = Actions(sphere=(L - 1.0, 0.0, -(R + 0.5 * t + 0.01), R))
    p = predict(f, 1.0, 1.0, t, 1.0, mesh_size=0.7, perturbation=1e-6, actions=a)
    c = run_ramp(
        p,
        1.0,
        1.0,
        1.0,
        Ramp("sphere", 0.5, steps=1, hold=(-20.0, 0.0, 21.0), direction=(0, 0, 1)),
        p.external,
    )
    assert c.success and c.contacts[-1] >= 1 and c.contacts[0] == 0
    tip = np.abs(p.mesh.points[:, 0] - (L - 1.0)) < 0.4
    delta = float(np.mean(c.X[tip, 2] - p.result.X[tip, 2]))
    EI = 3 * 1.0 * W * t**3 / 12
    assert c.force[-1] == pytest.approx(3 * EI * delta / 18.0**3, rel=0.06)
    # the sphere presses straight up: the magnitudes of its contact forces add to the reaction
    from fabkit.shell.experiments import pressing_force

    ball = p.external.contact.obstacles[0]
    assert pressing_force(p.external.contact, c.X, ball) == pytest.approx(c.force[-1], rel=0.02)


def test_ramp_ends_once_the_force_falls_below_a_fraction_of_its_peak():
    """The sphere pressed up under the cantilever's free end, then lowered: the holding force falls from
    its start (the peak) with the deflection, linearly, so with stop_below 0.5 the ramp ends at the first
    state below half the start force, short of the whole distance."""
    from fabkit.shell.predict import Actions

    L, W, t, R = 20.0, 2.0, 0.2, 2.0
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    a = Actions(sphere=(L - 1.0, 0.0, -(R + 0.5 * t + 0.01), R))
    p = predict(f, 1.0, 1.0, t, 1.0, mesh_size=0.7, perturbation=1e-6, actions=a)
    hold = (-20.0, 0.0, 21.0)
    up = run_ramp(p, 1.0, 1.0, 1.0, Ramp("sphere", 0.5, steps=1, hold=hold, direction=(0, 0, 1)), p.external)
    p.result.X = up.X
    down = Ramp("sphere", -0.45, steps=6, hold=hold, direction=(0, 0, 1), stop_below=0.5)
    c = run_ramp(p, 1.0, 1.0, 1.0, down, p.external)
    assert c.success and "past the peak" in c.message
    assert c.displacement[-1] == pytest.approx(-0.3)  # forces 1, 0.84, 0.67, 0.51, 0.34 of the start
    assert c.force[-1] < 0.5 * c.force[0] <= c.force[-2]
    assert np.all(np.diff(c.force) < 0)


def test_simulate_stage_writes_the_load_curve(tmp_path):
    import json

    from fabkit import api

    recipe = {
        "name": "pull",
        "fold": {"lce": {"pattern": "A-", "width": 3.0}, "length": 6.0, "thickness": 0.4},
        "material": {"preset": "toluene"},
        "print": {"layers": 4, "line_width": 0.2},
        "director": {"grid": 0.2},
        "stages": ["director", "simulate"],
        "simulate": {
            "mesh_size": 1.2,
            "formats": ["vtk"],
            "obstacles": {"sphere": [3.0, 0.0, -50.0, 1.0, 3.0, 0.0, 50.0, 1.0]},  # two, far away
            "ramp": {"move": "grip", "hold": [0, 0, 1.0], "grip": [6, 0, 1.0], "distance": 0.5, "steps": 2},
        },
    }
    out = api.run(recipe, tmp_path).out
    s = json.loads((out / "summary.json").read_text())["simulate"]["load_curve"]
    assert s["states"] == 3 and s["success"] and s["peak_force"] > 0 and s["stiffness"] > 0
    rows = (out / "load_curve.csv").read_text().splitlines()
    assert rows[0] == "displacement_mm,force_N,converged,contacts,buckled" and len(rows) == 4
    assert (out / "load_curve.png").stat().st_size > 0 and (out / "load_end.vtk").exists()
    vtk = (out / "shell.vtk").read_text()
    assert "VECTORS contact_force double" in vtk and "SCALARS contact_pairs double" in vtk


def test_several_pins_and_forces_act_together():
    """Two clamps and two equal point forces on a flat strip: a symmetric sag; one force alone is not."""
    from fabkit.shell.predict import Actions

    L, W, t = 20.0, 2.0, 0.2
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    pins = (-20.0, 0.0, 21.0, L + 20.0, 0.0, 21.0)
    both = Actions(pin=pins, force=(7.0, 0.0, 0.0, 0.0, -1e-4, 13.0, 0.0, 0.0, 0.0, -1e-4))
    one = Actions(pin=pins, force=(7.0, 0.0, 0.0, 0.0, -1e-4))
    z = []
    for a in (both, one):
        p = predict(f, 1.0, 1.0, t, 1.0, mesh_size=0.7, perturbation=1e-6, actions=a, tol=1e-9)
        assert p.result.success
        pts, X = p.mesh.points, p.result.X
        z.append([X[np.argmin(np.hypot(pts[:, 0] - x, pts[:, 1])), 2] for x in (7.0, 13.0)])
    (a7, a13), (b7, b13) = z
    assert a7 < 0 and a13 == pytest.approx(a7, rel=0.02)
    assert b7 < b13 < 0


@pytest.mark.parametrize("mu,tol", [(50.0, 0.05), (1.0, 0.02)])
def test_strip_hanging_from_a_table_edge_meets_the_heavy_elastica(mu, tol):
    """A flat strip clamped over x < 1 mm hangs under its own weight: its tip drop is the heavy elastica's
    (linear at mu = 50 MPa, drop/l = 2 %; large at mu = 1 MPa, drop/l = 64 %)."""
    import sys
    from pathlib import Path

    from fabkit.shell.predict import Actions

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from bench_shell import heavy_elastica_tip

    L, W, t, rho = 20.0, 2.0, 0.2, 1.2
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    q = 1e-6 * rho * t * W * 9.81
    a = Actions(density=rho, pin=(-20.0, 0.0, 21.0))
    p = predict(f, 1.0, 1.0, t, mu, mesh_size=0.5, perturbation=1e-6, actions=a, tol=1e-3 * q / (mu * t))
    assert p.result.success
    X, pts = p.result.X, p.mesh.points
    drop = X[np.abs(pts[:, 0] - 1.0) < 0.2, 2].mean() - X[np.abs(pts[:, 0] - L) < 0.2, 2].mean()
    EI = 3 * mu * W * t**3 / 12
    assert drop == pytest.approx(heavy_elastica_tip(q / EI, L - 1.0), rel=tol)


def test_held_weight_figures():
    """simulate.held_weight from a ramp's peak: grams held, the sheet's own weight and their ratio."""
    from types import SimpleNamespace

    from fabkit.stages import simulate
    from fabkit.stages.simulate import Obstacles, Settings
    from fabkit.stages.simulate import Ramp as RampSettings

    mesh = SimpleNamespace(points=np.array([[0, 0], [10, 0], [0, 10.0]]), triangles=np.array([[0, 1, 2]]))
    ctx = SimpleNamespace(recipe=SimpleNamespace(fold=SimpleNamespace(thickness=0.4)))
    curve = SimpleNamespace(force=np.array([0.0, 0.02, 0.0]), peak=1, contacts=np.array([5, 3, 0]))
    curve.success = True
    st = Settings(
        obstacles=Obstacles(sphere=(0, 0, -8, 7.5)),
        ramp=RampSettings(move="sphere", hold=(0, 0, 1), sheet_density=1.2, object_density=0.24),
    )
    h = simulate._held_weight(ctx, st, SimpleNamespace(mesh=mesh), curve)
    assert h["held_grams"] == pytest.approx(0.02 / 9.81 * 1e3)
    assert h["sheet_grams"] == pytest.approx(1.2 * 50 * 0.4 * 1e-3)
    assert h["ratio"] == pytest.approx(h["held_grams"] / h["sheet_grams"]) and h["escaped"]
    assert h["object_grams"] == pytest.approx(0.24 * 4 / 3 * np.pi * 7.5**3 * 1e-3) and h["object_held"]


def test_wrap_angle_is_how_far_round_the_sphere_the_sheet_reaches():
    from fabkit.shell.contact import Sphere
    from fabkit.shell.experiments import wrap_angle

    ball = Sphere(np.array([0.0, 0.0, -2.0]), 2.0)
    th = np.radians([0.0, 40.0, 100.0])  # from the top pole; the pull is downwards (0, 0, -1)
    X = ball.centre + 2.1 * np.column_stack([np.sin(th), 0 * th, np.cos(th)])
    assert wrap_angle(X, ball, (0, 0, -1), 0.2) == pytest.approx(100.0)
    assert wrap_angle(X[:2], ball, (0, 0, -1), 0.2) == pytest.approx(40.0)
    assert np.isnan(wrap_angle(X + 5.0, ball, (0, 0, -1), 0.2))
