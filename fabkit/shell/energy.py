"""Active-shell energy of an LCE sheet on linear triangles: stretch + bend against a programmed metric.

Target metric (reference coordinates): abar = l_par^2 n n + l_perp^2 n_perp n_perp, bbar = 0 (flat
target curvature; with a through-thickness actuation gradient bbar = -abar'/2, see `target`), thickness t,
shear modulus mu. It is discretised edge by edge (see `target`): each
edge's target length is the quadrature of the continuous metric along it, and each triangle carries
the constant metric with those three lengths, so neighbouring triangles agree on their shared edge.
The director per triangle (headless Q-tensor average) is kept for output and as a fallback.

Stretch (incompressible neo-Hookean sheet, plane stress with the thickness eliminated):
    W_s = (mu t / 2) (tr(abar^-1 a) + det abar / det a - 3) per unit target area,
a = F^T F the deformed metric of the triangle. For small strain e (in the abar frame) this is
2 mu t (e1^2 + e2^2 + e1 e2), i.e. Young's modulus 3 mu, Y = 3 mu t, as in the paper's ridge theory.
Bend (Koiter form for nu = 1/2, incompressible): W_b = (mu t^3 / 12) (tr(X^2) + tr(X)^2) with
X = abar^-1 (b - bbar); a cylinder of curvature k costs (D/2) k^2 with D = mu t^3 / 3 (bbar = 0).
Both are integrated over the target area sqrt(det abar) dA_ref.

Discrete curvature: for each triangle a quadratic r(x, y) is interpolated through six nodes -- its
three vertices and the three vertices opposite across its edges (at the boundary, the nearest
other nodes that keep the fit well posed) -- as in MorphoShell. b_ij = r_,ij . n. Why: it uses only
nodal positions (no rotation unknowns), the second derivatives of an interpolating quadratic converge
to the surface's (O(h), O(h^2) on regular meshes), and its energy is smooth, so the exact Hessian
exists and Newton converges.
n is the triangle's own normal (always defined while the triangle is), not the fit's, so a badly
shaped boundary patch cannot make the energy singular.
Hinge-angle (dihedral) bending would need mesh-dependent calibration and converges only on
regular meshes.

Everything here is a pure vectorised function of the node positions; the derivatives are exact
(hand-derived, checked against finite differences in tests/test_shell_energy.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Model:
    """Precomputed per mesh: geometry of the reference triangles and the bending patches."""

    tri: np.ndarray  # (T, 3) nodes
    G: np.ndarray  # (T, 3, 2) gradients of the linear shape functions (reference)
    area: np.ndarray  # (T,) reference areas
    patch: np.ndarray  # (T, 6) patch nodes (first three = the triangle)
    W: np.ndarray  # (T, 5, 6) weights for r_x, r_y, r_xx, r_xy, r_yy at the centroid
    psi: np.ndarray  # (T,) director angle per triangle (headless Q-tensor average, for output)
    n_nodes: int
    edges: np.ndarray  # (T, 3, 2) reference edge vectors v1-v0, v2-v1, v0-v2
    edge_psi: np.ndarray  # (T, 3, nq) director angle at the Gauss points of each edge
    scatter: object = None  # sparse sum of element gradient rows onto the nodes (made on first use)
    # stimulus of the top face (+z on the flat sheet, the side of the normal) minus the bottom face's, as
    # a fraction of the mid-surface's: the faces' stretches are 1 + (1 +- g / 2)(lambda - 1)
    actuation_gradient: float = 0.0


@dataclass
class Target:
    ai: np.ndarray  # (T, 2, 2) abar^-1
    det: np.ndarray  # (T,) det abar
    aw: np.ndarray  # (T,) target area = area * sqrt(det abar)
    cs: float  # mu t / 2
    cb: float  # mu t^3 / 12
    M: np.ndarray  # (T, 3, 3) bending quadratic form in (b11, b12, b22), incl. area
    bb: np.ndarray | None = None  # (T, 3) natural curvature bbar (b11, b12, b22), None = flat (bbar = 0)


def triangle_director(points, tri, angle) -> np.ndarray:
    """Headless average of the director over each triangle: mean Q-tensor (cos 2psi, sin 2psi) at
    the centroid and the three points halfway to the vertices (never at a vertex, where a defect
    may sit)."""
    p = points[tri]
    c = p.mean(axis=1)
    q = np.concatenate([c[:, None], 0.5 * (p + c[:, None])], axis=1)  # (T, 4, 2)
    psi = angle(q[..., 0], q[..., 1])
    return 0.5 * np.arctan2(np.sin(2 * psi).mean(axis=1), np.cos(2 * psi).mean(axis=1))


_COND_OK = 100.0  # condition number of the 6-node fit above which its second derivatives degrade


def _patches(points, tri):
    """Six patch nodes per triangle: own vertices, then the opposite vertex across edge (1,2), (2,0),
    (0,1); missing ones (boundary) from the nearest nodes that keep the quadratic fit well posed."""
    T = len(tri)
    edges = np.stack([tri[:, [1, 2]], tri[:, [2, 0]], tri[:, [0, 1]]], axis=1)  # (T, 3, 2)
    key = np.sort(edges, axis=2).reshape(-1, 2)
    k1 = key[:, 0].astype(np.int64) * (len(points) + 1) + key[:, 1]
    order = np.argsort(k1, kind="stable")
    ks = k1[order]
    opp = np.full(3 * T, -1, np.int64)
    same = np.flatnonzero(ks[1:] == ks[:-1])
    a, b = order[same], order[same + 1]
    third = tri.reshape(-1)  # edge slot j of triangle t is opposite vertex j
    opp[a] = third[b]
    opp[b] = third[a]
    patch = np.concatenate([tri, opp.reshape(T, 3)], axis=1)
    ok = (patch >= 0).all(axis=1)
    pp = points[np.where(patch >= 0, patch, 0)]
    c = points[tri].mean(axis=1)
    V = _vander(pp, c, np.sqrt(np.abs(_cross2(pp[:, 1] - pp[:, 0], pp[:, 2] - pp[:, 0]))))
    ok[ok] = np.linalg.cond(V[ok]) < _COND_OK
    bad = np.flatnonzero(~ok)
    if len(bad):
        # missing (boundary) or ill-posed (six nodes near a conic): add nodes greedily from the nearest
        # ones, each time the one that keeps the fit best conditioned (errors grow with the condition)
        from scipy.spatial import cKDTree

        _, near = cKDTree(points).query(c[bad], k=min(14, len(points)))
        near = near.reshape(len(bad), -1)
        own = patch[bad]
        n_opp = (own[:, 3:] >= 0).sum(axis=1)
        with_opp, with_opp_cond = np.zeros((len(bad), 6), np.int64), np.zeros(len(bad))
        for k in np.unique(n_opp):  # the triangle's own opposite nodes first, grouped by their number
            rows = np.flatnonzero(n_opp == k)
            opp = own[rows, 3:]
            start = np.column_stack([own[rows, :3], opp[opp >= 0].reshape(len(rows), k)])
            with_opp[rows], with_opp_cond[rows] = _grow(points, start, near[rows])
        alone, alone_cond = _grow(points, own[:, :3], near)
        patch[bad] = np.where((with_opp_cond <= alone_cond)[:, None], with_opp, alone)
    return patch


def _grow(points, chosen, cands):
    """Six-node fits completed greedily for a batch: to each row of chosen (B, k) add, one at a time,
    the candidate of its row (B, m) that gives the best-conditioned fit. (patches (B, 6), conditions)."""
    rows = np.arange(len(chosen))
    free = (cands[:, :, None] != chosen[:, None, :]).all(axis=2)
    while chosen.shape[1] < 6:
        conds = np.full(cands.shape, np.inf)
        for j in range(cands.shape[1]):
            ok = np.flatnonzero(free[:, j])
            if len(ok):
                conds[ok, j] = _conds(points, np.column_stack([chosen[ok], cands[ok, j]]))
        pick = np.argmin(conds, axis=1)
        chosen = np.column_stack([chosen, cands[rows, pick]])
        free[rows, pick] = False
    return chosen, _conds(points, chosen)


def _conds(points, idx):
    """Condition numbers of the quadratic fits through the node rows idx (B, k) (with fewer than six
    nodes, of the columns they can determine)."""
    p = points[idx]
    c = p[:, :3].mean(axis=1)
    h = np.sqrt(np.abs(_cross2(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])) + 1e-300)
    sv = np.linalg.svd(_vander(p, c, h), compute_uv=False)
    return sv[:, 0] / np.maximum(sv[:, -1], 1e-300)


def _cross2(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _vander(pts, c, h):
    u = (pts[..., 0] - c[..., None, 0]) / h[..., None]
    v = (pts[..., 1] - c[..., None, 1]) / h[..., None]
    return np.stack([np.ones_like(u), u, v, u * u, u * v, v * v], axis=-1)


def build_model(points, tri, angle) -> Model:
    points = np.asarray(points, float)
    tri = np.asarray(tri, np.int64)
    p = points[tri]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    Dm = np.stack([e1, e2], axis=2)  # (T, 2, 2) columns = reference edges
    area = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    if np.any(area <= 0):
        raise ValueError("triangles must be counter-clockwise and non-degenerate")
    Dinv = np.linalg.inv(Dm)  # rows: d(xi)/dx
    G = np.zeros((len(tri), 3, 2))
    G[:, 1] = Dinv[:, 0]
    G[:, 2] = Dinv[:, 1]
    G[:, 0] = -G[:, 1] - G[:, 2]
    patch = _patches(points, tri)
    pp = points[patch]
    c = p.mean(axis=1)
    h = np.sqrt(area)
    Vi = np.linalg.inv(_vander(pp, c, h))  # (T, 6 coeff, 6 nodes)
    # tangents from the triangle itself (linear shape functions): its normal is defined whenever the
    # triangle is, whereas the fit's tangents can degenerate on a poorly shaped boundary patch
    lin = np.concatenate([G, np.zeros((len(tri), 3, 2))], axis=1)  # (T, 6, 2)
    W = np.stack(
        [
            lin[:, :, 0],
            lin[:, :, 1],
            2 * Vi[:, 3] / h[:, None] ** 2,
            Vi[:, 4] / h[:, None] ** 2,
            2 * Vi[:, 5] / h[:, None] ** 2,
        ],
        axis=1,
    )
    psi = triangle_director(points, tri, angle)
    E = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 1], p[:, 0] - p[:, 2]], axis=1)
    start = np.stack([p[:, 0], p[:, 1], p[:, 2]], axis=1)
    q = start[:, :, None, :] + _GAUSS_X[None, None, :, None] * E[:, :, None, :]  # (T, 3, nq, 2)
    edge_psi = angle(q[..., 0], q[..., 1])
    return Model(tri, G, area, patch, W, psi, len(points), E, np.asarray(edge_psi, float))


# 4-point Gauss-Legendre rule on [0, 1] (symmetric: both triangles of an edge see the same points)
_GX, _GW = np.polynomial.legendre.leggauss(4)
_GAUSS_X, _GAUSS_W = 0.5 * (_GX + 1.0), 0.5 * _GW


def target(model: Model, lam_par: float, lam_perp: float, thickness: float, mu: float) -> Target:
    """Programmed metric abar = lpar^2 n n + lperp^2 n_perp n_perp, discretised edge by edge: each
    edge's target length is the Gauss quadrature of the continuous metric along it (shared by the two
    triangles of the edge), and each triangle gets the constant metric reproducing its three edge
    lengths (Regge calculus). A per-triangle metric from an averaged director would give two
    different lengths to a shared edge, an O(h |grad psi| (lperp^2 - lpar^2)) incompatibility that
    the sheet can only take up by straining; edge lengths leave only the O(h^2) angle defects at
    nodes that a flat (K = 0) target does not have.

    With model.actuation_gradient g != 0 the stimulus varies linearly through the thickness, so the
    target metric does too, abar(z) = abar + z abar'; a shell's metric at height z along the normal is
    a - 2 z b + O(z^2), so the natural curvature is bbar = -abar' / 2 = -(abar(t/2) - abar(-t/2)) / (2 t)
    (exact for the quadratic abar(z) of stretches linear in z), each face's metric discretised as above.
    For the LCE metric, bbar = -(l_par l_par' n n + l_perp l_perp' n_perp n_perp): a strip curls at
    -l'/l along each principal direction, towards the face that shrinks more."""
    ab, det = _edge_metric(model, lam_par, lam_perp)
    ai = (
        np.stack([np.stack([ab[:, 1, 1], -ab[:, 0, 1]], -1), np.stack([-ab[:, 1, 0], ab[:, 0, 0]], -1)], -2)
        / det[:, None, None]
    )
    aw = model.area * np.sqrt(det)
    cs, cb = 0.5 * mu * thickness, mu * thickness**3 / 12.0
    # b = sum_c beta_c B_c with B = E11, E12 + E21, E22; tr(X^2) = beta^T K beta, tr X = m . beta
    B = np.zeros((3, 2, 2))
    B[0, 0, 0] = 1
    B[1, 0, 1] = B[1, 1, 0] = 1
    B[2, 1, 1] = 1
    AB = np.einsum("tij,cjk->tcik", ai, B)
    K = np.einsum("tcij,tdji->tcd", AB, AB)
    mv = np.einsum("tcii->tc", AB)
    M = (aw * cb)[:, None, None] * (K + mv[:, :, None] * mv[:, None, :])
    return Target(ai, det, aw, cs, cb, M, _natural_curvature(model, lam_par, lam_perp, thickness))


def _natural_curvature(model: Model, lam_par: float, lam_perp: float, thickness: float):
    """bbar (T, 3) as (b11, b12, b22) from the faces' metrics (see `target`), or None without a gradient."""
    g = float(model.actuation_gradient)
    if g == 0.0:
        return None
    top, _ = _edge_metric(model, 1 + (1 + g / 2) * (lam_par - 1), 1 + (1 + g / 2) * (lam_perp - 1))
    bottom, _ = _edge_metric(model, 1 + (1 - g / 2) * (lam_par - 1), 1 + (1 - g / 2) * (lam_perp - 1))
    bb = -(top - bottom) / (2.0 * thickness)
    return np.stack([bb[:, 0, 0], bb[:, 0, 1], bb[:, 1, 1]], axis=1)


_AREA_OFF = 2.0  # target area of an edge-length metric over the continuous one's beyond which it is not used


def _edge_metric(model: Model, lam_par: float, lam_perp: float):
    """The per-triangle metric abar (T, 2, 2) reproducing the edges' quadrature lengths, and det abar."""
    E = model.edges
    th = np.arctan2(E[..., 1], E[..., 0])
    dpsi = th[..., None] - model.edge_psi
    stretch = np.sqrt(lam_par**2 * np.cos(dpsi) ** 2 + lam_perp**2 * np.sin(dpsi) ** 2) @ _GAUSS_W
    L2 = (stretch**2) * np.einsum("tki,tki->tk", E, E)  # target squared lengths (T, 3)
    A = np.stack([E[..., 0] ** 2, 2 * E[..., 0] * E[..., 1], E[..., 1] ** 2], axis=2)  # (T, 3, 3)
    c = np.linalg.solve(A, L2[..., None])[..., 0]
    ab = np.stack([np.stack([c[:, 0], c[:, 1]], -1), np.stack([c[:, 1], c[:, 2]], -1)], -2)
    det = ab[:, 0, 0] * ab[:, 1, 1] - ab[:, 0, 1] ** 2
    # a triangle too coarse for its director variation (its edge lengths give a degenerate metric, or one
    # whose area is off from the continuous lpar lperp by more than _AREA_OFF): averaged director there
    area = np.sqrt(np.abs(det)) / (lam_par * lam_perp)
    bad = ~((det > 0) & (ab[:, 0, 0] > 0) & (area > 1 / _AREA_OFF) & (area < _AREA_OFF))
    if np.any(bad):
        cs_, sn_ = np.cos(model.psi[bad]), np.sin(model.psi[bad])
        n = np.stack([cs_, sn_], 1)
        m = np.stack([-sn_, cs_], 1)
        ab[bad] = lam_par**2 * n[:, :, None] * n[:, None, :] + lam_perp**2 * m[:, :, None] * m[:, None, :]
        det[bad] = (lam_par * lam_perp) ** 2
    return ab, det


# ---------------------------------------------------------------------------------------------
def _skew(v):
    z = np.zeros(v.shape[:-1])
    return np.stack(
        [
            np.stack([z, -v[..., 2], v[..., 1]], -1),
            np.stack([v[..., 2], z, -v[..., 0]], -1),
            np.stack([-v[..., 1], v[..., 0], z], -1),
        ],
        -2,
    )


def stretch_metric(model: Model, X: np.ndarray):
    F = np.matmul(X[model.tri].transpose(0, 2, 1), model.G)  # (T, 3, 2)
    return F, np.matmul(F.transpose(0, 2, 1), F)


@dataclass
class Stretch:
    """The stretch state of every triangle: deformation gradient F (T, 3, 2), deformed metric
    a = F^T F (T, 2, 2), its determinant det (T,), and w = tr(abar^-1 a) + det abar / det a - 3, the
    energy density over mu t / 2 (meaningless where det <= 0: an inverted or degenerate triangle)."""

    F: np.ndarray
    a: np.ndarray
    det: np.ndarray
    w: np.ndarray

    @property
    def valid(self) -> bool:
        return bool(np.all(self.det > 0))

    def adjugate(self) -> np.ndarray:
        a = self.a
        return np.stack(
            [np.stack([a[:, 1, 1], -a[:, 0, 1]], -1), np.stack([-a[:, 1, 0], a[:, 0, 0]], -1)], -2
        )


def stretch(model: Model, tg: Target, X: np.ndarray) -> Stretch:
    F, a = stretch_metric(model, X)
    d = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] ** 2
    tr = np.einsum("tij,tji->t", tg.ai, a)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = tr + tg.det / d - 3.0
    return Stretch(F, a, d, w)


def _stress(tg: Target, st: Stretch, c: np.ndarray) -> np.ndarray:
    """dW/da (symmetric, T x 2 x 2) of the stretch energy c w, c = target area * mu t / 2."""
    return c[:, None, None] * (tg.ai - (tg.det / st.det**2)[:, None, None] * st.adjugate())


def bend_terms(model: Model, X: np.ndarray):
    Xp = X[model.patch]  # (T, 6, 3)
    r = np.matmul(model.W, Xp)  # (T, 5, 3): r_x, r_y, r_xx, r_xy, r_yy
    N = np.cross(r[:, 0], r[:, 1])
    nN = np.linalg.norm(N, axis=1)
    n = N / nN[:, None]
    beta = np.matmul(r[:, 2:], n[:, :, None])[..., 0]
    return r, N, nN, n, beta


def _relative(tg: Target, beta: np.ndarray) -> np.ndarray:
    """beta - bbar: the curvature the bend energy penalises."""
    return beta if tg.bb is None else beta - tg.bb


def energy(model: Model, tg: Target, X: np.ndarray) -> float:
    """Total energy; +inf if a triangle is inverted or degenerate."""
    st = stretch(model, tg, X)
    if not st.valid:
        return np.inf
    Es = np.sum(tg.aw * tg.cs * st.w)
    _, _, nN, _, beta = bend_terms(model, X)
    if not np.all(nN > 0):
        return np.inf
    db = _relative(tg, beta)
    Eb = np.sum(db * np.matmul(tg.M, db[:, :, None])[..., 0])
    return float(Es + Eb)


def energy_parts(model: Model, tg: Target, X: np.ndarray):
    """Per-triangle stretch and bend energy densities (per target area) and curvature tensors."""
    st = stretch(model, tg, X)
    ws = tg.cs * st.w
    _, _, _, _, beta = bend_terms(model, X)
    db = _relative(tg, beta)
    wb = np.einsum("tc,tcd,td->t", db, tg.M, db) / tg.aw
    return ws, wb, st.a, beta


def gradient(model: Model, tg: Target, X: np.ndarray):
    """Energy and gradient (N, 3) only (no Hessian); +inf and None if a triangle is inverted."""
    st = stretch(model, tg, X)
    if not st.valid:
        return np.inf, None
    c = tg.aw * tg.cs
    Es = np.sum(c * st.w)
    S = _stress(tg, st, c)
    gs = 2 * np.matmul(model.G, np.matmul(st.F, S).transpose(0, 2, 1))  # (T, 3 nodes, 3)
    r, N, nN, n, beta = bend_terms(model, X)
    if not np.all(nN > 0):
        return np.inf, None
    db = _relative(tg, beta)
    Mb = np.matmul(tg.M, db[:, :, None])[..., 0]
    P = (np.eye(3) - n[:, :, None] * n[:, None, :]) / nN[:, None, None]
    wx, wy, wq = model.W[:, 0], model.W[:, 1], model.W[:, 2:]
    # d(beta . m)/dx_k = (sum_c m_c w_ck) n + dN_k^T P q_m, with q_m = sum_c m_c q_c
    m2 = 2 * Mb
    qm = np.matmul(m2[:, None, :], r[:, 2:])[:, 0]
    v = np.matmul(P, qm[:, :, None])[..., 0]  # P is symmetric
    # dN_k^T v = wx_k (v x t2)... : (-[t2]x)^T v = [t2]x v = t2 x v; ([t1]x)^T v = -t1 x v
    gb = (
        np.matmul(m2[:, None, :], wq)[:, 0, :, None] * n[:, None, :]
        + wx[:, :, None] * np.cross(r[:, 1], v)[:, None, :]
        - wy[:, :, None] * np.cross(r[:, 0], v)[:, None, :]
    )
    return float(Es + np.einsum("tc,tc->", db, Mb)), _nodal(model, gs, gb)


def _nodal(model: Model, gs: np.ndarray, gb: np.ndarray) -> np.ndarray:
    """Element gradients (T, 3, 3) of the stretch and (T, 6, 3) of the bend, summed onto the nodes."""
    if model.scatter is None:
        import scipy.sparse as sp

        idx = np.concatenate([model.tri.ravel(), model.patch.ravel()])
        model.scatter = sp.csr_matrix(
            (np.ones(len(idx)), (idx, np.arange(len(idx)))), shape=(model.n_nodes, len(idx))
        )
    return model.scatter @ np.concatenate([gs.reshape(-1, 3), gb.reshape(-1, 3)])


def derivatives(
    model: Model, tg: Target, X: np.ndarray, exact: bool = True, halves: bool = False, gradient: bool = True
):
    """Energy, gradient (N, 3) and element Hessians: stretch (T, 9, 9) and bend (T, 18, 18).

    halves=True gives instead element matrices Y with Hessian Y + Y^T (half the stretch Hessian;
    the bend's factor, see `_bend_hessian`), for an assembly that adds the transpose once, globally.

    exact=False gives the convex (positive semi-definite) approximation used far from equilibrium:
    compressive geometric stiffness of the stretch term dropped (stress replaced by its positive
    part) and the bend Hessian by its Gauss-Newton part 2 J^T M J.
    gradient=False leaves the gradient out (None), for a caller that has it already.
    """
    T = len(model.tri)
    G = model.G
    st = stretch(model, tg, X)
    if not st.valid:
        raise FloatingPointError("inverted triangle")
    F, a, d = st.F, st.a, st.det
    c = tg.aw * tg.cs
    Es = np.sum(c * st.w)
    S = _stress(tg, st, c)
    gs = 2 * np.matmul(G, np.matmul(F, S).transpose(0, 2, 1)) if gradient else None  # (T, 3 nodes, 3)
    # material part: J^T H_W J in the components (a11, a22, a12)
    f1, f2 = F[:, :, 0], F[:, :, 1]
    J = np.empty((T, 3, 3, 3))
    J[:, 0] = 2 * G[:, :, 0, None] * f1[:, None]
    J[:, 1] = 2 * G[:, :, 1, None] * f2[:, None]
    J[:, 2] = G[:, :, 0, None] * f2[:, None] + G[:, :, 1, None] * f1[:, None]
    J = J.reshape(T, 3, 9)
    gd = np.stack([a[:, 1, 1], a[:, 0, 0], -2 * a[:, 0, 1]], 1)
    Hd = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -2]])
    HW = (c * tg.det)[:, None, None] * (
        2 * gd[:, :, None] * gd[:, None, :] / d[:, None, None] ** 3 - Hd / d[:, None, None] ** 2
    )
    Hs = np.matmul(J.transpose(0, 2, 1), np.matmul(HW, J))
    Sg = S
    if not exact:  # positive part of the stress: drop compressive geometric stiffness
        ev, evec = np.linalg.eigh(S)
        Sg = np.einsum("tik,tk,tjk->tij", evec, np.maximum(ev, 0), evec)
    Kg = 2 * np.matmul(G, np.matmul(Sg, G.transpose(0, 2, 1)))
    Hs5 = Hs.reshape(T, 3, 3, 3, 3)  # (node, comp, node, comp): Kg on the equal-component blocks
    for i in range(3):
        Hs5[:, :, i, :, i] += Kg

    # bend
    r, N, nN, n, beta = bend_terms(model, X)
    W = model.W
    wx, wy, wq = W[:, 0], W[:, 1], W[:, 2:]
    db = _relative(tg, beta)
    Mb = np.einsum("tcd,td->tc", tg.M, db)
    Eb = float(np.einsum("tc,tc->", db, Mb))
    P = (np.eye(3) - n[:, :, None] * n[:, None, :]) / nN[:, None, None]
    # dN/dx_k and dn/dx_k as (T, 3 n-comp, 18 = (node k, x-comp)): plain batched products
    dN = wy[:, None, :, None] * _skew(r[:, 0])[:, :, None] - wx[:, None, :, None] * _skew(r[:, 1])[:, :, None]
    dN = dN.reshape(T, 3, 18)
    dn = np.matmul(P, dN)
    q = r[:, 2:]
    Jb = (wq[:, :, :, None] * n[:, None, None, :]).reshape(T, 3, 18) + np.matmul(q, dn)
    gb = 2 * np.einsum("tc,tck->tk", Mb, Jb).reshape(T, 6, 3) if gradient else None
    Y = _bend_hessian(Jb, tg.M, (Mb, q, n, nN, P, dN, dn, wx, wy, wq) if exact else None)
    Hb = Y if halves else Y + Y.transpose(0, 2, 1)
    if halves:
        Hs = 0.5 * Hs

    return Es + Eb, _nodal(model, gs, gb) if gradient else None, Hs, Hb


def _bend_hessian(Jb, M, curv):
    """Y (T, 18, 18) with bend Hessian Y + Y^T: one batched product of rank-12 factors (dN, dn: the
    derivatives of N and n, (T, 3 comp, 18 = (node, x-comp))).

    Gauss-Newton part 2 Jb^T M Jb; with curv (exact) also the second derivatives of beta . 2 M beta:
    blocks (k, l) = om_k dn_l + om_l dn_k^T + dN_k^T Hf dN_l + (wx_k wy_l - wx_l wy_k) C, written as
    Y = [Jb^T | dN^T | om x I | wx x I] [M Jb; Hf dN / 2; dn; C (wy x I)^T]. The factors are
    filled in place (the identity blocks on their diagonals), not concatenated."""
    T = len(Jb)
    rank = 3 if curv is None else 12
    left, right = np.zeros((T, 6, 3, rank)), np.empty((T, rank, 6, 3))  # rows/cols (node, x-comp)
    left[..., :3] = Jb.reshape(T, 3, 6, 3).transpose(0, 2, 3, 1)
    right[:, :3] = np.matmul(M, Jb).reshape(T, 3, 6, 3)
    if curv is not None:
        Mb, q, n, nN, P, dN, dn, wx, wy, wq = curv
        mt = 2 * Mb
        Q = np.einsum("tc,tcj->tj", mt, q)
        om = np.einsum("tc,tck->tk", mt, wq)
        Qn = np.einsum("tj,tj->t", Q, n)
        Hf = (
            -Q[:, :, None] * n[:, None, :]
            - n[:, :, None] * Q[:, None, :]
            - Qn[:, None, None] * np.eye(3)
            + 3 * Qn[:, None, None] * n[:, :, None] * n[:, None, :]
        ) / nN[:, None, None] ** 2
        C = -_skew(np.einsum("tij,tj->ti", P, Q))
        left[..., 3:6] = dN.reshape(T, 3, 6, 3).transpose(0, 2, 3, 1)
        for i in range(3):
            left[:, :, i, 6 + i] = om
            left[:, :, i, 9 + i] = wx
        right[:, 3:6] = (0.5 * np.matmul(Hf, dN)).reshape(T, 3, 6, 3)
        right[:, 6:9] = dn.reshape(T, 3, 6, 3)
        right[:, 9:12] = C[:, :, None, :] * wy[:, None, :, None]
    return np.matmul(left.reshape(T, 18, rank), right.reshape(T, rank, 18))


def cell_fields(model: Model, tg: Target, X: np.ndarray) -> dict:
    """Per-triangle output fields on the deformed sheet.

    director      -- unit 3D director F n / |F n| (the programmed direction, carried by the deformation)
    director_angle -- reference director angle psi (rad)
    strain        -- largest principal Green strain against the target, |eig(1/2 (abar^-1 a - I))|
    mean_curvature, gaussian_curvature -- H = 1/2 tr(a^-1 b), K = det b / det a (1/mm, 1/mm^2)
    stretch_energy, bend_energy -- densities per target area (mJ/mm^2 with mu in MPa)
    """
    st = stretch(model, tg, X)
    F, a = st.F, st.a
    nvec = np.stack([np.cos(model.psi), np.sin(model.psi)], axis=1)
    d3 = np.einsum("tji,ti->tj", F, nvec)
    d3 /= np.linalg.norm(d3, axis=1, keepdims=True)
    C = np.einsum("tij,tjk->tik", tg.ai, a)
    ev = np.linalg.eigvals(C).real  # similar to a symmetric matrix: real eigenvalues
    strain = np.max(np.abs(0.5 * (ev - 1.0)), axis=1)
    ws, wb, _, beta = energy_parts(model, tg, X)
    b = np.stack([np.stack([beta[:, 0], beta[:, 1]], -1), np.stack([beta[:, 1], beta[:, 2]], -1)], -2)
    da = st.det
    H = 0.5 * np.einsum("tij,tji->t", np.linalg.inv(a), b)
    K = (b[:, 0, 0] * b[:, 1, 1] - b[:, 0, 1] ** 2) / da
    return {
        "director": d3,
        "director_angle": model.psi.copy(),
        "strain": strain,
        "mean_curvature": H,
        "gaussian_curvature": K,
        "stretch_energy": ws,
        "bend_energy": wb,
    }
