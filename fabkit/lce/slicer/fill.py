"""Short lines in the gaps a layer leaves: after the line ends are placed, the cells no path covers
(the ends pass's count raster) are searched for gaps at least `width` line widths wide (a disc of that
diameter fits in them); each is seeded at its widest point, moved to the middle (`centred`), the
streamline through it traced both ways until it comes within `stop` d of a path, and kept when it is
at least `min_length` long and the gap cells its band covers outweigh the overlap cells it makes,
weighted as the ends pass weighs them (10 h against 2 o, the layer's empty and overlapped shares).
The farthest-point rounds leave such gaps behind where a line fitting them would be shorter than the
prune length (wedges where lines diverge, along the outline); the lines kept here get their ends
placed by the ends pass.
"""

from __future__ import annotations

import numpy as np

from fabkit.lce.slicer.ends import GRID, Counts, weights
from fabkit.lce.slicer.polyline import path_length
from fabkit.lce.slicer.raster import DistanceRaster
from fabkit.lce.slicer.tracing import Halt, inside, trace


def gap_lines(fld, poly, paths, d, step, stop, width, min_length, grid=GRID, ratio=1.0):
    """The short lines filling the gaps of the layer `paths` (see module doc), widest gap first; lines
    traced inside the polygon `poly` (the inset outline); `ratio` scales the weight of a gap cell
    closed. Returns a list of (n, 2) arrays."""
    from scipy.ndimage import distance_transform_edt

    from fabkit.lce.path_quality import band_cells  # path_quality imports the slicer package
    from fabkit.lce.slicer.placement import cut  # placement calls this module
    from fabkit.lce.slicer.seeding import _maxima

    counts = Counts(fld.domain, paths, d, grid)
    h = counts.h
    empty = counts.inside & (counts.count == 0)
    half = distance_transform_edt(empty) * h  # half the width of the gap at each empty cell
    ii, jj = _maxima(half, empty, 0.5 * width * d, max(1, int(round(d / h))))
    if len(ii) == 0:
        return []
    order = np.argsort(-half[ii, jj], kind="stable")
    seeds = np.column_stack([counts.x0 + (jj[order] + 0.5) * h, counts.y0 + (ii[order] + 0.5) * h])
    ras = DistanceRaster(poly.bounds, 0.25 * d, 1.5 * d)
    for p in paths:
        ras.stamp(p)
    seeds = centred(ras, seeds, h)
    seeds = seeds[inside(poly, seeds)]
    if len(seeds) == 0:
        return []
    limit = stop * d
    traces, idx = trace(fld, poly, seeds, step, 2.0 * fld.domain.length, None, Halt(ras, limit))
    gain, cost = weights(counts)
    gain *= ratio
    out = []
    for pth, i0 in zip(traces, idx):
        if len(pth) < 2:
            continue
        dist = ras.sample(pth)  # lines kept before this one count too
        run = cut(pth, i0, dist, limit)
        if run is None or path_length(run) < min_length:
            continue
        i, j = band_cells(run, counts.x0, counts.y0, counts.h, counts.r, counts.count.shape)
        ok = counts.inside[i, j]
        new = int(np.sum(ok & (counts.count[i, j] == 0)))
        over = int(np.sum(ok)) - new
        if gain * new > cost * over:
            counts.count[i, j] += 1
            ras.stamp(run)
            out.append(run)
    return out


def centred(ras, seeds, h):
    """The seeds moved to the middle of their gaps, along x and y by at most h each: the peak of the
    tent (slopes of one, as the distance between two paths has) through the distances to the nearest
    path at each seed and h to either side. A seed is a cell centre of the count raster, up to a cell
    off the middle the line is for."""
    out = seeds.copy()
    f0 = ras.sample(seeds)
    for axis in (0, 1):
        step = np.zeros(2)
        step[axis] = h
        fm, fp = ras.sample(seeds - step), ras.sample(seeds + step)
        drop = np.maximum(f0 - np.minimum(fm, fp), 1e-12)  # flat (beyond the cutoff): no move
        out[:, axis] += h * np.clip(0.5 * (fp - fm) / drop, -1.0, 1.0)
    return out
