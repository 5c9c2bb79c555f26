"""PNG render of the simulated (actuated) sheet: shaded triangles coloured by mean curvature, with the
interfaces (fold lines) drawn. Matplotlib is imported here only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fabkit.io.common import require_finite
from fabkit.io.plots import equal_axes_3d, figure, save


def plot_shell(
    path: Path,
    vertices: np.ndarray,
    faces: np.ndarray,
    colour: np.ndarray,
    lines=(),
    title: str = "",
    colour_label: str = "mean curvature (1/mm)",
) -> str:
    vertices, faces, colour = np.asarray(vertices, float), np.asarray(faces, int), np.asarray(colour, float)
    require_finite(str(path), vertices, colour)
    from matplotlib import cm, colors
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    fig = figure(6.5, 5.5)
    ax = fig.add_subplot(projection="3d")
    tri = vertices[faces]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
    shade = 0.55 + 0.45 * np.abs(nrm @ np.array([0.3, -0.5, 0.81]))
    lim = float(np.percentile(np.abs(colour), 98)) if len(colour) else 1.0
    norm = colors.Normalize(-max(lim, 1e-12), max(lim, 1e-12))
    rgb = cm.coolwarm(norm(colour))[:, :3] * shade[:, None]
    ax.add_collection3d(Poly3DCollection(tri, facecolors=rgb, edgecolors="none", linewidths=0))
    segs = [np.asarray(p, float) for p in lines if len(p) >= 2]
    if segs:
        ax.add_collection3d(Line3DCollection(segs, colors="k", linewidths=1.2))
    equal_axes_3d(ax, vertices)
    sm = cm.ScalarMappable(norm=norm, cmap=cm.coolwarm)
    fig.colorbar(sm, ax=ax, shrink=0.6, label=colour_label)
    if title:
        ax.set_title(title, fontsize=9)
    return save(fig, path)


def plot_load_curve(path: Path, curve, title: str = "") -> str:
    """Force against displacement of a load ramp (experiments.LoadCurve); unconverged states hollow."""
    u, f, ok = np.asarray(curve.displacement), np.asarray(curve.force), np.asarray(curve.converged)
    require_finite(str(path), u, f)
    fig = figure(5.5, 4.0)
    ax = fig.add_subplot()
    ax.plot(u, f, "-", color="C0")
    ax.plot(u[ok], f[ok], "o", color="C0", ms=4)
    if not np.all(ok):
        ax.plot(u[~ok], f[~ok], "o", mfc="none", color="C3", ms=5, label="not converged")
        ax.legend(fontsize=8)
    i = int(np.argmax(f))
    ax.annotate(f"peak {f[i]:.4g} N", (u[i], f[i]), textcoords="offset points", xytext=(-40, -14), fontsize=8)
    ax.set_xlabel("grip displacement (mm)" if curve.move == "force" else f"{curve.move} travel (mm)")
    ax.set_ylabel("force along the ramp (N)")
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    return save(fig, path)
