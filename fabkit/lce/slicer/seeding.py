"""Where streamlines start: along the outline and the interfaces (method 'interface'), a
Jobard & Lefer front (method 'evenly_spaced'), the farthest free cells (gap filling) and half a
spacing beside another layer's paths (layer mode 'shift').

The strategies that trace work on a `Canvas` (fabkit.lce.slicer.placement): one layer being
filled, with its distance rasters and the paths accepted so far."""

from __future__ import annotations

import math

import numpy as np

from fabkit.lce.slicer.polyline import arc_lengths, even_points, points_at, resample
from fabkit.lce.slicer.tracing import inside


def outline_rings(poly):
    """Every exterior and interior ring of a (multi)polygon, as shapely LinearRings."""
    import shapely

    return [r for g in shapely.get_parts(poly) for r in [g.exterior, *g.interiors]]


def _rings(poly):
    """Coordinates of every ring of a (multi)polygon (`outline_rings`)."""
    return [np.asarray(r.coords) for r in outline_rings(poly)]


def edge_seeds(fld, poly, d, max_angle, phase=0.0):
    """Seeds every line width along the inset outline (nudged just inside it) where the director
    runs within max_angle of the outline on both sides of the seed (the chords to its neighbours
    along the ring: at a corner the mean of two sides is no tangent): the streamline through them is
    the contour-parallel line next to the outline, so the printed line lies exactly along the edge."""
    out = []
    for ring in _rings(poly):
        q = even_points(ring, d, phase)
        if len(q) < 2:
            continue
        n = fld.director(q[:, 0], q[:, 1])
        ok = np.ones(len(q), bool)
        for t in (np.roll(q, -1, axis=0) - q, q - np.roll(q, 1, axis=0)):
            t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
            ok &= np.abs(np.sum(n * t, axis=1)) >= math.cos(max_angle)
        t = np.roll(q, -1, axis=0) - np.roll(q, 1, axis=0)  # the inward normal from both neighbours
        t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
        inward = np.column_stack([-t[:, 1], t[:, 0]])
        inward *= np.where(inside(poly, q + 1e-4 * inward), 1.0, -1.0)[:, None]
        q = q + 1e-6 * inward
        out.append(q[ok & inside(poly, q)])
    return np.vstack(out) if out else np.zeros((0, 2))


def edge_rings(fld, poly, d, max_angle, step):
    """The rings of the inset outline (points `step` apart, closed) that the director follows all
    round within max_angle (breaks shorter than a line width, at outline corners, bridged): there
    the line next to the outline is the inset ring itself, where a streamline would drift off an
    outline that is not quite a streamline (a pixel outline)."""
    out = []
    for ring in _rings(poly):
        q = resample(ring, step)
        if len(q) < 4:
            continue
        # cyclic tangent (q[-1] == q[0]) over +-d/2: a pixel outline's steps average out
        k = max(1, min(int(round(0.5 * d / step)), (len(q) - 1) // 4))
        t = np.roll(q[:-1], -k, axis=0) - np.roll(q[:-1], k, axis=0)
        t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
        n = fld.director(q[:-1, 0], q[:-1, 1])
        ok = np.abs(np.sum(n * t, axis=1)) >= math.cos(max_angle)
        if all(m * step < d for _, m in _runs(~ok)):
            out.append(q)
    return out


def _runs(ok):
    """(first index, length) of the runs of the cyclic mask ok; [(0, len)] when it holds everywhere."""
    m = len(ok)
    if ok.all():
        return [(0, m)]
    start = int(np.argmin(ok))  # a False point: no run wraps past it
    good = ok[(np.arange(m) + start) % m].astype(int)
    edges = np.diff(np.concatenate([[0], good, [0]]))
    a, b = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    return [((i + start) % m, j - i) for i, j in zip(a, b)]


def batches(seeds, stride):
    """Seeds in `stride` interleaved batches: traced one batch after the other, each path is steered
    against its already accepted neighbour (a vectorised sweep)."""
    seeds = np.asarray(seeds, float).reshape(-1, 2)
    return [seeds[k::stride] for k in range(stride)] if len(seeds) else []


def interface_batches(fld, poly, cfg):
    """Method 'interface': seeds every line width along each interface, then on the inset outline
    where the director runs along it, each in interleaved batches. The interface lines go first: they
    set the spacing where the director is uniform beside an interface (A+), which lines traced in
    from the outline would cross at any offset."""
    d = cfg.line_width
    seeds = []
    if cfg.interface_seeds:
        for itf in fld.interfaces:
            s = even_points(np.asarray(itf, float), d, cfg.phase)
            seeds.append(s[inside(poly, s)])
    out = batches(np.vstack(seeds) if seeds else np.zeros((0, 2)), cfg.stride)
    if cfg.edge > 0:
        out += batches(edge_seeds(fld, poly, d, cfg.edge, cfg.phase), cfg.stride)
    return out


def has_line_seeds(fld, cfg) -> bool:
    """Whether the method seeds along the interfaces or the outline (so a phase moves its lines)."""
    if cfg.interface_seeds and len(fld.interfaces):
        return True
    if cfg.edge <= 0:
        return False
    poly = fld.domain.buffer(-cfg.inset * cfg.line_width)
    return len(edge_seeds(fld, poly, cfg.line_width, cfg.edge)) > 0


def farthest_seeds(canvas, cfg, tried):
    """The local maxima of the free distance min(to paths, to outline) that are at least `seed * d`
    from everything, at most one per block x block line widths and `max_seeds` in all, farthest
    first; cells in `tried` are skipped."""
    score = np.where(canvas.inside, np.minimum(canvas.ras.d, canvas.db), -1.0)
    block = max(1, int(round(cfg.block * cfg.line_width / canvas.ras.h)))
    ii, jj = _maxima(score, canvas.inside & ~tried, cfg.seed * cfg.line_width, block)
    if len(ii) == 0:
        return np.zeros((0, 2))
    top = np.argsort(-score[ii, jj], kind="stable")[: cfg.max_seeds]
    return np.column_stack([canvas.X[ii[top], jj[top]], canvas.Y[ii[top], jj[top]]])


def _maxima(score, mask, level, cell):
    """Local maxima of `score` inside `mask` and >= level, at most one per cell x cell block
    (deterministic: highest score, then lowest raster index)."""
    ii, jj = np.nonzero(mask & (score >= level))
    s = score[ii, jj]
    # the 3 x 3 maximum about each candidate (the raster's edge cells repeated), at the few candidates
    ny, nx = score.shape
    mx = s.copy()
    for di in (-1, 0, 1):
        i = np.minimum(np.maximum(ii + di, 0), ny - 1)
        for dj in (-1, 0, 1):
            np.maximum(mx, score[i, np.minimum(np.maximum(jj + dj, 0), nx - 1)], out=mx)
    top = s >= mx - 1e-12
    ii, jj, s = ii[top], jj[top], s[top]
    if len(ii) == 0:
        return ii, jj
    block = (ii // cell) * (score.shape[1] // cell + 1) + jj // cell
    order = np.lexsort((ii * score.shape[1] + jj, -s, block))
    b = block[order]
    keep = order[np.concatenate([[True], b[1:] != b[:-1]])]
    return ii[keep], jj[keep]


def shift_seeds(paths, d, frac=0.5):
    """Seeds `frac` of a spacing beside every path (one side), every line width along it."""
    out = []
    for p in paths:
        q = resample(p, d)
        if len(q) < 3:
            continue
        tng = np.gradient(q, axis=0)
        tng /= np.maximum(np.linalg.norm(tng, axis=1, keepdims=True), 1e-12)
        nrm = np.column_stack([-tng[:, 1], tng[:, 0]])
        # a consistent side: normal with a non-negative y (then x) component
        flip = (nrm[:, 1] < -1e-9) | ((np.abs(nrm[:, 1]) <= 1e-9) & (nrm[:, 0] < 0))
        nrm[flip] *= -1
        out.append(q + frac * d * nrm)
    return np.vstack(out) if out else np.zeros((0, 2))


# ---------------------------------------------------------------------------------------------
# method 'evenly_spaced'
# ---------------------------------------------------------------------------------------------
def front(canvas, cfg, seeds=None) -> int:
    """Evenly spaced streamlines after Jobard & Lefer (1997): start from the edge lines (inset rings
    the director follows all round, `edge_rings`, and streamlines from `edge_seeds`) and the
    streamlines through `starts` points spread evenly along each interface, then, generation by
    generation, seed candidates one line width beside every line of the last generation (every
    `every` d along it, both sides, offset along the local director normal); candidates at least
    `front_seed * d` from all lines and the outline are traced in one batch, each lane halted where
    it comes within `test * d` of an accepted line, and accepted in order (cut against the lines
    accepted before it, pruned below `min_length`). Each new line starts exactly d beside its
    parent. (On a translation-invariant pattern such as the strips each generation repeats the
    last one shifted, so the line ends still line up in rows; benchmarks/bench_toolpath.py.)
    With `seeds` given the first lines are the streamlines through them instead.
    Accepts the lines on the canvas; returns the number of generations grown."""
    return front_generations(canvas, cfg, front_first(canvas, cfg, seeds))


def front_first(canvas, cfg, seeds=None):
    """The front's first lines (`front`), accepted on the canvas; returns them."""
    d = cfg.line_width
    limit = cfg.test * d
    if seeds is None:
        return _front_first(canvas, cfg, limit)
    # the rings along the outline stay (they are the lines there); the rest grows from the seeds
    rings = edge_rings(canvas.fld, canvas.poly, d, cfg.edge, cfg.step) if cfg.edge > 0 else []
    return canvas.accept(rings) + canvas.grow(seeds, cfg.seed, limit)


def front_generations(canvas, cfg, gen) -> int:
    """Grow the front generation by generation from the lines `gen` (`front`); returns the number of
    generations grown."""
    d = cfg.line_width
    limit = cfg.test * d
    generations = 0
    while gen:
        # a candidate's parent is exactly d away, so it must be allowed closer than d
        cand = _beside(canvas.fld, gen, d, cfg.every, cfg.front_phase)
        gen = canvas.grow(cand, min(cfg.front_seed, 0.999), limit)
        generations += 1
    return generations


def _front_first(canvas, cfg, limit):
    """The front's first lines: the inset rings the director follows all round, the start lines, then
    the streamlines from the other edges (after the start lines, which set the spacing from the
    interfaces: lines traced in from the outline would cross them at any offset)."""
    d = cfg.line_width
    paths, edge = [], np.zeros((0, 2))
    if cfg.edge > 0:
        paths = canvas.accept(edge_rings(canvas.fld, canvas.poly, d, cfg.edge, cfg.step))
        edge = edge_seeds(canvas.fld, canvas.poly, d, cfg.edge, cfg.phase)
    starts = _front_starts(canvas, cfg.starts, bool(paths) or len(edge) > 0, cfg.phase * d)
    for seeds in (starts, edge):
        if len(seeds):
            paths += canvas.grow(seeds, cfg.seed, limit)
    return paths


def _front_starts(canvas, starts, have_edge_lines, shift=0.0):
    """`starts` points spread evenly along each interface (at least one when there are no edge
    lines), moved `shift` along it; the shape's representative point when there is nothing else
    to start from."""
    out = []
    for itf in canvas.fld.interfaces if starts > 0 or not have_edge_lines else ():
        itf = np.asarray(itf, float)
        s = arc_lengths(itf)
        t = np.minimum(s[-1] * (np.arange(max(starts, 1)) + 0.5) / max(starts, 1) + shift, s[-1])
        out.append(points_at(itf, s, t))
    if not out and not have_edge_lines:
        c = canvas.poly.representative_point()
        out.append(np.array([[c.x, c.y]]))
    return np.vstack(out) if out else np.zeros((0, 2))


def _beside(fld, lines, d, every, phase=0.0):
    """Candidates one line width beside every line (every `every` d along it, moved along it by
    `phase` of that spacing, both sides, along the local director normal)."""
    q = np.vstack([even_points(p, every * d, phase) for p in lines])
    n = fld.director(q[:, 0], q[:, 1])
    nrm = np.column_stack([-n[:, 1], n[:, 0]])
    cand = np.stack([q + d * nrm, q - d * nrm], axis=1).reshape(-1, 2)
    return cand[np.all(np.isfinite(cand), axis=1)]
