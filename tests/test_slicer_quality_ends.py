"""Line ends placed by the objective (fabkit.lce.slicer.ends) and edge seeds at outline corners."""

import math
from dataclasses import replace

import numpy as np
import pytest
from shapely.geometry import MultiPoint, box
from toolpath_fields import slice_settings, strip

from fabkit.lce import path_quality as pq
from fabkit.lce import slicer
from fabkit.lce.field import DirectorField
from fabkit.lce.slicer.ends import tune_ends
from fabkit.lce.slicer.placement import place
from fabkit.lce.slicer.seeding import edge_seeds

D = 0.2


def _uniform(shape, deg=0.0):
    return DirectorField(shape, lambda x, y: np.full(np.broadcast(x, y).shape, math.radians(deg)))


def _line(y, x0, x1):
    return np.column_stack([np.linspace(x0, x1, 41), np.full(41, y)])


def _three_rows(top_end):
    """Three rows of lines along x in a 10 mm long band three line widths wide; the top row ends at
    x = top_end (mm): everything beyond it on that row is gap."""
    dom = box(0, -0.5 * D, 10, 2.5 * D + 0.01)  # the top row just inside the inset outline
    inset = dom.buffer(-0.5 * D)
    return _uniform(dom), inset, [_line(0, 0.1, 9.9), _line(D, 0.1, 9.9), _line(2 * D, 0.1, top_end)]


def test_an_end_with_a_gap_ahead_runs_on_along_the_director_by_the_reach():
    fld, inset, paths = _three_rows(6.0)
    out = tune_ends(fld, inset, paths, D, 0.05, 1.5 * D, 1.5 * D, 3 * D)
    # nothing else covers the top row: the end runs on by the whole reach, along the director
    assert out[2][-1, 0] == pytest.approx(6.0 + 1.5 * D, abs=0.06)
    assert np.allclose(out[2][:, 1], 2 * D)
    # the lines ending on the outline have nowhere to go; the start of the top row is on it too
    for a, b in zip(out[:2], paths[:2]):
        assert np.allclose(a[[0, -1]], b[[0, -1]], atol=1e-9)
    assert out[2][0] == pytest.approx(paths[2][0])


def test_an_end_overlapping_a_line_ahead_is_trimmed_back_to_it():
    fld, inset, paths = _three_rows(6.25)
    paths.append(_line(2 * D, 6.0, 9.9))  # the top row goes on from x = 6: the pieces overlap
    before = pq.band_counts(fld.domain, paths, D)
    out = tune_ends(fld, inset, paths, D, 0.05, 1.5 * D, 1.5 * D, 3 * D)
    after = pq.band_counts(fld.domain, out, D)
    empty = [np.sum(c[1] & (c[0] == 0)) for c in (before, after)]
    over = [np.sum(c[1] & (c[0] >= 2)) for c in (before, after)]
    # the overlap shrinks to the caps meeting, for a few gap cells between the caps
    assert over[1] < 0.4 * over[0] and empty[1] - empty[0] < 0.1 * (over[0] - over[1])
    assert 6.0 - D <= out[2][-1, 0] <= 6.0 + 0.5 * D


def test_the_ends_lower_the_layer_objective():
    f = strip("A+", 3.0, 8.0)
    d = 0.3
    cfg = slice_settings(d, method="evenly_spaced", end_reach_widths=0.0)
    score = []
    for reach in (0.0, 1.5):
        paths, _ = place(f, replace(cfg, end_reach=reach))
        score.append(pq.layer_quality(f, paths, d, 0.125)["vs_objective"])
    assert score[1] < score[0]


def test_edge_seeds_skip_outline_corners():
    # a uniform director at 30 deg runs along neither side: no seed, not even at the corners, where
    # the mean of the two sides points within 10 deg of it
    inset = box(0, 0, 20, 10).buffer(-0.1, join_style="mitre")
    fld = _uniform(box(0, 0, 20, 10), 30.0)
    for phase in (0.0, 0.25, 0.5, 0.75):
        assert len(edge_seeds(fld, inset, D, math.radians(10), phase)) == 0
    # along a side the seeds stay
    assert len(edge_seeds(_uniform(box(0, 0, 20, 10)), inset, D, math.radians(10))) > 150


def test_ends_may_run_on_past_the_outline_by_the_overhang():
    fld = _uniform(box(0, 0, 4, 2), 30.0)
    cover, margins = [], []
    for overhang in (0.0, 0.1, 0.5):
        cfg = slice_settings(D, method="evenly_spaced", end_overhang_widths=overhang)
        paths = slicer.slice_field(fld, cfg).layers[0]
        cover.append(pq.layer_quality(fld, paths, D)["coverage"])
        x, y = np.vstack(paths).T
        margins.append(min(x.min(), y.min(), 4 - x.max(), 2 - y.max()))
    # round ends at a slanted outline leave notches; running on past it closes them, the more the
    # farther the printed line may reach past it
    assert cover[0] + 0.003 < cover[1] < cover[2] - 0.003
    for margin, overhang in zip(margins, (0.0, 0.1, 0.5)):  # the centre lines' nearest approach
        assert (0.5 - overhang) * D - 1e-3 <= margin
    assert margins[1] < 0.45 * D and margins[2] < 0.05 * D  # and the ends use that room
    assert slice_settings(D).end_overhang == 0.1  # the recipe default


def test_auto_judges_the_first_two_staggered_layers():
    f = strip("S-", 2.0, 4.0)
    d = 0.25
    cfg = slice_settings(d, 2)
    auto = slicer.slice_field(f, cfg)
    cands = slicer.auto_candidates(cfg)
    score = []
    for c in cands:
        tp = slicer.slice_field(f, c)
        if c == auto.settings:  # the second layer auto sliced while judging is the one kept
            for a, b in zip(auto.layers, tp.layers):
                assert len(a) == len(b) and all(np.array_equal(p, q) for p, q in zip(a, b))
        handicap = cfg.auto_margin if c.gap > 0 else 1.0
        objective = [pq.layer_quality(f, lay, d, 0.25)["vs_objective"] for lay in tp.layers]
        score.append(np.mean(objective) / handicap)
    best = cands[int(np.argmin(score))]
    # the picked candidate, or its tighter variant where that scores lower, either on a leash where
    # auto tried one (test_slicer_quality_fill)
    assert replace(auto.settings, steer_leash=math.inf) in (best, slicer.tightened(best))
    again = slicer.slice_field(f, auto.settings)  # the layers auto kept are those of its settings
    for a, b in zip(auto.layers, again.layers):
        assert len(a) == len(b) and all(np.array_equal(p, q) for p, q in zip(a, b))


def _grazing(deg=5.0):
    """A line at `deg` to the x axis rising to the top inset edge of a 10 x 1 mm box, whose director
    runs at `deg` too, and a straight line along that edge beyond: between them the end meets the
    outline at a grazing angle and leaves a gap wedge above it."""
    dom = box(0, 0, 10, 1)
    inset = dom.buffer(-0.5 * D, join_style="mitre")
    t = math.tan(math.radians(deg))
    x = np.linspace(1.0, 5.0, 81)
    rising = np.column_stack([x, 0.9 - t * (5.0 - x)])
    ahead = _line(0.9 - D, 7.0, 9.9)  # a line further on, one width below the edge
    return _uniform(dom, deg), inset, [rising, ahead]


@pytest.mark.parametrize("deg", [3.0, 8.0])
def test_an_end_meeting_the_outline_at_a_grazing_angle_runs_on_beside_it(deg):
    fld, inset, paths = _grazing(deg)
    slide = (math.radians(10), 0.55 * D)
    out = tune_ends(fld, inset, paths, D, 0.05, 3 * D, 3 * D, 3 * D, slide=slide)
    end = out[0][-1]
    # it runs on along the inset edge (y = 0.9), inside the inset outline, by the reach less nothing
    assert end[1] == pytest.approx(0.9, abs=1e-6) and end[0] == pytest.approx(5.0 + 3 * D, abs=0.06)
    assert inset.buffer(1e-9).contains(MultiPoint(out[0]))
    # without the slide the end stays where it met the outline; the band near the edge is fuller with it
    plain = tune_ends(fld, inset, paths, D, 0.05, 3 * D, 3 * D, 3 * D)
    assert plain[0][-1, 0] == pytest.approx(5.0, abs=0.06)
    empty = [np.sum(c[1] & (c[0] == 0)) for c in (pq.band_counts(fld.domain, p, D) for p in (plain, out))]
    assert empty[1] < empty[0]


def test_no_slide_past_the_director_angle_nor_within_the_stop_distance_of_another_path():
    fld, inset, paths = _grazing(12.0)  # the director 12 deg off the edge: beyond the 10 deg allowed
    out = tune_ends(fld, inset, paths, D, 0.05, 3 * D, 3 * D, 3 * D, slide=(math.radians(10), 0.55 * D))
    assert out[0][-1, 0] == pytest.approx(5.0, abs=0.06)
    fld, inset, paths = _grazing(3.0)
    paths[1] = _line(0.9 - 0.4 * D, 5.3, 9.9)  # a line 0.4 d below the edge starting 0.3 mm ahead
    out = tune_ends(fld, inset, paths, D, 0.05, 3 * D, 3 * D, 3 * D, slide=(math.radians(10), 0.55 * D))
    gap = np.min(np.hypot(*(out[0][:, None, :] - slicer.resample(paths[1], 0.01)[None]).transpose(2, 0, 1)))
    assert gap >= 0.55 * D - 1e-9
    assert out[0][-1, 0] < 5.3


def test_a_heavier_gap_weight_buys_coverage_with_overlap():
    f = strip("S-", 3.0, 8.0)
    d = 0.3
    cfg = slice_settings(d, method="evenly_spaced")
    q = [
        pq.layer_quality(f, place(f, replace(cfg, end_gap_weight=w))[0], d, 0.125) for w in (0.5, 1.0, 3.0)
    ]
    cover, over = [x["coverage"] for x in q], [x["overlap"] for x in q]
    assert cover[0] < cover[1] < cover[2] and over[0] < over[1] < over[2]
    # the recipe key reaches the slicer
    assert slice_settings(d, end_gap_weight=2.5).end_gap_weight == 2.5
