"""Distance rasters of one layer: to the accepted paths (lowered as paths are stamped, up to a
cutoff) and the static distance to the inset outline."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fabkit.lce.slicer.polyline import resample
from fabkit.parameters import ParameterError

MAX_CELLS = 20_000_000  # cells of one raster (160 MB of float64)


def check_cells(nx: int, ny: int, h: float, name: str) -> None:
    """A raster of nx x ny cells of size h within the budget (ParameterError naming `name`)."""
    if nx * ny > MAX_CELLS:
        raise ParameterError(
            name, f"a {h:.3g} mm cell makes {nx} x {ny} raster cells; allowed <= {MAX_CELLS} (a coarser cell)"
        )


class DistanceRaster:
    """Distances on a regular grid (cell centres x0 + (j + 1/2) h, y0 + (i + 1/2) h)."""

    def __init__(self, bounds, h, cutoff):
        x0, y0, x1, y1 = bounds
        pad = cutoff + 2 * h
        self.x0, self.y0, self.h = x0 - pad, y0 - pad, h
        self.nx = int(math.ceil((x1 - x0 + 2 * pad) / h))
        self.ny = int(math.ceil((y1 - y0 + 2 * pad) / h))
        check_cells(self.nx, self.ny, h, "grid")
        self.cutoff = cutoff
        self.d = np.full((self.ny, self.nx), cutoff)
        r = int(math.ceil(cutoff / h)) + 1
        oi, oj = np.mgrid[-r : r + 1, -r : r + 1]
        # only offsets whose cell centre can lie within the cutoff of a point in the centre cell
        disc = np.hypot(oi, oj) <= cutoff / h + 0.75
        self.oi, self.oj = oi[disc], oj[disc]
        self.xs = self.x0 + (np.arange(self.nx) + 0.5) * self.h  # cell centres (as in centres())
        self.ys = self.y0 + (np.arange(self.ny) + 0.5) * self.h

    def centres(self):
        return np.meshgrid(self.xs, self.ys)

    def cell(self, p):
        """Row and column of the cell holding each point p (n, 2), clipped to the raster."""
        j = np.minimum(np.maximum(np.floor((p[:, 0] - self.x0) / self.h).astype(int), 0), self.nx - 1)
        i = np.minimum(np.maximum(np.floor((p[:, 1] - self.y0) / self.h).astype(int), 0), self.ny - 1)
        return i, j

    def sample(self, p):
        """Bilinear interpolation at points p (n, 2)."""
        p = np.asarray(p, float)
        return _sample_all(self.d, self.x0, self.y0, self.h, p[:, 0], p[:, 1])

    def sample_with_gradient(self, p):
        """(sample(p), gradient(p)): the gradient by central differences of the bilinear distance over
        half a cell."""
        p = np.asarray(p, float)
        args = (self.d, self.x0, self.y0, self.h, p[:, 0].copy(), p[:, 1].copy())
        gx, gy = _gradient_all(*args)
        return _sample_all(*args), np.column_stack([gx, gy])

    def stamp(self, path):
        """Lower the distances by those to the polyline (resampled every half cell: the distance to the
        chord between samples is then off by at most (h/4)^2 / (2 r))."""
        q = resample(path, 0.5 * self.h)
        _stamp(self.d, self.xs, self.ys, self.x0, self.y0, self.h, np.ascontiguousarray(q), self.oi, self.oj)


@njit(cache=True)
def _stamp(D, xs, ys, x0, y0, h, q, oi, oj):
    """D lowered to the distance from every cell centre within the disc offsets of each point's cell
    to the point (a distance beyond the cutoff never lowers a cell: all start at it)."""
    ny, nx = D.shape
    for k in range(len(q)):
        ci = int(math.floor((q[k, 1] - y0) / h))
        cj = int(math.floor((q[k, 0] - x0) / h))
        for o in range(len(oi)):
            i, j = ci + oi[o], cj + oj[o]
            if 0 <= i < ny and 0 <= j < nx:
                dx, dy = xs[j] - q[k, 0], ys[i] - q[k, 1]
                d2 = dx * dx + dy * dy
                if d2 < D[i, j] * D[i, j]:
                    D[i, j] = math.sqrt(d2)


@njit(cache=True)
def _sample(D, x0, y0, h, x, y):
    """Bilinear interpolation of the cell-centred raster D at (x, y) (NaN at undefined points)."""
    if not (math.isfinite(x) and math.isfinite(y)):
        return math.nan
    ny, nx = D.shape
    fx = (x - x0) / h - 0.5
    fy = (y - y0) / h - 0.5
    # truncation instead of floor: they differ only below 0, where both clamp to 0
    j = min(max(int(fx), 0), nx - 2)
    i = min(max(int(fy), 0), ny - 2)
    tx = min(max(fx - j, 0.0), 1.0)
    ty = min(max(fy - i, 0.0), 1.0)
    sx = 1 - tx
    return (D[i, j] * sx + D[i, j + 1] * tx) * (1 - ty) + (D[i + 1, j] * sx + D[i + 1, j + 1] * tx) * ty


@njit(cache=True)
def _gradient(D, x0, y0, h, x, y):
    """Central differences of the bilinear raster over half a cell."""
    e = 0.5 * h
    gx = (_sample(D, x0, y0, h, x + e, y) - _sample(D, x0, y0, h, x - e, y)) / (2 * e)
    gy = (_sample(D, x0, y0, h, x, y + e) - _sample(D, x0, y0, h, x, y - e)) / (2 * e)
    return gx, gy


@njit(cache=True)
def _sample_all(D, x0, y0, h, x, y):
    out = np.empty(len(x))
    for k in range(len(x)):
        out[k] = _sample(D, x0, y0, h, x[k], y[k])
    return out


@njit(cache=True)
def _gradient_all(D, x0, y0, h, x, y):
    gx, gy = np.empty(len(x)), np.empty(len(x))
    for k in range(len(x)):
        gx[k], gy[k] = _gradient(D, x0, y0, h, x[k], y[k])
    return gx, gy


_OUTLINES: dict = {}  # the last few outline rasters: every layer of a slice shares its outline


def outline_distance(ras: DistanceRaster, poly, offset):
    """Distance of every raster cell centre inside `poly` to its boundary, plus `offset` (-1 outside),
    with the cell centres and the inside mask: (X, Y, inside, distance) -- fresh arrays, computed once
    per outline, raster and offset."""
    import shapely

    key = (shapely.to_wkb(poly), ras.x0, ras.y0, ras.h, ras.nx, ras.ny, offset)
    if key not in _OUTLINES:
        if len(_OUTLINES) >= 2:
            del _OUTLINES[next(iter(_OUTLINES))]
        X, Y = ras.centres()
        ins = shapely.contains_xy(poly, X, Y)
        db = np.full(X.shape, -1.0)
        db[ins] = shapely.distance(poly.boundary, shapely.points(X[ins], Y[ins])) + offset
        _OUTLINES[key] = (X, Y, ins, db)
    return tuple(a.copy() for a in _OUTLINES[key])
