"""PNG previews of print paths over the outline (matplotlib imported only here, only when asked)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fabkit.io.plots import save


def _rings(geom):
    polys = getattr(geom, "geoms", [geom])
    for p in polys:
        yield np.asarray(p.exterior.coords)
        for r in p.interiors:
            yield np.asarray(r.coords)


def plot_layer(path: Path, domain, paths, interfaces=(), title: str = "", travel: bool = True) -> str:
    """One layer: outline (black), interfaces (red dashed), paths (colour by print order) and
    travel moves (thin grey)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    x0, y0, x1, y1 = domain.bounds
    w = 7.0
    h = max(2.0, min(9.0, w * (y1 - y0) / max(x1 - x0, 1e-9) + 0.8))
    fig = plt.figure(figsize=(w, h), dpi=150)
    ax = fig.add_subplot()
    for r in _rings(domain):
        ax.plot(r[:, 0], r[:, 1], color="k", lw=0.8)
    for itf in interfaces:
        itf = np.asarray(itf)
        ax.plot(itf[:, 0], itf[:, 1], color="tab:red", lw=0.8, ls="--")
    if paths:
        cmap = plt.get_cmap("viridis")
        cols = [cmap(i / max(len(paths) - 1, 1)) for i in range(len(paths))]
        ax.add_collection(LineCollection([np.asarray(p) for p in paths], colors=cols, linewidths=0.35))
        if travel and len(paths) > 1:
            hops = [np.array([a[-1], b[0]]) for a, b in zip(paths[:-1], paths[1:])]
            ax.add_collection(LineCollection(hops, colors="0.6", linewidths=0.25, linestyles=":"))
    ax.set_aspect("equal")
    ax.set_xlim(x0 - 0.5, x1 + 0.5)
    ax.set_ylim(y0 - 0.5, y1 + 0.5)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return save(fig, path)


GAP, OVER, ONE, OUT = (0.85, 0.1, 0.1), (0.1, 0.3, 0.9), (0.86, 0.86, 0.86), (1.0, 1.0, 1.0)
PART = (0.98, 0.65, 0.2)  # empty in some layer only


def defect_image(count, inside, partial=None):
    """RGB image of a coverage raster: gaps red, overlaps blue, single cover grey, outside white;
    `partial` (cells empty in some layer only) orange."""
    img = np.empty((*count.shape, 3))
    img[:] = OUT
    img[inside] = ONE
    if partial is not None:
        img[inside & partial] = PART
    img[inside & (count == 0)] = GAP
    img[inside & (count >= 2)] = OVER
    return img


LAYER_LABELS = (("gap", GAP), ("overlap", OVER), ("covered once", ONE))
UNION_LABELS = (
    ("empty in every layer", GAP),
    ("overlapped in every layer", OVER),
    ("empty in some layer", PART),
)


def plot_defects(
    path: Path, domain, image, extent, segments=None, errors_deg=None, title="", labels=LAYER_LABELS
) -> str:
    """Defect map: the coverage image (defect_image) and, when segments are given, a second panel
    with the paths coloured by their angle error against the director (0 to 10 deg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Patch

    x0, y0, x1, y1 = domain.bounds
    panels = 2 if segments is not None else 1
    vertical = (x1 - x0) > 1.5 * (y1 - y0)
    w = 7.0 if vertical or panels == 1 else 12.0
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    h = max(2.5, min(11.0, (w / (1 if vertical else panels)) * aspect * (panels if vertical else 1) + 1.2))
    fig, axes = plt.subplots(panels if vertical else 1, 1 if vertical else panels, figsize=(w, h), dpi=150)
    axes = np.atleast_1d(axes)
    axes[0].imshow(image, extent=extent, origin="lower", interpolation="nearest")
    axes[0].legend(handles=[Patch(color=c, label=t) for t, c in labels], fontsize=6, loc="upper right")
    if segments is not None:
        lc = LineCollection(segments, cmap="magma_r", linewidths=0.5)
        lc.set_array(np.asarray(errors_deg))
        lc.set_clim(0.0, 10.0)
        axes[1].add_collection(lc)
        fig.colorbar(lc, ax=axes[1], shrink=0.8, label="angle error (deg)")
    for ax in axes:
        for r in _rings(domain):
            ax.plot(r[:, 0], r[:, 1], color="k", lw=0.6)
        ax.set_aspect("equal")
        ax.set_xlim(x0 - 0.3, x1 + 0.3)
        ax.set_ylim(y0 - 0.3, y1 + 0.3)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save(fig, path)
