"""Short lines in the gaps a layer leaves (fabkit.lce.slicer.fill), no turn where a line is squeezed
between two paths, the turns on a leash, and method 'auto''s tighter and leashed variants kept only
by their rules."""

import math
from dataclasses import replace

import numpy as np
import pytest
from shapely.geometry import box
from toolpath_fields import slice_settings

from fabkit.lce import path_quality as pq
from fabkit.lce import slicer
from fabkit.lce.field import DirectorField
from fabkit.lce.slicer.ends import tune_ends
from fabkit.lce.slicer.fill import gap_lines
from fabkit.lce.slicer.raster import DistanceRaster
from fabkit.lce.slicer.tracing import Steer, _steered, trace

D = 0.2


def _uniform(shape):
    return DirectorField(shape, lambda x, y: np.zeros(np.broadcast(x, y).shape))


def _row(y, x0=0.1, x1=5.9):
    return np.column_stack([np.linspace(x0, x1, 30), np.full(30, y)])


def _band(rows):
    """A 6 mm long band along x (uniform director) with rows of lines at the heights `rows` (in d),
    the outermost ones just inside the inset outline."""
    lo, hi = min(rows) * D, max(rows) * D
    dom = box(0, lo - 0.5 * D - 0.01, 6, hi + 0.5 * D + 0.01)
    return _uniform(dom), dom.buffer(-0.5 * D), [_row(r * D) for r in rows]


def test_a_gap_one_line_wide_gets_a_line_along_its_middle():
    fld, inset, paths = _band([0, 1, 3, 4])  # rows 1 and 3: one line width of gap between their bands
    lines = gap_lines(fld, inset, paths, D, 0.05, 0.55, 0.6, D)
    assert len(lines) == 1
    line = lines[0]
    assert np.allclose(line[:, 1], 2 * D, atol=0.005)  # the raster rounds the peak of the distance
    assert line[:, 0].min() < 0.2 and line[:, 0].max() > 5.8  # from outline to outline
    before = pq.band_counts(fld.domain, paths, D)
    after = pq.band_counts(fld.domain, paths + lines, D)
    empty = [np.sum(c[1] & (c[0] == 0)) / np.sum(c[1]) for c in (before, after)]
    # as with the whole row printed: only the corners by the band ends stay empty
    full = pq.band_counts(fld.domain, paths + [_row(2 * D)], D)
    assert empty[0] > 0.2 and empty[1] < np.sum(full[1] & (full[0] == 0)) / np.sum(full[1]) + 0.002


def test_a_gap_narrower_than_the_fill_width_gets_none():
    fld, inset, paths = _band([0, 1, 2.5, 3.5])  # half a line width of gap
    assert gap_lines(fld, inset, paths, D, 0.05, 0.55, 0.6, D) == []
    assert len(gap_lines(fld, inset, paths, D, 0.05, 0.55, 0.4, D)) == 1


def test_a_gap_line_must_cover_more_gap_than_it_overlaps():
    fld, inset, paths = _band([0, 1, 3, 4])
    # the gap is only 1.2 mm long here: the rest of row 2 is printed, so a line along the whole row
    # would mostly overlap it; the line traced is cut where it comes near that piece
    paths.append(_row(2 * D, 1.5, 5.9))
    lines = gap_lines(fld, inset, paths, D, 0.05, 0.55, 0.6, D)
    assert len(lines) == 1 and lines[0][:, 0].max() < 1.5 - 0.5 * D
    # a fill line shorter than the prune length is not kept
    assert gap_lines(fld, inset, paths, D, 0.05, 0.55, 0.6, 1.5) == []


def test_the_ends_pass_moves_only_the_ends_of_the_paths_named():
    fld, inset, paths = _band([0, 1, 2])
    paths[2] = _row(2 * D, 0.1, 4.0)  # the top row ends early: a gap ahead of it
    moved = tune_ends(fld, inset, paths, D, 0.05, 1.5 * D, 1.5 * D, 3 * D)
    assert moved[2][-1, 0] > 4.0 + D
    kept = tune_ends(fld, inset, paths, D, 0.05, 1.5 * D, 1.5 * D, 3 * D, which=[0, 1])
    assert all(np.array_equal(a, b) for a, b in zip(kept, paths))


def test_no_turn_where_a_line_is_squeezed_between_two_paths():
    ras = DistanceRaster((0, -1, 4, 1), 0.25 * D, 1.5 * D)
    ras.stamp(np.array([[0.0, 0.0], [4.0, 0.0]]))
    ras.stamp(np.array([[0.0, 1.5 * D], [4.0, 1.5 * D]]))  # 1.5 d apart: no room for d on both sides

    def turn(y, squeezed):
        args = (ras.d, ras.x0, ras.y0, ras.h, D, 2.0, math.radians(8), 0.98 * ras.cutoff, squeezed)
        dx, dy = _steered(*args, math.inf, 0.0, 2.0, y, 0.05, 0.0)
        return math.degrees(math.atan2(dy, dx))

    assert turn(0.5 * D, False) == pytest.approx(8.0)  # away from the nearer path, at the limit
    assert turn(0.5 * D, True) == 0.0
    ras2 = DistanceRaster((0, -1, 4, 1), 0.25 * D, 1.5 * D)
    ras2.stamp(np.array([[0.0, 0.0], [4.0, 0.0]]))  # one path only: the spacing control as before
    args = (ras2.d, ras2.x0, ras2.y0, ras2.h, D, 2.0, math.radians(8), 0.98 * ras2.cutoff, True)
    assert math.degrees(math.atan2(*_steered(*args, math.inf, 0.0, 2.0, 0.5 * D, 0.05, 0.0)[::-1])) == pytest.approx(8.0)


def test_auto_keeps_the_tighter_variant_only_when_it_scores_lower(monkeypatch):
    fld = _uniform(box(0, 0, 3, 2))
    cfg = replace(slice_settings(D, 1), workers=1)
    for tight, kept in ((0.9e-3, True), (1e-3, False), (1.1e-3, False)):  # a tie keeps the first

        def scored(fld, kind, c, cfg, tight=tight):  # one layer: each candidate's only job
            return (tight if c.steer_squeezed else 1e-3), [_row(1.0)], 1, None, None

        monkeypatch.setattr(slicer, "_auto_job", scored)
        tp = slicer.slice_field(fld, cfg)
        assert (tp.settings.steer_gain, tp.settings.fill_width) == (cfg.auto_tight if kept else (2.0, 0.0))
        assert tp.settings.steer_squeezed is kept
    monkeypatch.setattr(
        slicer, "_auto_job", lambda fld, kind, c, cfg: (1e-3 / (1 + c.steer_squeezed), [_row(1.0)], 1, None, None)
    )
    assert slicer.slice_field(fld, replace(cfg, auto_tight=())).settings.steer_gain == 2.0


def test_the_leash_bounds_how_far_the_turns_move_a_line():
    fld = _uniform(box(0, -1, 6, 1))
    poly = fld.domain.buffer(-0.5 * D)
    ras = DistanceRaster(poly.bounds, 0.25 * D, 1.5 * D)
    ras.stamp(_row(0.0))
    y0 = 0.5 * D  # half a spacing beside the path: the turns push the line out toward d

    def drift(leash):
        steer = Steer(ras, D, 2.0, math.radians(8), False, leash)
        (p,), _ = trace(fld, poly, np.array([[1.0, y0]]), 0.02, 10.0, steer)
        return p[:, 1] - y0

    free = drift(math.inf)
    assert free.max() == pytest.approx(0.5 * D, abs=0.05 * D)  # held at the spacing d
    for leash in (0.1 * D, 0.25 * D):
        y = drift(leash)
        assert y.min() >= -1e-12 and y.max() <= leash + 1e-12
        assert y.max() == pytest.approx(leash, rel=1e-6)  # the whole leash used, no more
    # the recipe key (line widths; 0: none) reaches the slicer
    assert slice_settings(D, steer_leash=1.5).steer_leash == 1.5
    assert slice_settings(D).steer_leash == math.inf


def test_auto_tries_the_leash_only_where_lines_run_at_the_turn_limit(monkeypatch):
    fld = _uniform(box(0, 0, 3, 2))
    cfg = replace(slice_settings(D, 1), workers=1, auto_tight=())
    scores = {math.inf: 1.00e-3, 1.0: 1.05e-3, 1.25: 1.20e-3, 2.0: 2e-3}
    errors = {math.inf: 0.05, 1.0: 0.03, 1.25: 0.02}
    monkeypatch.setattr(
        slicer, "_auto_job", lambda fld, kind, c, cfg: (scores[c.steer_leash], [_row(1.0)], 1, None, None)
    )
    monkeypatch.setattr(slicer, "_mean_error", lambda fld, c, raw, second: errors[c.steer_leash])
    for share, kept in ((0.1, math.inf), (0.3, 1.0)):  # 1.25 scores outside the margin
        monkeypatch.setattr(slicer, "_at_turn_limit", lambda fld, raw, c, share=share: share)
        assert slicer.slice_field(fld, cfg).settings.steer_leash == kept
    scores[1.25] = 0.95e-3  # the lowest objective: the kept one within its margin, the angle decides
    assert slicer.slice_field(fld, cfg).settings.steer_leash == 1.25
    errors[math.inf] = 0.01
    assert slicer.slice_field(fld, cfg).settings.steer_leash == math.inf
    assert slicer.slice_field(fld, replace(cfg, auto_leash=())).settings.steer_leash == math.inf
    assert slicer.slice_field(fld, replace(cfg, steer_leash=2.0)).settings.steer_leash == 2.0  # the user's


def test_a_radial_disk_gets_the_leash_and_a_lower_angle_error():
    from shapely.geometry import Point
    from toolpath_fields import disk_angle

    disk = DirectorField(Point(0, 0).buffer(4.0, 256), disk_angle("radial", 0.0, 0.0))
    cfg = slice_settings(D, 2)
    tp = slicer.slice_field(disk, cfg)
    assert tp.settings.steer_leash in cfg.auto_leash[1]
    free = slicer.slice_field(disk, replace(tp.settings, steer_leash=math.inf))
    q = [[pq.layer_quality(disk, lay, D) for lay in t.layers] for t in (tp, free)]
    err = [np.mean([x["mean_angle_error_deg"] for x in layers]) for layers in q]
    assert err[0] < err[1] - 0.2
    # the leash was kept within the margin of the objective (on the finer raster here: 2 x the margin)
    obj = [np.mean([x["vs_objective"] for x in layers]) for layers in q]
    assert obj[0] * cfg.auto_margin**2 < obj[1]
    strip_cfg = slicer.slice_field(_uniform(box(0, 0, 4, 2)), cfg).settings
    assert strip_cfg.steer_leash == math.inf  # lines along a uniform director never reach the limit
