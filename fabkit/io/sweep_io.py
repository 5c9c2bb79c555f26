"""Writers for `fabkit sweep`: the point table (CSV) and the sweep plot (PNG). No physics here."""

from __future__ import annotations

import math
from pathlib import Path

from fabkit.io.common import write_text
from fabkit.io.plots import pyplot


def _cell(v) -> str:
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError("refusing to write non-finite values to sweep.csv")
        return f"{v:.12g}"
    s = str(v)
    return f'"{s}"' if ("," in s or '"' in s) else s


def write_table(path: Path, header: list[str], rows: list[list]) -> str:
    """One row per sweep point; floats with 12 significant digits (deterministic), empty cell = absent."""
    lines = [",".join(header)] + [",".join(_cell(v) for v in row) for row in rows]
    return write_text(path, "\n".join(lines) + "\n")


def plot_sweep(path: Path, xs, ys, groups, inputs, ykey, log: bool, exponent) -> str:
    """y against the first axis, one line per combination of the other axes; log axes when asked for and
    all values are positive, with the fitted power-law exponent in the legend."""
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=120)
    order = []
    for g in groups:
        if g not in order:
            order.append(g)
    for g in order:
        sel = [i for i, gi in enumerate(groups) if gi == g]
        label = ", ".join(
            f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in zip(inputs[1:], g)
        )
        if exponent is not None:
            label = f"slope {exponent:.4f}"
        ax.plot([xs[i] for i in sel], [ys[i] for i in sel], "o-", ms=4, lw=1.2, label=label or None)
    if log and all(isinstance(v, (int, float)) and v > 0 for v in list(xs) + list(ys)):
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel(inputs[0])
    ax.set_ylabel(ykey)
    if exponent is not None or len(order) > 1:
        ax.legend(fontsize=8)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    return path.name
