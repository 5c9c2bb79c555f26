"""Short lines in the gaps a layer leaves (fabkit.lce.slicer.fill), no turn where a line is squeezed
between two paths, and method 'auto''s tighter variant kept only when it scores lower."""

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
from fabkit.lce.slicer.tracing import _steered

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
        dx, dy = _steered(*args, 2.0, y, 0.05, 0.0)
        return math.degrees(math.atan2(dy, dx))

    assert turn(0.5 * D, False) == pytest.approx(8.0)  # away from the nearer path, at the limit
    assert turn(0.5 * D, True) == 0.0
    ras2 = DistanceRaster((0, -1, 4, 1), 0.25 * D, 1.5 * D)
    ras2.stamp(np.array([[0.0, 0.0], [4.0, 0.0]]))  # one path only: the spacing control as before
    args = (ras2.d, ras2.x0, ras2.y0, ras2.h, D, 2.0, math.radians(8), 0.98 * ras2.cutoff, True)
    assert math.degrees(math.atan2(*_steered(*args, 2.0, 0.5 * D, 0.05, 0.0)[::-1])) == pytest.approx(8.0)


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
