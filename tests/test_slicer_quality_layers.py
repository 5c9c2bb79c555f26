"""Through the thickness: a staggered layer that would print the first layer's lines again is seeded
beside them instead, and the line ends are placed once more against holes through every layer."""

from dataclasses import replace

import numpy as np
import pytest
import shapely
from shapely.geometry import box
from toolpath_fields import slice_settings, strip

from fabkit.lce import path_quality as pq
from fabkit.lce import slicer
from fabkit.lce.field import DirectorField
from fabkit.lce.slicer import _repeats
from fabkit.lce.slicer.placement import through_ends

D = 0.2


def _row(x0, x1, y, n=41):
    return np.column_stack([np.linspace(x0, x1, n), np.full(n, y)])


def _rows(offset=0.0, x0=0.0):
    return [_row(x0, x0 + 6, k * D + offset, 61) for k in range(5)]


def test_a_layer_repeats_another_only_where_most_of_it_lies_on_its_lines():
    first = _rows()
    assert _repeats(first, first, D)
    assert _repeats(_rows(x0=0.37), first, D)  # moved along its own lines: the same lines again
    assert _repeats(_rows(0.05 * D), first, D)  # within a tenth of a width
    assert not _repeats(_rows(0.25 * D), first, D)  # a quarter spacing aside: a staggered layer
    assert not _repeats(_rows()[:2] + _rows(0.5 * D)[2:], first, D)  # two rows of five repeat
    assert _repeats(_rows()[:3] + _rows(0.5 * D)[3:], first, D)  # three of five


def _figures(tp, fld):
    q = pq.quality(fld, tp)
    return q, [lay["coverage"] for lay in q["layers"]]


def test_staggered_layers_of_a_fold_strip_do_not_print_the_same_lines():
    # beside the straight fold line of an S- strip the director varies across the lines only: the
    # front's seeds moved along its lines start the same streamlines in every layer
    fld = strip("S-", 3.0, 8.0)
    tp = slicer.slice_field(fld, slice_settings(D, 4))
    q, cover = _figures(tp, fld)
    for k in (1, 2, 3):
        assert not _repeats(tp.layers[k], tp.layers[0], D)
    # the layers' gaps fall under other layers' lines: a small share of one layer's gap goes through
    assert q["empty_all_layers"] < 0.15 * min(1 - c for c in cover)
    assert q["overlap_all_layers"] < 0.02


def test_line_ends_placed_again_close_holes_through_every_layer():
    fld = strip("S-", 4.0, 10.0)
    cfg = slice_settings(D, 4, through_gap_weight=0.0)
    plain = slicer.slice_field(fld, cfg)
    again = slicer.slice_field(fld, replace(cfg, through_gap_weight=3.0))
    assert again.settings.through_gap_weight == 3.0 and slice_settings(D).through_gap_weight == 3.0
    q0, cover0 = _figures(plain, fld)
    q1, cover1 = _figures(again, fld)
    assert q1["empty_all_layers"] < 0.85 * q0["empty_all_layers"]
    assert all(b >= a - 1e-9 for a, b in zip(cover0, cover1))  # no layer opens a gap for it
    assert q1["overlap"] < q0["overlap"] + 0.005
    # only paths with an end near such a hole move; the pass itself gives the same layers
    moved = sum(
        not np.array_equal(a, b) for x, y in zip(plain.layers, again.layers) for a, b in zip(x, y)
    ) + sum(abs(len(x) - len(y)) for x, y in zip(plain.layers, again.layers))
    assert 0 < moved < 0.1 * sum(len(lay) for lay in plain.layers)
    bound = fld.domain.buffer(-(0.5 - cfg.end_overhang) * D + 1e-6)
    assert all(shapely.contains_xy(bound, p[:, 0], p[:, 1]).all() for lay in again.layers for p in lay)


def _split_rows(gap_at=None):
    """Five rows along x, 0.9 line widths apart, filling a 6 mm band to its edges but its ends, each
    broken by a 0.3 mm gap at x = gap_at (None: whole)."""
    out = []
    for k in range(5):
        y = 0.9 * k * D
        xs = [(0.1, 5.9)] if gap_at is None else [(0.1, gap_at - 0.15), (gap_at + 0.15, 5.9)]
        out += [_row(a, b, y) for a, b in xs]
    return out


def test_the_through_pass_moves_only_ends_at_holes_through_every_layer():
    band = box(0, -0.5 * D, 6, 3.6 * D + 0.5 * D)
    fld = DirectorField(band, lambda x, y: np.zeros(np.broadcast(x, y).shape))
    cfg = slice_settings(D, 2, through_gap_weight=3.0, end_overhang_widths=0.0)
    # whole rows: the only holes are the notches between the round tips at the band's ends, where
    # the tips already reach the inset outline: nothing moves
    whole = [_split_rows(), _split_rows()]
    out = through_ends(fld, cfg, whole)
    assert all(p is q for x, y in zip(out, whole) for p, q in zip(x, y))
    stacked = [_split_rows(3.0), _split_rows(3.0)]  # gaps on top of each other: holes through both
    before = pq.stack_figures([pq.band_counts(fld.domain, lay, D) for lay in stacked])["empty_all_layers"]
    out = through_ends(fld, cfg, stacked)
    after = pq.stack_figures([pq.band_counts(fld.domain, lay, D) for lay in out])["empty_all_layers"]
    assert before > 0.005 and after < 0.5 * before
    # the tips beside the holes moved along their rows, by the reach at most; the other ends stayed
    reach = cfg.end_reach * D
    for x, y in zip(out, stacked):
        for p, q in zip(x, y):
            assert np.abs(p[:, 1] - q[0, 1]).max() < 1e-9
            assert p[0, 0] == pytest.approx(q[0, 0]) or p[-1, 0] == pytest.approx(q[-1, 0])
            assert np.abs(p[[0, -1], 0] - q[[0, -1], 0]).max() <= reach + 1e-9
    assert sum(not np.array_equal(p, q) for x, y in zip(out, stacked) for p, q in zip(x, y)) >= 5
