"""Streamline integration: RK4 on the headless director, all seeds of a batch, both ways, in one
compiled call (numba).

The director is tabulated once per field (unit vectors, either sign) on nodes half an RK step apart,
on whole multiples of the node spacing (so a line along x = 0 or y = 0 is a row of nodes), and
interpolated as its nematic tensor, bilinearly (headless by construction: psi and psi + pi give the
same tensor; an imported pattern is itself a bilinear tensor), the step along the tensor's axis; the
outline's inside test is an exact crossing count over the edges of the point's row band; the spacing
control (`Steer`) and the halt rules (`Halt`) are the distance-raster rules of placement, evaluated
in the same kernel. Each lane (two per seed) is integrated on its own: the lanes of a batch do not depend
on each other, except that a lane closing an orbit ends its partner at the same step."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from fabkit.lce.slicer.raster import _gradient, _sample

TABLE_CHUNK = 1 << 16  # nodes of the director table evaluated at a time
MAX_NODES = 8_000_000  # nodes of one director table (two float64 components: 128 MB)


def inside(poly, p):
    """Mask of the points p (n, 2) inside the (prepared) shapely polygon."""
    import shapely

    return shapely.contains_xy(poly, p[:, 0], p[:, 1])


# ---------------------------------------------------------------------------------------------
# what the kernel reads: director table, outline edges, spacing and halt rules
# ---------------------------------------------------------------------------------------------
class DirectorTable:
    """The director (`n`: cos psi, sin psi, either sign) of a field at the nodes (j / per_mm, i / per_mm),
    j0 <= j, i0 <= i, over its domain (padded). The nodes sit on whole multiples of 1 / per_mm mm
    (per_mm an integer): a line along x = 0 or y = 0 (an interface there) is a row of nodes and a
    lookup on it weights no other row, so a streamline along it stays on it as on the field itself."""

    def __init__(self, fld, h, pad):
        x0, y0, x1, y1 = fld.domain.bounds
        span = max(x1 - x0, y1 - y0) + 2 * pad
        per_mm = max(1, round(1.0 / h))
        per_mm = min(per_mm, max(1, int(math.sqrt(MAX_NODES) / span)))  # a huge shape: coarser nodes
        self.per_mm = float(per_mm)
        self.j0, self.i0 = math.floor((x0 - pad) * per_mm), math.floor((y0 - pad) * per_mm)
        j = np.arange(self.j0, math.ceil((x1 + pad) * per_mm) + 2)
        i = np.arange(self.i0, math.ceil((y1 + pad) * per_mm) + 2)
        x = j / self.per_mm
        self.n = np.empty((len(i), len(j), 2))  # (ny, nx, 2): a node in one cache line
        rows = max(1, TABLE_CHUNK // len(j))  # a few rows at a time: the temporaries stay in cache
        for r in range(0, len(i), rows):
            X, Y = np.meshgrid(x, i[r : r + rows] / self.per_mm)
            psi = np.asarray(fld.angle(X, Y), float)
            self.n[r : r + rows, :, 0], self.n[r : r + rows, :, 1] = np.cos(psi), np.sin(psi)


_TABLES: dict = {}  # the last few tables, by field angle: every slice of a field shares one


def director_table(fld, step) -> DirectorTable:
    """The field's director table with nodes half an RK step apart (built once per field and step)."""
    key = (id(fld.angle), id(fld.domain), step)  # held below, so the ids are not reused meanwhile
    hit = _TABLES.get(key)
    if hit is None or hit[0] is not fld.angle or hit[1] is not fld.domain:
        if len(_TABLES) >= 3:
            del _TABLES[next(iter(_TABLES))]
        hit = _TABLES[key] = (fld.angle, fld.domain, DirectorTable(fld, 0.5 * step, 2 * step))
    return hit[2]


class Outline:
    """A polygon's edges bucketed by horizontal bands of height h: the rows start[k]:start[k + 1] of
    `edges` are band k's edges that are not horizontal, as (y1, y2, x1, dx/dy)."""

    def __init__(self, poly, h):
        import shapely

        rings = [np.asarray(r.coords) for g in shapely.get_parts(poly) for r in [g.exterior, *g.interiors]]
        e = np.vstack([np.hstack([r[:-1], r[1:]]) for r in rings]) if rings else np.zeros((0, 4))
        e = e[e[:, 1] != e[:, 3]]  # a horizontal edge crosses no horizontal ray
        self.y0, self.inv_h = float(poly.bounds[1]) - h, 1.0 / h
        nb = int(math.ceil((poly.bounds[3] - self.y0) / h)) + 2
        lo = np.floor((np.minimum(e[:, 1], e[:, 3]) - self.y0) / h).astype(int)
        hi = np.floor((np.maximum(e[:, 1], e[:, 3]) - self.y0) / h).astype(int)
        n = hi - lo + 1
        band = np.repeat(lo, n) + np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
        which = np.repeat(np.arange(len(e)), n)
        order = np.argsort(band, kind="stable")
        rows = np.column_stack([e[:, 1], e[:, 3], e[:, 0], (e[:, 2] - e[:, 0]) / (e[:, 3] - e[:, 1])])
        self.edges = np.ascontiguousarray(rows[which[order]])
        self.start = np.searchsorted(band[order], np.arange(nb + 1))


_OUTLINES: dict = {}


def outline_of(poly, h) -> Outline:
    key = (id(poly), h)
    hit = _OUTLINES.get(key)
    if hit is None or hit[0] is not poly:
        if len(_OUTLINES) >= 8:
            del _OUTLINES[next(iter(_OUTLINES))]
        hit = _OUTLINES[key] = (poly, Outline(poly, h))
    return hit[1]


@dataclass(frozen=True)
class Steer:
    """Spacing control: turn each step toward the distance `target` from the nearest accepted path by
    clip(gain (target - D) / target, +-max_turn) away from it, only where the nearest path lies to the
    side (not ahead) and within the raster's cutoff (`raster`: a DistanceRaster). With `squeezed`, no
    turn where the paths on both sides are nearer than 2 target together: anywhere between them the
    line overlaps both by the same width in all, so a turn there only adds angle error. The turns move
    a line at most `leash` (mm) to either side of its streamline in all: where the director splays,
    a line held at the spacing of a neighbour that is itself held so inherits its tilt, and a fan of
    such lines runs at the turn limit along its whole length, as far apart as untilted lines."""

    raster: object
    target: float
    gain: float
    max_turn: float
    squeezed: bool = False
    leash: float = math.inf


@dataclass(frozen=True)
class Halt:
    """End a lane after the step that reaches a point nearer than `limit` to an accepted path
    (distance raster `raster`); with gap > 0 also where the space between the paths on both sides is
    narrower than gap * d (placement.Canvas.near: min(D1, test d + D1 + D2 - gap d) < limit)."""

    raster: object
    limit: float
    gap: float = 0.0
    test: float = 0.0
    d: float = 0.0


_NO_RASTER = np.zeros((2, 2))


def _raster_args(r):
    if r is None:
        return _NO_RASTER, 0.0, 0.0, 1.0
    return r.d, r.x0, r.y0, r.h


# ---------------------------------------------------------------------------------------------
# the kernel
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _turned(cx, cy, rx, ry, w):
    """The weight w of a corner director (cx, cy), negated when it points against (rx, ry)."""
    return -w if cx * rx + cy * ry < 0 else w


@njit(cache=True)
def _director(N, j0, i0, per_mm, x, y, rx, ry):
    """Director at (x, y) with the sign that continues (rx, ry): the bilinear mix of the cell's nematic
    tensor, taken as the mix of its corner directors turned to (rx, ry) where those agree within ~1 deg
    (the two mixes then differ by < 1e-6 rad; one square root instead of two)."""
    ny, nx = N.shape[0], N.shape[1]
    fx = min(max(x * per_mm - j0, 0.0), nx - 1.0)  # whole at a node
    fy = min(max(y * per_mm - i0, 0.0), ny - 1.0)
    j = min(int(fx), nx - 2)
    i = min(int(fy), ny - 2)
    a, b = fx - j, fy - i
    w00, w01, w10, w11 = (1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b
    x00, y00, x01, y01 = N[i, j, 0], N[i, j, 1], N[i, j + 1, 0], N[i, j + 1, 1]
    x10, y10, x11, y11 = N[i + 1, j, 0], N[i + 1, j, 1], N[i + 1, j + 1, 0], N[i + 1, j + 1, 1]
    t00, t01 = _turned(x00, y00, rx, ry, w00), _turned(x01, y01, rx, ry, w01)
    t10, t11 = _turned(x10, y10, rx, ry, w10), _turned(x11, y11, rx, ry, w11)
    vx = t00 * x00 + t01 * x01 + t10 * x10 + t11 * x11
    vy = t00 * y00 + t01 * y01 + t10 * y10 + t11 * y11
    m2 = vx * vx + vy * vy
    if m2 >= 0.9999:
        m = math.sqrt(m2)
        return vx / m, vy / m
    # corners further apart (an interface, a defect) or NaN: the tensor mix and its axis
    c = w00 * (x00 * x00 - y00 * y00) + w01 * (x01 * x01 - y01 * y01)
    c += w10 * (x10 * x10 - y10 * y10) + w11 * (x11 * x11 - y11 * y11)
    s = 2 * (w00 * x00 * y00 + w01 * x01 * y01 + w10 * x10 * y10 + w11 * x11 * y11)
    r = math.sqrt(c * c + s * s)
    # the axis at half the tensor's angle: (r + c, s), or (s, r - c) where c < 0 (no cancellation)
    vx, vy = (r + c, s) if c >= 0 else (s, r - c)
    m = math.sqrt(vx * vx + vy * vy)
    if m == 0.0:  # an isotropic mix: keep going
        return rx, ry
    if vx * rx + vy * ry < 0:
        m = -m
    return vx / m, vy / m


@njit(cache=True)
def _inside(edges, start, ey0, inv_h, x, y):
    """Crossing count of a ray to +x over the edges of the point's band (even: outside)."""
    if not (math.isfinite(x) and math.isfinite(y)):
        return False
    k = int(math.floor((y - ey0) * inv_h))
    if k < 0 or k >= len(start) - 1:
        return False
    odd = False
    for n in range(start[k], start[k + 1]):
        y1 = edges[n, 0]
        if (y1 > y) != (edges[n, 1] > y) and x < edges[n, 2] + (y - y1) * edges[n, 3]:
            odd = not odd
    return odd


@njit(cache=True)
def _near(HD, hx0, hy0, hh, gap, test, d, x, y):
    """placement.Canvas.near at (x, y): the distance D1 to the nearest path, lowered to
    test d + D1 + D2 - gap d where the path across the point (D2 away) makes the space narrow."""
    d1 = _sample(HD, hx0, hy0, hh, x, y)
    if gap <= 0:
        return d1
    gx, gy = _gradient(HD, hx0, hy0, hh, x, y)
    g = max(math.hypot(gx, gy), 1e-300)
    v = _sample(HD, hx0, hy0, hh, x + 0.5 * d * (gx / g), y + 0.5 * d * (gy / g))
    # min(D1 + d/2, D2 - d/2) in the gap across the point: v + d/2 is D2 where v is below D1 + d/2
    if not v < d1 + 0.5 * d - 0.05 * d:
        return d1
    return min(d1, test * d + d1 + (v + 0.5 * d) - gap * d)


@njit(cache=True)
def _near_all(HD, hx0, hy0, hh, gap, test, d, p):
    out = np.empty(len(p))
    for k in range(len(p)):
        out[k] = _near(HD, hx0, hy0, hh, gap, test, d, p[k, 0], p[k, 1])
    return out


@njit(cache=True)
def _halted(HD, hx0, hy0, hh, limit, gap, test, d, x, y):
    """The Halt rule at (x, y), `_near` < limit, its gap term evaluated only where it can decide (below
    `limit` the nearest path decides alone; from limit + (gap - test - 1/2) d on the gap term cannot
    come below `limit`, since the space across the point is at least d/2; NaN never halts)."""
    d1 = _sample(HD, hx0, hy0, hh, x, y)
    if d1 < limit:
        return True
    if gap <= 0 or d1 >= limit + (gap - test - 0.5) * d + 1e-9 * d:
        return False
    return _near(HD, hx0, hy0, hh, gap, test, d, x, y) < limit


@njit(cache=True)
def _halted_all(HD, hx0, hy0, hh, limit, gap, test, d, p):
    out = np.zeros(len(p), np.bool_)
    for k in range(len(p)):
        out[k] = _halted(HD, hx0, hy0, hh, limit, gap, test, d, p[k, 0], p[k, 1])
    return out


def near(raster, gap, test, d, p):
    """`_near` at the points p (n, 2) on the distance raster `raster`."""
    HD, hx0, hy0, hh = _raster_args(raster)
    return _near_all(HD, hx0, hy0, hh, gap, test, d, np.ascontiguousarray(p, float))


def halts(halt, p):
    """Mask of the points p (n, 2) where the Halt rule ends a lane."""
    HD, hx0, hy0, hh = _raster_args(halt.raster)
    p = np.ascontiguousarray(p, float)
    return _halted_all(HD, hx0, hy0, hh, halt.limit, halt.gap, halt.test, halt.d, p)


@njit(cache=True)
def _steered(SD, x0, y0, h, target, gain, max_turn, near, squeezed, leash, drift, x, y, dx, dy):
    """The step (dx, dy) from (x, y) turned toward the distance `target` from the nearest accepted path
    (`Steer`): only where that path lies to the side (not ahead) and within the cutoff (`near`), and
    no farther than keeps the lane's sideways move so far (`drift`) within +-`leash`."""
    D = _sample(SD, x0, y0, h, x, y)
    if not D < near:
        return dx, dy
    gx, gy = _gradient(SD, x0, y0, h, x, y)
    if squeezed and D < target:
        # the path across: half a target along the gradient the distance is min(D + t/2, D2 - t/2)
        g = max(math.sqrt(gx * gx + gy * gy), 1e-300)
        v = _sample(SD, x0, y0, h, x + 0.5 * target * (gx / g), y + 0.5 * target * (gy / g))
        if v < D + 0.45 * target and D + v + 0.5 * target < 2 * target:
            return dx, dy
    L = max(math.sqrt(dx * dx + dy * dy), 1e-300)
    ux, uy = dx / L, dy / L
    along = gx * ux + gy * uy
    px, py = gx - along * ux, gy - along * uy  # the gradient across the step
    gn = math.sqrt(px * px + py * py)
    if not gn > 0.5:
        return dx, dy
    a = min(max(gain * (target - D) / target, -max_turn), max_turn)
    ca, sa = math.cos(a), math.sin(a)
    if leash < math.inf:  # the sideways move so far (`drift`, left positive) kept within +-leash
        side = 1.0 if px * -uy + py * ux >= 0 else -1.0
        sa = min(max(sa * side, (-leash - drift) / L), (leash - drift) / L) * side
        ca = math.sqrt(1.0 - sa * sa)
    return (ca * ux + sa * (px / gn)) * L, (ca * uy + sa * (py / gn)) * L


@njit(cache=True)
def _onto_outline(edges, start, ey0, einv, x, y, cx, cy, h):
    """Last point inside the outline along the Euler direction (cx, cy) from (x, y), within one step
    (bisection: h / 4096)."""
    ex = cx if math.isfinite(cx) else 0.0
    ey = cy if math.isfinite(cy) else 0.0
    lo, hi = 0.0, h
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        if _inside(edges, start, ey0, einv, x + mid * ex, y + mid * ey):
            lo = mid
        else:
            hi = mid
    return x + lo * ex, y + lo * ey


@njit(cache=True)
def _lane(
    out, x, y, tx, ty, h, nmax, N, nj0, ni0, per_mm, edges, start, ey0, einv,
    steer, SD, sx0, sy0, sh, target, gain, max_turn, near, squeezed, leash,
    halt, HD, hx0, hy0, hh, limit, gap, test, d,
):
    """Integrate one lane from (x, y) (out[0]) continuing (tx, ty), at most nmax steps; writes the
    points to out (room for nmax + 1) and returns (points, closed: whether it came back to its seed)."""
    half, w = 0.5 * h, h / 6.0
    sx, sy = x, y
    travelled = drift = 0.0  # drift: the turns' sideways move so far (left positive)
    n = 1
    for _ in range(nmax):
        c1, s1 = _director(N, nj0, ni0, per_mm, x, y, tx, ty)
        c2, s2 = _director(N, nj0, ni0, per_mm, x + half * c1, y + half * s1, c1, s1)
        c3, s3 = _director(N, nj0, ni0, per_mm, x + half * c2, y + half * s2, c2, s2)
        c4, s4 = _director(N, nj0, ni0, per_mm, x + h * c3, y + h * s3, c3, s3)
        dx = w * (c1 + 2 * c2 + 2 * c3 + c4)
        dy = w * (s1 + 2 * s2 + 2 * s3 + s4)
        if steer:
            ex, ey = dx, dy
            dx, dy = _steered(
                SD, sx0, sy0, sh, target, gain, max_turn, near, squeezed, leash, drift, x, y, dx, dy
            )
            if leash < math.inf:
                drift += (ex * dy - ey * dx) / max(math.sqrt(ex * ex + ey * ey), 1e-300)
        xn, yn = x + dx, y + dy
        out_ = not _inside(edges, start, ey0, einv, xn, yn)
        if out_:  # leaving (or undefined): end on the outline along the Euler direction
            xn, yn = _onto_outline(edges, start, ey0, einv, x, y, c1, s1, h)
        mx, my = xn - x, yn - y
        moved = math.sqrt(mx * mx + my * my)
        travelled += moved
        stop = out_ or moved < 1e-3 * h
        if halt and not stop:
            stop = _halted(HD, hx0, hy0, hh, limit, gap, test, d, xn, yn)
        closed = travelled > 8 * h and math.sqrt((xn - sx) ** 2 + (yn - sy) ** 2) < 0.6 * h
        if closed:
            xn, yn = sx, sy
        out[n, 0], out[n, 1] = xn, yn
        n += 1
        if stop or closed:
            return n, closed
        x, y = xn, yn
        tx = c4 if math.isfinite(c4) else c1
        ty = s4 if math.isfinite(s4) else s1
    return n, False


@njit(cache=True)
def _lanes(
    buf, ends, closed, k0, P, T, running, h, nmax, N, nj0, ni0, per_mm, edges, start, ey0, einv,
    steer, SD, sx0, sy0, sh, target, gain, max_turn, near, squeezed, leash,
    halt, HD, hx0, hy0, hh, limit, gap, test, d,
):
    """Lanes k0, k0 + 1, ... one after the other into buf (lane k ends before buf[ends[k]]) while a
    whole lane still fits; returns the first lane not traced."""
    pos = 0
    for k in range(k0, len(P)):
        if pos + nmax + 1 > len(buf):
            return k
        buf[pos, 0], buf[pos, 1] = P[k, 0], P[k, 1]
        n = 1
        if running[k]:
            n, closed[k] = _lane(
                buf[pos:], P[k, 0], P[k, 1], T[k, 0], T[k, 1], h, nmax, N, nj0, ni0, per_mm,
                edges, start, ey0, einv,
                steer, SD, sx0, sy0, sh, target, gain, max_turn, near, squeezed, leash,
                halt, HD, hx0, hy0, hh, limit, gap, test, d,
            )
        pos += n
        ends[k] = pos
    return len(P)


# ---------------------------------------------------------------------------------------------
# the batch
# ---------------------------------------------------------------------------------------------
def trace(field, poly, seeds, step, max_length, steer=None, halt=None, untraced=None):
    """Streamlines through `seeds` (m, 2), both ways, until they leave `poly` (shapely polygon), stall
    or close on themselves. Returns (list of (n, 2) arrays, seed index in each).
    `steer` (a Steer) may turn each step (spacing control); `halt` (a Halt) ends a lane after the step
    that reaches a point it rules out; the seeds where the mask `untraced` is True are not traced
    (their path is the seed alone)."""
    seeds = np.asarray(seeds, float).reshape(-1, 2)
    m = len(seeds)
    if m == 0:
        return [], []
    n0 = field.director(seeds[:, 0], seeds[:, 1])
    both = np.vstack([seeds, seeds])
    t0 = np.vstack([n0, -n0])
    running = np.all(np.isfinite(t0), axis=1) & inside(poly, both)
    if untraced is not None:
        running &= ~np.concatenate([untraced, untraced])
    tab = director_table(field, step)
    ol = outline_of(poly, 4 * step)
    SD, sx0, sy0, sh = _raster_args(steer.raster if steer is not None else None)
    HD, hx0, hy0, hh = _raster_args(halt.raster if halt is not None else None)
    st = steer if steer is not None else Steer(None, 1.0, 0.0, 0.0)
    ht = halt if halt is not None else Halt(None, -math.inf)
    near = 0.98 * steer.raster.cutoff if steer is not None else 0.0
    nmax = int(math.ceil(max_length / step)) + 2
    lanes, closed, ends = [], np.zeros(2 * m, bool), np.zeros(2 * m, np.int64)
    k = 0
    while k < 2 * m:  # buffers of about 64 points a lane (at least one whole lane)
        buf = np.empty((64 * (2 * m - k) + nmax + 1, 2))
        k1 = _lanes(
            buf, ends, closed, k, both, t0, running, step, nmax,
            tab.n, tab.j0, tab.i0, tab.per_mm, ol.edges, ol.start, ol.y0, ol.inv_h,
            steer is not None, SD, sx0, sy0, sh, st.target, st.gain, st.max_turn, near, st.squeezed,
            st.leash,
            halt is not None, HD, hx0, hy0, hh, ht.limit, ht.gap, ht.test, ht.d,
        )
        lanes += [buf[(ends[j - 1] if j > k else 0) : ends[j]] for j in range(k, k1)]
        k = k1
    return _by_seed(lanes, closed, seeds)


def _by_seed(lanes, closed, seeds):
    """One path per seed (backward lane reversed, then forward); a lane that closed its orbit ends its
    partner at the same step (the forward lane keeps a loop it closes)."""
    m = len(seeds)
    paths, seed_idx = [], []
    for i in range(m):
        f, b = lanes[i], lanes[i + m]
        if closed[i]:
            b = b[: len(f)]
        elif closed[i + m]:
            f = f[: len(b)]
        bk = b[1:][::-1]
        if len(f) > 8 and closed[i]:
            bk = bk[:0]  # closed orbit: the forward lane already has it all
        paths.append(np.concatenate([bk, f]))
        seed_idx.append(len(bk))
    return paths, seed_idx
