"""Frictionless contact and external loads for the shell solve: self-contact, obstacles, gravity, forces.

Self-contact is a penalty between each vertex and the triangles that are near it in space but far from
it on the sheet: with d the distance from the vertex to the triangle and d_c the contact distance (the
sheet thickness: two mid-surfaces touch when their faces do),

    E = sum over (vertex p, triangle T) with d < d_c of  A_p (k / 2) (d_c - d)^2,

A_p the vertex's reference area (a pressure stiffness k, so the energy does not depend on the mesh).
The pairs within d_c come from a compiled pass over a uniform grid of the vertices (numba): each
triangle tests the vertices in the cells its box widened by d_c covers, skips its neighbours and
computes the exact distance, so the cost stays near-linear in the mesh and only touching pairs leave
the kernel. Pairs closer than `exclusion` on the reference (flat) sheet are neighbours, never contacts.

The derivatives are exact: d^2 = min over the closest point's free parameters theta (two in the face,
one on an edge, none at a vertex) of |p - sum_i w_i(theta) x_i|^2, so by the envelope theorem its
gradient is taken at fixed theta and its Hessian is the Schur complement
f_yy - f_y,theta f_theta,theta^-1 f_theta,y (the closest point moves with the triangle).

Obstacles (planes, spheres) act on vertices with the same penalty at distance d_c / 2 (one face of
the sheet). Gravity and point forces are linear potentials -f . x on the nodes.

Friction with a sphere (`Friction`) is lagged and smoothed Coulomb, as in incremental potential contact:
the normal forces and tangent planes are taken from the state before a load increment and held fixed in
its solve, and a node's tangential slip y relative to the sphere costs mu lam f0(y), whose force
mu lam f1(y) rises smoothly from 0 to the sliding force mu lam over a slip eps (static below).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from fabkit.parameters import ParameterError

# ----------------------------------------------------------------------------- closest points
DEGENERATE = 1e-10  # sin^2 of the smallest angle below which a triangle counts as a segment


def _edge_param(p, a, b):
    ab = b - a
    ll = np.einsum("ij,ij->i", ab, ab)
    num = np.einsum("ij,ij->i", p - a, ab)
    # a zero-length edge is its end point (s = 0): no division by a vanishing length
    s = np.divide(num, ll, out=np.zeros_like(num), where=ll > 0)
    return np.clip(s, 0.0, 1.0)


def closest_weights(p, x0, x1, x2):
    """Closest point of each triangle (x0, x1, x2) to p (all (n, 3)): barycentric weights w (n, 3) and
    the derivative directions of w in its free parameters, c (n, 2, 3) (zero rows where not free)."""
    n = len(p)
    e1, e2, r = x1 - x0, x2 - x0, p - x0
    g11, g12, g22 = (np.einsum("ij,ij->i", a, b) for a, b in ((e1, e1), (e1, e2), (e2, e2)))
    r1, r2 = np.einsum("ij,ij->i", r, e1), np.einsum("ij,ij->i", r, e2)
    det = g11 * g22 - g12**2
    # a degenerate (collinear or collapsed) triangle has no interior: its closest point is on an edge.
    # The test is relative, so the face solve below divides only by a well-sized determinant.
    flat = ~(det > DEGENERATE * g11 * g22)
    det = np.where(flat, 1.0, det)
    u = np.where(flat, -1.0, (g22 * r1 - g12 * r2) / det)
    v = np.where(flat, -1.0, (g11 * r2 - g12 * r1) / det)
    inside = (u > 0) & (v > 0) & (u + v < 1)
    w = np.stack([1 - u - v, u, v], axis=1)
    c = np.zeros((n, 2, 3))
    c[:, 0] = (-1.0, 1.0, 0.0)
    c[:, 1] = (-1.0, 0.0, 1.0)
    out = ~inside
    if np.any(out):
        xs = (x0[out], x1[out], x2[out])
        best = np.full(out.sum(), np.inf)
        wo, co = np.zeros((out.sum(), 3)), np.zeros((out.sum(), 2, 3))
        for i, j in ((0, 1), (1, 2), (2, 0)):
            s = _edge_param(p[out], xs[i], xs[j])
            q = xs[i] + s[:, None] * (xs[j] - xs[i])
            d2 = np.einsum("ij,ij->i", p[out] - q, p[out] - q)
            take = d2 < best
            best[take] = d2[take]
            wk = np.zeros((take.sum(), 3))
            wk[:, i], wk[:, j] = 1 - s[take], s[take]
            wo[take] = wk
            ck = np.zeros((take.sum(), 2, 3))
            free = (s[take] > 0) & (s[take] < 1)
            ck[free, 0, i], ck[free, 0, j] = -1.0, 1.0
            co[take] = ck
        w[out], c[out] = wo, co
    return w, c


def distance_derivatives(p, x0, x1, x2, hessian: bool = True):
    """Squared distance f from p to each triangle, its gradient (n, 12) and exact Hessian (n, 12, 12)
    in y = (p, x0, x1, x2) (None unless hessian)."""
    w, c = closest_weights(p, x0, x1, x2)
    X = np.stack([x0, x1, x2], axis=1)  # (n, 3, 3)
    r = p - np.einsum("ni,nij->nj", w, X)
    t = np.einsum("nai,nij->naj", c, X)  # (n, 2, 3) tangents of the free parameters
    b = np.concatenate([np.ones((len(p), 1)), -w], axis=1)  # (n, 4)
    gam = np.concatenate([np.zeros((len(p), 2, 1)), -c], axis=2)  # (n, 2, 4)
    f = np.einsum("ni,ni->n", r, r)
    fy = 2 * (b[:, :, None] * r[:, None, :]).reshape(-1, 12)
    if not hessian:
        return f, fy, None
    I3 = np.eye(3)
    fyy = 2 * np.einsum("na,nb,ij->naibj", b, b, I3).reshape(-1, 12, 12)
    fyt = 2 * (-b[:, None, :, None] * t[:, :, None, :] + gam[:, :, :, None] * r[:, None, None, :])
    fyt = fyt.reshape(-1, 2, 12)
    free = np.any(c != 0, axis=2)  # (n, 2)
    G = 2 * np.einsum("naj,nbj->nab", t, t)
    G = np.where(free[:, :, None] & free[:, None, :], G, 0.0) + np.eye(2) * (~free)[:, :, None]
    fyt = fyt * free[:, :, None]
    H = fyy - np.einsum("nay,nab,nbz->nyz", fyt, np.linalg.inv(G), fyt)
    return f, fy, H


@njit(cache=True)
def _segment_distance2(p0, p1, p2, x0, x1, x2, y0, y1, y2):
    """Squared distance from p to the segment x y (a collapsed one is its end point x)."""
    d0, d1, d2, r0, r1, r2 = y0 - x0, y1 - x1, y2 - x2, p0 - x0, p1 - x1, p2 - x2
    ll = d0 * d0 + d1 * d1 + d2 * d2
    s = min(max((r0 * d0 + r1 * d1 + r2 * d2) / ll, 0.0), 1.0) if ll > 0 else 0.0
    q0, q1, q2 = r0 - s * d0, r1 - s * d1, r2 - s * d2
    return q0 * q0 + q1 * q1 + q2 * q2


@njit(cache=True)
def _distance2(X, v, a, b, c):
    """Squared distance from vertex v to triangle (a, b, c) of X by the same cases as `closest_weights`
    (scalar arithmetic: no temporary arrays in the innermost loop)."""
    p0, p1, p2 = X[v, 0], X[v, 1], X[v, 2]
    a0, a1, a2 = X[a, 0], X[a, 1], X[a, 2]
    b0, b1, b2 = X[b, 0], X[b, 1], X[b, 2]
    c0, c1, c2 = X[c, 0], X[c, 1], X[c, 2]
    e0, e1, e2, f0, f1, f2 = b0 - a0, b1 - a1, b2 - a2, c0 - a0, c1 - a1, c2 - a2
    r0, r1, r2 = p0 - a0, p1 - a1, p2 - a2
    g11, g12, g22 = e0 * e0 + e1 * e1 + e2 * e2, e0 * f0 + e1 * f1 + e2 * f2, f0 * f0 + f1 * f1 + f2 * f2
    s1, s2 = r0 * e0 + r1 * e1 + r2 * e2, r0 * f0 + r1 * f1 + r2 * f2
    det = g11 * g22 - g12 * g12
    if det > DEGENERATE * g11 * g22:
        u, w = (g22 * s1 - g12 * s2) / det, (g11 * s2 - g12 * s1) / det
        if u > 0 and w > 0 and u + w < 1:
            q0, q1, q2 = r0 - u * e0 - w * f0, r1 - u * e1 - w * f1, r2 - u * e2 - w * f2
            return q0 * q0 + q1 * q1 + q2 * q2
    return min(
        _segment_distance2(p0, p1, p2, a0, a1, a2, b0, b1, b2),
        _segment_distance2(p0, p1, p2, b0, b1, b2, c0, c1, c2),
        _segment_distance2(p0, p1, p2, c0, c1, c2, a0, a1, a2),
    )


@njit(cache=True)
def _bisect(a, lo, hi, x):
    """The first index in the sorted a[lo:hi] whose value is not below x (hi if none)."""
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _widened_boxes(X, tri, reach):
    """Each triangle's bounding box widened by reach, (T, 3) low and high corners, and its largest side."""
    T = len(tri)
    bl, bh, size = np.empty((T, 3)), np.empty((T, 3)), np.zeros(T)
    for t in range(T):
        for k in range(3):
            a, b, c = X[tri[t, 0], k], X[tri[t, 1], k], X[tri[t, 2], k]
            bl[t, k], bh[t, k] = min(a, b, c) - reach, max(a, b, c) + reach
            size[t] = max(size[t], bh[t, k] - bl[t, k])
    return bl, bh, size


@njit(cache=True)
def _cell_keys(X, lo, cell, dims):
    key = np.empty(len(X), np.int64)
    for v in range(len(X)):
        i, j, m = int((X[v, 0] - lo[0]) / cell), int((X[v, 1] - lo[1]) / cell), int((X[v, 2] - lo[2]) / cell)
        key[v] = (i * dims[1] + j) * dims[2] + m
    return key


@njit(cache=True)
def _cell_range(a, b, lo, cell, dim):
    return max(int((a - lo) / cell), 0), min(int((b - lo) / cell), dim - 1)


@njit(cache=True)
def _listed(ref, ref_centre, sure, excl_start, excl_tri, v, t):
    """Whether triangle t is listed for vertex v (excl_tri[excl_start[v]:excl_start[v + 1]], sorted). A
    vertex within `sure` of the triangle's centroid on the reference sheet is listed: tested first, as the
    list is read from memory at random."""
    dx, dy = ref[v, 0] - ref_centre[t, 0], ref[v, 1] - ref_centre[t, 1]
    if dx * dx + dy * dy <= sure * sure:
        return True
    x = _bisect(excl_tri, excl_start[v], excl_start[v + 1], t)
    return x < excl_start[v + 1] and excl_tri[x] == t


@njit(cache=True)
def _near_pairs(X, tri, reach, ref, ref_centre, sure, excl_start, excl_tri):
    """(vertices, triangles) with the vertex within `reach` of the triangle and not listed for it (see
    `_listed`; a triangle's corners must be), in triangle order. X must be finite."""
    bl, bh, size = _widened_boxes(X, tri, reach)
    lo, hi = np.empty(3), np.empty(3)
    for k in range(3):
        lo[k], hi[k] = X[:, k].min(), X[:, k].max()
    # a typical widened box spans two to three cells per axis; at most 2^20 cells per axis
    cell = max(0.5 * np.median(size), (hi - lo).max() / 2**20)
    dims = ((hi - lo) / cell).astype(np.int64) + 1
    key = _cell_keys(X, lo, cell, dims)
    order = np.argsort(key)
    keys, Xs = key[order], X[order]  # the vertices in cell order: the scan reads memory in sequence
    vs, ts = np.empty(1024, np.int64), np.empty(1024, np.int64)
    n, reach2 = 0, reach * reach
    for t in range(len(tri)):
        i0, i1 = _cell_range(bl[t, 0], bh[t, 0], lo[0], cell, dims[0])
        j0, j1 = _cell_range(bl[t, 1], bh[t, 1], lo[1], cell, dims[1])
        m0, m1 = _cell_range(bl[t, 2], bh[t, 2], lo[2], cell, dims[2])
        # a triangle spanning more columns of cells than there are vertices (one stretched far at a
        # trial point) tests every vertex instead
        whole = (i1 - i0 + 1) * (j1 - j0 + 1) > len(keys)
        for i in range(i0, i0 + 1 if whole else i1 + 1):
            for j in range(j0, j0 + 1 if whole else j1 + 1):
                first = (i * dims[1] + j) * dims[2]
                q = 0 if whole else _bisect(keys, 0, len(keys), first + m0)
                end = len(keys) if whole else _bisect(keys, q, len(keys), first + m1 + 1)
                while q < end:
                    inside = (
                        (Xs[q, 0] >= bl[t, 0])
                        & (Xs[q, 0] <= bh[t, 0])
                        & (Xs[q, 1] >= bl[t, 1])
                        & (Xs[q, 1] <= bh[t, 1])
                        & (Xs[q, 2] >= bl[t, 2])
                        & (Xs[q, 2] <= bh[t, 2])
                    )
                    v = order[q]
                    q += 1
                    if not inside or _listed(ref, ref_centre, sure, excl_start, excl_tri, v, t):
                        continue
                    if _distance2(X, v, tri[t, 0], tri[t, 1], tri[t, 2]) < reach2:
                        if n == len(vs):
                            vs, ts = np.concatenate((vs, vs)), np.concatenate((ts, ts))
                        vs[n], ts[n] = v, t
                        n += 1
    return vs[:n], ts[:n]


# ----------------------------------------------------------------------------- penalty of a distance
def _penalty(f, dc, k):
    """phi(d) = (k/2)(dc - d)^2 for d = sqrt(f) < dc, and its derivatives in f."""
    d = np.sqrt(np.maximum(f, 1e-300))
    gap = np.maximum(dc - d, 0.0)
    e = 0.5 * k * gap**2
    d1 = -k * gap / (2 * d)
    # the curvature in f grows as d^-3 at a vertex sunk onto the triangle: bounded below 1 % of dc
    # (energy and gradient stay exact; only so deep a penetration sees a softer Hessian)
    d2 = k * dc / (4 * np.maximum(d, 1e-2 * dc) ** 3) * (gap > 0)
    return e, d1, d2


@dataclass
class Sphere:
    centre: np.ndarray  # (3,)
    radius: float


@dataclass
class Plane:
    point: np.ndarray  # (3,)
    normal: np.ndarray  # (3,) unit, pointing to the side the sheet is on


@dataclass
class Friction:
    """Lagged smoothed Coulomb friction between the sheet and one sphere: the nodes touching it at the
    lag, their normal forces lam (N), tangent projectors P = I - n n and positions relative to the centre
    there (rel), held fixed in a solve. Slip u = P ((x - c) - rel) costs mu lam f0(|u|): f0(y) = y^2 / eps -
    y^3 / (3 eps^2) below eps, y - eps / 3 above, so f1 = f0' = 2 y / eps - y^2 / eps^2 rises to 1 (C^1)."""

    sphere: Sphere
    mu: float
    eps: float
    nodes: np.ndarray
    lam: np.ndarray
    P: np.ndarray  # (n, 3, 3)
    rel: np.ndarray  # (n, 3)

    def terms(self, X):
        """(nodes, energy (n,), gradient (n, 3), Hessian (n, 3, 3)) at X; the Hessian is positive
        semi-definite (f0 is convex)."""
        u = np.einsum("nij,nj->ni", self.P, X[self.nodes] - self.sphere.centre - self.rel)
        y = np.linalg.norm(u, axis=1)
        e, yy = self.eps, np.maximum(y, 1e-300)
        slow = y < e
        f0 = np.where(slow, y**2 / e - y**3 / (3 * e**2), y - e / 3)
        s = np.where(slow, 2 / e - y / e**2, 1 / yy)  # f1(y) / y
        ds = np.where(slow, -1 / e**2, -1 / yy**2)  # d(f1 / y) / dy
        c = self.mu * self.lam
        uu = u[:, :, None] * u[:, None, :] / yy[:, None, None]
        H = c[:, None, None] * (s[:, None, None] * self.P + ds[:, None, None] * uu)
        return self.nodes, c * f0, (c * s)[:, None] * u, H


def lag_friction(contact, X, sphere: Sphere, mu: float, eps: float) -> Friction:
    """Friction with `sphere` (one of contact's obstacles) lagged at the state X: its contact nodes, their
    normal forces and tangent planes there."""
    nodes, _, g, _ = contact.obstacle_terms(X, sphere)
    r = X[nodes] - sphere.centre
    n = r / np.linalg.norm(r, axis=1, keepdims=True)
    P = np.eye(3) - n[:, :, None] * n[:, None, :]
    return Friction(sphere, float(mu), float(eps), nodes, np.linalg.norm(g, axis=1), P, r)


@dataclass
class ContactReport:
    pairs: np.ndarray  # (P, 2) vertex, triangle in contact (d < dc)
    gaps: np.ndarray  # (P,) distances
    forces: np.ndarray  # (N, 3) contact forces on the nodes (self and obstacles)


class Contact:
    """Self-contact and obstacle penalty on one mesh: energy, gradient and Hessian triplets at X."""

    def __init__(
        self, points, tri, dc: float, k: float, *, exclusion: float, self_contact: bool = True, obstacles=()
    ):
        if not dc > 0:
            raise ParameterError("contact_distance", f"got {dc!r}; must be > 0")
        self.tri = np.asarray(tri, np.int64)
        self.n = len(points)
        pts = np.asarray(points, float)
        self.node_area = node_areas(pts, self.tri)
        self.ref = pts
        self.ref_centre = pts[self.tri].mean(axis=1)
        self.dc, self.k, self.exclusion = float(dc), float(k), float(exclusion)
        self.self_contact = self_contact
        self.obstacles = list(obstacles)
        self._excluded = None
        self._recent = []  # (positions, vertices, triangles) of the last two candidate searches
        self.friction = None  # Friction with a sphere (set by a load ramp), or None

    def _pairs(self, X):
        """`_candidates(X)`. The Newton solver asks at the same positions twice in a row (energy then
        gradient at a trial point, gradient then Hessian at an iterate): the last two answers are kept."""
        for Xk, v, t in self._recent:
            if np.array_equal(X, Xk):
                return v, t
        v, t = self._candidates(X)
        self._recent = [(X.copy(), v, t), *self._recent[:1]]
        return v, t

    def _candidates(self, X):
        """(vertex, triangle) pairs closer than dc in space (with a relative margin of 1e-9, so the
        closest-point test of `_self_terms` decides) and not neighbours on the reference sheet (see
        `_neighbours`), sorted by vertex then triangle."""
        if self._excluded is None:
            self._excluded = self._neighbours()
        if not np.all(np.isfinite(X)):  # a diverged trial point: its energy is not finite either
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        T = len(self.tri)
        v, t = _near_pairs(
            np.ascontiguousarray(X, float), self.tri, self.dc * (1 + 1e-9), self.ref, self.ref_centre,
            self.exclusion * (1 - 1e-9), *self._excluded,
        )  # fmt: skip
        key = np.sort(v * T + t)
        return key // T, key % T

    def _neighbours(self):
        """The vertex-triangle pairs within `exclusion` on the reference sheet (incident triangles
        included), computed once: per vertex v, its triangles tri_ids[start[v]:start[v + 1]], sorted."""
        from scipy.spatial import cKDTree

        R = self.ref[self.tri]
        cen = R.mean(axis=1)
        rad = np.max(np.linalg.norm(R - cen[:, None], axis=2), axis=1)
        near = cKDTree(self.ref).sparse_distance_matrix(
            cKDTree(cen), self.exclusion + float(rad.max()), output_type="ndarray"
        )
        v, t = near["i"].astype(np.int64), near["j"].astype(np.int64)
        close = self.reference_distance(v, t) <= self.exclusion
        key = np.unique(v[close] * len(self.tri) + t[close])
        start = np.searchsorted(key // len(self.tri), np.arange(self.n + 1))
        return start, key % len(self.tri)

    def reference_distance(self, v, t) -> np.ndarray:
        """Distance on the flat reference sheet from vertices v to triangles t."""
        R = np.column_stack([self.ref, np.zeros(len(self.ref))])
        tr = self.tri[t]
        w, _ = closest_weights(R[v], R[tr[:, 0]], R[tr[:, 1]], R[tr[:, 2]])
        return np.linalg.norm(R[v] - np.einsum("ni,nij->nj", w, R[tr]), axis=1)

    def _self_terms(self, X, hessian: bool = True):
        if not self.self_contact:
            return None
        v, t = self._pairs(X)
        if len(v) == 0:
            return None
        tr = self.tri[t]
        w, _ = closest_weights(X[v], X[tr[:, 0]], X[tr[:, 1]], X[tr[:, 2]])
        gap = X[v] - np.einsum("ni,nij->nj", w, X[tr])
        close = np.einsum("ij,ij->i", gap, gap) < self.dc**2
        if not np.any(close):
            return None
        v, t, tr = v[close], t[close], tr[close]
        f, fy, Hf = distance_derivatives(X[v], X[tr[:, 0]], X[tr[:, 1]], X[tr[:, 2]], hessian)
        e, d1, d2 = _penalty(f, self.dc, self.k * self.node_area[v])
        act = e > 0
        if not np.any(act):
            return None
        nodes = np.concatenate([v[:, None], tr], axis=1)[act]
        Hf = Hf[act] if Hf is not None else None
        return nodes, f[act], e[act], d1[act], d2[act], fy[act], Hf, t[act]

    def obstacle_terms(self, X, obstacle):
        """(nodes, energy, gradient, Hessian) of the penalty of `obstacle`, one of self.obstacles, at X."""
        k = next(i for i, o in enumerate(self.obstacles) if o is obstacle)
        return self._obstacle_terms(X)[k]

    def _obstacle_terms(self, X):
        """Per vertex and obstacle: (nodes, energy, gradient (n, 3), Hessian (n, 3, 3)) of the penalty."""
        out = []
        for ob in self.obstacles:
            if isinstance(ob, Plane):
                d = (X - ob.point) @ ob.normal
                gap = np.maximum(0.5 * self.dc - d, 0.0)
                k = self.k * self.node_area
                act = np.flatnonzero(gap > 0)
                e = 0.5 * k[act] * gap[act] ** 2
                g = -(k[act] * gap[act])[:, None] * ob.normal
                H = k[act][:, None, None] * np.outer(ob.normal, ob.normal)
                out.append((act, e, g, H))
            else:
                r = X - ob.centre
                f = np.einsum("ij,ij->i", r, r)
                e, d1, d2 = _penalty(f, ob.radius + 0.5 * self.dc, self.k * self.node_area)
                act = np.flatnonzero(e > 0)
                r, d1, d2 = r[act], d1[act], d2[act]
                g = 2 * d1[:, None] * r
                H = 4 * d2[:, None, None] * r[:, :, None] * r[:, None, :] + 2 * d1[:, None, None] * np.eye(3)
                out.append((act, e[act], g, H))
        return out

    def _terms(self, X):
        """Per-node terms of the obstacles and of friction: (nodes, energy, gradient, Hessian) each."""
        out = self._obstacle_terms(X)
        return out + [self.friction.terms(X)] if self.friction is not None else out

    def energy(self, X) -> float:
        total = 0.0
        s = self._self_terms(X, hessian=False)
        if s is not None:
            total += float(s[2].sum())
        for _, e, _, _ in self._terms(X):
            total += float(e.sum())
        return total

    def gradient(self, X):
        """Energy and gradient (N, 3)."""
        grad = np.zeros((self.n, 3))
        total = 0.0
        s = self._self_terms(X, hessian=False)
        if s is not None:
            nodes, f, e, d1, d2, fy, _, _ = s
            total += float(e.sum())
            np.add.at(grad, nodes.ravel(), (d1[:, None] * fy).reshape(-1, 3))
        for act, e, g, _ in self._terms(X):
            total += float(e.sum())
            np.add.at(grad, act, g)
        return total, grad

    def derivatives(self, X, exact: bool = True):
        """Energy, gradient (N, 3) and the Hessian as COO triplets (rows, cols, values) over dofs."""
        grad = np.zeros((self.n, 3))
        rows, cols, vals, total = [], [], [], 0.0
        s = self._self_terms(X)
        if s is not None:
            nodes, f, e, d1, d2, fy, Hf, _ = s
            total += float(e.sum())
            np.add.at(grad, nodes.ravel(), (d1[:, None] * fy).reshape(-1, 3))
            # exact: phi'' f_y f_y^T + phi' H_f; convex: the first term alone (phi' < 0)
            H = d2[:, None, None] * fy[:, :, None] * fy[:, None, :]
            if exact:
                H = H + d1[:, None, None] * Hf
            _triplets(nodes, H, rows, cols, vals)
        for act, e, g, H in self._terms(X):
            total += float(e.sum())
            np.add.at(grad, act, g)
            _triplets(act[:, None], H, rows, cols, vals)
        if not rows:
            return total, grad, None
        return total, grad, (np.concatenate(rows), np.concatenate(cols), np.concatenate(vals))

    def penetration(self, X) -> float:
        """Deepest penetration of the contact distance, as a fraction of it (0 when nothing touches)."""
        s = self._self_terms(X, hessian=False)
        deep = 0.0 if s is None else float(1 - np.sqrt(s[1].min()) / self.dc)
        for act, e, _, _ in self._obstacle_terms(X):
            if len(act):
                k = self.k * self.node_area[act]
                deep = max(deep, float(np.max(np.sqrt(2 * e / k)) / (0.5 * self.dc)))
        return deep

    def report(self, X) -> ContactReport:
        s = self._self_terms(X, hessian=False)
        _, grad = self.gradient(X)
        if s is None:
            return ContactReport(np.zeros((0, 2), np.int64), np.zeros(0), -grad)
        nodes, f, *_, t = s
        return ContactReport(np.column_stack([nodes[:, 0], t]), np.sqrt(f), -grad)


def _triplets(nodes, H, rows, cols, vals):
    if len(nodes) == 0:
        return
    dof = (3 * nodes[:, :, None] + np.arange(3)).reshape(len(nodes), -1)
    m = dof.shape[1]
    rows.append(np.repeat(dof, m, axis=1).ravel())
    cols.append(np.tile(dof, (1, m)).ravel())
    vals.append(H.reshape(-1))


def gravity_forces(points, tri, thickness: float, density: float, g=(0.0, 0.0, -9.81)) -> np.ndarray:
    """Lumped nodal weights (N, 3) in N of a sheet of density rho (g/cm^3 = 1e-6 kg/mm^3) and thickness t
    (mm): 1e-6 rho t A_node g, g in m/s^2."""
    return (1e-6 * density * thickness * node_areas(points, tri))[:, None] * np.asarray(g, float)


def node_areas(points, tri) -> np.ndarray:
    """Reference area lumped on the nodes (a third of each triangle's), (N,)."""
    pts = np.asarray(points, float)
    p = pts[np.asarray(tri, np.int64)]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    a = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return np.bincount(np.ravel(tri), np.repeat(a / 3, 3), minlength=len(pts))


class External:
    """Everything besides the shell energy, as the Newton solver sees it: contact, nodal forces, pins."""

    def __init__(self, n_nodes: int, contact: Contact | None = None, forces=None, pinned=None):
        self.contact = contact
        self.forces = None if forces is None else np.asarray(forces, float)
        self.pinned = None if pinned is None or not np.any(pinned) else np.asarray(pinned, bool)
        self.n = n_nodes

    def energy(self, X) -> float:
        E = self.contact.energy(X) if self.contact is not None else 0.0
        return E - float(np.sum(self.forces * X)) if self.forces is not None else E

    def gradient(self, X):
        E, g = self.contact.gradient(X) if self.contact is not None else (0.0, np.zeros((self.n, 3)))
        if self.forces is not None:
            E, g = E - float(np.sum(self.forces * X)), g - self.forces
        return E, g

    def free(self, g):
        """The gradient with the pinned nodes' rows zeroed (they do not move)."""
        if self.pinned is not None:
            g = g.copy()
            g[self.pinned] = 0.0
        return g

    def hessian(self, X, H, exact: bool, scale: float):
        import scipy.sparse as sp

        if self.contact is not None:
            _, _, trip = self.contact.derivatives(X, exact)
            if trip is not None:
                H = H + sp.csr_matrix((trip[2], (trip[0], trip[1])), shape=H.shape)
        if self.pinned is not None:
            free = np.repeat(~self.pinned, 3).astype(float)
            D = sp.diags(free)
            H = (D @ H @ D + sp.diags(scale * (1 - free))).tocsr()
        return H
