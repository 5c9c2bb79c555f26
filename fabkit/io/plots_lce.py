"""PNG line-field plot of a director pattern: short segments along the director, the outline, region
boundaries and the interfaces (where the folds form) marked. Matplotlib is imported here only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fabkit.io.common import require_finite
from fabkit.io.plots import pyplot


def _rings(geom):
    """Exterior and interior rings of a (Multi)Polygon as (n, 2) arrays."""
    polys = getattr(geom, "geoms", [geom])
    out = []
    for p in polys:
        if p.is_empty or not hasattr(p, "exterior"):
            continue
        out.append(np.asarray(p.exterior.coords))
        out.extend(np.asarray(r.coords) for r in p.interiors)
    return out


def plot_director(
    path, domain, regions, interfaces, centres, directors, seg_length: float, title: str, dpi: int = 150
) -> str:
    """centres (n, 2) and unit directors (n, 2) of the segments, each seg_length long (mm)."""
    plt = pyplot()
    from matplotlib.collections import LineCollection

    centres, directors = np.asarray(centres, float), np.asarray(directors, float)
    require_finite(str(path), centres, directors)
    x0, y0, x1, y1 = domain.bounds
    w, h = max(x1 - x0, 1e-9), max(y1 - y0, 1e-9)
    size = 8.0
    fig, ax = plt.subplots(figsize=(size, max(2.0, min(size, size * h / w) + 0.8)))
    half = 0.5 * seg_length * directors
    segs = np.stack([centres - half, centres + half], axis=1)
    ax.add_collection(LineCollection(segs, colors="0.15", linewidths=0.7))
    for _, reg in regions:
        for r in _rings(reg):
            ax.plot(r[:, 0], r[:, 1], color="0.7", lw=0.5)
    for r in _rings(domain):
        ax.plot(r[:, 0], r[:, 1], color="k", lw=1.2)
    for i, c in enumerate(interfaces):
        c = np.asarray(c, float)
        ax.plot(c[:, 0], c[:, 1], color="tab:red", lw=1.6, label="interface (fold)" if i == 0 else None)
    if len(interfaces):
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    pad = 0.03 * max(w, h)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title, fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return path.name
