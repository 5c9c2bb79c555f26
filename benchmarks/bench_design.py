"""Inverse design benchmark: each target designed by the design stage and checked forward.

python benchmarks/bench_design.py
Prints target -> mode -> deviation (mm and relative to the length; LCE: relative curvature error)
-> iterations -> seconds (the stage's own time), and in the last column the deviation of the fold line
that `fabkit run design.yaml` makes on its own (shape stage: state mode curve for isometric designs, the
equilibrium solver from its default start for equilibrium designs; fold_line.csv rigidly fitted to
target_line.csv), or for LCE the shell's fold curvature when design.yaml is simulated.
Points targets: the deviation is from the quintic spline through the points (target_line.csv).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _table import table  # noqa: E402

from fabkit import api  # noqa: E402
from fabkit.design.forward import rigid_fit  # noqa: E402

LINES = {
    "helix R30 p50": "helix: {radius: 30, pitch: 50, length: 120}",
    "helix R20 p10": "helix: {radius: 20, pitch: 10, length: 100}",
    "helix R15 p60": "helix: {radius: 15, pitch: 60, length: 100}",
    "helix R40 p150": "helix: {radius: 40, pitch: 150, length: 150}",
    "arc R40.5": "arc: {radius: 40.5, length: 127.2}",
    "planar 1/35 (1+0.4cos)": 'planar: {kappa: "(1/35) * (1 + 0.4 * cos(2*pi*l/L))", length: 110}',
    "planar spiral (clothoid-like)": 'planar: {kappa: "0.01 + 0.03 * l / L", length: 120}',
    "curve k,tau varying": (
        'curve: {kappa: "0.03 + 0.005*sin(2*pi*l/L)", tau: "0.004*cos(pi*l/L)", length: 100}'
    ),
    "points (CSV, spline)": "points: pts.csv",
}


def _points(folder: Path) -> None:
    t = np.linspace(0, 1.6 * np.pi, 300)
    r = np.stack([20 * np.cos(t), 20 * np.sin(t), 8 * t + 0.2 * t**2], 1)
    np.savetxt(folder / "pts.csv", r, delimiter=",", header="x,y,z", comments="")


def _run(folder: Path, name: str, text: str) -> dict:
    p = folder / f"{name}.yaml"
    p.write_text(text)
    api.run(p, out=folder / "out")
    return json.loads((folder / "out" / name / "summary.json").read_text())["design"]


def forward_deviation(folder: Path, name: str) -> float:
    """Largest distance (relative to the length) of design.yaml's own fold line from the target."""
    target = np.loadtxt(folder / "out" / name / "target_line.csv", delimiter=",", skiprows=1)
    overrides = [f"shape.samples_l={len(target)}", "shape.plot=false", "shape.formats=[ply]"]
    api.run(folder / "out" / name / "design.yaml", out=folder / "fwd", only=["shape"], overrides=overrides)
    line = np.loadtxt(folder / "fwd" / f"{name}_design" / "fold_line.csv", delimiter=",", skiprows=1)
    dev = np.linalg.norm(rigid_fit(line[:, 1:4], target[:, 1:]) - target[:, 1:], axis=1)
    return float(dev.max() / target[-1, 0])


def line_rows(folder: Path) -> list:
    rows = []
    for i, (label, target) in enumerate(LINES.items()):
        for split in ("symmetric", "lock"):
            if split == "lock" and not label.startswith(("planar", "arc")):
                continue
            text = (
                f"name: b{i}{split[0]}\ndesign:\n  target:\n    {target}\n  fold_angle_deg: 90\n"
                f"  split: {split}\n  widths: [5, 5]\n  plot: false\nstages: [design]\n"
            )
            d = _run(folder, f"b{i}{split[0]}", text)
            rows.append(
                (
                    label,
                    f"isometric/{split}",
                    d["max_deviation"],
                    d["max_deviation_relative"],
                    d["iterations"],
                    d["seconds"],
                    forward_deviation(folder, f"b{i}{split[0]}"),
                )
            )
    return rows


SPACE = (
    "helix R30 p50",
    "helix R20 p10",
    "helix R15 p60",
    "helix R40 p150",
    "curve k,tau varying",
    "planar spiral (clothoid-like)",
    "points (CSV, spline)",
)


def equilibrium_rows(folder: Path) -> list:
    """Targets through the free-hinge equilibrium (3 mm pieces requested; twisted lines by the fitted
    kappa_g_i(l), narrowed to the ruling width limit where needed), and the line design.yaml's own
    equilibrium (shape stage, L-BFGS-B from its default start) makes."""
    rows = []
    for i, label in enumerate(SPACE):
        name = f"e{i}"
        text = (
            f"name: {name}\ndesign:\n  target:\n    {LINES[label]}\n  mode: equilibrium\n"
            "  fold_angle_deg: 100\n  widths: [3, 3]\n  plot: false\nstages: [design]\n"
        )
        d = _run(folder, name, text)
        rows.append(
            (
                label,
                f"equilibrium ({_pieces(d)})",
                d["max_deviation"],
                d["max_deviation_relative"],
                d["iterations"],
                d["seconds"],
                forward_deviation(folder, name),
            )
        )
    return rows


def _pieces(d: dict) -> str:
    if "widths_requested" not in d:
        return "locked state, exact"
    w = "/".join(f"{v:.3g}" for v in d["widths"])
    if not d["pieces_admissible"]:
        return f"NOT admissible at {w} mm, rulings clamped {max(d['rulings_clamped_fraction']):.1%}"
    return f"rulings ok at {w} mm" + (", narrowed" if d["widths"] != d["widths_requested"] else "")


def lce_rows(folder: Path) -> list:
    rows = []
    for pattern in ("S+", "S-", "A+", "A-"):
        for kappa in (0.05, 0.2, 1.0):
            name = f"lce{'p' if pattern[1] == '+' else 'm'}{pattern[0]}{int(kappa * 100)}"
            d = _run(folder, name, _lce_text(name, pattern, kappa, ""))
            rows.append(
                (
                    f"kappa {kappa} /mm, {pattern}",
                    f"lce (W = {d['width']:.6g} mm)",
                    "-",
                    d["kappa_relative_error"],
                    d["iterations"],
                    d["seconds"],
                    "-",
                )
            )
    return rows


def _lce_text(name: str, pattern: str, kappa: float, extra: str) -> str:
    return (
        f"name: {name}\ndesign:\n  target: {{kappa: {kappa}}}\n  mode: lce\n{extra}"
        f"fold:\n  lce: {{pattern: {pattern}, width: 5}}\n  length: 30\n"
        "  thickness: 0.4\nmaterial: {preset: toluene}\nprint: {layers: 4, line_width: 0.2}\n"
        "stages: [design]\n"
    )


def pattern_rows(folder: Path) -> list:
    """A target (kappa, fold angle) pair: the class whose exact-width fold angle is closest; the last
    column is the shell's fold curvature (simulate stage of design.yaml) relative to the target."""
    rows = []
    for j, angle in enumerate((100, 108, -96, -90)):
        name = f"pat{j}"
        d = _run(folder, name, _lce_text(name, "S+", 0.2, f"  lce_fold_angle_deg: {angle}\n"))
        rows.append(
            (
                f"kappa 0.2 /mm, fold angle {angle} deg",
                f"lce -> {d['pattern']} (W = {d['width']:.6g} mm, angle error "
                f"{np.degrees(d['fold_angle_error']):.3g} deg)",
                "-",
                d["kappa_relative_error"],
                d["iterations"],
                d["seconds"],
                simulate_kappa(folder, name) if j == 0 else "-",
            )
        )
    return rows


def simulate_kappa(folder: Path, name: str) -> str:
    """The shell's fold curvature when design.yaml is printed and simulated, beside the target."""
    api.run(folder / "out" / name / "design.yaml", out=folder / "sim", only=["director", "simulate"])
    s = json.loads((folder / "sim" / f"{name}_design" / "summary.json").read_text())["simulate"]
    k, target = s["folds"][0]["kappa"], s["theory"]["kappa"]
    return f"shell kappa {k:.4g} vs {target:.4g} /mm ({k / target - 1:+.1%})"


PARTS = {"isometric": line_rows, "equilibrium": equilibrium_rows, "lce": lce_rows, "pattern": pattern_rows}


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(PARTS), help=f"comma-separated parts of {', '.join(PARTS)}")
    parts = ap.parse_args().only.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _points(folder)
        rows = [row for part in parts for row in PARTS[part](folder)]
    header = ["target", "mode", "max dev (mm)", "relative", "iterations", "seconds", "design.yaml"]
    table("design: target -> mode -> deviation -> iterations -> seconds", header, rows)


if __name__ == "__main__":
    main()
