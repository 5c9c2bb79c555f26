"""Streamline integration: RK4 on the headless director, all seeds at once, both ways.

The lanes (two per seed) are stepped in lockstep on compact arrays of the lanes still running, so
a step costs a fixed number of numpy calls whatever the number of lanes."""

from __future__ import annotations

import math

import numpy as np


def inside(poly, p):
    """Mask of the points p (n, 2) inside the (prepared) shapely polygon."""
    import shapely

    return shapely.contains_xy(poly, p[:, 0], p[:, 1])


def _aligned(field, x, y, rx, ry):
    """Director (x and y components) at the points (x, y) with the sign that continues (rx, ry)
    (headless field -> oriented step)."""
    psi = field.angle(x, y)
    c, s = np.cos(psi), np.sin(psi)
    back = c * rx + s * ry < 0
    np.negative(c, out=c, where=back)
    np.negative(s, out=s, where=back)
    return c, s


def _rk4(field, x, y, tx, ty, h):
    """One RK4 step of length h from (x, y), continuing the directions (tx, ty); returns
    (step x, step y, k1, k4), each k an (x, y) pair. Component arrays: the same arithmetic as on
    (n, 2) arrays, at half the calls."""
    half = 0.5 * h
    c1, s1 = _aligned(field, x, y, tx, ty)
    c2, s2 = _aligned(field, x + half * c1, y + half * s1, c1, s1)
    c3, s3 = _aligned(field, x + half * c2, y + half * s2, c2, s2)
    c4, s4 = _aligned(field, x + h * c3, y + h * s3, c3, s3)
    w = h / 6.0
    return w * (c1 + 2 * c2 + 2 * c3 + c4), w * (s1 + 2 * s2 + 2 * s3 + s4), (c1, s1), (c4, s4)


def _onto_outline(poly, a, k1, h):
    """Last point inside `poly` along the Euler direction k1 from a, within one step (bisection)."""
    d1 = np.where(np.isfinite(k1), k1, 0.0)
    lo, hi = np.zeros(len(a)), np.full(len(a), h)
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        inn = inside(poly, a + mid[:, None] * d1)
        lo = np.where(inn, mid, lo)
        hi = np.where(inn, hi, mid)
    return a + lo[:, None] * d1


def _norm(v):
    """Row norms of v (n, 2), the same values as np.linalg.norm(v, axis=1) at less overhead."""
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1])


class _Lanes:
    """The running lanes: lane index, position (x, y and the (n, 2) points), direction (tx, ty),
    length travelled and seed (compact)."""

    def __init__(self, seeds, n0, running):
        m = len(seeds)
        lane = np.nonzero(running)[0]
        self.m = m
        self.lane = lane
        self.p = np.vstack([seeds, seeds])[lane]
        t = np.vstack([n0, -n0])[lane]
        self.x, self.y, self.tx, self.ty = self.p[:, 0], self.p[:, 1], t[:, 0], t[:, 1]
        self.travelled = np.zeros(len(lane))
        self.seed = seeds[lane % m]
        self.stopped = np.zeros(2 * m, bool)  # lanes ended by their partner closing the loop

    def advance(self, qn, tx, ty, moved, stop):
        """Move to qn in the directions (tx, ty) and drop the lanes that stop here or whose partner
        closed an orbit."""
        keep = ~(stop | self.stopped[self.lane])
        if keep.all():
            self.p, self.tx, self.ty, self.travelled = qn, tx, ty, self.travelled + moved
        else:
            self.lane = self.lane[keep]
            self.p, self.tx, self.ty = qn[keep], tx[keep], ty[keep]
            self.travelled = self.travelled[keep] + moved[keep]
            self.seed = self.seed[keep]
        self.x, self.y = self.p[:, 0], self.p[:, 1]


def _finite_or(a, b):
    return np.where(np.isfinite(a), a, b)


def _step(field, poly, lanes, h, steer, halt):
    """One RK4 step of every running lane: (new points, new directions x and y, length moved, stop
    mask)."""
    x, y = lanes.x, lanes.y
    dx, dy, (c1, s1), (c4, s4) = _rk4(field, x, y, lanes.tx, lanes.ty, h)
    if steer is not None:
        dx, dy = steer(x, y, dx, dy)
    xn, yn = x + dx, y + dy
    qn = np.column_stack([xn, yn])
    ok = np.isfinite(xn) & np.isfinite(yn)
    ok[ok] = inside(poly, qn[ok])
    # leaving (or undefined outside): end on the outline along the Euler direction
    out = ~ok
    if out.any():
        qn[out] = _onto_outline(poly, lanes.p[out], np.column_stack([c1, s1])[out], h)
        xn, yn = qn[:, 0], qn[:, 1]
    ex, ey = xn - x, yn - y
    moved = np.sqrt(ex * ex + ey * ey)
    travelled = lanes.travelled + moved
    stop = out | (moved < 1e-3 * h)
    if halt is not None:
        stop |= halt(qn)
    # closed orbit: back at the seed after a real excursion (the forward lane keeps the loop)
    back = (travelled > 8 * h) & (_norm(qn - lanes.seed) < 0.6 * h)
    if back.any():
        qn[back] = lanes.seed[back]
        lanes.stopped[(lanes.lane[back] + lanes.m) % (2 * lanes.m)] = True
        stop |= back
    return qn, _finite_or(c4, c1), _finite_or(s4, s1), moved, stop


def trace(field, poly, seeds, step, max_length, steer=None, halt=None, untraced=None):
    """Streamlines through `seeds` (m, 2), both ways, until they leave `poly` (prepared shapely
    polygon), stall or close on themselves. Returns (list of (n, 2) arrays, seed index in each).
    `steer(x, y, dx, dy) -> (dx, dy)` may turn each step (x, y: points; dx, dy: steps; spacing control);
    `halt(points) -> bool mask` ends a lane after the step that reaches a True point; the seeds
    where the mask `untraced` is True are not traced (their path is the seed alone)."""
    seeds = np.asarray(seeds, float).reshape(-1, 2)
    m = len(seeds)
    if m == 0:
        return [], []
    n0 = field.director(seeds[:, 0], seeds[:, 1])
    both = np.vstack([seeds, seeds])
    running = np.all(np.isfinite(np.vstack([n0, -n0])), axis=1) & inside(poly, both)
    if untraced is not None:
        running &= ~np.concatenate([untraced, untraced])
    lanes = _Lanes(seeds, n0, running)
    hist_lane, hist_pt = [np.arange(2 * m)], [both]  # every accepted step, lane by lane
    for _ in range(int(math.ceil(max_length / step)) + 2):
        if len(lanes.lane) == 0:
            break
        qn, tx, ty, moved, stop = _step(field, poly, lanes, step, steer, halt)
        hist_lane.append(lanes.lane)
        hist_pt.append(qn)
        lanes.advance(qn, tx, ty, moved, stop)
    return _by_seed(hist_lane, hist_pt, seeds)


def _by_seed(hist_lane, hist_pt, seeds):
    """Regroup the step history into one path per seed (backward lane reversed, then forward)."""
    m = len(seeds)
    L = np.concatenate(hist_lane)
    P = np.vstack(hist_pt)
    order = np.argsort(L, kind="stable")  # stable: keeps the step order within a lane
    L, P = L[order], P[order]
    cuts = np.searchsorted(L, np.arange(2 * m + 1))
    paths, seed_idx = [], []
    for i in range(m):
        f = P[cuts[i] : cuts[i + 1]]
        bk = P[cuts[i + m] + 1 : cuts[i + m + 1]][::-1]
        if len(f) > 1 and np.array_equal(f[-1], seeds[i]) and len(f) > 8:
            bk = bk[:0]  # closed orbit: the forward lane already has it all
        paths.append(np.vstack([bk, f]))
        seed_idx.append(len(bk))
    return paths, seed_idx
