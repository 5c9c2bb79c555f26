"""simulate stage: files (VTK readable, PLY), summary keys, determinism, bad settings."""

import json
import shutil
import subprocess

import numpy as np
import pytest
from shell_patterns import sim_recipe as _recipe

from fabkit.errors import SpecError
from fabkit.io.mesh import read_ply
from fabkit.io.vtk import read_vtk, write_vtk
from fabkit.runner import run_stage


def _run(r, out):
    d = run_stage("director", r, out, {})
    return run_stage("simulate", r, out, {"director": d})


def test_stage_outputs_and_determinism(tmp_path):
    r = _recipe()
    a = _run(r, tmp_path / "a")
    _run(r, tmp_path / "b")
    assert set(a.files) == {"shell.vtk", "shell.ply", "shell.obj", "shell.png"}
    s = a.summary["simulate"]
    for k in ("triangles", "newton_iterations", "residual", "energy", "seconds", "folds", "theory"):
        assert k in s
    assert s["success"] and s["residual"] <= 1e-6
    json.dumps(a.summary)  # JSON-ready
    fold = s["folds"][0]
    assert fold["sides"] == ["flank1", "flank2"]
    assert 0.5 < fold["kappa"] / s["theory"]["kappa"] < 1.5
    for f in ("shell.vtk", "shell.ply", "shell.obj"):  # byte-identical on a second run
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    v = read_vtk(tmp_path / "a" / "shell.vtk")
    assert v["faces"].shape == (s["triangles"], 3)
    assert np.allclose(v["points"], a.data.result.X, rtol=1e-8, atol=1e-8)
    for name in ("director", "strain", "mean_curvature", "gaussian_curvature", "director_angle"):
        assert len(v["cell"][name]) == s["triangles"]
    assert np.allclose(np.linalg.norm(v["cell"]["director"], axis=1), 1.0, atol=1e-6)
    assert v["point"]["reference"].shape == (s["nodes"], 3)
    pv, pf = read_ply(tmp_path / "a" / "shell.ply")
    assert np.array_equal(pf, v["faces"]) and np.allclose(pv, v["points"], atol=1e-6)


def test_perturbation_sign_picks_the_branch(tmp_path):
    up = _run(_recipe(perturbation=0.02, formats=[], plot=False), tmp_path / "u").data
    dn = _run(_recipe(perturbation=-0.02, formats=[], plot=False), tmp_path / "d").data
    assert up.result.energy == pytest.approx(dn.result.energy, rel=1e-6)  # mirror images
    assert np.allclose(
        up.result.X[:, 2] - up.result.X[0, 2], -(dn.result.X[:, 2] - dn.result.X[0, 2]), atol=1e-5
    )


def test_bad_settings_and_writer_guards(tmp_path):
    with pytest.raises(SpecError, match="simulate.mesh_size"):
        _recipe(mesh_size=-1.0)
    with pytest.raises(SpecError, match="simulate.thickness_scaling"):
        _recipe(thickness_scaling="squashed")
    with pytest.raises(SpecError, match="simulate.perturbation"):
        _run(_recipe(perturbation=0.0), tmp_path)
    r = _recipe()
    with pytest.raises(SpecError, match="stages"):
        run_stage("simulate", r, tmp_path, {})
    with pytest.raises(ValueError, match="non-finite"):
        write_vtk(tmp_path / "x.vtk", np.array([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]]), np.array([[0, 1, 2]]))


PV_SCRIPT = """
import json, sys
from paraview.simple import LegacyVTKReader
r = LegacyVTKReader(FileNames=[sys.argv[1]])
r.UpdatePipeline()
out = {}
for kind, arrays in (("cell", r.CellData), ("point", r.PointData)):
    for name in arrays.keys():
        a = arrays[name]
        n = a.GetNumberOfComponents()
        out[name] = [kind, n, list(a.GetRange(-1 if n > 1 else 0))]  # -1: the magnitude
print("ARRAYS", json.dumps(out))
"""


def _small_vtk(path):
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]], float)
    faces = np.array([[0, 1, 2], [1, 3, 2]])
    cells = {"mean curvature": np.array([-0.25, 0.75]), "director": np.array([[1, 0, 0], [0, 1, 0]])}
    write_vtk(path, pts, faces, cells, {"reference": pts * 2})
    return cells


def test_vtk_scalars_are_named_with_a_lookup_table(tmp_path):
    _small_vtk(tmp_path / "s.vtk")
    text = (tmp_path / "s.vtk").read_text()
    assert "SCALARS mean_curvature double 1\nLOOKUP_TABLE default\n-0.25\n0.75\n" in text
    assert "VECTORS director double\n" in text and "VECTORS reference double\n" in text
    assert set(read_vtk(tmp_path / "s.vtk")["cell"]) == {"mean_curvature", "director"}


@pytest.mark.skipif(shutil.which("pvpython") is None, reason="ParaView (pvpython) is not installed")
def test_paraview_lists_the_fields_with_their_ranges(tmp_path):
    _small_vtk(tmp_path / "s.vtk")
    (tmp_path / "pv.py").write_text(PV_SCRIPT)
    cmd = ["pvpython", str(tmp_path / "pv.py"), str(tmp_path / "s.vtk")]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    line = next(ln for ln in done.stdout.splitlines() if ln.startswith("ARRAYS "))
    arrays = json.loads(line[len("ARRAYS ") :])
    assert arrays["mean_curvature"] == ["cell", 1, [-0.25, 0.75]]
    assert arrays["director"][:2] == ["cell", 3] and arrays["director"][2] == pytest.approx([1, 1])
    assert arrays["reference"][:2] == ["point", 3]
    assert arrays["reference"][2] == pytest.approx([0, 3])  # |(2, 2, 1)|
