"""PNG previews of print paths over the outline (matplotlib imported only here, only when asked)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import njit

from fabkit.io.plots import pyplot, save


def _rings(geom):
    polys = getattr(geom, "geoms", [geom])
    for p in polys:
        yield np.asarray(p.exterior.coords)
        for r in p.interiors:
            yield np.asarray(r.coords)


def plot_layer(path: Path, domain, paths, interfaces=(), title: str = "", travel: bool = True) -> str:
    """One layer: outline (black), interfaces (red dashed), paths (colour by print order) and
    travel moves (thin grey)."""
    plt = pyplot()
    from matplotlib.collections import LineCollection

    x0, y0, x1, y1 = domain.bounds
    w = 7.0
    h = max(2.0, min(9.0, w * (y1 - y0) / max(x1 - x0, 1e-9) + 0.8))
    fig = plt.figure(figsize=(w, h), dpi=DPI)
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
PALETTE = np.array([OUT, ONE, PART, GAP, OVER])  # the colours of defect_classes' values 0..4
DPI = 150
ERROR_STEP = 0.25  # deg: the angle-error colour bins of the path panel


def defect_classes(count, inside, partial=None):
    """The class of each cell of a coverage raster (uint8 index into PALETTE): 0 outside, 1 covered
    once, 2 empty in some layer only (`partial`), 3 gap, 4 overlap."""
    cls = np.zeros(count.shape, np.uint8)
    cls[inside] = 1
    if partial is not None:
        cls[inside & partial] = 2
    cls[inside & (count == 0)] = 3
    cls[inside & (count >= 2)] = 4
    return cls


def block_colours(classes, block):
    """RGB image of `classes` with each block x block cells one pixel of their mean colour (the cells
    past the raster's edge outside): a defect narrower than a pixel tints it in proportion to its
    area instead of showing or vanishing by where the resampling falls (the raster has several cells
    per screen pixel)."""
    return _block_mean(classes, block, PALETTE)


@njit(cache=True)
def _block_mean(classes, block, palette):
    ny, nx = classes.shape
    my, mx = -(-ny // block), -(-nx // block)
    w = 1.0 / (block * block)
    img = np.zeros((my, mx, 3))
    for i in range(my):  # the cells past the edge: palette[0]
        for j in range(mx):
            n = (min(ny, (i + 1) * block) - i * block) * (min(nx, (j + 1) * block) - j * block)
            for c in range(3):
                img[i, j, c] = (block * block - n) * w * palette[0, c]
    for i in range(ny):
        for j in range(nx):
            k = classes[i, j]
            for c in range(3):
                img[i // block, j // block, c] += w * palette[k, c]
    return img


def error_runs(segments, errors_deg):
    """(polylines, error of each): the consecutive segments of one path whose angle errors fall in
    the same ERROR_STEP bin (0 to 10 deg) joined into one line, at the mean error of the run: one
    line per run to draw instead of one per segment."""
    if len(segments) == 0:
        return [], np.zeros(0)
    b = np.floor(np.clip(errors_deg, 0.0, 10.0) / ERROR_STEP)
    joined = np.all(segments[1:, 0] == segments[:-1, 1], axis=1) & (b[1:] == b[:-1])
    start = np.concatenate([[0], np.nonzero(~joined)[0] + 1])
    stop = np.append(start[1:], len(segments))
    lines = [np.vstack([segments[a:z, 0], segments[z - 1, 1]]) for a, z in zip(start, stop)]
    return lines, np.add.reduceat(errors_deg, start) / (stop - start)


LAYER_LABELS = (("gap", GAP), ("overlap", OVER), ("covered once", ONE))
UNION_LABELS = (
    ("empty in every layer", GAP),
    ("overlapped in every layer", OVER),
    ("empty in some layer", PART),
)


def plot_defects(
    path: Path, domain, classes, cell, segments=None, errors_deg=None, title="", labels=LAYER_LABELS
) -> str:
    """Defect map: the coverage raster (`defect_classes`, cells `cell` mm from the domain's lower
    left corner) at about screen resolution (`block_colours`) and, when segments are given, a
    second panel with the paths coloured by their angle error against the director (0 to 10 deg)."""
    plt = pyplot()
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Patch

    x0, y0, x1, y1 = domain.bounds
    panels = 2 if segments is not None else 1
    vertical = (x1 - x0) > 1.5 * (y1 - y0)
    w = 7.0 if vertical or panels == 1 else 12.0
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    h = max(2.5, min(11.0, (w / (1 if vertical else panels)) * aspect * (panels if vertical else 1) + 1.2))
    fig, axes = plt.subplots(panels if vertical else 1, 1 if vertical else panels, figsize=(w, h), dpi=DPI)
    axes = np.atleast_1d(axes)
    axes[0].legend(handles=[Patch(color=c, label=t) for t, c in labels], fontsize=6, loc="upper right")
    if segments is not None:
        lines, err = error_runs(np.asarray(segments), np.asarray(errors_deg, float))
        lc = LineCollection(lines, cmap="magma_r", linewidths=0.5)
        lc.set_array(err)
        lc.set_clim(0.0, 10.0)
        axes[1].add_collection(lc)
        fig.colorbar(lc, ax=axes[1], shrink=0.8, label="angle error (deg)")
    for ax in axes:
        for r in _rings(domain):
            ax.plot(r[:, 0], r[:, 1], color="k", lw=0.6)
        ax.set_aspect("equal")
    if title:
        fig.suptitle(title, fontsize=9)
    lim = (x0 - 0.3, x1 + 0.3), (y0 - 0.3, y1 + 0.3)
    for ax in axes:
        ax.set_xlim(*lim[0])
        ax.set_ylim(*lim[1])
    fig.tight_layout()
    # the raster at the panel's size on screen: a pixel of the image per pixel of the PNG, or more
    axes[0].apply_aspect()
    across = axes[0].get_position().width * w * DPI
    block = max(1, int((lim[0][1] - lim[0][0]) / max(across, 1.0) / cell))
    ny, nx = (-(-n // block) * block for n in classes.shape)
    extent = (x0, x0 + nx * cell, y0, y0 + ny * cell)
    axes[0].imshow(block_colours(classes, block), extent=extent, origin="lower", interpolation="nearest")
    axes[0].set_xlim(*lim[0])
    axes[0].set_ylim(*lim[1])
    return save(fig, path)
