"""Shape figures measured on the deformed mesh: fold-line curvature and fold angles, cone angles.

Fold line: the deformed positions of the interface nodes (ends trimmed, where the fold relaxes)
are fitted by a circle (best plane by SVD, then an algebraic least-squares circle): kappa = 1/R,
with the principal normal N pointing to the circle's centre. Fold angles follow the paper's
definition cos(alpha_i) = N . u_i with u_i the flank's unit conormal pointing away from the fold:
u_i is measured as the chord between two points of flank i at reference distances 0.5 w_i and
0.9 w_i from the interface (outside the blunted ridge, whose width is ~ sqrt(R t)), with its
component along the fold tangent removed. Signed about the fold tangent, alpha_1 >= 0 (paper
convention: alpha_2 < 0 when the flanks lie on opposite sides of N); fold angle = alpha_1 - alpha_2.
"""
from __future__ import annotations

import numpy as np


def locate(points: np.ndarray, tri: np.ndarray, q: np.ndarray, chunk: int = 256):
    """Triangle index and barycentric coordinates of reference points q (M, 2) (nearest triangle
    when a point lies just outside)."""
    P = points[tri]
    v0, v1 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    ks, bs = [], []
    for s in range(0, len(q), chunk):
        v2 = q[s:s + chunk, None, :] - P[None, :, 0]
        l1 = (v2[..., 0] * v1[:, 1] - v2[..., 1] * v1[:, 0]) / det
        l2 = (v0[:, 0] * v2[..., 1] - v0[:, 1] * v2[..., 0]) / det
        score = np.minimum(np.minimum(l1, l2), 1 - l1 - l2)
        k = np.argmax(score, axis=1)
        r = np.arange(len(k))
        ks.append(k)
        bs.append(np.column_stack([1 - l1[r, k] - l2[r, k], l1[r, k], l2[r, k]]))
    return np.concatenate(ks), np.concatenate(bs)


def interpolate(points, tri, X, q):
    k, b = locate(points, tri, np.asarray(q, float))
    return np.einsum("mv,mvj->mj", b, X[tri[k]])


def fit_circle(C: np.ndarray):
    """Best circle through 3D points: (centre, radius, unit plane normal, rms distance to plane)."""
    c0 = C.mean(axis=0)
    _, sv, vt = np.linalg.svd(C - c0)
    e1, e2, nrm = vt[0], vt[1], vt[2]
    u, v = (C - c0) @ e1, (C - c0) @ e2
    A = np.column_stack([2 * u, 2 * v, np.ones_like(u)])
    sol, *_ = np.linalg.lstsq(A, u * u + v * v, rcond=None)
    uc, vc = sol[0], sol[1]
    R = float(np.sqrt(max(sol[2] + uc * uc + vc * vc, 0.0)))
    return c0 + uc * e1 + vc * e2, R, nrm, float(np.sqrt(np.mean(((C - c0) @ nrm) ** 2)))


def _side_width(domain, p, nu, cap):
    """Reference distance from p along nu to the domain boundary (first exit)."""
    from shapely.geometry import LineString, Point

    seg = LineString([p, p + cap * nu])
    inter = domain.intersection(seg)
    if inter.is_empty:
        return 0.0
    geoms = getattr(inter, "geoms", [inter])
    best = 0.0
    for g in geoms:  # the piece starting at p
        if g.distance(Point(p)) < 1e-9 * max(cap, 1.0):
            best = max(best, g.length)
    return best


def fold_figures(points, tri, X, chain, sides, trim: float = 0.2) -> dict | None:
    """Curvature and fold angles of one interface (node chain in order along it); sides = (polygon of
    flank 1, polygon of flank 2) in the reference plane."""
    import shapely

    chain = np.asarray(chain)
    if len(chain) < 5:
        return None
    P = points[chain]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P, axis=0).T))])
    mid = (s >= trim * s[-1]) & (s <= (1 - trim) * s[-1])
    if mid.sum() < 3:
        return None
    C = X[chain[mid]]
    centre, R, plane_n, planar_rms = fit_circle(C)
    kappa = 1.0 / R if R > 0 else 0.0
    # reference normal to the interface at each node, oriented into flank 1
    tan = np.gradient(P, s, axis=0)[mid]
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    nu = np.column_stack([-tan[:, 1], tan[:, 0]])
    Pm = P[mid]
    diam = float(np.hypot(*(points.max(axis=0) - points.min(axis=0))))
    j = len(Pm) // 2
    probe = Pm[j] + 1e-4 * diam * nu[j]
    side_sign = [1.0, -1.0] if shapely.contains_xy(sides[0], probe[0], probe[1]) else [-1.0, 1.0]
    ws = [_side_width(sides[i], Pm[j], side_sign[i] * nu[j], diam) for i in range(2)]
    if min(ws) <= 0:
        return None
    # deformed tangent along the fold and principal normal (towards the circle centre)
    T3 = np.gradient(X[chain], s, axis=0)[mid]
    T3 /= np.linalg.norm(T3, axis=1, keepdims=True)
    N = centre - C
    N -= np.sum(N * T3, axis=1, keepdims=True) * T3
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    thetas = []
    for i in range(2):
        nn = side_sign[i] * nu
        a = interpolate(points, tri, X, Pm + 0.5 * ws[i] * nn)
        b = interpolate(points, tri, X, Pm + 0.9 * ws[i] * nn)
        u = b - a
        u -= np.sum(u * T3, axis=1, keepdims=True) * T3
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        th = np.arctan2(np.sum(np.cross(N, u) * T3, axis=1), np.sum(N * u, axis=1))
        thetas.append(th)
    if np.median(thetas[0]) < 0:
        thetas = [-thetas[0], -thetas[1]]
    a1, a2 = float(np.median(thetas[0])), float(np.median(thetas[1]))
    return {"kappa": kappa, "radius": R, "alpha1": a1, "alpha2": a2, "fold_angle": a1 - a2,
            "planarity_rms": planar_rms, "nodes": int(mid.sum()),
            "reference_widths": [float(ws[0]), float(ws[1])]}


def ring_ratio(points, tri, X, r1: float, r2: float, centre=(0.0, 0.0), n: int = 256) -> float:
    """(L(r2) - L(r1)) / (2 pi <|x(r2, th) - x(r1, th)|>) for reference circles r1 < r2: sin(phi) of a
    cone (length of circles over distance along the generators), 1 + excess / 2 pi for an anticone.
    Using two rings cancels the blunted tip."""
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = lambda r: np.column_stack([centre[0] + r * np.cos(th), centre[1] + r * np.sin(th)])
    a, b = interpolate(points, tri, X, ring(r1)), interpolate(points, tri, X, ring(r2))
    La = np.sum(np.linalg.norm(np.roll(a, -1, 0) - a, axis=1))
    Lb = np.sum(np.linalg.norm(np.roll(b, -1, 0) - b, axis=1))
    return float((Lb - La) / (2 * np.pi * np.mean(np.linalg.norm(b - a, axis=1))))
