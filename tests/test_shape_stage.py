"""The shape stage: the relaxed ridge of an LCE fold, the locked equilibrium held on the kinematic bound."""

import json
import re

import numpy as np
from cli_helpers import GOOD, ROOT, run_cli, write  # noqa: F401


def test_lce_recipe_shape_draws_the_relaxed_ridge(tmp_path, capsys):
    code, _, err = run_cli(
        [
            "run",
            str(ROOT / "recipes/lce_s_plus.yaml"),
            "--only",
            "shape",
            "--out",
            str(tmp_path),
            "--set",
            "shape.plot=false",
            "--set",
            "shape.formats=[ply]",
        ],
        capsys,
    )
    assert code == 0, err
    s = json.loads((tmp_path / "lce_s_plus" / "summary.json").read_text())
    assert s["fold"]["source"] == "lce" and s["fold"]["class"] == "S+"
    eq = s["equilibrium"]
    assert eq["hinge"] == "lce" and eq["kappa"] > max(s["fold"]["kappa_g"])
    assert s["shape"]["ridge"]["admissible"] and s["shape"]["ridge"]["max_dR"] > 0
    V, _ = __import__("fabkit.io.mesh", fromlist=["read_ply"]).read_ply(
        tmp_path / "lce_s_plus" / "blunted.ply"
    )
    # the relaxed ridge stays near the sharp one: radius from the axis within max_dR of 1/kappa at the apex
    centre = np.array([0.0, 1 / eq["kappa"], 0.0])
    r = np.hypot(V[:, 0] - centre[0], V[:, 1] - centre[1])
    assert (
        r.max() <= 1 / eq["kappa"] + 1e-6 and r.max() >= 1 / eq["kappa"] - 2 * s["shape"]["ridge"]["max_dR"]
    )


LOCKED = """name: locked
fold:
  length: 110
  flanks:
    - {kappa_g: "(1/35) * (1 + 0.4 * cos(2*pi*l/L))", width: 6}
    - {kappa_g: "(1/35) * (1 + 0.4 * cos(2*pi*l/L)) * 0.17364817766693041", width: 6}
  hinge: {model: free}
material: {preset: paper}
state: {mode: equilibrium}
stages: [shape]
shape: {plot: false, formats: [ply]}
"""


def test_locked_asymmetric_equilibrium_is_held_on_the_bound(tmp_path, capsys):
    """Flank 1 attains the bound along the whole seam; the spline of the solver's kappa dips about 2e-9
    below it between nodes, which is the bound (no error), and fold_line.csv carries it."""
    code, _, err = run_cli(["run", str(write(tmp_path, LOCKED)), "--out", str(tmp_path / "o")], capsys)
    assert code == 0, err
    line = np.loadtxt(tmp_path / "o" / "locked" / "fold_line.csv", delimiter=",", skiprows=1)
    l, kappa, a1, a2 = line[:, 0], line[:, 4], line[:, 6], line[:, 7]
    bound = (1 / 35) * (1 + 0.4 * np.cos(2 * np.pi * l / 110))
    assert np.all(kappa >= bound * (1 - 1e-11)) and np.allclose(kappa, bound, rtol=1e-8)  # %.12g
    assert np.allclose(a1, 0.0, atol=1e-3) and np.allclose(a1 - a2, np.radians(80), atol=1e-3)


def test_a_kappa_spline_below_the_bound_beyond_round_off_is_refused():
    import pytest

    from fabkit.geometry import shape
    from fabkit.parameters import ParameterError

    class Fold:
        length = 10.0
        kappa_g = (lambda s: np.full(np.shape(s), 0.1), lambda s: np.full(np.shape(s), 0.05))

    held = shape._above_bound(Fold, lambda s: np.full(np.shape(s), 0.1 * (1 - 1e-8)), 11)
    assert np.all(held(np.linspace(0, 10, 7)) == 0.1)
    with pytest.raises(ParameterError, match="below the kinematic bound") as exc:
        shape._above_bound(Fold, lambda s: 0.1 * (1 - 1e-4 * np.sin(np.asarray(s))), 11)
    assert exc.value.name == "equilibrium_nodes"


def test_rulings_that_cannot_reach_the_free_edge_are_refused(tmp_path, capsys):
    """The torsion example with a 13 mm strip: at equilibrium its rulings cross inside the piece."""
    args = ["run", str(ROOT / "recipes/paper_torsion.yaml"), "--only", "shape", "--out", str(tmp_path)]
    code, _, err = run_cli([*args, "--set", "fold.flanks.0.width=13", "--set", "shape.plot=false"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "fold.flanks.0.width" in err and "flank 1's rulings cannot reach its free edge" in err
    # the narrowest reach of the rulings at this far state moves in its third digit with the seam
    # nodes (2.587-2.592 mm at 201-401) and the energy minimiser's last steps (2.58x with scipy < 1.15)
    widest = float(re.search(r"widest admissible ([0-9.]+) mm", err).group(1))
    assert 2.55 < widest < 2.63
    assert not (tmp_path / "paper_torsion").exists()
