"""design stage: isometric designs reproduce their target lines, refuse widths past the ruling limit,
the LCE width reproduces the target curvature, and design.yaml runs forward."""

import json

import numpy as np
import pytest
from cli_helpers import ROOT, run_cli, write

from fabkit import api
from fabkit.design import forward, isometric, targets
from fabkit.fold import resolve_fold, resolve_state
from fabkit.geometry.shape import predict

HELIX = """name: dhelix
design:
  target:
    helix: {radius: 30, pitch: 50, length: 120}
  fold_angle_deg: 100
  widths: [8, 8]
  plot: false
stages: [design]
"""
ARC = """name: darc
design:
  target:
    arc: {radius: 40.5, length: 127.2}
  fold_angle_deg: 60
  widths: [13, 13]
  plot: false
stages: [design]
"""
PLANAR = """name: dplanar
design:
  target:
    planar: {kappa: "(1/35) * (1 + 0.4 * cos(2*pi*l/L))", length: 110}
  fold_angle_deg: 80
  split: SPLIT
  widths: [6, 6]
  plot: false
stages: [design]
"""


def _design(tmp_path, text, name):
    api.run(write(tmp_path, text, f"{name}.yaml"), out=tmp_path / "out")
    return tmp_path / "out" / name, json.loads((tmp_path / "out" / name / "summary.json").read_text())


@pytest.mark.parametrize("text,name", [(HELIX, "dhelix"), (ARC, "darc")])
def test_isometric_helix_and_arc_reproduce_the_target(tmp_path, text, name):
    out, summary = _design(tmp_path, text, name)
    d = summary["design"]
    assert d["max_deviation_relative"] <= 1e-6
    assert d["fold_angle_error"] <= 1e-9
    assert d["rulings_clamped_fraction"] == [0.0, 0.0]
    achieved = np.loadtxt(out / "achieved_line.csv", delimiter=",", skiprows=1)
    target = np.loadtxt(out / "target_line.csv", delimiter=",", skiprows=1)
    assert np.max(np.linalg.norm(achieved[:, 1:] - target[:, 1:], axis=1)) <= 1e-6 * d["length"]


def test_helix_kappa_g_is_kappa_cos_half_angle():
    T = targets.helix(30, 50, 120, 101)
    d = isometric.design(T, np.radians(100), "symmetric")
    kappa = 30 / (30**2 + (50 / (2 * np.pi)) ** 2)
    assert d.flanks[0].kappa_g[0] == pytest.approx(kappa * np.cos(np.radians(50)), rel=1e-14)


def test_width_limit_is_where_the_forward_surface_starts_clamping():
    T = targets.helix(30, 50, 120, 201)
    d = isometric.design(T, np.radians(100), "symmetric")
    wmax = d.flanks[0].max_width
    kg = [lambda s, v=float(f.kappa_g[0]): np.full(np.shape(s), v) for f in d.flanks]
    inside = forward.check(kg, (0.99 * wmax,) * 2, T.l, T.r, T.tau, np.radians(100), False)
    beyond = forward.check(kg, (1.01 * wmax,) * 2, T.l, T.r, T.tau, np.radians(100), False)
    assert inside.clamped_fraction == (0.0, 0.0)
    assert min(beyond.clamped_fraction) > 0.5


def test_width_beyond_the_ruling_limit_is_one_line_exit_2(tmp_path, capsys):
    p = write(tmp_path, HELIX.replace("widths: [8, 8]", "widths: [8, 40]"))
    code, out, err = run_cli(["run", str(p), "--out", str(tmp_path / "o")], capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "design.widths.1" in err and "flank 2" in err and "largest admissible width" in err


@pytest.mark.parametrize("split", ["symmetric", "lock"])
def test_planar_design_yaml_reproduces_the_line_forward(tmp_path, split):
    out, summary = _design(tmp_path, PLANAR.replace("SPLIT", split), "dplanar")
    assert summary["design"]["max_deviation_relative"] <= 1e-6
    recipe = api.load(out / "design.yaml")
    fold = resolve_fold(recipe)
    state = resolve_state(recipe, fold, True)
    fa = recipe.state.value if state.mode == "fold_angle" else None
    pred = predict(fold, state, 401, 5, 5, fa)
    target = np.loadtxt(out / "target_line.csv", delimiter=",", skiprows=1)[:, 1:]
    dev = np.linalg.norm(forward.rigid_fit(pred.surface.curve.r, target) - target, axis=1)
    assert dev.max() <= 1e-6 * 110


def test_design_yaml_runs_forward(tmp_path):
    out, _ = _design(tmp_path, HELIX, "dhelix")
    res = api.run(out / "design.yaml", out=tmp_path / "fwd")
    files = {p.name for p in (tmp_path / "fwd" / "dhelix_design").iterdir()}
    assert {"paper_cut.svg", "paper_cut.dxf", "fold.ply"} <= files
    assert res is not None


@pytest.mark.parametrize("pattern", ["S+", "S-", "A+", "A-"])
def test_lce_width_reproduces_the_target_kappa(tmp_path, pattern):
    text = (ROOT / "recipes" / "design_lce.yaml").read_text().replace("pattern: S+", f"pattern: {pattern}")
    out, summary = _design(tmp_path, text, "design_lce")
    assert summary["design"]["kappa_relative_error"] <= 1e-9
    recipe = api.load(out / "design.yaml")
    state = resolve_state(recipe, resolve_fold(recipe))
    assert state.kappa == pytest.approx(0.2, rel=1e-9)


def test_exactly_one_target(tmp_path, capsys):
    p = write(tmp_path, HELIX.replace("    helix:", "    arc: {radius: 40, length: 100}\n    helix:"))
    code, _, err = run_cli(["validate", str(p)], capsys)
    assert code == 2 and "design.target" in err and "exactly one" in err


def test_equilibrium_planar_design_is_the_locked_state(tmp_path):
    text = PLANAR.replace("  split: SPLIT\n", "  mode: equilibrium\n")
    out, summary = _design(tmp_path, text, "dplanar")
    d = summary["design"]
    assert d["mode"] == "equilibrium" and d["split"] == "lock"
    assert d["max_deviation_relative"] <= 1e-4
    assert d["iterations"] > 0
    assert "mode: equilibrium" in (out / "design.yaml").read_text()


def _forward_line(tmp_path, design_text, name):
    """The design's design.yaml run forward by the shape stage alone: its fold_line.csv."""
    out, _ = _design(tmp_path, design_text, name)
    overrides = ["shape.plot=false", "shape.formats=[ply]"]
    api.run(out / "design.yaml", out=tmp_path / "fwd", only=["shape"], overrides=overrides)
    return np.loadtxt(tmp_path / "fwd" / f"{name}_design" / "fold_line.csv", delimiter=",", skiprows=1)


def test_forward_run_of_design_helix_reproduces_the_helix(tmp_path):
    text = (ROOT / "recipes" / "design_helix.yaml").read_text() + "\n"
    line = _forward_line(
        tmp_path, text.replace("  widths: [8, 8]\n", "  widths: [8, 8]\n  plot: false\n"), "design_helix"
    )
    helix = targets.helix(30, 50, 120, len(line))
    assert np.array_equal(line[:, 0], helix.l)
    dev = np.linalg.norm(forward.rigid_fit(line[:, 1:4], helix.r) - helix.r, axis=1)
    assert dev.max() <= 1e-6 * 120
    kappa, tau = (
        30 / (30**2 + (50 / (2 * np.pi)) ** 2),
        (50 / (2 * np.pi)) / (30**2 + (50 / (2 * np.pi)) ** 2),
    )
    assert np.allclose(line[:, 4], kappa, rtol=1e-10) and np.allclose(line[:, 5], tau, rtol=1e-10)
    assert np.allclose(line[:, 6] - line[:, 7], np.radians(100), atol=1e-10)


def test_forward_run_of_a_twisted_curve_target_follows_its_torsion(tmp_path):
    text = HELIX.replace(
        "helix: {radius: 30, pitch: 50, length: 120}",
        'curve: {kappa: "0.03 + 0.005*sin(2*pi*l/L)", tau: "0.004*cos(pi*l/L)", length: 100}',
    )
    line = _forward_line(tmp_path, text, "dhelix")
    target = np.loadtxt(tmp_path / "out" / "dhelix" / "target_line.csv", delimiter=",", skiprows=1)
    t = np.stack([np.interp(line[:, 0], target[:, 0], target[:, j]) for j in (1, 2, 3)], 1)
    exact = targets.intrinsic(
        lambda s: 0.03 + 0.005 * np.sin(2 * np.pi * s / 100),
        lambda s: 0.004 * np.cos(np.pi * s / 100),
        100,
        len(line),
        "curve",
    )
    assert np.max(np.abs(t - exact.r)) < 1e-2  # the target file, linearly interpolated, is that curve
    dev = np.linalg.norm(forward.rigid_fit(line[:, 1:4], exact.r) - exact.r, axis=1)
    assert dev.max() <= 1e-6 * 100
    assert np.allclose(line[:, 5], 0.004 * np.cos(np.pi * line[:, 0] / 100), atol=1e-12)


def test_curve_state_checks_the_pieces(tmp_path, capsys):
    base = """name: c
fold:
  length: 100
  flanks:
    - {kappa_g: 0.02, width: 5}
    - {kappa_g: 0.02, width: 5}
state: {mode: curve, curve: CURVE, fold_angle_deg: ANGLE}
stages: [shape]
"""
    cases = [
        ("{kappa: 0.01, tau: 0.0}", "90", "state.curve.kappa", "below the kinematic bound"),
        ("{kappa: 0.03, tau: 0.001}", "90", "state.fold_angle_deg", "the pieces meet at"),
        ("{tau: 0.001, l: [0, 100]}", "90", "state.curve.l", "only with kappa or tau given as lists"),
        ("{kappa: [0.03, 0.03], tau: 0.0, l: [0, 50]}", "90", "state.curve.l", "cover [0, 100]"),
        ('{kappa: "0.03 - l/1000", tau: 0}', "90", "state.curve.kappa", "allowed 0 < kappa"),
        ("{kappa: 0.03}", "90", "state.curve", "expected {kappa"),
    ]
    for curve, angle, key, words in cases:
        p = write(tmp_path, base.replace("CURVE", curve).replace("ANGLE", angle))
        code, _, err = run_cli(["validate", str(p)], capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1, (curve, err)
        assert key in err and words in err, (curve, err)
    k = 0.02 / float(np.cos(np.radians(45)))
    p = write(tmp_path, base.replace("CURVE", f"{{kappa: {k!r}, tau: 0.005}}").replace("ANGLE", "90"))
    assert run_cli(["validate", str(p)], capsys)[0] == 0
    p = write(tmp_path, base.replace("CURVE", "{tau: 0.005}").replace("ANGLE", "90"))
    recipe = api.load(p)
    state = resolve_state(recipe, resolve_fold(recipe), True)
    assert state.kappa == pytest.approx(k, rel=1e-12)


def test_space_curve_equilibrium_design_reports_its_deviation(tmp_path):
    """A gentle helix through the free-hinge equilibrium: the fitted pieces' equilibrium line (the shape
    stage's solver) is within 1 % of the length, and the summary's figures are those of its files."""
    text = HELIX.replace("radius: 30, pitch: 50, length: 120", "radius: 40, pitch: 30, length: 60")
    text = text.replace("  fold_angle_deg: 100\n", "  mode: equilibrium\n  fold_angle_deg: 100\n")
    out, summary = _design(tmp_path, text.replace("widths: [8, 8]", "widths: [3, 3]"), "dhelix")
    d = summary["design"]
    achieved = np.loadtxt(out / "achieved_line.csv", delimiter=",", skiprows=1)
    target = np.loadtxt(out / "target_line.csv", delimiter=",", skiprows=1)
    dev = np.linalg.norm(achieved[:, 1:] - target[:, 1:], axis=1).max()
    assert dev == pytest.approx(d["max_deviation"], rel=1e-6, abs=1e-9)
    assert d["max_deviation_relative"] <= 0.01 and d["reached_1_percent"]
    assert d["iterations"] > 0 and d["pieces_admissible"] == all(
        w <= v for w, v in zip(d["widths"], d["ruling_width_limits"])
    )
    assert d["pieces_admissible"] and d["rulings_clamped_fraction"] == [0.0, 0.0]
    assert all(w <= r for w, r in zip(d["widths"], d["widths_requested"]))
    recipe = api.load(out / "design.yaml")
    assert [f.width for f in recipe.fold.flanks] == d["widths"]
    assert recipe.state.mode == "equilibrium"
