"""PNG preview of a paper sheet (matplotlib imported lazily, Agg backend, no metadata stamps)."""

from __future__ import annotations

from fabkit.io.plots import pyplot
from fabkit.io.svg import COLOURS
from fabkit.paper.geom import flatten

_PREVIEW = {"marks": "#00a000"}  # pure green is hard to see on white


def write_sheet_png(path, sheet, title: str = "", tol: float = 0.05) -> str:
    plt = pyplot()

    W, H = sheet.width, sheet.height
    fig, ax = plt.subplots(figsize=(6, 6 * H / W + 0.4), dpi=120)
    ax.add_patch(plt.Rectangle((0, 0), W, H, fill=False, lw=1.0, ec="0.5"))
    for name, paths in sheet.layers.items():
        c = _PREVIEW.get(name, COLOURS[name])
        for p in paths:
            xy = flatten(p, tol)
            if p.closed:
                xy = list(xy) + [xy[0]]
            xs, ys = zip(*xy)
            if p.fill:
                ax.fill(xs, ys, color=c, lw=0)
            else:
                ax.plot(xs, ys, color=c, lw=0.6 if name == "cut" else 0.4)
    ax.set_xlim(-5, W + 5)
    ax.set_ylim(H + 5, -5)  # sheet frame has y down, like the SVG
    ax.set_aspect("equal")
    ax.set_xlabel("mm")
    ax.set_title(title or f"{W:g} x {H:g} mm", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    return str(path).rsplit("/", 1)[-1]
