"""Crease-pattern mesh of a fold's two pieces and its folded state at the recipe's curvature.

Each flank is meshed along its rulings (fabkit.geometry.surface.build_fold): seam and free-edge vertices
at common seam positions l_j, quads split into two triangles. The flat coordinates come from the same
isometric map as the folded ones, so every edge keeps its length between the frames (the tests check it).
Origami folds (kappa_g1 = -kappa_g2) fit together flat: flank 2 is mirrored onto the other side of
flank 1's seam and the seam vertices are shared (a free hinge). Intrinsic folds cannot lie flat joined,
so their pieces are drawn apart and the seam is given as vertex pairs that coincide when folded.
"""
from __future__ import annotations

import numpy as np

from fabkit.errors import SpecError
from fabkit.geometry import kinematics as kin


def state_kappa(spec):
    """Fold-line curvature of the recipe's state: a float for homogeneous folds, else a callable of l."""
    f1, f2 = spec.fold.flanks
    st = spec.state
    homo = f1.uniform and f2.uniform
    if st.mode == "kappa":
        return float(st.value)
    if st.mode == "least_curved":
        if homo:
            return float(kin.kappa_bound(f1.kappa_g0, f2.kappa_g0))
        return lambda s: np.maximum(kin.kappa_bound(f1.kappa_g(s), f2.kappa_g(s)), 1e-12)
    if st.mode == "fold_angle":
        def k_of(s):
            try:
                return kin.kappa_for_fold_angle(f1.kappa_g(s), f2.kappa_g(s), st.value, st.branch)
            except ValueError as exc:
                raise SpecError("state.fold_angle_deg", str(exc)) from None
        if homo:
            return float(k_of(np.array(0.0)))
        return k_of
    # equilibrium: the mechanics package decides the state; fall back to nothing silently is not allowed
    try:
        from fabkit.mechanics import equilibrium
    except ImportError:
        raise SpecError("state.mode", "equilibrium needs fabkit.mechanics (not installed in this build); "
                        "use state.kappa, state.fold_angle_deg or mode: least_curved") from None
    res = equilibrium.inhomogeneous(f1, f2, spec.fold.length, spec.fold.hinge, spec.fold.thickness, spec.material)
    if not res.success:
        raise SpecError("state.mode", f"equilibrium not found: {res.message}")
    return lambda s, l=np.asarray(res.l), k=np.asarray(res.kappa): np.interp(s, l, k)


def seam_nodes(pieces, tol: float) -> np.ndarray:
    """Common seam positions l_j for both pieces: each cell split so both its edges (radii 1/|k| and
    (1 - k w)/|k|) stay within chord tolerance."""
    ls = []
    for p in pieces:
        s = p.seam
        for a, b, k in zip(s.l[:-1], s.l[1:], s.k):
            r = max(1.0, 1.0 - k * p.width) / max(abs(k), 1e-300)
            step = 2 * np.arccos(max(1 - tol / r, -1.0)) if tol < r else np.pi
            n = max(1, int(np.ceil(abs(k) * (b - a) / step - 1e-12)))
            ls.append(np.linspace(a, b, n + 1))
    l = np.unique(np.round(np.concatenate(ls), 12))
    return l


def _dihedral(V, faces, e):
    """Signed fold angle (rad) of each edge e (2 vertex ids) between its two faces; 0 for boundary edges.

    theta = atan2((n_a x n_b) . t, n_a . n_b) with t the edge direction as face a traverses it: > 0 when
    the faces turn towards their normals' side (FOLD's valley sign)."""
    out = np.zeros(len(e))
    key = {}
    for fi, f in enumerate(faces):
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            key.setdefault((min(a, b), max(a, b)), []).append((fi, a, b))
    P = V[faces]
    nrm = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    for i, (a, b) in enumerate(e):
        adj = key.get((min(a, b), max(a, b)), [])
        if len(adj) != 2:
            continue
        (fa, va, vb), (fb, _, _) = adj
        t = V[vb] - V[va]
        t /= np.linalg.norm(t)
        out[i] = np.arctan2(np.dot(np.cross(nrm[fa], nrm[fb]), t), np.dot(nrm[fa], nrm[fb]))
    return out


def crease_model(spec, pieces, tol: float) -> dict:
    """Vertices (2D flat, 3D folded), edges with FOLD assignments, CCW faces, fold angles, seam pairs."""
    from fabkit.geometry.surface import build_fold

    f1, f2 = spec.fold.flanks
    L = spec.fold.length
    l = seam_nodes(pieces, tol)
    kappa = state_kappa(spec)
    surf = build_fold([f1.kappa_g0 if f1.uniform else f1.kappa_g, f2.kappa_g0 if f2.uniform else f2.kappa_g],
                      (f1.width, f2.width), L, kappa, 0.0, l=l, q=np.array([0.0, 1.0]), branch=spec.state.branch)
    n = len(l)
    kg1 = f1.kappa_g(l)
    kg2 = f2.kappa_g(l)
    cls = kin.classify_along(kg1, kg2)
    joined = cls == "origami"
    flat, xyz, faces, edges, assign, kgs = [], [], [], [], [], []
    pairs = []
    for i, fs in enumerate(surf.flanks):
        P = fs.flat.copy()  # (n, 2, 2)
        if i == 1 and joined:
            P[..., 1] *= -1  # mirror onto the other side of flank 1's seam
        base = sum(len(v) for v in flat)
        if i == 1 and not joined:
            prev = np.concatenate(flat)
            P += np.array([prev[:, 0].min() - P[..., 0].min(), prev[:, 1].max() + 10.0 - P[..., 1].min()])
        if i == 1 and joined:
            seam_idx = np.arange(n)  # shared with flank 1
            free_idx = base + np.arange(n)
            flat.append(P[:, 1])
            xyz.append(fs.xyz[:, 1])
        else:
            seam_idx = base + np.arange(n)
            free_idx = base + n + np.arange(n)
            flat.append(np.concatenate([P[:, 0], P[:, 1]]))
            xyz.append(np.concatenate([fs.xyz[:, 0], fs.xyz[:, 1]]))
            if i == 1:
                pairs = np.stack([np.arange(n), seam_idx], axis=-1)
        s0, s1, q0, q1 = seam_idx[:-1], seam_idx[1:], free_idx[:-1], free_idx[1:]
        tri = np.concatenate([np.stack([s0, s1, q1], -1), np.stack([s0, q1, q0], -1)])
        if i == 1 and joined:
            tri = tri[:, ::-1]  # mirrored: keep counter-clockwise
        faces.append(tri)
        kg = kg1 if i == 0 else kg2
        if not (i == 1 and joined):
            edges += [np.stack([s0, s1], -1)]
            assign += ["B"] * (n - 1)
            kgs += list(0.5 * (kg[:-1] + kg[1:]))
        else:  # the shared seam edges become a free hinge
            for j in range(n - 1):
                assign[j] = "U"
        edges += [np.stack([q0, q1], -1), np.array([[seam_idx[0], free_idx[0]], [seam_idx[-1], free_idx[-1]]]),
                  np.stack([seam_idx[1:-1], free_idx[1:-1]], -1), np.stack([s0, q1], -1)]
        assign += ["B"] * (n - 1) + ["B", "B"] + ["U"] * (n - 2) + ["F"] * (n - 1)
        kgs += [None] * (n - 1 + 2 + n - 2 + n - 1)
    V2 = np.concatenate(flat)
    V3 = np.concatenate(xyz)
    F = np.concatenate(faces)
    E = np.concatenate(edges)
    fold3 = np.degrees(_dihedral(V3, F, E))
    kval = None if callable(kappa) else float(kappa)
    return {"class": cls, "joined": joined, "kappa": kval, "kappa_l": surf.curve.kappa, "l": l, "vertices_2d": V2, "vertices_3d": V3,
            "edges": E, "assignment": assign, "faces": F, "fold_angle_deg": fold3, "seam_pairs": np.asarray(pairs),
            "edge_kappa_g": kgs, "alpha": (surf.flanks[0].alpha, surf.flanks[1].alpha)}
