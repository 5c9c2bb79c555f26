"""PNG previews (matplotlib, imported only here and only when a plot is asked for)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def pyplot():
    """matplotlib.pyplot on the Agg backend (imported at the first call)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure(w=6.0, h=4.5):
    return pyplot().figure(figsize=(w, h), dpi=110)


def save(fig, path: Path) -> str:
    import matplotlib.pyplot as plt

    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    return Path(path).name


def equal_axes_3d(ax, vertices: np.ndarray) -> None:
    """Equal-scale 3D axes around the points, mm labels and the common viewing angle."""
    lo, hi = vertices.min(0), vertices.max(0)
    c, r = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-9)
    ax.set_xlim(c[0] - r, c[0] + r), ax.set_ylim(c[1] - r, c[1] + r), ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (mm)"), ax.set_ylabel("y (mm)"), ax.set_zlabel("z (mm)")
    ax.view_init(elev=28, azim=-60)


def plot_surface(
    path: Path, vertices: np.ndarray, faces: np.ndarray, face_group: np.ndarray | None = None, title: str = ""
) -> str:
    """Shaded 3D view of a triangle mesh with equal axes."""
    fig = figure(6.0, 5.0)
    ax = fig.add_subplot(projection="3d")
    colours = np.array([[0.85, 0.35, 0.3], [0.3, 0.5, 0.85], [0.6, 0.6, 0.6]])
    g = np.zeros(len(faces), int) if face_group is None else np.asarray(face_group) % 3
    tri = vertices[faces]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
    shade = 0.45 + 0.55 * np.abs(nrm @ np.array([0.3, -0.5, 0.81]))
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    col = Poly3DCollection(tri, facecolors=colours[g] * shade[:, None], edgecolors="none", linewidths=0)
    ax.add_collection3d(col)
    equal_axes_3d(ax, vertices)
    if title:
        ax.set_title(title, fontsize=9)
    return save(fig, path)


def plot_family(path: Path, kappa, a1, a2, state_kappa=None, title: str = "") -> str:
    """Fold angle and flank angles against fold-line curvature (the isometry family)."""
    fig = figure()
    ax = fig.add_subplot()
    ax.plot(kappa, np.degrees(a1 - a2), "k-", label="fold angle a1 - a2")
    ax.plot(kappa, np.degrees(a1), "r--", label="a1")
    ax.plot(kappa, np.degrees(a2), "b--", label="a2")
    if state_kappa is not None:
        ax.axvline(state_kappa, color="0.5", lw=0.8, label="recipe state")
    ax.set_xscale("log")
    ax.set_xlabel("|kappa| (1/mm)")
    ax.set_ylabel("angle (deg)")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return save(fig, path)
