"""Quality of print paths against their director field, measured on the printed geometry.

- angle error: length-weighted mean of the headless angle between the path tangent and the
  director, sampled along every segment (points at most `d/4` apart), and the fraction of the
  printed length more than 10 degrees off;
- coverage: area fraction of the shape within half a line width of some path;
- overlap: area fraction of the shape within half a line width of two or more different paths;
- through the thickness: the area fraction empty in every layer and overlapped in every layer;
- Vector Slicer's objective max(P^0.2, 1) (5 h^2 + o^2 + 40 q^2) / 46 per layer (h empty fraction,
  o overlap, q = 1 - length-weighted mean |cos(angle error)|, P paths), averaged over the layers.
Areas are counted on a raster of cell `grid * d` inside the shape only (a path's band is the
union of discs of radius d/2 around its points, resampled finer than a cell).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fabkit.lce.slicer.polyline import path_length
from fabkit.lce.slicer.raster import check_cells


def headless_diff(a, b):
    """|a - b| for directors (mod pi), in [0, pi/2]."""
    e = np.mod(np.asarray(a) - np.asarray(b), np.pi)
    return np.minimum(e, np.pi - e)


def angle_errors(fld, paths, spacing):
    """(segment lengths, angle errors in rad) at points along all paths."""
    ls, es = [], []
    for p in paths:
        p = np.asarray(p, float)
        if len(p) < 2:
            continue
        seg = np.diff(p, axis=0)
        L = np.hypot(seg[:, 0], seg[:, 1])
        n = np.maximum(1, np.ceil(L / spacing).astype(int))
        # midpoints of n equal sub-pieces of every segment
        k = np.repeat(np.arange(len(seg)), n)
        first = np.repeat(np.cumsum(n) - n, n)
        t = (np.arange(len(k)) - first + 0.5) / n[k]
        q = p[k] + seg[k] * t[:, None]
        ls.append(L[k] / n[k])
        es.append(headless_diff(np.arctan2(seg[k, 1], seg[k, 0]), fld.angle(q[:, 0], q[:, 1])))
    if not ls:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(ls), np.concatenate(es)


def band_counts(domain, paths, line_width, grid=0.125):
    """(count raster of distinct paths within d/2 of each cell, inside mask, cell area)."""

    h = grid * line_width
    r = 0.5 * line_width
    x0, y0, x1, y1 = domain.bounds
    nx, ny = int(math.ceil((x1 - x0) / h)), int(math.ceil((y1 - y0) / h))
    check_cells(nx, ny, h, "quality_grid")
    inside = _inside_cells(domain, x0, y0, h, nx, ny)
    count = np.zeros((ny, nx), np.int32)
    last = np.full((ny, nx), -1)  # last path that marked each cell: counts distinct paths without sorting
    offsets = _offsets(r, h)
    for k, p in enumerate(paths):
        _count_path(count, last, k, np.asarray(p, float), 0.5 * h, x0, y0, h, r, *offsets, 0, 0)
    return count, inside, h * h


def band_cells(path, x0, y0, h, r, shape):
    """(rows, columns) of the cells of the raster (origin x0, y0, cell h, `shape`) within r of the
    path, by the rule of band_counts, each once, in raster order."""
    p = np.asarray(path, float)
    ny, nx = shape
    lo = np.floor((p.min(axis=0) - r - (x0, y0)) / h).astype(int) - 1
    hi = np.ceil((p.max(axis=0) + r - (x0, y0)) / h).astype(int) + 1
    j0, i0, j1, i1 = max(lo[0], 0), max(lo[1], 0), min(hi[0], nx), min(hi[1], ny)
    count = np.zeros((max(i1 - i0, 0), max(j1 - j0, 0)), np.int32)  # a window round the path
    _count_path(count, np.full(count.shape, -1), 0, p, 0.5 * h, x0, y0, h, r, *_offsets(r, h), i0, j0)
    ii, jj = np.nonzero(count)
    return ii + i0, jj + j0


def _offsets(r, h):
    """Cell offsets (rows si, columns sj) within r of every point of the centre cell (a margin far
    above rounding: marked untested) and (ri, rj) that may be within r of a point in it."""
    m = int(math.ceil(r / h)) + 1
    oi, oj = np.mgrid[-m : m + 1, -m : m + 1]
    disc = np.hypot(oi, oj) <= r / h + 0.75  # farther offsets can never be within r
    sure = np.hypot(np.abs(oi) + 0.5, np.abs(oj) + 0.5) <= r / h - 0.01
    ring = disc & ~sure
    return oi[sure], oj[sure], oi[ring], oj[ring]


@njit(cache=True)
def _count_path(count, last, k, p, ds, x0, y0, h, r, si, sj, ri, rj, i0, j0):
    """Count path k once in every cell within r of one of its points: the polyline p resampled no
    more than ds apart (as polyline.resample does it, point by point). count and last hold the cells
    from row i0 and column j0 of the raster on."""
    cell = (-1, -1)
    if len(p) < 2:
        for n in range(len(p)):
            cell = _count_point(count, last, k, p[n, 0], p[n, 1], cell, x0, y0, h, r, si, sj, ri, rj, i0, j0)
        return
    for n in range(len(p) - 1):
        dx, dy = p[n + 1, 0] - p[n, 0], p[n + 1, 1] - p[n, 1]
        m = max(1, int(math.ceil(math.hypot(dx, dy) / ds)))
        for j in range(m):
            t = j / m
            x, y = p[n, 0] + dx * t, p[n, 1] + dy * t
            cell = _count_point(count, last, k, x, y, cell, x0, y0, h, r, si, sj, ri, rj, i0, j0)
    _count_point(count, last, k, p[-1, 0], p[-1, 1], cell, x0, y0, h, r, si, sj, ri, rj, i0, j0)


@njit(cache=True)
def _count_point(count, last, k, x, y, prev, x0, y0, h, r, si, sj, ri, rj, i0, j0):
    """Mark path k in the cells within r of (x, y): those at the offsets (si, sj) from its cell
    untested (only when the cell differs from `prev`, the last point's), those at (ri, rj) where the
    cell centre is within r. Returns the point's cell."""
    ny, nx = count.shape
    ci = int(math.floor((y - y0) / h))
    cj = int(math.floor((x - x0) / h))
    if (ci, cj) != prev:
        for o in range(len(si)):
            i, j = ci + si[o] - i0, cj + sj[o] - j0
            if 0 <= i < ny and 0 <= j < nx and last[i, j] != k:
                count[i, j] += 1
                last[i, j] = k
    # squared distances clear of r by far more than rounding decide alone; hypot decides the rest
    lo2, hi2 = (r * (1 - 1e-9)) ** 2, (r * (1 + 1e-9)) ** 2
    for o in range(len(ri)):
        i, j = ci + ri[o], cj + rj[o]
        if i < i0 or i >= i0 + ny or j < j0 or j >= j0 + nx or last[i - i0, j - j0] == k:
            continue
        dx, dy = x0 + (j + 0.5) * h - x, y0 + (i + 0.5) * h - y
        d2 = dx * dx + dy * dy
        if d2 > hi2 or (d2 >= lo2 and math.hypot(dx, dy) > r):
            continue
        count[i - i0, j - j0] += 1
        last[i - i0, j - j0] = k
    return ci, cj


_INSIDE = {}  # (shape, raster) -> inside mask: the ends pass and method 'auto' count one shape many times


def _inside_cells(domain, x0, y0, h, nx, ny):
    """Mask of the raster cell centres inside the shape (a copy: callers may change it)."""
    import shapely

    key = (domain.wkb, x0, y0, h, nx, ny)
    if key not in _INSIDE:
        X, Y = np.meshgrid(x0 + (np.arange(nx) + 0.5) * h, y0 + (np.arange(ny) + 0.5) * h)
        if len(_INSIDE) >= 8:
            _INSIDE.clear()
        _INSIDE[key] = shapely.contains_xy(domain, X, Y)
    return _INSIDE[key].copy()


def layer_quality(fld, paths, line_width, grid=0.125, limit_deg=10.0, counts=None) -> dict:
    """Quality figures of one layer (see module doc); `counts` = band_counts(...) if known."""
    dl, err = angle_errors(fld, paths, 0.25 * line_width)
    total = float(dl.sum())
    count, inside, _ = counts if counts is not None else band_counts(fld.domain, paths, line_width, grid)
    n_in = max(int(inside.sum()), 1)
    q = {
        "mean_angle_error_deg": math.degrees(float(np.sum(dl * err)) / total) if total > 0 else 0.0,
        "frac_length_over_10deg": float(np.sum(dl[err > math.radians(limit_deg)])) / total
        if total > 0
        else 0.0,
        "coverage": float(np.sum(inside & (count >= 1))) / n_in,
        "overlap": float(np.sum(inside & (count >= 2))) / n_in,
        "paths": len(paths),
        "printed_length": float(sum(path_length(p) for p in paths)),
    }
    cos_err = float(np.sum(dl * np.cos(err))) / total if total > 0 else 0.0
    q["vs_objective"] = vs_objective(1.0 - q["coverage"], q["overlap"], 1.0 - cos_err, len(paths))
    return q


def vs_objective(empty, overlap, misalignment, paths) -> float:
    """Vector Slicer's figure of merit of one layer (lower is better)."""
    return max(paths**0.2, 1.0) * (5 * empty**2 + overlap**2 + 40 * misalignment**2) / 46


def travel_length(layers) -> float:
    """Straight travel between consecutive paths, within and between layers, in print order."""
    ends = [p for lay in layers for p in lay if len(p)]
    return float(sum(math.hypot(*(b[0] - a[-1])) for a, b in zip(ends[:-1], ends[1:])))


def layer_counts(fld, toolpaths, grid=0.125):
    """Per layer the band_counts(...) triple (identical geometry counted once, shared)."""
    cache, out = {}, []
    for lay in toolpaths.layers:
        key = _geometry_key(lay)
        if key not in cache:
            cache[key] = band_counts(fld.domain, lay, toolpaths.line_width, grid)
        out.append(cache[key])
    return out


def stack_masks(counts):
    """(empty in every layer, overlapped in every layer) masks of the cells inside the shape."""
    inside = counts[0][1]
    empty = np.logical_and.reduce([c[0] == 0 for c in counts]) & inside
    over = np.logical_and.reduce([c[0] >= 2 for c in counts]) & inside
    return empty, over


def stack_figures(counts) -> dict:
    """Area fractions empty in every layer and overlapped in every layer (counts: layer_counts)."""
    n_in = max(int(counts[0][1].sum()), 1)
    empty, over = stack_masks(counts)
    return {"empty_all_layers": float(empty.sum()) / n_in, "overlap_all_layers": float(over.sum()) / n_in}


def quality(fld, toolpaths, grid=0.125, counts=None) -> dict:
    """Figures for a whole run: per-layer angle error, coverage, overlap and Vector Slicer's
    objective averaged over layers (identical geometry measured once), the area empty and
    overlapped in every layer, path count, printed and travel length summed."""
    d = toolpaths.line_width
    counts = counts if counts is not None else layer_counts(fld, toolpaths, grid)
    cache, per = {}, []
    for lay, cnt in zip(toolpaths.layers, counts):
        key = _geometry_key(lay)
        if key not in cache:
            cache[key] = layer_quality(fld, lay, d, grid, counts=cnt)
        per.append(cache[key])
    keys = ("mean_angle_error_deg", "frac_length_over_10deg", "coverage", "overlap", "vs_objective")
    out = {k: float(np.mean([q[k] for q in per])) for k in keys}
    out["worst_coverage"] = min(q["coverage"] for q in per)
    out["worst_overlap"] = max(q["overlap"] for q in per)
    out.update(stack_figures(counts))
    out["paths"] = int(sum(q["paths"] for q in per))
    out["printed_length"] = float(sum(q["printed_length"] for q in per))
    out["travel_length"] = travel_length(toolpaths.layers)
    out["layers"] = [{k: q[k] for k in (*keys, "paths", "printed_length")} for q in per]
    return out


def _geometry_key(layer):
    """Order- and direction-independent fingerprint of a layer's paths."""
    parts = sorted((round(float(p[:, 0].sum() + p[:, 1].sum() * 1.6180339887), 6), len(p)) for p in layer)
    return tuple(parts)


def segment_errors(fld, paths):
    """(segments (m, 2, 2), angle error at each segment's midpoint in rad) of all paths."""
    seg = [np.stack([p[:-1], p[1:]], axis=1) for p in map(np.asarray, paths) if len(p) > 1]
    if not seg:
        return np.zeros((0, 2, 2)), np.zeros(0)
    s = np.concatenate(seg)
    mid = s.mean(axis=1)
    dx = s[:, 1] - s[:, 0]
    return s, headless_diff(np.arctan2(dx[:, 1], dx[:, 0]), fld.angle(mid[:, 0], mid[:, 1]))
