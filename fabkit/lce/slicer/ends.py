"""Line ends placed by the objective: after a layer is placed, every open path end is moved along its
line -- extended along the director (traced on) or trimmed back -- to the length that lowers the
Vector Slicer terms 5 h^2 + o^2 of the layer most, measured on a count raster of the printed bands.

A converging director forces line ends, and each end leaves a wedge of gap or overlap beside it. The
stop rule ends every line at one fixed distance from its neighbour, whatever area that leaves; here
each end is judged by the cells it would cover: a cell no other path covers is a gap closed (gain
10 h per cell, the derivative of 5 h^2), a cell another path covers already is an overlap made (cost
2 o per cell; h and o are the layer's, at least 0.2 % and 1 %), so where a gap costs more than an
overlap an end runs further into its wedge than the stop rule lets it. The ends are traced on inside
the polygon given: the inset outline, or the outline itself (the printed tip then past it by d/2).
An end is never trimmed back past a cell that only it covers: a trim only takes overlap away.
The ends are taken one after the other (count raster updated), both ends of each path in path order.
"""

from __future__ import annotations

import math

import numpy as np

from fabkit.lce.slicer.polyline import arc_lengths, path_length, points_at, resample
from fabkit.lce.slicer.tracing import trace


class _Counts:
    """Distinct paths within d/2 of every cell centre of a raster over the shape, and the inside mask."""

    def __init__(self, domain, paths, d, grid):
        from fabkit.lce.path_quality import band_counts

        count, inside, _ = band_counts(domain, paths, d, grid)
        self.count, self.inside = count, inside
        self.h = grid * d
        self.x0, self.y0 = domain.bounds[:2]
        self.r = 0.5 * d

    def window(self, pts):
        """Row, column and centre of every raster cell within d/2 of the box around `pts`."""
        h, r = self.h, self.r
        lo = np.floor((pts.min(axis=0) - r - (self.x0, self.y0)) / h).astype(int)
        hi = np.ceil((pts.max(axis=0) + r - (self.x0, self.y0)) / h).astype(int)
        ny, nx = self.count.shape
        cols, rows = np.arange(max(lo[0], 0), min(hi[0], nx)), np.arange(max(lo[1], 0), min(hi[1], ny))
        jj, ii = np.meshgrid(cols, rows)
        ii, jj = ii.ravel(), jj.ravel()
        xy = np.column_stack([self.x0 + (jj + 0.5) * h, self.y0 + (ii + 0.5) * h])
        return ii, jj, xy


def _within(xy, pts, r):
    """Mask (cells, points) of the cell centres xy within r of the points."""
    dx = xy[:, 0:1] - pts[None, :, 0]
    dy = xy[:, 1:2] - pts[None, :, 1]
    return dx * dx + dy * dy <= r * r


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
        out.append(np.vstack([q[s < reach], points_at(q, s, [reach])]) if s[-1] > reach else q)
    return out


def _fixed_points(c, s, lo, n, moving, ds, r):
    """Points (ds apart) of the part of the path c that stays, up to arc length lo, near `moving`."""
    part = resample(c[: min(np.searchsorted(s, lo, side="right"), n)], ds)
    part = np.vstack([part, points_at(c, s, [lo])]) if len(part) else points_at(c, s, [lo])
    near = np.abs(part - moving.mean(axis=0)) <= np.ptp(moving, axis=0) / 2 + 3 * r
    return part[np.all(near, axis=1)]


def _tune_end(counts, path, ext, gain, cost, trim, keep, keep_cover=True):
    """(new path, covered-cell update) for the last end of `path`: its end moved to the arc length in
    [L - trim, L + len(ext)] with the lowest cost over the cells that change (see module doc); `keep`
    is the shortest length the path may be trimmed to; with `keep_cover` no trim opens a gap."""
    c = np.vstack([path, ext[1:]]) if len(ext) > 1 else path
    s = arc_lengths(c)
    L = s[len(path) - 1]
    lo = max(L - trim, min(keep, L))
    ds = 0.5 * counts.h
    u = np.linspace(lo, s[-1], max(2, int(math.ceil((s[-1] - lo) / ds)) + 1))
    if s[-1] - lo < ds:
        return None
    moving = points_at(c, s, u)
    ii, jj, xy = counts.window(moving)
    if len(ii) == 0:
        return None
    near = _within(xy, moving, counts.r)
    first = np.where(near.any(axis=1), u[np.argmax(near, axis=1)], np.inf)  # covered once the end passes
    fixed = _within(xy, _fixed_points(c, s, lo, len(path), moving, ds, counts.r), counts.r).any(axis=1)
    own = fixed | (first <= L)
    other = np.maximum(counts.count[ii, jj] - own, 0)
    w = np.where(other == 0, -gain, cost) * counts.inside[ii, jj] * ~fixed
    order = np.argsort(first, kind="stable")
    total = np.concatenate([[0.0], np.cumsum(w[order])])
    # cost of an end at u[k]: the cells first covered at or before u[k]
    at = total[np.searchsorted(first[order], u, side="right")]
    now = total[np.searchsorted(first[order], L, side="right")]
    if keep_cover:  # no trim back past a cell that only this end covers
        alone = (w < 0) & (first <= L)
        at[u < (first[alone].max() if alone.any() else -np.inf)] = np.inf
    k = int(np.argmin(at))
    if at[k] > now - 0.5 * min(gain, cost):  # not worth a change (half a cell)
        return None
    t = u[k]
    new = np.vstack([c[s < t], points_at(c, s, [t])])
    covered = fixed | (first <= t)
    return new, (ii, jj, covered.astype(int) - own.astype(int))


def tune_ends(fld, poly, paths, d, step, reach, trim, min_length, grid=0.125, ratio=1.0, keep_cover=True):
    """The paths with their open ends moved (see module doc): each extended along the director by at
    most `reach` or trimmed by at most `trim` (mm), never below half its length nor `min_length` plus
    a raster cell (the simplified path stays above it); closed loops unchanged. `ratio` scales the
    gain of a gap cell closed against the cost of an overlap cell made, and `keep_cover` False lets a
    trim open gaps (together they trace the gap-against-overlap trade-off of the ends,
    benchmarks/bench_toolpath.py --tradeoff)."""
    paths = [np.asarray(p, float) for p in paths]
    open_ = [k for k, p in enumerate(paths) if len(p) >= 2 and math.hypot(*(p[0] - p[-1])) > 0.25 * d]
    if not open_:
        return paths
    counts = _Counts(fld.domain, paths, d, grid)
    n_in = max(int(counts.inside.sum()), 1)
    empty = float(np.sum(counts.inside & (counts.count == 0))) / n_in
    over = float(np.sum(counts.inside & (counts.count >= 2))) / n_in
    # derivatives of 5 h^2 and o^2 per cell (floors: a layer with no gap or overlap still judges both)
    gain, cost = 10 * max(empty, 0.002) * ratio, 2 * max(over, 0.01)
    for side in (1, 0):  # last ends, then first ends (the paths reversed)
        cur = [paths[k] if side else paths[k][::-1] for k in open_]
        ext = extensions(fld, poly, cur, step, reach)
        for k, p, e in zip(open_, cur, ext):
            keep = max(min_length + counts.h, 0.5 * path_length(p))
            res = _tune_end(counts, p, e, gain, cost, trim, keep, keep_cover)
            if res is None:
                continue
            new, (ii, jj, delta) = res
            counts.count[ii, jj] = np.maximum(counts.count[ii, jj] + delta, 0)
            paths[k] = new if side else new[::-1]
    return paths
