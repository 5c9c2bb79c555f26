"""Farthest-point placement of the streamlines of one layer (see the package doc)."""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import numpy as np

from fabkit.lce.slicer import seeding
from fabkit.lce.slicer.ends import GRID, Counts, tune_ends
from fabkit.lce.slicer.fill import gap_lines
from fabkit.lce.slicer.ordering import join_loops
from fabkit.lce.slicer.polyline import path_length, simplify
from fabkit.lce.slicer.raster import DistanceRaster, outline_distance
from fabkit.lce.slicer.tracing import Halt, Steer, inside, near, trace
from fabkit.parameters import ParameterError

GROW_CHUNK = 4  # seeds traced at a time by Canvas.grow


class Canvas:
    """One layer being filled: the outline inset by `inset` line widths, the distance raster of the
    accepted paths, the static distance to the inset outline plus one line width (the outside acts
    as a virtual path one spacing beyond the last printable centre line) and the accepted paths."""

    def __init__(self, fld, cfg):
        import shapely

        d = cfg.line_width
        poly = fld.domain.buffer(-cfg.inset * d) if cfg.inset > 0 else fld.domain
        if poly.is_empty or poly.area <= 0:
            raise ParameterError("line_width", f"got {d!r}; the shape has no room for a line that wide")
        shapely.prepare(poly)
        self.fld, self.cfg, self.poly = fld, cfg, poly
        self.ras = DistanceRaster(poly.bounds, cfg.grid * d, cfg.reach * d)
        self.X, self.Y, self.inside, self.db = outline_distance(self.ras, poly, d)
        self.max_length = 2.0 * fld.domain.length
        steer = Steer(self.ras, d, cfg.steer_gain, cfg.steer_max, cfg.steer_squeezed, cfg.steer_leash * d)
        self.steer = steer if cfg.steer_max > 0 else None
        self.paths = []

    def outline(self, p):
        """Nearest-cell lookup of the distance to the outline (outside -> -1)."""
        i, j = self.ras.cell(p)
        return self.db[i, j]

    def free(self, p):
        """Free distance at p: to the nearest accepted path or the outline, whichever is nearer."""
        return np.minimum(self.ras.sample(p), self.outline(p))

    def near(self, p):
        """Distance from p to the nearest accepted path, lowered where the space between the paths on
        both sides of p (the nearest one and the one across p from it) is narrower than `gap` line
        widths: min(D1, test d + D1 + D2 - gap d), so a front line ends where either is reached."""
        cfg = self.cfg
        return near(self.ras, cfg.gap, cfg.test, cfg.line_width, p)

    def halt(self, limit, ras=None):
        """The rule that ends a front lane where near(p) < limit (tracing.Halt), on the raster `ras`
        (default: the live one)."""
        cfg = self.cfg
        return Halt(self.ras if ras is None else ras, limit, cfg.gap, cfg.test, cfg.line_width)

    def trace(self, seeds, halt=None, untraced=None, steer=None):
        steer = self.steer if steer is None else steer
        return trace(self.fld, self.poly, seeds, self.cfg.step, self.max_length, steer, halt, untraced)

    def keep(self, run):
        self.ras.stamp(run)
        self.paths.append(run)

    def long_enough(self, run) -> bool:
        return run is not None and path_length(run) >= self.cfg.min_length

    def accept(self, lines):
        """Accept the given lines as they are (those long enough); returns them."""
        new = [p for p in lines if self.long_enough(p)]
        for p in new:
            self.keep(p)
        return new

    def grow(self, seeds, free, limit):
        """Trace the seeds inside the outline at least `free` line widths from everything as one
        batch, each lane halted within `limit` of an accepted path (as the paths stand before the
        batch); accept them in order (each cut at `limit` against those before it). Returns the
        accepted paths. The batch is traced `GROW_CHUNK` seeds at a time against a copy of the raster
        taken before it: the same lanes, but a seed whose place a line of the batch has taken by its
        turn (most of a front's seeds beside one line) is never traced."""
        d = self.cfg.line_width
        seeds = seeds[inside(self.poly, seeds)] if len(seeds) else seeds
        if len(seeds) == 0:
            return []
        seeds = seeds[self.free(seeds) >= free * d]
        ras, steer = self.ras, self.steer
        if len(seeds) > GROW_CHUNK:
            ras = copy.copy(self.ras)
            ras.d = self.ras.d.copy()
            steer = replace(steer, raster=ras) if steer is not None else None
        new = []
        for k in range(0, len(seeds), GROW_CHUNK):
            chunk = seeds[k : k + GROW_CHUNK]
            chunk = chunk[self.ras.sample(chunk) >= free * d]  # a line of this batch took the place
            traces, idx = self.trace(chunk, self.halt(limit, ras), steer=steer)
            for pth, i0 in zip(traces, idx):
                if len(pth) < 2:
                    continue
                if self.ras.sample(pth[i0 : i0 + 1])[0] < free * d:
                    continue
                run = cut(pth, i0, self.near(pth), limit)
                if self.long_enough(run):
                    self.keep(run)
                    new.append(run)
        return new


def cut(path, i0, dist, limit):
    """Run of `path` around index i0 where dist >= limit; ends interpolated onto dist = limit."""
    bad = dist < limit
    if bad[i0]:
        return None
    before = np.nonzero(bad[:i0])[0]
    after = np.nonzero(bad[i0 + 1 :])[0]
    a = before[-1] + 1 if len(before) else 0
    b = i0 + after[0] if len(after) else len(path) - 1
    run = path[a : b + 1]
    if a > 0:  # interpolate between the bad point a-1 and the good point a
        s = (dist[a] - limit) / max(dist[a] - dist[a - 1], 1e-12)
        run = np.concatenate([(path[a] + s * (path[a - 1] - path[a]))[None], run])
    if b < len(path) - 1:
        s = (dist[b] - limit) / max(dist[b] - dist[b + 1], 1e-12)
        run = np.concatenate([run, (path[b] + s * (path[b + 1] - path[b]))[None]])
    return run


def place_streamlines(fld, cfg, initial_seeds=None):
    """One layer of evenly spaced streamlines (unordered). Returns a list of (n, 2) arrays."""
    return place(fld, cfg, initial_seeds)[0]


def place(fld, cfg, initial_seeds=None):
    """(paths of one layer, rounds): the method's first lines (or the streamlines through
    `initial_seeds`: method evenly_spaced grows its front from them), then farthest-point rounds
    until no free cell is left; the open line ends moved by the objective when `end_reach` > 0
    (`ends.tune_ends`); nested closed loops joined into spirals when `ramp` > 0."""
    return place_from(fld, cfg, initial_seeds)[:2]


def first_lines(fld, cfg):
    """The front's first lines of a layer sliced with `cfg` (method evenly_spaced, `place_from`)."""
    return [p.copy() for p in seeding.front_first(Canvas(fld, cfg), cfg)]


def place_from(fld, cfg, initial_seeds=None, repeat_of=None):
    """(paths, rounds, the front's first lines or None) of one layer as `place` does it. With
    `repeat_of` the first lines of a layer sliced with the same settings but `phase` (which nothing
    after the first lines uses): (None, None, first lines) when these are the same byte for byte,
    since the rest of the layer would then repeat that layer exactly."""
    canvas = Canvas(fld, cfg)
    rounds, start = 0, None
    if cfg.method == "evenly_spaced":
        # the Jobard-Lefer front first (from the given seeds, if any); farthest-point rounds fill the rest
        first = seeding.front_first(canvas, cfg, initial_seeds)
        start = [p.copy() for p in first]
        if repeat_of is not None and _identical(start, repeat_of):
            return None, None, start
        rounds += seeding.front_generations(canvas, cfg, first)
        pending = []
    elif initial_seeds is not None:
        pending = seeding.batches(initial_seeds, cfg.stride)
    else:
        pending = seeding.interface_batches(fld, canvas.poly, cfg)
    rounds += _fill(canvas, cfg, pending)
    if cfg.end_reach > 0:
        canvas.paths = _tuned(fld, canvas, cfg, canvas.paths, cfg.min_length)
    if cfg.fill_width > 0:
        canvas.paths = _fill_gaps(fld, canvas, cfg)
    if cfg.ramp > 0:
        return join_loops(canvas.paths, cfg.line_width, cfg.ramp * cfg.line_width), rounds, start
    return canvas.paths, rounds, start


def _fill_gaps(fld, canvas, cfg):
    """The layer with short lines in its gaps (`fill.gap_lines`), their ends placed by the ends pass
    when `end_reach` > 0."""
    d = cfg.line_width
    lines = gap_lines(
        fld,
        canvas.poly,
        canvas.paths,
        d,
        cfg.step,
        cfg.stop,
        cfg.fill_width,
        cfg.fill_length * d,
        ratio=cfg.end_gap_weight,
    )
    paths = canvas.paths + lines
    if lines and cfg.end_reach > 0:
        new = range(len(canvas.paths), len(paths))
        paths = _tuned(fld, canvas, cfg, paths, cfg.fill_length * d, which=new)
    return paths


def _tuned(fld, canvas, cfg, paths, min_length, which=None):
    """`paths` with their ends (those of `which`, default all) moved by the ends pass
    (`ends.tune_ends`, by `end_rule`), up to `end_reach` line widths, inside `end_bound`."""
    reach = cfg.end_reach * cfg.line_width
    bound = end_bound(fld, cfg, canvas.poly)
    return tune_ends(
        fld, bound, paths, cfg.line_width, cfg.step, reach, reach, min_length, which=which, **end_rule(cfg)
    )


def through_ends(fld, cfg, layers):
    """The distinct layers with their line ends placed once more, one layer after the other (`_tuned`'s
    pass), where a gap cell closed that every other layer leaves empty gains 1 + `through_gap_weight`
    times as much: a hole through the whole sheet, which each layer's own objective does not see (the
    lines beside a fold line can meet tip to tip at the same places in every layer). Only the paths
    with an end within reach of such a hole move; those that do are simplified again."""
    from scipy.spatial import cKDTree

    d, reach = cfg.line_width, cfg.end_reach * cfg.line_width
    bound, rule = end_bound(fld, cfg), end_rule(cfg)
    layers = [list(lay) for lay in layers]
    counts = [Counts(fld.domain, lay, d, GRID) for lay in layers]  # kept up to date by tune_ends
    inside, h, x0, y0 = counts[0].inside, counts[0].h, counts[0].x0, counts[0].y0
    for k, lay in enumerate(layers):
        others = np.logical_and.reduce([c.count == 0 for j, c in enumerate(counts) if j != k]) & inside
        holes = np.argwhere(others & (counts[k].count == 0))
        ends = [(i, p[e]) for i, p in enumerate(lay) for e in (0, -1) if len(p) >= 2]
        if not len(holes) or not ends:
            continue
        # an end moves by the reach at most and prints half a width round it
        tree = cKDTree((holes[:, ::-1] + 0.5) * h + (x0, y0))
        dist = tree.query(np.array([q for _, q in ends]), distance_upper_bound=reach + 0.5 * d)[0]
        which = sorted({i for (i, _), r in zip(ends, dist) if np.isfinite(r)})
        if not which:
            continue
        moved = tune_ends(fld, bound, lay, d, cfg.step, reach, reach, cfg.min_length, which=which,
                          boost=cfg.through_gap_weight * others, counts=counts[k], **rule)  # fmt: skip
        for i in which:
            if not np.array_equal(moved[i], lay[i]):
                lay[i] = simplify(moved[i], cfg.tolerance)
    return layers


def end_bound(fld, cfg, inset=None):
    """Where the ends pass may take the line ends: the outline inset so that the printed line reaches
    at most `end_overhang` line widths past it (`inset`: the slicer's inset outline, when the ends
    reach no farther than it; 0.5: the outline itself)."""
    import shapely

    d, over = cfg.line_width, cfg.end_overhang
    if over >= 0.5:
        return fld.domain
    if over <= 0 and inset is not None:
        return inset
    bound = fld.domain.buffer(-(0.5 - over) * d)
    shapely.prepare(bound)
    return bound


def end_rule(cfg):
    """The ends pass's weighing and slide (`ends.tune_ends`): a gap cell closed counts `end_gap_weight`
    times its share of the objective; line ends run on along `end_bound` (`ends._slide`) up to
    `edge` between director and outline (the angle at which a line is taken to follow the outline),
    until within `stop` line widths of another path; never when the ends may reach the outline itself
    (`end_overhang` 0.5: they cover the edge that way) nor for pure streamlines (`steer_max` 0: no
    line leaves the director)."""
    off = cfg.end_overhang >= 0.5 or cfg.steer_max <= 0 or cfg.edge <= 0
    return {"ratio": cfg.end_gap_weight, "slide": () if off else (cfg.edge, cfg.stop * cfg.line_width)}


def _identical(paths, others) -> bool:
    """Whether two lists of paths are the same arrays in the same order, byte for byte."""
    same = (a.shape == b.shape and a.tobytes() == b.tobytes() for a, b in zip(paths, others))
    return len(paths) == len(others) and all(same)


def _fill(canvas, cfg, pending) -> int:
    """Trace the pending batches, then farthest-point seeds, round after round; returns the rounds."""
    tried = np.zeros(canvas.X.shape, bool)  # cells whose seed failed: never seed there again
    rounds = 0
    for _ in range(cfg.max_rounds + cfg.stride):
        seeds = pending.pop(0) if pending else np.zeros((0, 2))
        if len(seeds) == 0:
            seeds = seeding.farthest_seeds(canvas, cfg, tried)
            if len(seeds) == 0:
                break
        _accept_farthest_first(canvas, cfg, seeds, tried)
        rounds += 1
    return rounds


def _accept_farthest_first(canvas, cfg, seeds, tried):
    """Trace the seeds; accept the traces farthest first (free distance at the seed, ties by seed
    order), each cut within `stop * d` of an accepted path; mark the cells around failed seeds."""
    d = cfg.line_width
    free = canvas.free(seeds)
    limit = cfg.stop * d
    # a lane ends at its first point within `limit` of a path: the cut below keeps nothing beyond it
    halt = Halt(canvas.ras, limit)
    traces, idx = canvas.trace(seeds, halt, untraced=free < cfg.seed * d)  # these fail the seed check below
    for k in np.lexsort((np.arange(len(seeds)), -free)):
        pth, i0 = traces[k], idx[k]
        run = None
        if len(pth) >= 2:
            dist = canvas.ras.sample(pth)
            if min(dist[i0], canvas.outline(pth[i0 : i0 + 1])[0]) >= cfg.seed * d:
                run = cut(pth, i0, dist, limit)
        if canvas.long_enough(run):
            canvas.keep(run)
        else:
            _mark_tried(tried, canvas.ras, seeds[k], int(math.ceil(0.5 * d / canvas.ras.h)))


def _mark_tried(tried, ras, seed, r):
    ci = int((seed[1] - ras.y0) / ras.h)
    cj = int((seed[0] - ras.x0) / ras.h)
    tried[max(ci - r, 0) : ci + r + 1, max(cj - r, 0) : cj + r + 1] = True
