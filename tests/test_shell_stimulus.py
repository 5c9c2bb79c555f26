"""simulate.stimulus: the stretches at a fraction of full actuation, and what a smaller stimulus does."""

import pytest
from shell_patterns import sim_recipe

from fabkit.errors import SpecError
from fabkit.runner import run_stage
from fabkit.stages.simulate import actuated_stretches


def _recipe(**sim):
    return sim_recipe(plot=False, formats=[], **sim)


def _simulate(tmp_path, **sim):
    r = _recipe(**sim)
    d = run_stage("director", r, tmp_path, {})
    return run_stage("simulate", r, tmp_path, {"director": d}).summary["simulate"]


def test_stretches_scale_the_strain():
    assert actuated_stretches((0.9, 2.4), 1.0) == (0.9, 2.4)  # bit for bit
    assert actuated_stretches((0.5, 1.33), 0.5) == pytest.approx((0.75, 1.165))
    assert actuated_stretches((0.5, 1.33), 0.25) == pytest.approx((0.875, 1.0825))


def test_half_stimulus_bends_the_fold_less(tmp_path):
    full = _simulate(tmp_path / "full")
    half = _simulate(tmp_path / "half", stimulus=0.5)
    assert "stretches" not in full
    assert half["stretches"] == pytest.approx([0.95, 1.7])
    assert full["success"] and half["success"]
    # the fold line curves from its flanks' strain mismatch: less strain, a gentler curve
    assert 0 < half["folds"][0]["kappa"] < 0.9 * full["folds"][0]["kappa"]
    assert "theory" in full and "theory" not in half  # the 1D law is for the designed (full) stretches


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.5, float("nan")])
def test_bad_stimulus(bad):
    with pytest.raises(SpecError, match="simulate.stimulus"):
        _recipe(stimulus=bad)
