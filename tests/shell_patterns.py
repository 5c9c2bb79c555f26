"""Director patterns for the shell tests and benchmark: the +1 defect discs (not a director-stage
pattern), thin wrappers around the director stage's strips and gripper, and a small simulate recipe."""

from __future__ import annotations

import numpy as np
from shapely.geometry import Point

from fabkit.lce import director as D
from fabkit.lce.field import DirectorField


def disc(kind: str, radius: float = 4.0) -> DirectorField:
    """+1 defect at the origin: 'azimuthal' (psi = atan2(y, x) + pi/2, a cone when lambda_par <
    lambda_perp) or 'radial' (psi = atan2(y, x), an anticone)."""
    dom = Point(0, 0).buffer(radius, 64)
    off = np.pi / 2 if kind == "azimuthal" else 0.0
    return DirectorField(dom, lambda x, y: np.arctan2(y, x) + off)


def strip(cls: str, la: float, lp: float, w: float = 5.0, length: float = 15.0) -> DirectorField:
    return D.strip_fold(cls, w, length, la, lp)


def gripper(la: float = 0.5, lp: float = 1.33) -> DirectorField:
    """The paper's cross (recipes/lce_gripper.yaml): 4 arms 12 mm wide, 48 mm tip to tip, A+ arms."""
    return D.gripper(4, 12.0, 48.0, 4.0, "A+", la, lp, "square")


def intersecting_pairs(X: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Pairs of triangles that share no vertex and cross each other: an edge of one passes through the
    other (Moller-Trumbore segment-triangle test, both ways). Candidates from a k-d tree on the
    centroids; independent of fabkit.shell.contact."""
    from scipy.spatial import cKDTree

    P = X[tri]
    cen = P.mean(axis=1)
    rad = np.max(np.linalg.norm(P - cen[:, None], axis=2))
    pairs = cKDTree(cen).query_pairs(2 * rad, output_type="ndarray")
    if len(pairs) == 0:
        return pairs
    a, b = pairs[:, 0], pairs[:, 1]
    disjoint = ~np.any(tri[a][:, :, None] == tri[b][:, None, :], axis=(1, 2))
    a, b = a[disjoint], b[disjoint]
    hit = np.zeros(len(a), bool)
    for s, t in ((a, b), (b, a)):
        for i, j in ((0, 1), (1, 2), (2, 0)):
            hit |= _segment_hits(P[s, i], P[s, j], P[t])
    return np.column_stack([a[hit], b[hit]])


def _segment_hits(p, q, T, eps: float = 1e-12) -> np.ndarray:
    d = q - p
    e1, e2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > eps
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = p - T[:, 0]
    u = inv * np.einsum("ij,ij->i", s, h)
    qv = np.cross(s, e1)
    v = inv * np.einsum("ij,ij->i", d, qv)
    t = inv * np.einsum("ij,ij->i", e2, qv)
    return ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)


def sim_recipe(**sim):
    """A small A+ strip recipe with the stages [director, simulate] and the given simulate settings."""
    from fabkit import spec

    return spec.build(
        {
            "name": "sim",
            "fold": {"lce": {"pattern": "A+", "width": 3.0}, "length": 8.0, "thickness": 0.3},
            "material": {"preset": "toluene"},
            "stages": ["director", "simulate"],
            "simulate": {"mesh_size": 0.8, **sim},
        }
    )
