"""Line ends placed by the objective: after a layer is placed, every open path end is moved along its
line -- extended along the director (traced on) or trimmed back -- to the length that lowers the
Vector Slicer terms 5 h^2 + o^2 of the layer most, measured on a count raster of the printed bands.

A converging director forces line ends, and each end leaves a wedge of gap or overlap beside it. The
stop rule ends every line at one fixed distance from its neighbour, whatever area that leaves; here
each end is judged by the cells it would cover: a cell no other path covers is a gap closed (gain
10 h per cell, the derivative of 5 h^2), a cell another path covers already is an overlap made (cost
2 o per cell; h and o are the layer's, at least 0.2 % and 1 %), so where a gap costs more than an
overlap an end runs further into its wedge than the stop rule lets it. The ends are traced on inside
the polygon given: the inset outline, or one inset less (the printed tip then past the outline).
An end is never trimmed back past a cell that only it covers: a trim only takes overlap away.
The ends are taken one after the other (count raster updated), both ends of each path in path order.
Where a streamline meets the outline at a grazing angle (the director turning along it) an end may also
run on beside the outline, as long as the director stays near its direction and no other path comes
within the stop distance: the wedge between streamline and outline is otherwise left empty.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fabkit.lce.slicer.polyline import arc_lengths, path_length, points_at
from fabkit.lce.slicer.seeding import outline_rings
from fabkit.lce.slicer.tracing import trace

GRID = 0.125  # cell of the count raster the ends pass and the gap fill judge on, in line widths
NO_BOOST = np.zeros((0, 0))  # `_move_end`'s boost when no gap cell gains more than another


class Counts:
    """Distinct paths within d/2 of every cell centre of a raster over the shape, and the inside mask
    (path_quality.band_counts)."""

    def __init__(self, domain, paths, d, grid):
        from fabkit.lce import path_quality

        self.count, self.inside, _ = path_quality.band_counts(domain, paths, d, grid)
        self.h = grid * d
        self.x0, self.y0 = domain.bounds[:2]
        self.r = 0.5 * d


def extensions(fld, poly, paths, step, reach):
    """For every path, the streamline traced on from its last point along its own direction (at most
    `reach` long, inside `poly`): a list of (n, 2) arrays starting at the end (n = 1: none)."""
    if not paths:
        return []
    ends = np.array([p[-1] for p in paths])
    tang = np.array([p[-1] - p[max(len(p) - 3, 0)] for p in paths])
    pth, idx = trace(fld, poly, ends, step, reach)
    n0 = fld.director(ends[:, 0], ends[:, 1])
    out = []
    for q, i, n, t in zip(pth, idx, n0, tang):
        if len(q) < 2:
            out.append(np.asarray(q[:1], float))
            continue
        q = q[i:] if float(n @ t) >= 0 else q[: i + 1][::-1]
        s = arc_lengths(q)
        out.append(np.concatenate([q[s < reach], points_at(q, s, [reach])]) if s[-1] > reach else q)
    return out


def _slid(fld, poly, ends, ext, step, reach, angle, clear, others):
    """The extensions `ext` of the path ends `ends` ((path, index in `others`) pairs; `extensions`)
    run on along the outline of `poly` where they end within a step of it (`_slide`: while the
    director stays within `angle` rad of it), each cut where it comes within `clear` of another of
    the paths `others`."""
    import shapely

    last = np.array([q[-1] if len(q) else p[-1] for (p, _), q in zip(ends, ext)])
    edge = poly.boundary
    gap = shapely.distance(edge, shapely.points(last))
    # a quick cut of the ends where the director crosses the outline: a step along it changes the
    # distance to a straight outline by step sin(angle) either way, to one side of a corner at least
    # (`_slide` checks the angle itself)
    n = step * fld.director(last[:, 0], last[:, 1])
    moved = [np.abs(shapely.distance(edge, shapely.points(last + k * n)) - gap) for k in (1, -1)]
    near = (gap <= step) & ~(np.minimum(*moved) > step * min(1.0, 2.0 * math.sin(angle) + 0.1))
    rings = np.array(outline_rings(poly), dtype=object)
    tree = None
    out = list(ext)
    for k in np.nonzero(near)[0]:
        p, own = ends[k]
        q = ext[k] if len(ext[k]) else p[-1:]
        t = q[-1] - q[max(len(q) - 3, 0)] if len(q) > 1 else p[-1] - p[max(len(p) - 3, 0)]
        run = _slide(fld, rings, q, t, step, reach - path_length(q), math.cos(angle))
        if len(run):
            tree = _Lines(others) if tree is None else tree
            out[k] = np.concatenate([q, run[: tree.first_near(run, own, clear)]])
    return out


class _Lines:
    """The segments of some paths, in runs of `CHUNK` with their bounding boxes in an STR tree: which
    paths come within a distance of a point (exact distances to the segments near it)."""

    CHUNK = 16

    def __init__(self, paths):
        import shapely

        pts = [np.asarray(p, float) for p in paths]
        keep = [k for k, p in enumerate(pts) if len(p) > 1]
        self.tree = None
        if not keep:
            return
        self.a = np.vstack([pts[k][:-1] for k in keep])
        self.b = np.vstack([pts[k][1:] for k in keep])
        self.label = np.repeat(keep, [len(pts[k]) - 1 for k in keep])
        starts = np.arange(0, len(self.a), self.CHUNK)
        lo = np.minimum.reduceat(np.minimum(self.a, self.b), starts)
        hi = np.maximum.reduceat(np.maximum(self.a, self.b), starts)
        self.bounds = np.append(starts, len(self.a))
        self.tree = shapely.STRtree(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))

    def first_near(self, q, own, r):
        """Index of the first point of q within r of a path other than `own`; len(q) when none is."""
        import shapely

        if len(q) == 0 or r <= 0 or self.tree is None:
            return len(q)
        lo, hi = q.min(axis=0) - r, q.max(axis=0) + r
        chunks = self.tree.query(shapely.box(*lo, *hi))
        if len(chunks) == 0:
            return len(q)
        seg = np.concatenate([np.arange(self.bounds[c], self.bounds[c + 1]) for c in chunks])
        seg = seg[self.label[seg] != own]
        if len(seg) == 0:
            return len(q)
        near = np.nonzero(_distances(q, self.a[seg], self.b[seg]).min(axis=1) < r)[0]
        return int(near[0]) if len(near) else len(q)


def _distances(q, a, b):
    """Distances (len(q), len(a)) from the points q to the segments a-b."""
    ab = b - a
    t = np.einsum("ijk,jk->ij", q[:, None, :] - a[None], ab) / np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    foot = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.hypot(*(q[:, None, :] - foot).transpose(2, 0, 1))


def _slide(fld, rings, q, t, step, room, cos_max):
    """The points that continue the extension q along the ring it ends on (within a step of it), the
    way t points, `step` apart for up to `room`, while the director stays within acos(cos_max) of the
    ring: where a streamline meets the outline at a grazing angle (a director turning along the
    outline) the line then runs on beside the outline instead of leaving the wedge between them
    empty, and its band stays inside the outline."""
    import shapely

    n = int(room / step)
    end = shapely.Point(q[-1])
    if n < 1:
        return np.zeros((0, 2))
    ring = rings[int(np.argmin(shapely.distance(rings, end)))]  # the caller: within a step of it
    s0, total = ring.project(end), ring.length
    ahead = np.asarray(ring.interpolate((s0 + step) % total).coords[0]) - q[-1]
    sign = 1.0 if float(ahead @ t) >= 0 else -1.0
    s = (s0 + sign * step * np.arange(n + 1)) % total
    pts = shapely.get_coordinates(shapely.line_interpolate_point(ring, s))
    seg = np.diff(pts, axis=0)
    length = np.maximum(np.hypot(seg[:, 0], seg[:, 1]), 1e-300)
    mid = 0.5 * (pts[1:] + pts[:-1])
    dr = fld.director(mid[:, 0], mid[:, 1])
    ok = np.abs(np.sum(dr * seg, axis=1)) / length >= cos_max
    m = int(np.argmin(ok)) if not ok.all() else len(ok)
    return pts[1 : m + 1]


def _fixed_points(c, s, lo, n, moving, ds, r):
    """Points (ds apart) of the part of the path c that stays, up to arc length lo, near `moving`."""
    m = min(int(np.searchsorted(s, lo, side="right")), n)
    half = np.ptp(moving, axis=0) / 2 + 3 * r
    return _points_near(c[:m], points_at(c, s, [lo])[0], ds, moving.mean(axis=0), half)


@njit(cache=True)
def _points_near(part, last, ds, centre, half):
    """The points of `part` resampled no more than ds apart (polyline.resample), then `last`, that lie
    in the box centre +- half (a segment whose bounding box misses the box, by more than rounding, is
    not resampled: none of its points would be kept)."""
    lo0, hi0 = centre[0] - half[0] - 1e-9, centre[0] + half[0] + 1e-9
    lo1, hi1 = centre[1] - half[1] - 1e-9, centre[1] + half[1] + 1e-9
    pts = []
    for i in range(len(part) - 1):
        ax, ay, bx, by = part[i, 0], part[i, 1], part[i + 1, 0], part[i + 1, 1]
        if max(ax, bx) < lo0 or min(ax, bx) > hi0 or max(ay, by) < lo1 or min(ay, by) > hi1:
            continue
        dx, dy = bx - ax, by - ay
        k = max(1, int(math.ceil(math.sqrt(dx * dx + dy * dy) / ds)))
        for j in range(k):
            pts.append((ax + dx * (j / k), ay + dy * (j / k)))
    if len(part):
        pts.append((part[-1, 0], part[-1, 1]))
    pts.append((last[0], last[1]))
    keep = [p for p in pts if abs(p[0] - centre[0]) <= half[0] and abs(p[1] - centre[1]) <= half[1]]
    out = np.empty((len(keep), 2))
    for i in range(len(keep)):
        out[i, 0], out[i, 1] = keep[i]
    return out


def _tune_end(counts, path, ext, gain, cost, trim, keep, keep_cover=True, boost=NO_BOOST):
    """The path with its last end moved to the arc length in [L - trim, L + len(ext)] with the lowest
    cost over the cells that change (see module doc), the count raster updated; None when no move
    pays. `keep` is the shortest length the path may be trimmed to; with `keep_cover` no trim opens
    a gap; `boost` as in `_move_end`."""
    c = np.concatenate([path, ext[1:]]) if len(ext) > 1 else path
    s = arc_lengths(c)
    L = s[len(path) - 1]
    lo = max(L - trim, min(keep, L))
    ds = 0.5 * counts.h
    u = np.linspace(lo, s[-1], max(2, int(math.ceil((s[-1] - lo) / ds)) + 1))
    if s[-1] - lo < ds:
        return None
    moving = points_at(c, s, u)
    fixed = _fixed_points(c, s, lo, len(path), moving, ds, counts.r)
    k = _move_end(
        counts.count, counts.inside, counts.x0, counts.y0, counts.h, counts.r,
        moving, u, fixed, L, gain, cost, keep_cover, boost,
    )  # fmt: skip
    if k < 0:
        return None
    return np.concatenate([c[s < u[k]], points_at(c, s, u[k : k + 1])])


@njit(cache=True)
def _first_near(pts, cx, cy, r2):
    """Index of the first point within sqrt(r2) of (cx, cy); -1 when none is."""
    for k in range(len(pts)):
        if (cx - pts[k, 0]) ** 2 + (cy - pts[k, 1]) ** 2 <= r2:
            return k
    return -1


@njit(cache=True)
def _move_end(count, inside, x0, y0, h, r, moving, u, fixed, L, gain, cost, keep_cover, boost):
    """Index k of the end position moving[k] (arc length u[k]) with the lowest cost, the count raster
    updated for it; -1 when none gains half a cell. A cell within r of the end's points is covered
    once the end passes its first point within r; `fixed` are the points of the part that stays; a
    gap cell's gain is scaled by 1 + boost[cell] (boost empty: by 1)."""
    ny, nx = count.shape
    j0 = max(int(math.floor((moving[:, 0].min() - r - x0) / h)), 0)
    j1 = min(int(math.ceil((moving[:, 0].max() + r - x0) / h)), nx)
    i0 = max(int(math.floor((moving[:, 1].min() - r - y0) / h)), 0)
    i1 = min(int(math.ceil((moving[:, 1].max() + r - y0) / h)), ny)
    nu, r2 = len(u), r * r
    first = np.full((max(i1 - i0, 0), max(j1 - j0, 0)), -1)  # index of the first point within r
    stays = np.zeros(first.shape, np.bool_)  # within r of the part that stays
    bins = np.zeros(nu)  # weight of the cells first covered at u[k]
    now, alone = 0.0, -np.inf
    for i in range(i0, i1):
        cy = y0 + (i + 0.5) * h
        for j in range(j0, j1):
            cx = x0 + (j + 0.5) * h
            k0, fx = _first_near(moving, cx, cy, r2), _first_near(fixed, cx, cy, r2) >= 0
            first[i - i0, j - j0], stays[i - i0, j - j0] = k0, fx
            if k0 < 0 or fx or not inside[i, j]:
                continue
            own = u[k0] <= L
            w = cost  # an overlap made (cost) or a gap closed (gain)
            if count[i, j] - own <= 0:
                w = -gain * (1.0 + boost[i, j]) if boost.size else -gain
            bins[k0] += w
            if own:
                now += w
                if keep_cover and w < 0:
                    alone = max(alone, u[k0])  # no trim back past a cell only this end covers
    at = np.cumsum(bins)
    allowed = np.nonzero(u >= alone)[0]
    best = allowed[np.argmin(at[allowed])] if len(allowed) else -1
    if best < 0 or at[best] > now - 0.5 * min(gain, cost):
        return -1
    t = u[best]
    for i in range(i0, i1):
        for j in range(j0, j1):
            k0, fx = first[i - i0, j - j0], stays[i - i0, j - j0]
            was = fx or (k0 >= 0 and u[k0] <= L)
            now_ = fx or (k0 >= 0 and u[k0] <= t)
            count[i, j] = max(count[i, j] + int(now_) - int(was), 0)
    return best


def weights(counts):
    """(gain of a gap cell closed, cost of an overlap cell made): the derivatives of 5 h^2 and o^2 per
    cell of the layer on the count raster (floors: a layer with no gap or overlap still judges both)."""
    n_in = max(int(counts.inside.sum()), 1)
    empty = float(np.sum(counts.inside & (counts.count == 0))) / n_in
    over = float(np.sum(counts.inside & (counts.count >= 2))) / n_in
    return 10 * max(empty, 0.002), 2 * max(over, 0.01)


def tune_ends(
    fld,
    poly,
    paths,
    d,
    step,
    reach,
    trim,
    min_length,
    grid=GRID,
    ratio=1.0,
    keep_cover=True,
    which=None,
    slide=(),
    boost=None,
    counts=None,
):
    """The paths with their open ends moved (see module doc): each extended along the director by at
    most `reach` or trimmed by at most `trim` (mm), never below half its length nor `min_length` plus
    a raster cell (the simplified path stays above it); closed loops unchanged. `ratio` scales the
    gain of a gap cell closed against the cost of an overlap cell made, and `keep_cover` False lets a
    trim open gaps (together they trace the gap-against-overlap trade-off of the ends,
    benchmarks/bench_toolpath.py --tradeoff). `which`: the indices of the paths whose ends move (None:
    every path). `slide` (angle rad, clearance mm): an end that meets the outline of `poly` may run on
    along it where the director is within that angle of it, until it comes within that clearance of
    another path (`_slid`; (): never). `boost`: a gap cell closed gains 1 + boost[cell] times as much
    (an array on the raster of path_quality.band_counts(fld.domain, ..., d, grid); None: 1 everywhere).
    `counts`: the paths' `Counts` on that raster, when known (updated in place as the ends move)."""
    paths = [np.asarray(p, float) for p in paths]
    some = range(len(paths)) if which is None else which
    open_ = [k for k in some if len(paths[k]) >= 2 and math.hypot(*(paths[k][0] - paths[k][-1])) > 0.25 * d]
    if not open_:
        return paths
    counts = Counts(fld.domain, paths, d, grid) if counts is None else counts
    boost = NO_BOOST if boost is None else np.asarray(boost, float)
    gain, cost = weights(counts)
    gain *= ratio
    for side in (1, 0):  # last ends, then first ends (the paths reversed)
        cur = [paths[k] if side else paths[k][::-1] for k in open_]
        ext = extensions(fld, poly, cur, step, reach)
        if slide:
            ext = _slid(fld, poly, list(zip(cur, open_)), ext, step, reach, *slide, paths)
        for k, p, e in zip(open_, cur, ext):
            keep = max(min_length + counts.h, 0.5 * path_length(p))
            new = _tune_end(counts, p, e, gain, cost, trim, keep, keep_cover, boost)
            if new is not None:
                paths[k] = new if side else new[::-1]
    return paths
