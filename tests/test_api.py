"""The Python API: the README's example runs as written (output folder moved to tmp_path); load and
validate take a dict and refuse a bad one with SpecError."""

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import fabkit
from fabkit.errors import SpecError

ROOT = Path(__file__).resolve().parents[1]


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Python API\n", 1)[1].split("\n## ", 1)[0]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def ridge_dict() -> dict:
    return yaml.safe_load((ROOT / "recipes" / "si_ridge.yaml").read_text())


def test_readme_example_runs(tmp_path):
    code = readme_example()
    assert len(code.strip().splitlines()) <= 5 and 'out="/tmp/o"' in code
    for shown in ("res.summary", "res.out", "res.files", 'res.result("toolpath").layers'):
        assert shown in code
    code = code.replace('out="/tmp/o"', f"out={str(tmp_path)!r}")
    code += "\nassert all(f.is_file() for f in res.files) and res.out.is_dir()\nprint(res.out)\n"
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    out = Path(done.stdout.split()[-1])
    assert out == tmp_path / "lce_s_plus"
    lines = done.stdout.splitlines()
    assert float(lines[0].split()[0]) > 0.9  # coverage
    assert lines[1] == "1"  # layers
    names = {p.name for p in out.iterdir()}
    assert {"director.csv", "paths.csv", "summary.json", "report.html"} <= names
    assert not any(n.endswith(".png") for n in names)  # the plots were switched off


def test_load_and_validate_a_dict():
    data = ridge_dict()
    r = fabkit.load(data, ["fold.thickness=0.02"])
    assert r.name == "si_ridge" and r.fold.thickness == 0.02 and data["fold"]["thickness"] == 0.01
    assert fabkit.validate(data).fold.thickness == 0.01


def test_bad_dict_raises_spec_error():
    with pytest.raises(SpecError) as e:
        fabkit.validate(ridge_dict(), ["fold.thickness=-1"])
    assert e.value.path == "fold.thickness"
    with pytest.raises(SpecError):
        fabkit.load({"name": "api_bad", "stages": ["no_such_stage"]})


def test_run_a_dict(tmp_path):
    res = fabkit.run({"name": "api_ridge", "stages": ["ridge"]}, out=tmp_path)
    assert res.out == tmp_path / "api_ridge" and "ridge" in res.summary["stages"]
    assert all(f.is_file() for f in res.files) and res.out / "report.html" in res.files
    with pytest.raises(KeyError, match="did not run"):
        res.result("toolpath")


def test_run_quiet_prints_no_progress(tmp_path, capfd):
    fabkit.run({"name": "api_loud", "stages": ["ridge"]}, out=tmp_path)
    assert "api_loud" in capfd.readouterr().err
    fabkit.run({"name": "api_quiet", "stages": ["ridge"]}, out=tmp_path, quiet=True)
    assert capfd.readouterr().err == ""
