"""Distance rasters of one layer: to the accepted paths (lowered as paths are stamped, up to a
cutoff) and the static distance to the inset outline."""

from __future__ import annotations

import math

import numpy as np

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
        self.reach = r  # no offset reaches further than r cells
        self.oflat = self.oi * self.nx + self.oj
        self.xs = self.x0 + (np.arange(self.nx) + 0.5) * self.h  # cell centres (as in centres())
        self.ys = self.y0 + (np.arange(self.ny) + 0.5) * self.h

    def centres(self):
        return np.meshgrid(self.xs, self.ys)

    def cell(self, p):
        """Row and column of the cell holding each point p (n, 2), clipped to the raster."""
        j = np.clip(np.floor((p[:, 0] - self.x0) / self.h).astype(int), 0, self.nx - 1)
        i = np.clip(np.floor((p[:, 1] - self.y0) / self.h).astype(int), 0, self.ny - 1)
        return i, j

    def sample(self, p):
        """Bilinear interpolation at points p (n, 2)."""
        return self.sample_xy(p[:, 0], p[:, 1])

    def sample_xy(self, x, y):
        """Bilinear interpolation at the points (x, y)."""
        fx = (x - self.x0) / self.h - 0.5
        fy = (y - self.y0) / self.h - 0.5
        # minimum/maximum instead of np.clip: same values, much less overhead on small arrays;
        # truncation instead of floor: they differ only below 0, where both clamp to 0
        j = np.minimum(np.maximum(fx.astype(int), 0), self.nx - 2)
        i = np.minimum(np.maximum(fy.astype(int), 0), self.ny - 2)
        tx = np.minimum(np.maximum(fx - j, 0.0), 1.0)
        ty = np.minimum(np.maximum(fy - i, 0.0), 1.0)
        d, k, sx = self.d.reshape(-1), i * self.nx + j, 1 - tx
        return (d.take(k) * sx + d.take(k + 1) * tx) * (1 - ty) + (
            d.take(k + self.nx) * sx + d.take(k + self.nx + 1) * tx
        ) * ty

    def gradient(self, p):
        """Central-difference gradient of the bilinear distance at p."""
        return self.sample_with_gradient(p)[1]

    def sample_with_gradient(self, p):
        """(sample(p), gradient(p)) from one interpolation of the five stencil points."""
        D, gx, gy = self.sample_with_gradient_xy(p[:, 0], p[:, 1])
        return D, np.column_stack([gx, gy])

    def sample_with_gradient_xy(self, x, y):
        """(sample, gradient x, gradient y) at the points (x, y), central differences of the
        bilinear distance over half a cell, from one interpolation of the five stencil points."""
        e, n = 0.5 * self.h, len(x)
        s = self.sample_xy(np.concatenate([x, x + e, x - e, x, x]), np.concatenate([y, y, y, y + e, y - e]))
        w = 2 * e
        return s[:n], (s[n : 2 * n] - s[2 * n : 3 * n]) / w, (s[3 * n : 4 * n] - s[4 * n :]) / w

    def steerer(self, target, gain, max_turn):
        """Turn steps toward the distance `target` from the nearest accepted path: by
        clip(gain (target - D) / target, +-max_turn) away from it, only where the nearest path
        lies to the side (not ahead) and within the cutoff. The steerer takes and returns x and y
        components: steer(x, y, dx, dy) -> (dx, dy)."""
        near = 0.98 * self.cutoff

        def steer(x, y, dx, dy):
            D, gx, gy = self.sample_with_gradient_xy(x, y)
            L = np.maximum(np.sqrt(dx * dx + dy * dy), 1e-300)
            tx, ty = dx / L, dy / L
            along = (gx * tx + gy * ty) + 0.0  # + 0.0: the signed zeros of np.sum
            px, py = gx - along * tx, gy - along * ty
            gn = np.sqrt(px * px + py * py)
            a = np.minimum(np.maximum(gain * (target - D) / target, -max_turn), max_turn)
            a[~((D < near) & (gn > 0.5))] = 0.0
            gn = np.maximum(gn, 1e-300)
            ca, sa = np.cos(a), np.sin(a)
            return (ca * tx + sa * (px / gn)) * L, (ca * ty + sa * (py / gn)) * L

        return steer

    def stamp(self, path):
        """Lower the distances by those to the polyline (resampled every half cell: the distance to the
        chord between samples is then off by at most (h/4)^2 / (2 r))."""
        q = resample(path, 0.5 * self.h)
        ci = np.floor((q[:, 1] - self.y0) / self.h).astype(int)
        cj = np.floor((q[:, 0] - self.x0) / self.h).astype(int)
        if self._disc_on_raster(ci, cj):
            self._stamp_inside(q, ci, cj)
            return
        ii = ci[:, None] + self.oi[None, :]
        jj = cj[:, None] + self.oj[None, :]
        ok = (ii >= 0) & (ii < self.ny) & (jj >= 0) & (jj < self.nx)
        xc = self.x0 + (jj + 0.5) * self.h
        yc = self.y0 + (ii + 0.5) * self.h
        dist = np.hypot(xc - q[:, 0:1], yc - q[:, 1:2])
        ok &= dist < self.cutoff
        flat = (ii * self.nx + jj)[ok]
        np.minimum.at(self.d.reshape(-1), flat, dist[ok])

    def _disc_on_raster(self, ci, cj) -> bool:
        """Whether every offset of every cell (ci, cj) lies on the raster."""
        r = self.reach
        if len(ci) == 0:
            return False
        return min(ci.min(), cj.min()) >= r and ci.max() < self.ny - r and cj.max() < self.nx - r

    def _stamp_inside(self, q, ci, cj):
        """The stamp of points whose whole disc of offsets lies on the raster: centre offsets per row
        and column of the disc's box from the centre tables, spread over the disc; no cutoff mask
        (a distance beyond the cutoff never lowers a cell: all start at it)."""
        box = np.arange(-self.reach, self.reach + 1)
        dx = (self.xs[cj[:, None] + box] - q[:, 0:1]).take(self.oj + self.reach, axis=1)
        dy = (self.ys[ci[:, None] + box] - q[:, 1:2]).take(self.oi + self.reach, axis=1)
        flat = (ci * self.nx + cj)[:, None] + self.oflat
        np.minimum.at(self.d.reshape(-1), flat.ravel(), np.hypot(dx, dy).ravel())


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
