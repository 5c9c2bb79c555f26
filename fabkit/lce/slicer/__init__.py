"""Director-following print paths: evenly spaced streamlines of a DirectorField.

Method (farthest-point streamline placement on a distance raster):
- a raster `dp` holds the distance of every cell to the accepted paths (up to a cutoff), and a
  static raster `db` the distance to the inset outline plus one line width (the outside acts as
  a virtual path one spacing beyond the last printable centre line) -- `raster`;
- each round seeds at the local maxima of min(dp, db) that are at least `seed * d` from
  everything (the first rounds seed along the interfaces, then along the outline where the director
  runs along it) -- `seeding`, traces all seeds at once with
  RK4 on the director tabulated as its nematic tensor (headless: the direction keeps the sign of the
  previous step; a compiled kernel) -- `tracing`, and accepts the traces farthest-first, each cut
  where it comes closer than `stop * d` to an accepted path (the cut point interpolated on the
  raster) and pruned when shorter than `min_length` -- `placement`;
- rounds repeat until no seed is left: later rounds are the gap filling;
- method 'evenly_spaced' replaces the interface seeds by a Jobard & Lefer (1997) front: start
  lines through `starts` points on each interface, then generation by generation new lines seeded
  exactly one line width beside the last ones (`seeding.front`); the rounds above then fill the gaps;
  with `gap` > 0 a front line also ends where the space between its neighbours on both sides (the
  nearest path and the one across the line from it) is narrower than `gap` line widths, so a line
  squeezed between two others ends at the same spacing as one converging on a single neighbour;
- method 'auto' slices the first layer (with staggered layers the first two) with each method and
  with the front ending its lines by that width (`auto_candidates`), and keeps the settings whose
  layers have the lowest Vector Slicer objective (`_first_layer`), then tries those settings
  `tightened` (a higher steering gain, no turn where a line is squeezed between two paths, the gaps
  filled) and keeps that where it scores lower; where over a quarter of the kept layer's length runs
  at the turn limit (a splaying director: each line held at the spacing of its tilted neighbour
  inherits the tilt) it tries them with the turns on a leash (`steer_leash`: a line moves at most
  that far off its streamline) and keeps, of those within `auto_margin` of the lowest objective, the
  lowest mean angle error; the other layers use them;
- with `end_reach` > 0 every open line end is then moved along its line, traced on along the
  director or trimmed back, to where the layer's Vector Slicer terms 5 h^2 + o^2 are lowest on a
  count raster of the printed bands (a gap cell weighted `end_gap_weight` more), never opening a
  gap, as far as the printed line reaches `end_overhang` line widths past the outline (closing the
  notches round ends leave along it); an end meeting that bound where the director runs within
  `edge` of it may run on beside it, until within `stop * d` of another path -- `ends`;
- with `fill_width` > 0 the gaps still at least that many line widths wide then get short
  streamlines, each kept when the gap it covers outweighs the overlap it makes -- `fill`;
- paths are simplified (Douglas-Peucker, `tolerance`); a staggered layer whose lines would mostly
  lie on the first layer's (`_repeats`: seeds moved along lines that the director varies across only
  start the same streamlines) is seeded beside the first layer's lines instead; with distinct layers
  and `through_gap_weight` > 0 the ends near holes through every layer are placed once more, a gap
  cell empty in every other layer gaining 1 + that weight as much (`placement.through_ends`);
- paths are ordered greedily by nearest end, with reversal, to keep travel short -- `ordering`;
- the slices that do not depend on each other (method 'auto''s candidates, each with its second
  staggered layer sliced ahead where that layer does not depend on the first, and the other
  staggered layers) run in up to `workers` forked processes, with the same results as in one
  process (one process when forking is not possible or not worth it) -- `workers`.
Paths are centre lines inside the outline inset by half a line width, so the printed line ends
on the outline; only the ends pass may print a line end up to `end_overhang` line widths past it.
Everything is deterministic (no random seeds; ties broken by raster index). Lengths in mm, angles
in radians.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

from fabkit.lce.slicer.ordering import order_paths, stack_layers
from fabkit.lce.slicer.placement import place, place_from, place_streamlines, through_ends
from fabkit.lce.slicer.polyline import even_points, path_length, resample, simplify
from fabkit.lce.slicer.seeding import edge_seeds, shift_seeds
from fabkit.lce.slicer.tracing import director_table, trace
from fabkit.lce.slicer.workers import Pool, worth_forking
from fabkit.results import Outcome

__all__ = [
    "SliceSettings",
    "Toolpaths",
    "edge_seeds",
    "even_points",
    "order_paths",
    "path_length",
    "place_streamlines",
    "resample",
    "simplify",
    "slice_field",
    "trace",
]


@dataclass(frozen=True)
class SliceSettings:
    """What the slicer needs (mm, radians). The first block comes from the recipe (the toolpath stage
    passes every value); the second holds constants of the method."""

    line_width: float  # path spacing d
    layers: int
    layer_mode: str  # 'same' | 'alternate' | 'shift' (odd layers seeded half a spacing aside)
    method: str  # 'interface' (seeds along interfaces) | 'evenly_spaced' (Jobard-Lefer front) | 'auto'
    step: float  # RK4 step
    grid: float  # distance raster cell, in line widths
    stop: float  # cut a path where it comes within stop * d of another
    seed: float  # seed only where the free distance is >= seed * d
    min_length: float  # prune paths shorter than this
    tolerance: float  # simplification tolerance
    steer_max: float  # largest turn off the director for spacing control, rad (0: pure streamlines)
    stride: int  # interleaved batches of the interface seeds
    edge: float  # seed on the inset outline where the director is within this of its tangent, rad (0: off)
    test: float  # evenly_spaced: a front line stops within test * d of another
    starts: int  # evenly_spaced: start lines per interface (evenly along it; 0: edge lines only)
    front_seed: float  # evenly_spaced: a candidate must be this many d from every line (its parent is d away)
    ramp: float  # nested closed loops joined into a spiral, ramping over this many d (0: loops kept)

    phase: float = 0.0  # seeds along the outline and interfaces moved by this many spacings (stagger)
    front_phase: float = 0.0  # evenly_spaced: the front's candidates moved along their parent (stagger)
    inset: float = 0.5  # centre lines stay this many line widths inside the outline
    reach: float = 1.5  # the path distance raster's cutoff, in line widths (steering sees paths this near)
    max_rounds: int = 60
    max_seeds: int = 400  # seeds traced per round (the farthest ones)
    steer_gain: float = 2.0  # turn (rad) per relative spacing error
    steer_squeezed: bool = False  # no turn between two paths less than 2 d apart together
    steer_leash: float = math.inf  # the turns move a line at most this many d off its streamline
    block: float = 2.0  # at most one seed per block x block line widths per round
    interface_seeds: bool = True
    every: float = 2.0  # evenly_spaced: candidate seeds every `every` line widths along a parent
    choose_grid: float = 0.25  # method 'auto': quality raster cell, in line widths
    # method 'auto': the evenly_spaced variant ending lines by the gap width: test, gap, and prune
    # length in line widths (at most: shorter fill pieces close the wedges those ends leave)
    auto_ends: tuple = (0.3, 1.3, 1.5)
    auto_margin: float = 0.92  # method 'auto': that variant is kept below this share of the best other
    # method 'auto': the picked settings tried again with this steering gain and the gaps this many d
    # wide filled (`tightened`), kept when their objective is lower (() : not tried)
    auto_tight: tuple = (6.0, 0.4)
    # method 'auto': where more than this share of the kept layer's length runs at the turn limit
    # (above 0.8 steer_max), the same with the turns on each of these leashes (steer_leash); of
    # those and the kept one, within auto_margin of the lowest objective, the lowest mean angle
    # error is kept (() : not tried)
    auto_leash: tuple = (0.25, (1.0, 1.25))
    gap: float = 0.0  # evenly_spaced: a front line also stops where its two neighbours are < gap * d apart
    workers: int = 3  # processes (this one too) for the independent slices (candidates, layers); 1: here
    end_reach: float = 0.0  # line ends moved by up to this many d to lower the objective (`ends`; 0: off)
    end_overhang: float = 0.0  # those ends may print up to this many d past the outline (0.5: centre on it)
    end_gap_weight: float = 1.0  # a gap cell closed counts this much over the objective's (`ends`, `fill`)
    through_gap_weight: float = 0.0  # and 1 + this much where every other distinct layer is empty too
    fill_width: float = 0.0  # gaps at least this many d wide get short lines (`fill`; 0: off)
    fill_length: float = 1.0  # those lines at least this many d long


@dataclass(kw_only=True)
class Toolpaths(Outcome):
    """Print paths per layer, in print order, mm. `layers[k][j]` is an (n, 2) array. success: some
    path fits; iterations: placement rounds and front generations over the layers sliced."""

    layers: list
    line_width: float
    settings: SliceSettings

    def all_paths(self):
        return [p for layer in self.layers for p in layer]


STAGGER = (0.0, 0.5, 0.25, 0.75)  # seed phases of the distinct layers, in spacings


def slice_field(fld, cfg: SliceSettings, progress=None) -> Toolpaths:
    """Print paths for every layer of a DirectorField, in print order (mm).

    layer_mode: 'same' (every layer identical), 'alternate' (odd layers print the same paths in
    reverse order and direction), 'shift' (odd layers are sliced again, seeded half a spacing
    beside the even layer's paths), 'stagger' (up to four distinct layers, the seeds along the
    outline and the interfaces moved by 0, 1/2, 1/4, 3/4 of a spacing: one layer's line ends and
    gaps fall under another's lines; a field seeded from neither is seeded that far beside the
    first layer's paths instead). `progress(msg)`, when given, is told each layer sliced."""
    t0 = time.perf_counter()
    director_table(fld, cfg.step)  # built before the workers fork: they share it
    with Pool(fld, cfg.workers if worth_forking(fld, cfg.line_width) else 1) as pool:
        cfg, raw, rounds, second, base = _first_layer(fld, cfg, pool)
        first = [simplify(p, cfg.tolerance) for p in raw]
        distinct = [first]
        _tell(progress, cfg, distinct, t0)
        if cfg.layer_mode == "shift" and cfg.layers > 1:
            raw, more = place(fld, cfg, initial_seeds=shift_seeds(_beside_what(first, cfg), cfg.line_width))
            distinct.append([simplify(p, cfg.tolerance) for p in raw])
            rounds += more
            _tell(progress, cfg, distinct, t0)
        elif cfg.layer_mode == "stagger":
            done = [second] if second is not None else []  # sliced already by method 'auto'
            jobs = [(cfg, phase, first, base) for phase in STAGGER[1 + len(done) : cfg.layers]]
            for raw, more in [*done, *pool.map(_staggered, jobs)]:
                distinct.append([simplify(p, cfg.tolerance) for p in raw])
                rounds += more
                _tell(progress, cfg, distinct, t0)
    if cfg.through_gap_weight > 0 and cfg.end_reach > 0 and len(distinct) > 1:
        distinct = through_ends(fld, cfg, distinct)
    layers = stack_layers(distinct, cfg.layers, cfg.layer_mode, fld.domain.bounds[:2])
    ok = any(layers)
    return Toolpaths(
        layers=layers,
        line_width=cfg.line_width,
        settings=cfg,
        success=ok,
        message="ok" if ok else "no path fits the shape",
        iterations=rounds,
        seconds=time.perf_counter() - t0,
    )


METHODS = ("interface", "evenly_spaced")


def auto_candidates(cfg):
    """The settings method 'auto' tries: each method as configured, and evenly_spaced ending its lines
    by the width left between both neighbours (`auto_ends`: test, gap, the prune length at most that
    many line widths) unless that rule is already on."""
    out = [replace(cfg, method=m) for m in METHODS]
    if cfg.gap <= 0:
        test, gap, widths = cfg.auto_ends
        shortest = min(cfg.min_length, widths * cfg.line_width)
        out.append(replace(cfg, method="evenly_spaced", test=test, gap=gap, min_length=shortest))
    return out


def _first_layer(fld, cfg, pool):
    """(settings with the method resolved, the first layer's paths, rounds, the second staggered
    layer's (paths, rounds) or None, the first layer's own (rounds, first lines): `_staggered`).
    Method 'auto' slices the first layer -- and with staggered layers the second -- with every
    candidate (`auto_candidates`, side by side in `pool`) and keeps
    the one with the lowest Vector Slicer objective (path_quality, on a raster of `choose_grid` line
    widths; the mean of both layers); a tie keeps the first. The front ending its lines by the gap
    width must score below `auto_margin` of the others: the coarse raster does not show all the
    overlap its ends stack through the layers. The one kept is then sliced again `tightened` and
    replaced when that scores lower (`auto_tight`), and, where its lines run at the turn limit, on
    each leash of `auto_leash` (`_at_turn_limit`, `_mean_error`)."""
    if cfg.method != "auto":
        raw, rounds, start = place_from(fld, cfg)
        return cfg, raw, rounds, None, (rounds, start)
    cands = auto_candidates(cfg)
    best, rounds = None, 0
    for c, (score, raw, n, second, start) in zip(cands, _score_all(fld, cands, cfg, pool)):
        rounds += n
        objective = score
        if c.gap > cfg.gap:
            score /= cfg.auto_margin
        if best is None or score < best[0]:
            best = (score, c, raw, second, (n, start), objective)
    if cfg.auto_tight:
        c = tightened(best[1])
        score, raw, n, second, start = _score_all(fld, [c], cfg, pool)[0]
        rounds += n
        if score < best[5]:
            best = (score, c, raw, second, (n, start), score)
    if cfg.auto_leash and best[1].steer_leash == math.inf and cfg.steer_max > 0:
        share, leashes = cfg.auto_leash
        if _at_turn_limit(fld, best[2], best[1]) > share:
            cands = [replace(best[1], steer_leash=x) for x in leashes]
            tries = [best]
            for c, (score, raw, n, second, start) in zip(cands, _score_all(fld, cands, cfg, pool)):
                rounds += n
                tries.append((score, c, raw, second, (n, start), score))
            low = min(t[5] for t in tries)  # within the margin of the lowest objective, the angle decides
            near = [t for t in tries if t[5] * cfg.auto_margin <= low]
            best = min(near, key=lambda t: _mean_error(fld, t[1], t[2], t[3]))
    return best[1], best[2], rounds, best[3], best[4]


def _at_turn_limit(fld, raw, cfg):
    """The share of the paths' length more than 0.8 steer_max off the director."""
    from fabkit.lce.path_quality import angle_errors

    dl, err = angle_errors(fld, raw, 0.25 * cfg.line_width)
    return float(dl[err > 0.8 * cfg.steer_max].sum() / max(dl.sum(), 1e-300))


def _mean_error(fld, cfg, raw, second):
    """The length-weighted mean angle error of the first layer's paths and the second's (or None)."""
    from fabkit.lce.path_quality import angle_errors

    dl, err = angle_errors(fld, raw + (list(second[0]) if second is not None else []), 0.25 * cfg.line_width)
    return float((dl * err).sum() / max(dl.sum(), 1e-300))


def tightened(cfg):
    """Method 'auto''s tighter variant of the settings it picked (`auto_tight`: steering gain, gap
    width filled): the spacing held closer (a proportional turn leaves a spacing error of
    turn / gain where lines diverge or converge), no turn where a line is squeezed between two paths,
    and short lines in the gaps at least that wide (`fill`)."""
    gain, width = cfg.auto_tight
    return replace(cfg, steer_gain=gain, steer_squeezed=True, fill_width=width)


def _score_all(fld, cands, cfg, pool):
    """`_scored` for every candidate, side by side in `pool`: with staggered layers each candidate's
    first and second layers are separate jobs (the second sliced ahead, `_ahead`), so the two layers
    of one candidate run at once."""
    if cfg.layer_mode != "stagger" or cfg.layers < 2:
        return pool.map(_auto_job, [("first", c, cfg) for c in cands])
    jobs = [(kind, c, cfg) for c in cands for kind in ("first", "ahead")]
    out = pool.map(_auto_job, jobs)
    return [_scored(fld, c, cfg, first, ahead) for c, first, ahead in zip(cands, out[::2], out[1::2])]


def _auto_job(fld, kind, c, cfg):
    """One job of `_score_all`: the candidate's first layer, scored ('first': (objective, paths,
    rounds, None, first lines)), or its second layer sliced ahead ('ahead': `_ahead`)."""
    if kind == "ahead":
        return _ahead(fld, c)
    from fabkit.lce.path_quality import layer_quality

    raw, n, start = place_from(fld, c)
    paths = [simplify(p, cfg.tolerance) for p in raw]
    return layer_quality(fld, paths, cfg.line_width, cfg.choose_grid)["vs_objective"], raw, n, None, start


def _scored(fld, c, cfg, first, ahead):
    """(Vector Slicer objective, paths, rounds, second layer, first lines) of the candidate c from its
    first layer's job and its second layer sliced ahead: the objective is the mean over the first two
    layers and the second layer's (paths, rounds) comes along: one layer does not show the gaps they
    share."""
    from fabkit.lce.path_quality import layer_quality

    score, raw, n, _, start = first
    paths = [simplify(p, cfg.tolerance) for p in raw]
    second = _staggered(fld, c, STAGGER[1], paths, (n, start), ahead)
    lay = [simplify(p, cfg.tolerance) for p in second[0]]
    score2 = layer_quality(fld, lay, cfg.line_width, cfg.choose_grid)["vs_objective"]
    return 0.5 * (score + score2), raw, n, second, start


def _ahead(fld, c):
    """The second staggered layer of the settings c sliced without the first, where `_staggered` would
    slice it so: ('moved', paths, rounds, first lines) with the seeds moved; ('front', paths, rounds)
    with the front's candidates moved, for the gap-ended front whose moved seeds move no first line;
    None when the method has no seeds along lines (that layer is seeded beside the first) or the
    moved seeds move none of the other front's first lines."""
    from fabkit.lce.slicer.placement import _identical, first_lines
    from fabkit.lce.slicer.seeding import has_line_seeds

    if not has_line_seeds(fld, c):
        return None
    moved = replace(c, phase=STAGGER[1])
    if c.method == "evenly_spaced" and _identical(first_lines(fld, moved), first_lines(fld, c)):
        return ("front", *place(fld, replace(moved, front_phase=STAGGER[1]))) if c.gap > 0 else None
    return ("moved", *place_from(fld, moved))


def _tell(progress, cfg, distinct, t0) -> None:
    """One progress line for the layer just sliced (the last of `distinct`)."""
    if progress is None:
        return
    k, n = len(distinct), cfg.layers
    rest = "; the other layers repeat it" if k == n_distinct(cfg) < n else ""
    progress(f"layer {k} of {n} sliced: {len(distinct[-1])} paths, {time.perf_counter() - t0:.1f} s{rest}")


def n_distinct(cfg) -> int:
    """How many layers are sliced (the rest repeat them)."""
    if cfg.layer_mode == "shift":
        return min(cfg.layers, 2)
    return min(cfg.layers, len(STAGGER)) if cfg.layer_mode == "stagger" else 1


def _staggered(fld, cfg, phase, first, base=None, ahead=None):
    """One staggered layer: the method's seeds moved by `phase` spacings along the outline and the
    interfaces; where that gives the first layer's lines again (`_repeats`) and the front ends its
    lines by the gap width, the front's candidates moved by `phase` of their spacing along their
    parents (with the nearest-line ends those layers stack their overlaps: A- 1.3 % in every layer);
    where that repeats them too, seeds `phase` spacings beside `first`. `base`: (rounds, first
    lines) of the layer `first` was sliced from (`place_from`), or None; `ahead`: the moved layer
    sliced already (`_ahead`), or None."""
    from fabkit.lce.slicer.seeding import has_line_seeds

    moved = replace(cfg, phase=phase)
    if has_line_seeds(fld, cfg):
        front = ahead is not None and ahead[0] == "front"  # the same first lines, known already
        raw, rounds = (None, base[0]) if front else _moved_layer(fld, moved, base, ahead and ahead[1:])
        if raw is not None and not _repeats(raw, first, cfg.line_width):
            return raw, rounds
        if cfg.method == "evenly_spaced" and cfg.gap > 0:  # the first lines again: move the candidates
            raw, more = ahead[1:] if front else place(fld, replace(moved, front_phase=phase))
            if not _repeats(raw, first, cfg.line_width):
                return raw, rounds + more
    return place(fld, moved, initial_seeds=shift_seeds(_beside_what(first, cfg), cfg.line_width, phase))


def _moved_layer(fld, moved, base, ahead=None):
    """(paths, rounds) of the layer sliced with `moved` (or taken from `ahead`, that layer sliced
    already: (paths, rounds, first lines)); (None, base's rounds) when its first lines come out as
    base's byte for byte: that layer would be base's again (same lines)."""
    from fabkit.lce.slicer.placement import _identical

    if ahead is not None:
        raw, rounds, start = ahead
        same = base is not None and base[1] is not None and start is not None and _identical(start, base[1])
        return (None, base[0]) if same else (raw, rounds)
    if base is None or base[1] is None:
        return place(fld, moved)
    raw, rounds, _ = place_from(fld, moved, repeat_of=base[1])
    return (raw, rounds) if raw is not None else (None, base[0])


def _beside_what(first, cfg):
    """The paths a shifted layer is seeded beside: the front grows from one line (beside the longest
    path), the interface method traces beside every path."""
    return [max(first, key=path_length)] if cfg.method == "evenly_spaced" and first else first


def _repeats(raw, first, d, tol=0.1, share=0.5):
    """Whether more than `share` of the paths `raw` (by length, points a line width apart) lies within
    `tol` line widths of the points of the paths `first` (tol apart: a point on them is within tol / 2
    of one): that layer would print the first's lines again, its gaps and overlaps over the first's.
    Seeds moved along the lines of a director that varies only across them start the same
    streamlines (the lines beside a straight fold line), so moving the seeds does not always move
    the lines."""
    import numpy as np
    from scipy.spatial import cKDTree

    pts = [resample(p, d) for p in raw if len(p) > 1]
    ref = [resample(p, tol * d) for p in first if len(p) > 1]
    if not pts or not ref:
        return not pts
    tree = cKDTree(np.vstack(ref), balanced_tree=False, compact_nodes=False)  # built once, queried once
    dist = tree.query(np.vstack(pts), distance_upper_bound=tol * d)[0]
    return bool(np.mean(np.isfinite(dist)) > share)
