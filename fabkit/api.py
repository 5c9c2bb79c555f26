"""The Python API: load, validate and run recipes from a script or notebook.

    import fabkit
    res = fabkit.run("recipes/lce_s_plus.yaml", out="/tmp/o", only=["director", "toolpath"])
    res.summary["toolpath"]["coverage"]; res.out; res.files; res.result("toolpath").layers
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass
class RunResult:
    """One recipe's run: its output folder, summary.json as a dict, the files written and each stage's
    typed result (`result("toolpath")` -> Toolpaths, ...)."""

    out: Path
    summary: dict
    files: list[Path]
    results: dict[str, Any] = field(default_factory=dict)

    def result(self, stage: str) -> Any:
        if stage not in self.results:
            raise KeyError(f"stage {stage!r} did not run; ran: {', '.join(self.results)}")
        return self.results[stage]


def load(recipe, overrides=()):
    """A validated, frozen Recipe from a path or a dict (raises fabkit.errors.SpecError)."""
    from fabkit import spec

    if isinstance(recipe, dict):
        data = copy.deepcopy(recipe)
        for assignment in overrides or ():
            spec.apply_override(data, assignment)
        return spec.build(data)
    return spec.load_recipe(recipe, overrides or ())


def validate(recipe, overrides=(), only=None):
    """Every check `fabkit validate` makes; returns the Recipe or raises SpecError."""
    from fabkit import runner

    r = load(recipe, overrides)
    runner.check_recipes([r], only)
    return r


def run(recipe, out=None, only=None, overrides=None, quiet=False) -> RunResult:
    """Run one recipe (a path or a dict) into `out`/<name>/ (default ./outputs); `quiet`: no progress
    on stderr."""
    from fabkit import runner

    r = validate(recipe, overrides or (), only)
    root = Path(out) if out is not None else Path.cwd() / "outputs"
    results: dict[str, Any] = {}
    summary = runner.run_recipe(r, root / r.name, only, quiet=quiet, results=results)
    folder = root / r.name
    files = [folder / f for stage in summary["stages"].values() for f in stage["files"]]
    extra = [folder / f for f in ("summary.json", "report.html") if (folder / f).exists()]
    return RunResult(folder, summary, [*files, *extra], results)
