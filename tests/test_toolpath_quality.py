"""Toolpath defaults and figures: method 'auto', nested loops joined into spirals, Vector Slicer's
objective on a hand case."""

import math
from dataclasses import replace

import numpy as np
import pytest
import shapely
from shapely.geometry import box
from toolpath_fields import slice_settings, strip

from fabkit.lce import path_quality as pq
from fabkit.lce import slicer
from fabkit.lce.field import DirectorField
from fabkit.lce.slicer.ordering import join_loops


def test_auto_keeps_the_candidate_with_the_lowest_objective():
    f = strip("S-", 2.0, 4.0)
    d = 0.25
    cfg = slice_settings(d)
    auto = slicer.slice_field(f, cfg)
    cands = slicer.auto_candidates(cfg)
    # both methods, and the front ending its lines by the width left between both neighbours
    assert [(c.method, c.gap, c.test) for c in cands[1:]] == [
        ("evenly_spaced", 0, 0.55),
        ("evenly_spaced", 1.3, 0.3),
    ]
    assert cands[0].method == "interface" and cands[2].min_length == pytest.approx(1.5 * d)
    objective, score = [], []
    for c in cands:
        tp = slicer.slice_field(f, c)
        objective.append(pq.layer_quality(f, tp.layers[0], d, 0.25)["vs_objective"])
        # the gap-ended front is kept only when clearly lower (auto_margin)
        score.append(objective[-1] / (cfg.auto_margin if c.gap > 0 else 1.0))
    assert len(set(score)) == 3
    k = int(np.argmin(score))
    # the candidate scoring lowest, or its tighter variant where that scores lower still, either of
    # them on a leash where auto tried one (test_slicer_quality_fill)
    tight = slicer.tightened(cands[k])
    kept = replace(auto.settings, steer_leash=math.inf)
    assert kept in (cands[k], tight) and auto.settings.steer_leash in (math.inf, *cfg.auto_leash[1])
    again = slicer.slice_field(f, auto.settings)
    assert all(np.array_equal(a, b) for a, b in zip(auto.layers[0], again.layers[0]))
    tight_objective = pq.layer_quality(f, slicer.slice_field(f, tight).layers[0], d, 0.25)["vs_objective"]
    assert (kept == tight) == (tight_objective < objective[k])
    # a gap rule already set: no third candidate
    assert len(slicer.auto_candidates(slice_settings(d, gap=1.5))) == 2


def _rings(radii, n=400):
    t = np.linspace(0, 2 * np.pi, n)
    out = []
    for r in radii:
        p = np.column_stack([r * np.cos(t), r * np.sin(t)])
        p[-1] = p[0]
        out.append(p)
    return out


def test_concentric_loops_join_into_one_spiral_from_the_inside_out():
    d, ramp = 0.25, 1.5  # under a quarter of the shortest loop (the cap)
    rings = _rings([1.5, 1.0, 1.25])  # any order, some clockwise
    rings[2] = rings[2][::-1]
    other = np.array([[3.0, 0.0], [4.0, 0.0]])
    out = join_loops([*rings, other], d, ramp)
    assert len(out) == 2 and np.array_equal(out[0], other)
    sp = out[1]
    r = np.hypot(sp[:, 0], sp[:, 1])
    # starts on the innermost loop, ends on the outermost half a ramp early, radius never decreasing
    assert r[0] == pytest.approx(1.0) and r[-1] == pytest.approx(1.5)
    assert np.all(np.diff(r) > -1e-4)  # chord sag of the given polylines
    # every ramp climbs one spacing over `ramp` of arc length: the turn off the loops is atan(d / ramp)
    seg = np.diff(sp, axis=0)
    s = np.hypot(seg[:, 0], seg[:, 1])
    slope = np.diff(r) / s
    assert slope.max() == pytest.approx(d / ramp, rel=0.02)
    length = sum(slicer.path_length(p) for p in rings)
    # the loops' length less the half ramp trimmed, plus what the ramps add climbing outward
    assert slicer.path_length(sp) == pytest.approx(length - 0.5 * ramp + 0.5 * ramp * (0.25 + 0.2), rel=0.005)
    # one direction of travel throughout (counter-clockwise, as the outermost loop given)
    ang = np.unwrap(np.arctan2(sp[:, 1], sp[:, 0]))
    assert np.all(np.diff(ang) > 0)


def test_loops_too_far_apart_stay_loops():
    d = 0.25
    rings = _rings([1.0, 1.5])  # two spacings apart
    assert len(join_loops(rings, d, 2.5)) == 2


def test_azimuthal_disk_prints_as_one_spiral():
    disc = shapely.Point(0, 0).buffer(2.0, 256)
    f = DirectorField(disc, lambda x, y: np.arctan2(y, x) + np.pi / 2)
    d = 0.25
    loops = slicer.slice_field(f, slice_settings(d, method="evenly_spaced", spiral_ramp_widths=0.0))
    spiral = slicer.slice_field(f, slice_settings(d, method="evenly_spaced"))
    closed = [p for p in loops.layers[0] if np.hypot(*(p[0] - p[-1])) < 1e-9]
    assert len(closed) >= 5 and len(spiral.layers[0]) <= len(loops.layers[0]) - len(closed) + 1
    ql, qs = pq.layer_quality(f, loops.layers[0], d), pq.layer_quality(f, spiral.layers[0], d)
    assert qs["coverage"] > ql["coverage"] - 0.01 and qs["overlap"] < ql["overlap"] + 0.005
    # the ramps turn atan(1/10) = 5.7 deg off the director: nothing over 10 deg but the centre
    assert qs["mean_angle_error_deg"] < ql["mean_angle_error_deg"] + 1.5
    assert qs["frac_length_over_10deg"] < 0.03


def test_edge_rings_where_the_director_follows_the_outline_all_round():
    from fabkit.lce.slicer.seeding import edge_rings

    d = 0.2
    disc = shapely.Point(0, 0).buffer(2.0, 64).buffer(-0.5 * d)
    azimuthal = DirectorField(disc, lambda x, y: np.arctan2(y, x) + np.pi / 2)
    rings = edge_rings(azimuthal, disc, d, math.radians(10), 0.05)
    assert len(rings) == 1 and np.array_equal(rings[0][0], rings[0][-1])
    assert np.hypot(*rings[0].T).min() > 1.9 - 1e-3
    radial = DirectorField(disc, lambda x, y: np.arctan2(y, x))
    assert edge_rings(radial, disc, d, math.radians(10), 0.05) == []
    # a box: the director along two sides only, no ring
    rect = box(0, 0, 4, 2)
    along_x = DirectorField(rect, lambda x, y: np.zeros(np.broadcast(x, y).shape))
    assert edge_rings(along_x, rect, d, math.radians(10), 0.05) == []


def test_vs_objective_of_a_hand_case():
    # one straight line through a one-line-wide strip, the director 30 deg off it
    d = 0.2
    f = DirectorField(box(0, 0, 2, d), lambda x, y: np.full(np.broadcast(x, y).shape, math.radians(30)))
    q = pq.layer_quality(f, [np.array([[0.0, 0.1], [2.0, 0.1]])], d)
    assert q["mean_angle_error_deg"] == pytest.approx(30.0) and q["frac_length_over_10deg"] == 1.0
    assert q["coverage"] > 0.99 and q["overlap"] == 0.0 and q["paths"] == 1
    h = 1 - q["coverage"]
    assert q["vs_objective"] == pytest.approx((5 * h * h + 40 * (1 - math.cos(math.radians(30))) ** 2) / 46)
    assert q["vs_objective"] == pytest.approx(0.015608, abs=1e-5)
