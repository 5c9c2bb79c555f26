"""The slicer's shortcuts change no path: fill lanes halted where their cut ends, the tabulated
director against the field's own, a front batch traced a few seeds at a time against the whole
batch at once, a staggered layer whose first lines repeat the first
layer's not sliced again, the band count raster against a brute-force count (and one path's cells
counted in a window), the front's halt
test against the full gap distance."""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely
from shapely.geometry import box
from toolpath_fields import slice_settings, strip

from fabkit.lce import slicer
from fabkit.lce.slicer import placement, seeding, tracing


def _same(a, b) -> bool:
    return len(a.layers) == len(b.layers) and all(
        len(la) == len(lb) and all(np.array_equal(p, q) for p, q in zip(la, lb))
        for la, lb in zip(a.layers, b.layers)
    )


def test_a_batch_traced_a_few_seeds_at_a_time_gives_the_paths_of_the_whole_batch(monkeypatch):
    f = strip("A-", 1.5, 3.0)
    cfg = dataclasses.replace(slice_settings(0.25, 2, method="evenly_spaced"), workers=1)
    calls = {"chunked": 0}
    traced = placement.Canvas.trace

    def counted(self, *a, **k):
        calls["chunked"] += 1
        return traced(self, *a, **k)

    monkeypatch.setattr(placement.Canvas, "trace", counted)
    chunked = slicer.slice_field(f, cfg)
    n = calls["chunked"]
    monkeypatch.setattr(placement, "GROW_CHUNK", 10**9)
    whole = slicer.slice_field(f, cfg)
    assert _same(chunked, whole) and sum(map(len, whole.layers)) > 20
    assert n > calls["chunked"] - n  # more, smaller batches


def test_fill_lanes_halted_at_their_cut_give_the_paths_traced_to_the_end(monkeypatch):
    f = strip("S+", 1.5, 3.0)
    cfg = dataclasses.replace(slice_settings(0.25, 2, method="interface"), workers=1)
    traced, points = placement.Canvas.trace, {True: 0, False: 0}

    def fill(self, seeds, halt=None, untraced=None, steer=None, to_the_end=False):
        # the fill rounds are the only callers that pass `untraced`
        if untraced is None:
            return traced(self, seeds, halt, untraced, steer)
        out = traced(self, seeds, None if to_the_end else halt, untraced, steer)
        points[to_the_end] += sum(map(len, out[0]))
        return out

    monkeypatch.setattr(placement.Canvas, "trace", fill)
    halted = slicer.slice_field(f, cfg)
    monkeypatch.setattr(placement.Canvas, "trace", lambda *a, **k: fill(*a, **k, to_the_end=True))
    assert _same(halted, slicer.slice_field(f, cfg)) and sum(map(len, halted.layers)) > 10
    assert points[False] < 0.8 * points[True]  # the halted lanes traced less


def test_the_tabulated_director_is_the_field_director():
    rng = np.random.default_rng(3)
    for cls in ("S+", "A-"):
        f = strip(cls, 2.0, 4.0)
        tab = tracing.director_table(f, 0.05)
        q = np.column_stack([rng.uniform(0.1, 3.9, 500), rng.uniform(-1.9, 1.9, 500)])
        n = f.director(q[:, 0], q[:, 1])
        t = np.array([tracing._director(tab.n, tab.j0, tab.i0, tab.per_mm, *p, *r) for p, r in zip(q, n)])
        # turned to the field's own sign (angle from the cross and dot products: t is unit to 5e-5)
        err = np.degrees(np.arctan2(n[:, 0] * t[:, 1] - n[:, 1] * t[:, 0], np.sum(n * t, axis=1)))
        far = np.abs(q[:, 1]) > 0.1  # the arc profile's square-root edges lie on y = 0 and y = +-w
        assert np.abs(err[far]).max() < 0.05 and np.abs(err).max() < 2.0
        assert np.all(np.abs(np.hypot(t[:, 0], t[:, 1]) - 1) < 5e-5)
    poly = box(0, -2, 4, 2)
    shapely.prepare(poly)
    (p,), (i0,) = tracing.trace(f, poly, np.array([[2.0, -1.0]]), 0.05, 20.0)
    assert i0 > 0 and np.all(np.abs(p[:, 1] + 1.0) < 1e-12)  # A-'s uniform half: a straight line along x
    assert abs(p[0, 0]) < 1e-4 and abs(p[-1, 0] - 4.0) < 1e-4  # ends on the outline (bisection: h / 4096)


def test_a_staggered_layer_whose_first_lines_repeat_is_not_sliced_again(monkeypatch):
    # lines along the interface and the lower edge: seeds moved by one RK4 step trace the same points
    f = strip("A-", 1.0, 3.0)
    c = dataclasses.replace(slice_settings(0.2, 4, method="evenly_spaced"), workers=1)
    raw, rounds, start = placement.place_from(f, c)
    moved = dataclasses.replace(c, phase=0.25)
    assert placement.place_from(f, moved, repeat_of=start)[:2] == (None, None)
    full = placement.place(f, moved)  # the slice skipped: the first layer again, byte for byte
    assert len(full[0]) == len(raw) and all(np.array_equal(p, q) for p, q in zip(full[0], raw))
    assert full[1] == rounds
    first = [slicer.simplify(p, c.tolerance) for p in raw]
    with_base = slicer._staggered(f, c, 0.25, first, (rounds, start))
    without = slicer._staggered(f, c, 0.25, first)
    assert with_base[1] == without[1] and len(with_base[0]) == len(without[0])
    assert all(np.array_equal(p, q) for p, q in zip(with_base[0], without[0]))


def test_band_counts_mark_the_cells_within_half_a_width_of_the_resampled_points():
    from fabkit.lce import path_quality as pq
    from fabkit.lce.slicer.polyline import resample

    rng = np.random.default_rng(3)
    for dom in (box(0.01, -0.02, 2.3, 1.7), box(0.01, -0.02, 2.3, 1.7).union(box(1.0, 1.0, 3.0, 2.5))):
        paths = [np.column_stack([rng.uniform(0, 3, 6), rng.uniform(0, 2.5, 6)]) for _ in range(8)]
        paths.append(np.array([[0.0, 0.48], [2.3, 0.48]]))  # along a row of cell centres
        for d, grid in ((0.2, 0.125), (0.25, 0.25), (0.3, 0.5)):
            count, inside, _ = pq.band_counts(dom, paths, d, grid)
            h = grid * d
            ny, nx = count.shape
            xc = dom.bounds[0] + (np.arange(nx) + 0.5) * h
            yc = dom.bounds[1] + (np.arange(ny) + 0.5) * h
            want = np.zeros((ny, nx), int)
            for p in paths:
                q = resample(p, 0.5 * h)
                dist = np.hypot(xc[None, :, None] - q[:, 0], yc[:, None, None] - q[:, 1])
                want += (dist <= 0.5 * d).any(axis=2)
            assert np.array_equal(count, want) and count.max() >= 3  # paths cross
            X, Y = np.meshgrid(xc, yc)
            assert np.array_equal(inside, shapely.contains_xy(dom, X, Y))
            for p in paths:  # one path's cells, counted in a window round it, as on the whole raster
                i, j = pq.band_cells(p, *dom.bounds[:2], h, 0.5 * d, count.shape)
                one = pq.band_counts(dom, [p], d, grid)[0]
                assert len(i) > 0 and np.array_equal(np.column_stack([i, j]), np.argwhere(one))


def test_the_front_halt_test_is_the_gap_distance_below_the_limit():
    f = strip("A-", 1.0, 3.0)
    c = dataclasses.replace(slice_settings(0.2, 1, method="evenly_spaced"), workers=1, gap=1.3, test=0.3)
    canvas = placement.Canvas(f, c)
    gen = seeding.front_first(canvas, c)
    canvas.grow(seeding._beside(f, gen, c.line_width, c.every), 0.95, c.test * c.line_width)
    p = np.random.default_rng(5).uniform((0, -1), (3, 1), (20000, 2))
    for limit in (0.06, 0.11, 0.2):
        assert np.array_equal(tracing.halts(canvas.halt(limit), p), canvas.near(p) < limit)
