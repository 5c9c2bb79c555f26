"""Print order: paths ordered greedily by nearest end, and the layers stacked by layer mode."""

from __future__ import annotations

import numpy as np

from fabkit.lce.slicer.polyline import arc_lengths, points_at


def order_paths(paths, start):
    """Greedy nearest-end order from `start`, reversing a path when its far end is nearer."""
    paths = list(paths)
    if not paths:
        return []
    ends = np.array([[p[0], p[-1]] for p in paths])  # (P, 2, 2)
    left = np.ones(len(paths), bool)
    pos = np.asarray(start, float)
    out = []
    for _ in range(len(paths)):
        dd = np.linalg.norm(ends - pos, axis=2)
        dd[~left] = np.inf
        k, e = np.unravel_index(int(np.argmin(dd)), dd.shape)
        p = paths[k] if e == 0 else paths[k][::-1].copy()
        out.append(p)
        left[k] = False
        pos = p[-1]
    return out


def stack_layers(distinct, layers, layer_mode, start):
    """`layers` layers in print order from the distinct layers' paths: 'same' repeats the first,
    'alternate' prints it backwards on odd layers (reverse order and direction), 'shift' and
    'stagger' cycle through the distinct layers, each ordered from where the last layer ended."""
    out, pos = [], start
    first = order_paths(distinct[0], pos)
    for k in range(layers):
        if layer_mode == "same" or (k % 2 == 0 and layer_mode in ("alternate", "shift")):
            lay = [p.copy() for p in first]
        elif layer_mode == "alternate":
            lay = [p[::-1].copy() for p in first[::-1]]
        else:
            lay = order_paths(distinct[k % len(distinct)], pos)
        out.append(lay)
        pos = lay[-1][-1] if lay else pos
    return out


# ---------------------------------------------------------------------------------------------
# closed loops joined into spirals
# ---------------------------------------------------------------------------------------------
def join_loops(paths, d, ramp):
    """Nested closed loops about one line width apart joined into one spiral per nest, from the inside
    out: each loop's last `ramp` of arc length (at most a quarter of the loop) moves linearly onto the
    next loop outward (a turn of about atan(d / ramp) off the director), and that loop starts where
    the ramp lands; the outermost loop
    stops half a ramp early (the last ramp runs beside it). The gap the first ramp leaves is on the
    innermost, shortest loop. Other paths pass unchanged; returns the new list."""
    loops = [k for k, p in enumerate(paths) if _closed(p, d)]
    nxt = _inner_neighbours(paths, loops, d)
    inner = set(nxt.values())
    out = [p for k, p in enumerate(paths) if k not in nxt and k not in inner]
    for k in loops:
        if k in nxt and k not in inner:  # an outermost loop heads a chain
            chain = [k]
            while chain[-1] in nxt:
                chain.append(nxt[chain[-1]])
            out.append(_spiral([paths[i] for i in chain[::-1]], ramp))
    return out


def _closed(p, d) -> bool:
    return len(p) > 8 and float(np.hypot(*(p[0] - p[-1]))) < 0.25 * d


def _inner_neighbours(paths, loops, d):
    """{loop: the loop just inside it}: inside it and everywhere within 1.6 d of it, the largest such;
    each loop has at most one outer neighbour."""
    import shapely

    polys = {k: shapely.Polygon(paths[k]) for k in loops}
    lines = {k: shapely.LineString(paths[k]) for k in loops}
    taken, nxt = set(), {}
    for k in sorted(loops, key=lambda k: -abs(polys[k].area)):
        best = None
        for j in loops:
            if j == k or j in taken or abs(polys[j].area) >= abs(polys[k].area):
                continue
            q = paths[j][:: max(1, len(paths[j]) // 64)]
            if not shapely.contains_xy(polys[k], q[:, 0], q[:, 1]).all():
                continue
            if shapely.distance(lines[k], shapely.points(q)).max() <= 1.6 * d:
                if best is None or abs(polys[j].area) > abs(polys[best].area):
                    best = j
        if best is not None:
            nxt[k] = best
            taken.add(best)
    return nxt


def _spiral(chain, ramp):
    """One path through the nested loops `chain` (neighbours in order); see join_loops."""
    turn = _turn(chain[0])
    cur = _open_at(chain[0] if turn > 0 else chain[0][::-1], 0)
    pieces = []
    for nxt in chain[1:]:
        nxt = nxt if _turn(nxt) * turn > 0 else nxt[::-1]
        nxt = _open_at(nxt, int(np.argmin(np.linalg.norm(nxt - cur[0], axis=1))))
        s_cur, s_nxt = arc_lengths(cur), arc_lengths(nxt)
        r = min(ramp, 0.25 * s_cur[-1])
        n = max(2, int(np.ceil(r / max(np.median(np.diff(s_cur)), 1e-9))))
        u = np.linspace(0.0, r, n + 1)
        a = points_at(cur, s_cur, s_cur[-1] - r + u)
        # the same fraction of each loop: corresponding points lie side by side
        b = points_at(nxt, s_nxt, s_nxt[-1] * (1 - (r - u) / s_cur[-1]))
        w = (u / r)[:, None]
        pieces.append(cur[s_cur < s_cur[-1] - r])
        pieces.append(((1 - w) * a + w * b)[:-1])  # ends where `nxt` starts
        cur = nxt
    s_cur = arc_lengths(cur)
    pieces.append(cur[s_cur <= s_cur[-1] - 0.5 * min(ramp, 0.25 * s_cur[-1])])
    return np.vstack(pieces)


def _turn(p):
    """Sign of the loop's signed area (+1 counter-clockwise)."""
    x, y = p[:, 0], p[:, 1]
    return 1.0 if float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) >= 0 else -1.0


def _open_at(p, i):
    """The closed loop p (first point == last) starting and ending at its point i."""
    ring = p[:-1]
    ring = np.vstack([ring[i:], ring[:i]])
    return np.vstack([ring, ring[:1]])
