"""Deterministic triangulation of a shapely domain, graded towards interfaces and free edges.

Method (own, DistMesh-like): a size field h(p) = min(h, h_i + g d_interface, h_e + g d_edge);
fixed nodes on the boundary rings and on the interface polylines at the local spacing h(p);
interior nodes from a hexagonal lattice at the finest spacing, thinned with a *seeded* generator
to density ~ 1/h(p)^2, then relaxed by a fixed number of spring iterations over Delaunay
triangulations (scipy.spatial.Delaunay). Interior nodes never cross the boundary (moves that leave
the domain are undone), and triangles whose centroid or edge midpoints lie outside are dropped,
so concave corners are handled. Interface nodes are fixed, so the interfaces end up as mesh edges
(checked: `Mesh.interface_edges_conform`). Same input -> same mesh, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fabkit.parameters import ParameterError


@dataclass
class Mesh:
    """Reference (flat) triangulation, mm.

    points     -- (N, 2) reference node positions
    triangles  -- (T, 3) node indices, counter-clockwise
    interfaces -- per interface polyline, the ordered node indices lying on it
    boundary   -- boolean (N,) mask of nodes on the domain boundary
    """

    points: np.ndarray
    triangles: np.ndarray
    interfaces: list = field(default_factory=list)
    boundary: np.ndarray | None = None

    @property
    def areas(self) -> np.ndarray:
        p = self.points[self.triangles]
        e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])

    def edges(self) -> np.ndarray:
        e = np.sort(self.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        return np.unique(e, axis=0)

    def interface_edges_conform(self) -> float:
        """Fraction of consecutive interface node pairs that are mesh edges (1.0 = conforming)."""
        ed = {tuple(e) for e in self.edges().tolist()}
        pairs = [tuple(sorted(p)) for idx in self.interfaces for p in zip(idx[:-1], idx[1:])]
        return 1.0 if not pairs else sum(p in ed for p in pairs) / len(pairs)


# ---------------------------------------------------------------------------------------------
def _seg_dist(pts: np.ndarray, segs: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """Distance from each point (n, 2) to the nearest of segments (m, 2, 2); vectorised in chunks."""
    if len(segs) == 0:
        return np.full(len(pts), np.inf)
    a, b = segs[:, 0], segs[:, 1]
    ab = b - a
    ll = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    out = np.empty(len(pts))
    for s in range(0, len(pts), chunk):
        p = pts[s : s + chunk, None, :]
        t = np.clip(np.einsum("nmj,mj->nm", p - a, ab) / ll, 0.0, 1.0)
        d = p - (a + t[..., None] * ab)
        out[s : s + chunk] = np.sqrt(np.min(np.einsum("nmj,nmj->nm", d, d), axis=1))
    return out


def _rings(domain) -> list[np.ndarray]:
    polys = list(domain.geoms) if domain.geom_type == "MultiPolygon" else [domain]
    out = []
    for p in polys:
        for ring in [p.exterior, *p.interiors]:
            c = np.asarray(ring.coords, float)[:-1]
            out.append(c)
    return out


def _segments(polylines, closed: bool) -> np.ndarray:
    segs = []
    for c in polylines:
        c = np.asarray(c, float)
        nxt = np.roll(c, -1, axis=0) if closed else c[1:]
        cur = c if closed else c[:-1]
        segs.append(np.stack([cur, nxt], axis=1))
    return np.concatenate(segs) if segs else np.zeros((0, 2, 2))


def _sample_polyline(
    c: np.ndarray, hfun, closed: bool, corner_deg: float = 20.0, span: float = 0.0
) -> np.ndarray:
    """Points along a polyline at local spacing hfun, keeping sharp corners (turn > corner_deg
    between the directions to the points `span` before and after along the curve)."""
    c = np.asarray(c, float)
    if closed:
        c = np.vstack([c, c[:1]])
    d = np.diff(c, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    keep = seg > 1e-12
    c = np.vstack([c[:1], c[1:][keep]])
    # corners split the polyline into smooth pieces sampled separately
    corner = np.zeros(len(c), bool)
    corner[0] = corner[-1] = True
    turn = _turns(c[:-1] if closed else c, closed, span)
    if closed:
        corner[:-1] = turn > np.radians(corner_deg)
        corner[-1] = corner[0]
        if not corner.any():
            corner[0] = corner[-1] = True
        else:  # start the closed loop at a corner
            k = int(np.argmax(corner[:-1]))
            c = np.vstack([c[k:-1], c[: k + 1]])
            corner = np.concatenate([corner[k:-1], corner[: k + 1]])
    out = []
    idx = np.flatnonzero(corner)
    for i0, i1 in zip(idx[:-1], idx[1:]):
        piece = c[i0 : i1 + 1]
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(piece, axis=0).T))])
        # march: spacing from the size field, then evenly rescaled to end on the corner
        fine = np.linspace(0, s[-1], max(int(s[-1] / (0.05 * hfun(piece).min() + 1e-300)) + 2, 3))
        fp = np.column_stack([np.interp(fine, s, piece[:, 0]), np.interp(fine, s, piece[:, 1])])
        dens = np.concatenate([[0.0], np.cumsum(np.diff(fine) / hfun(0.5 * (fp[1:] + fp[:-1])))])
        n = max(int(np.round(dens[-1])), 1)
        si = np.interp(np.linspace(0, dens[-1], n + 1), dens, fine)
        out.append(np.column_stack([np.interp(si, s, piece[:, 0]), np.interp(si, s, piece[:, 1])])[:-1])
    pts = np.concatenate(out)
    if not closed:
        pts = np.vstack([pts, c[-1:]])
    return pts


def _check_size(domain, size: float) -> None:
    if not size > 0 or not np.isfinite(size):
        raise ParameterError("size", f"got {size!r}; allowed > 0")
    if domain is None or domain.is_empty or domain.area <= 0:
        raise ParameterError("domain", "the director domain is empty")
    if (domain.area / size**2) > 2.0e6:
        raise ParameterError("size", f"got {size!r}; too fine for a domain of {domain.area:.4g} mm^2")


class _SizeField:
    """h(p) = min(size, h_i + grading d_interface, h_e + grading d_edge), distances from dense samples
    of the curves (error <= h0 / 16)."""

    def __init__(self, bsegs, isegs, size, h_i, h_e, h0, grading):
        from scipy.spatial import cKDTree

        self.size, self.h_i, self.h_e, self.grading = size, h_i, h_e, grading
        self.btree = cKDTree(_densify(bsegs, h0 / 8))
        self.itree = cKDTree(_densify(isegs, h0 / 8)) if len(isegs) else None

    def dist_b(self, p, bound=np.inf):
        """Distance to the boundary; +inf where it is at least `bound` (a bounded query is cheap)."""
        return self.btree.query(p, distance_upper_bound=bound)[0]

    def dist_i(self, p, bound=np.inf):
        if self.itree is None:
            return np.full(len(p), np.inf)
        return self.itree.query(p, distance_upper_bound=bound)[0]

    def __call__(self, p):
        return self.sized(p)[0]

    def sized(self, p, near: float = 0.0):
        """h(p) and the distances to the boundary and the interfaces, exact below max(near, the
        distance at which h reaches `size`) and +inf beyond (where h = size either way)."""
        p = np.atleast_2d(p)
        h = np.full(len(p), self.size)
        g = max(self.grading, 1e-300)
        db = self.dist_b(p, 1.01 * max(near, (self.size - self.h_e) / g) + 1e-12)
        di = self.dist_i(p, 1.01 * max(near, (self.size - self.h_i) / g) + 1e-12)
        if self.itree is not None:
            h = np.minimum(h, self.h_i + self.grading * di)
        return np.minimum(h, self.h_e + self.grading * db), db, di


def _fixed_nodes(rings, iface, hfun, h0: float) -> np.ndarray:
    """Nodes on the sharp boundary corners (they win every merge), the interfaces, then the boundary
    rings, at the local spacing, with near-duplicates dropped (interface ends on the boundary)."""
    ipts = [_sample_polyline(c, hfun, closed=False) for c in iface]
    bpts = [_sample_polyline(c, hfun, closed=True, span=0.25 * h0) for c in rings]
    corners = [_corners(c, 0.25 * h0) for c in rings]
    fixed = np.concatenate(corners + ipts + bpts) if ipts or bpts else np.zeros((0, 2))
    keep = np.ones(len(fixed), bool)
    hf = hfun(fixed)
    for i in range(len(fixed)):
        if keep[i]:
            d = np.hypot(*(fixed[i + 1 :] - fixed[i]).T)
            keep[i + 1 :] &= ~(d < 0.4 * np.minimum(hf[i], hf[i + 1 :]))
    return fixed[keep]


def _meshed_outline(src, rings, fixed, size: float):
    """The polygon of the surviving boundary nodes, in order along each ring: boundary edges are then
    exactly its sides."""
    outline = []
    for c in rings:
        on = np.flatnonzero(_seg_dist(fixed, _segments([c], True)) < 1e-9 * max(size, 1.0))
        closed = np.vstack([c, c[:1]])
        outline.append(fixed[on[np.argsort(_arclength_param(fixed[on], closed), kind="stable")]])
    return _polygon(src, outline)


def _interior_candidates(domain, bounds, h0: float, hfun: _SizeField) -> np.ndarray:
    """Hex lattice at the finest spacing, thinned with a seeded generator to density ~ 1/h(p)^2, kept
    away from the fixed curves."""
    import shapely

    minx, miny, maxx, maxy = bounds
    ys = np.arange(miny + 0.5 * h0, maxy, h0 * np.sqrt(3) / 2)
    xs = np.arange(minx + 0.25 * h0, maxx, h0)
    gx, gy = np.meshgrid(xs, ys)
    gx = gx + 0.5 * h0 * (np.arange(len(ys))[:, None] % 2)
    cand = np.column_stack([gx.ravel(), gy.ravel()])
    cand = cand[shapely.contains_xy(domain, cand[:, 0], cand[:, 1])]
    hc = hfun(cand)
    rng = np.random.default_rng(12345)
    cand = cand[rng.random(len(cand)) < (h0 / hc) ** 2]
    hc, db, di = hfun.sized(cand, 0.6 * hfun.size)
    return cand[np.minimum(db, di) > 0.6 * hc]


def _keep_tris(domain, p, tri, size: float):
    """Triangles whose centroid and edge midpoints lie inside the domain, not degenerate."""
    import shapely

    c = p[tri].mean(axis=1)
    ok = shapely.contains_xy(domain, c[:, 0], c[:, 1])
    for a, b in ((0, 1), (1, 2), (2, 0)):
        m = 0.5 * (p[tri[:, a]] + p[tri[:, b]])
        m = m + 1e-6 * (c - m)  # nudged inwards: boundary edges must not fail on round-off
        ok &= shapely.contains_xy(domain, m[:, 0], m[:, 1])
    e1, e2 = p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]
    ar = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    return tri[ok & (np.abs(ar) > 1e-12 * size**2)]


def _relax(domain, pts, nfix: int, hfun: _SizeField, size: float, iterations: int) -> np.ndarray:
    """Spring relaxation of the interior nodes (DistMesh forces); moves that leave the domain or come
    too close to the fixed curves are undone."""
    import shapely
    from scipy.spatial import Delaunay

    for _ in range(iterations):
        if len(pts) == nfix:
            break
        tri = _keep_tris(domain, pts, Delaunay(pts).simplices, size)
        e = _unique_edges(tri, len(pts))
        vec = pts[e[:, 1]] - pts[e[:, 0]]
        L = np.hypot(vec[:, 0], vec[:, 1])
        hm = hfun(0.5 * (pts[e[:, 0]] + pts[e[:, 1]]))
        L0 = hm * 1.2 * np.sqrt(np.sum(L**2) / np.sum(hm**2))
        f = np.maximum(L0 - L, 0.0) / np.maximum(L, 1e-300)
        fv = f[:, None] * vec
        # nodal sums in the order the edges list them (ends 1, then ends 0)
        ends, pulls = np.concatenate([e[:, 1], e[:, 0]]), np.concatenate([fv, -fv])
        force = np.column_stack([np.bincount(ends, pulls[:, k], minlength=len(pts)) for k in (0, 1)])
        new = pts + 0.2 * force
        new[:nfix] = pts[:nfix]
        mv = new[nfix:]
        hn, db, di = hfun.sized(mv, 0.35 * size)
        ok = shapely.contains_xy(domain, mv[:, 0], mv[:, 1])
        ok &= np.minimum(db, di) > 0.35 * hn
        mv[~ok] = pts[nfix:][~ok]
        pts = new
    return pts


def _unique_edges(tri, n: int) -> np.ndarray:
    """The edges (m, 2) of triangles tri, each once as (low, high), sorted lexicographically."""
    e = np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1).astype(np.int64)
    key = np.unique(e[:, 0] * n + e[:, 1])
    return np.column_stack([key // n, key % n])


def _compact(pts, tri):
    """Drop unused nodes and orient every triangle counter-clockwise."""
    used = np.zeros(len(pts), bool)
    used[tri.ravel()] = True
    remap = np.cumsum(used) - 1
    pts, tri = pts[used], remap[tri]
    p = pts[tri]
    cw = (
        (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
        - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    ) < 0
    tri[cw] = tri[cw][:, [0, 2, 1]]
    return pts, tri


def _interface_chains(pts, iface, hfun: _SizeField, h0: float, size: float) -> list:
    """Per interface polyline, the nodes lying on it in order along it."""
    ichains = []
    near = np.flatnonzero(hfun.dist_i(pts, h0 / 2) < h0 / 4)
    for c in iface:
        d = _seg_dist(pts[near], _segments([c], False))
        idx = near[d < 1e-9 * max(size, 1.0)]
        s = _arclength_param(pts[idx], c)
        ichains.append(idx[np.argsort(s, kind="stable")])
    return ichains


def triangulate(
    domain,
    size: float,
    interfaces=(),
    interface_size: float = 0.5,
    edge_size: float = 1.0,
    grading: float = 0.3,
    iterations: int = 30,
) -> Mesh:
    """Triangulate `domain` (shapely Polygon/MultiPolygon) with target edge length `size` (mm),
    `interface_size` * size on the interfaces and `edge_size` * size on the boundary, growing by
    `grading` per unit distance. Deterministic."""
    from scipy.spatial import Delaunay

    _check_size(domain, size)
    bounds = domain.bounds
    h_i, h_e = size * interface_size, size * edge_size
    h0 = min(h_i, h_e, size)
    if domain.geom_type == "MultiPolygon":  # pieces touching along edges (pixel masks): merge them
        domain = domain.buffer(1e-6 * size, join_style="mitre").buffer(-1e-6 * size, join_style="mitre")
    rings = [_destair(_simplify(c, 1e-3 * h0, closed=True), h0) for c in _rings(domain)]
    iface = [_simplify(np.asarray(c, float), 1e-3 * h0, closed=False) for c in interfaces if len(c) >= 2]
    bsegs, isegs = _segments(rings, True), _segments(iface, False)
    hfun = _SizeField(bsegs, isegs, size, h_i, h_e, h0, grading)
    fixed = _fixed_nodes(rings, iface, hfun, h0)
    domain = _meshed_outline(domain, rings, fixed, size)
    h0 = min(h_i if len(isegs) else size, h_e, size)
    pts = np.vstack([fixed, _interior_candidates(domain, bounds, h0, hfun)])
    pts = _relax(domain, pts, len(fixed), hfun, size, iterations)
    pts, tri = _compact(pts, _keep_tris(domain, pts, Delaunay(pts).simplices, size))
    bnd = np.zeros(len(pts), bool)
    nb = np.flatnonzero(hfun.dist_b(pts, h0 / 2) < h0 / 4)
    bnd[nb] = _seg_dist(pts[nb], bsegs) < 1e-9 * max(size, 1.0)
    return Mesh(pts, tri.astype(np.int64), _interface_chains(pts, iface, hfun, h0, size), bnd)


def _turns(c: np.ndarray, closed: bool, span: float) -> np.ndarray:
    """Turning angle at each vertex between the directions from the point `span` before to the
    vertex and from the vertex to the point `span` after (adjacent vertices when span = 0), so
    that small wiggles (a smoothed pixel staircase) are not taken for corners."""
    n = len(c)
    if closed:
        cc = np.vstack([c, c[:1]])
    else:
        cc = c
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(cc, axis=0).T))])
    total = s[-1]
    sv = s[:n]

    def at(q):
        if closed:
            q = np.mod(q, total)
        else:
            q = np.clip(q, 0, total)
        return np.column_stack([np.interp(q, s, cc[:, 0]), np.interp(q, s, cc[:, 1])])

    if span > 0:
        back, fwd = at(sv - span), at(sv + span)
    else:
        idx = np.arange(n)
        back = c[(idx - 1) % n] if closed else c[np.maximum(idx - 1, 0)]
        fwd = c[(idx + 1) % n] if closed else c[np.minimum(idx + 1, n - 1)]
    a1 = np.arctan2(*(c - back).T[::-1])
    a2 = np.arctan2(*(fwd - c).T[::-1])
    t = np.abs((a2 - a1 + np.pi) % (2 * np.pi) - np.pi)
    if not closed:
        t[0] = t[-1] = 0.0
    return t


def _corners(c: np.ndarray, span: float = 0.0, corner_deg: float = 20.0) -> np.ndarray:
    """Vertices of a closed ring where it turns by more than corner_deg."""
    return c[_turns(c, True, span) > np.radians(corner_deg)]


def _destair(c: np.ndarray, h0: float) -> np.ndarray:
    """A pixel-staircase outline (mask of a Vector Slicer pattern: short segments, right-angle turns)
    is smoothed to within one step, so its pixel corners do not become mesh corners."""
    d = np.roll(c, -1, axis=0) - c
    seg = np.hypot(d[:, 0], d[:, 1])
    ang = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((ang - np.roll(ang, 1) + np.pi) % (2 * np.pi) - np.pi)
    step = float(np.median(seg))
    if len(c) < 8 or step > 0.5 * h0 or np.median(turn) < np.radians(45):
        return c
    return _simplify(c, 0.75 * step, closed=True)


def _polygon(domain, rings):
    """Polygon (or MultiPolygon) of the given rings, in the order _rings lists them."""
    from shapely.geometry import MultiPolygon, Polygon

    polys = list(domain.geoms) if domain.geom_type == "MultiPolygon" else [domain]
    out, k = [], 0  # the rings follow _rings' order: exterior, then interiors, per polygon
    for p in polys:
        n = 1 + len(p.interiors)
        out.append(Polygon(rings[k], rings[k + 1 : k + n]))
        k += n
    return out[0] if len(out) == 1 else MultiPolygon(out)


def _simplify(c: np.ndarray, tol: float, closed: bool) -> np.ndarray:
    """Drop nearly collinear points (within tol) so distance queries stay cheap."""
    from shapely.geometry import LinearRing, LineString

    g = (LinearRing(c) if closed else LineString(c)).simplify(tol, preserve_topology=False)
    out = np.asarray(g.coords, float)
    return out[:-1] if closed else out


def _densify(segs: np.ndarray, step: float) -> np.ndarray:
    """Points along segments (m, 2, 2) at spacing <= step, endpoints included."""
    L = np.hypot(*(segs[:, 1] - segs[:, 0]).T)
    n = np.maximum(np.ceil(L / step).astype(int), 1)
    t = np.concatenate([np.arange(k) / k for k in n])
    i = np.repeat(np.arange(len(segs)), n)
    pts = segs[i, 0] + t[:, None] * (segs[i, 1] - segs[i, 0])
    return np.vstack([pts, segs[:, 1]])


def _arclength_param(q: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Arc-length position of points q (lying on polyline c) along c."""
    a, b = c[:-1], c[1:]
    ab = b - a
    ll = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("nmj,mj->nm", q[:, None] - a, ab) / ll, 0, 1)
    d = np.linalg.norm(q[:, None] - (a + t[..., None] * ab), axis=2)
    k = np.argmin(d, axis=1)
    s0 = np.concatenate([[0.0], np.cumsum(np.sqrt(ll))])
    return s0[k] + t[np.arange(len(q)), k] * np.sqrt(ll[k])
