"""design mode lce: a target (kappa, fold angle) pair chooses the pattern class; the width reproduces
kappa exactly; design.yaml prints and simulates the designed strip."""

import json
import math

import pytest
from cli_helpers import ROOT, write

from fabkit import api


def _design(tmp_path, angle):
    text = (ROOT / "recipes" / "design_lce.yaml").read_text()
    text = text.replace("  mode: lce\n", f"  mode: lce\n  lce_fold_angle_deg: {angle}\n")
    api.run(write(tmp_path, text, "design_lce.yaml"), out=tmp_path / "out")
    out = tmp_path / "out" / "design_lce"
    return out, json.loads((out / "summary.json").read_text())["design"]


@pytest.mark.parametrize("angle,pattern", [(96, "S+"), (108, "A+"), (-96, "S-"), (-90, "A-")])
def test_fold_angle_chooses_the_pattern_class(tmp_path, angle, pattern):
    out, d = _design(tmp_path, angle)
    assert d["pattern"] == pattern
    folds = {c["pattern"]: c["fold_angle"] for c in d["candidates"]}
    best = min(folds, key=lambda p: abs(folds[p] - math.radians(angle)))
    assert best == pattern and d["fold_angle"] == pytest.approx(folds[pattern], abs=1e-12)
    assert d["fold_angle_error"] == pytest.approx(abs(folds[pattern] - math.radians(angle)), abs=1e-12)
    assert d["kappa_relative_error"] <= 1e-9
    recipe = api.load(out / "design.yaml")
    assert recipe.fold.lce.pattern == pattern and recipe.fold.lce.width == d["width"]
    assert "simulate" in recipe.stages
