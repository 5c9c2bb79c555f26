"""Slicer: RK4 streamlines against the closed form, headless sign continuity, spacing control,
pruning, ordering, layer modes, errors."""

import math
from dataclasses import replace

import numpy as np
import pytest
import shapely
from shapely.geometry import box
from toolpath_fields import cross, slice_settings, strip

from fabkit import spec
from fabkit.errors import SpecError
from fabkit.lce import path_quality as pq
from fabkit.lce import slicer
from fabkit.lce.field import DirectorField
from fabkit.parameters import ParameterError
from fabkit.stages import toolpath

W = 5.0


def _recipe(**tp):
    return spec.build(
        {
            "name": "tp",
            "fold": {"lce": {"pattern": "S+", "width": 1.0}, "length": 3.0},
            "toolpath": tp,
            "stages": ["director", "toolpath"],
        }
    )


def arc_x(y, w=W):
    """x(y) - x(0) of the arc-pattern streamline from the psi = pi/2 edge: dx/dy = cot psi with
    cos 2 psi = t = 2y/w - 1, so x = (w/2) [arcsin t - sqrt(1 - t^2) + pi/2]."""
    t = 2 * np.asarray(y) / w - 1
    return 0.5 * w * (np.arcsin(t) - np.sqrt(1 - t * t) + np.pi / 2)


def test_trace_matches_closed_form_streamline():
    f = strip("S+", W, 30.0)
    poly = f.domain.buffer(-0.1)
    shapely.prepare(poly)
    (p,), (i0,) = slicer.trace(f, poly, np.array([[10.0, 0.0]]), 0.02, 60.0)
    assert np.allclose(p[i0], [10.0, 0.0])
    up = p[p[:, 1] > 0]
    err = np.abs(np.abs(up[:, 0] - 10.0) - arc_x(up[:, 1]))
    assert err.max() < 2e-3
    # it ends on the inset outline (y = w - 0.1), both ways, mirrored about the interface
    assert abs(abs(p[0, 1]) - 4.9) < 1e-3 and abs(abs(p[-1, 1]) - 4.9) < 1e-3
    assert abs(p[0, 0] - p[-1, 0]) < 1e-3


def test_trace_is_headless():
    f = strip("S+")
    flipped = DirectorField(
        f.domain, lambda x, y: f.angle(x, y) + np.pi * (np.floor(7 * np.asarray(x)) % 2), f.interfaces
    )
    poly = f.domain.buffer(-0.1)
    seeds = np.array([[5.0, 1.0], [12.0, -2.0]])
    a, _ = slicer.trace(f, poly, seeds, 0.05, 60.0)
    b, _ = slicer.trace(flipped, poly, seeds, 0.05, 60.0)
    for u, v in zip(a, b):
        # same curve; the orientation follows the director's sign at the seed
        assert u.shape == v.shape and (np.allclose(u, v, atol=1e-9) or np.allclose(u, v[::-1], atol=1e-9))


def test_closed_orbit_stops():
    disc = shapely.Point(0, 0).buffer(3.0, 64)
    f = DirectorField(disc, lambda x, y: np.arctan2(y, x) + np.pi / 2)
    (p,), _ = slicer.trace(f, disc, np.array([[2.0, 0.0]]), 0.02, 100.0)
    L = slicer.path_length(p)
    assert abs(L - 2 * np.pi * 2.0) < 0.05
    assert np.allclose(np.hypot(p[:, 0], p[:, 1]), 2.0, atol=1e-4)


def _min_gap(paths, d):
    from scipy.spatial import cKDTree

    pts = [slicer.resample(p, 0.02) for p in paths]
    lab = np.concatenate([np.full(len(q), i) for i, q in enumerate(pts)])
    allp = np.vstack(pts)
    tree = cKDTree(allp)
    pairs = tree.query_pairs(d, output_type="ndarray")
    other = pairs[lab[pairs[:, 0]] != lab[pairs[:, 1]]]
    if len(other) == 0:
        return d
    return float(np.min(np.linalg.norm(allp[other[:, 0]] - allp[other[:, 1]], axis=1)))


@pytest.mark.parametrize("steer", [0.0, 8.0])
def test_strip_paths_follow_director_and_keep_spacing(steer):
    f = strip("S+", W, 8.0)
    d = 0.2
    tp = slicer.slice_field(f, slice_settings(d, steer_max=math.radians(steer), method="interface"))
    paths = tp.layers[0]
    q = pq.layer_quality(f, paths, d)
    # pure streamlines cannot keep the spacing where the director splays; steering halves the overlap
    assert q["coverage"] > 0.95 and q["overlap"] < (0.3 if steer == 0 else 0.15)
    assert q["mean_angle_error_deg"] < (0.6 if steer == 0 else steer)
    dl, err = pq.angle_errors(f, paths, 0.05)
    assert np.degrees(err).max() < steer + 5.0
    # no two different paths closer than the stop distance (raster interpolation slack), but where the
    # ends pass runs an end on into the wedge beside another
    assert _min_gap(paths, d) > 0.4 * d
    assert _min_gap(slicer.slice_field(f, replace(tp.settings, end_reach=0.0)).layers[0], d) > 0.85 * 0.55 * d
    # all centre lines inside the outline inset by half a line width less the ends' overhang, none
    # shorter than the pruning length
    inset = f.domain.buffer(-(0.5 - tp.settings.end_overhang) * d + 1e-6)
    assert all(shapely.contains_xy(inset, p[:, 0], p[:, 1]).all() for p in paths)
    assert min(slicer.path_length(p) for p in paths) >= 3 * d - 1e-9


def test_uniform_field_gives_parallel_lines_at_line_width():
    f = DirectorField(box(0, 0, 6, 3), lambda x, y: np.zeros_like(np.asarray(x + y, float)))
    d = 0.2
    paths = slicer.slice_field(f, slice_settings(d, method="interface")).layers[0]
    ys = np.sort([p[:, 1].mean() for p in paths])
    gaps = np.diff(ys)
    # straight lines; the ones next to the outline lie on its inset (edge seeds), d/2 inside
    assert all(np.ptp(p[:, 1]) < 1e-9 for p in paths)
    assert abs(ys[0] - 0.5 * d) < 1e-5 and abs(ys[-1] - (3 - 0.5 * d)) < 1e-5
    # mostly one line width apart; gap filling between the two fronts leaves a few up to 1.25 d
    assert abs(np.median(gaps) - d) < 1e-6
    assert gaps.min() > 0.55 * d - 0.01 and gaps.max() < 1.3 * d
    q = pq.layer_quality(f, paths, d)
    assert q["coverage"] > 0.95 and q["overlap"] < 0.05 and q["mean_angle_error_deg"] < 1e-6
    # without edge seeds the outermost lines sit off the inset edge (a gap along the outline)
    off = slicer.slice_field(f, slice_settings(d, edge=0.0, method="interface")).layers[0]
    assert pq.layer_quality(f, off, d)["coverage"] < q["coverage"] - 0.02


def test_edge_seeds_only_where_director_runs_along_the_outline():
    f = DirectorField(
        box(0, 0, 4, 2), lambda x, y: np.full(np.shape(np.asarray(x + y, float)), np.radians(5.0))
    )
    poly = f.domain.buffer(-0.1, join_style="mitre")
    s = slicer.edge_seeds(f, poly, 0.2, np.radians(10.0))
    # 5 deg off the long sides (kept), 85 deg off the short ones (none there)
    assert len(s) > 0 and np.all((np.abs(s[:, 1] - 0.1) < 1e-5) | (np.abs(s[:, 1] - 1.9) < 1e-5))
    assert shapely.contains_xy(poly, s[:, 0], s[:, 1]).all()
    assert len(slicer.edge_seeds(f, poly, 0.2, np.radians(4.0))) == 0


def test_layer_modes_and_order():
    f = strip("A+", W, 6.0)
    alt = slicer.slice_field(f, slice_settings(0.25, 3, layer_mode="alternate"))
    assert len(alt.layers) == 3
    assert all(np.array_equal(a, b[::-1]) for a, b in zip(alt.layers[0], alt.layers[1][::-1]))
    assert all(np.array_equal(a, b) for a, b in zip(alt.layers[0], alt.layers[2]))
    sh = slicer.slice_field(f, slice_settings(0.25, 2, layer_mode="shift"))
    assert not all(np.array_equal(a, b) for a, b in zip(sh.layers[0], sh.layers[1]))
    # the shifted layer's coverage moves by +-0.015 under 1e-7 rad changes of the director (0.89-0.93)
    assert pq.layer_quality(f, sh.layers[1], 0.25)["coverage"] > 0.88
    # greedy nearest-end order never travels more than the slicer's raw order
    raw = slicer.place_streamlines(f, slice_settings(0.25))
    start = np.array(f.domain.bounds[:2])
    ordered = slicer.order_paths(raw, start)
    assert pq.travel_length([ordered]) <= pq.travel_length([raw]) + 1e-9
    assert sorted(len(p) for p in ordered) == sorted(len(p) for p in raw)


def test_deterministic_and_general_domain():
    f = cross(8.0, 24.0)
    a = slicer.slice_field(f, slice_settings(0.3))
    b = slicer.slice_field(f, slice_settings(0.3))
    assert len(a.layers[0]) == len(b.layers[0])
    assert all(np.array_equal(u, v) for u, v in zip(a.layers[0], b.layers[0]))
    assert pq.layer_quality(f, a.layers[0], 0.3)["coverage"] > 0.9


def test_errors():
    f = strip("S+", 1.0, 3.0)
    # choices and cross-field limits are the recipe's, checked before the slicer runs
    with pytest.raises(SpecError, match="layer_mode"):
        _recipe(layer_mode="zigzag")
    with pytest.raises(ParameterError, match="line_width"):
        slicer.slice_field(f, slice_settings(2.5))
    with pytest.raises(SpecError, match="stop"):
        toolpath.check_settings(toolpath.Settings(stop=0.9, seed=0.5))


# --- evenly_spaced (Jobard-Lefer front) ---------------------------------------------------------
def test_front_places_each_line_one_spacing_beside_its_parent():
    # uniform field, no edge lines: the front grows from the centre line, every line exactly d
    # beside the previous one, until the outline (the last gap, against the outline, is left open)
    f = DirectorField(
        box(0, 0, 6, 3),
        lambda x, y: np.zeros_like(np.asarray(x + y, float)),
        (np.array([[0.0, 1.5], [6.0, 1.5]]),),
    )
    d = 0.2
    cfg = slice_settings(d, method="evenly_spaced", edge=0.0, steer_max=0.0, end_overhang_widths=0.0)
    paths = slicer.slice_field(f, cfg).layers[0]  # no overhang: the lines end on the inset outline
    ys = np.sort([p[:, 1].mean() for p in paths])
    assert all(np.ptp(p[:, 1]) < 1e-9 for p in paths)
    k = np.round((ys - 1.5) / d)
    on = np.abs(ys - (1.5 + k * d)) < 1e-9  # a lattice through the start line
    assert on.sum() >= 14 and on.sum() >= len(ys) - 1  # at most one gap-fill line off it
    assert len(np.unique(k[on])) == on.sum() and np.ptp(k[on]) == on.sum() - 1
    # all the way to the inset outline: the outermost lines lie within one spacing of it
    assert ys[0] - 0.5 * d < d and 3 - 0.5 * d - ys[-1] < d
    assert np.diff(ys).min() > 0.55 * d - 0.01
    # straight lines span the whole inset width (both ends bisected onto the outline to step / 2^12)
    assert all(abs(slicer.path_length(p) - (6 - d)) < 2 * 0.05 / 2**12 for p in paths)


def test_front_line_ends_by_the_width_between_both_neighbours():
    from fabkit.lce.slicer.placement import Canvas

    f = DirectorField(box(0, 0, 6, 3), lambda x, y: np.zeros_like(np.asarray(x + y, float)))
    d = 0.2
    below, above = np.array([[0.5, 1.0], [5.5, 1.0]]), np.array([[0.5, 1.0 + 1.2 * d], [5.5, 1.0 + 1.2 * d]])
    mid = np.array([[3.0, 1.0 + 0.6 * d], [3.0, 1.0 + 0.4 * d]])
    off = slice_settings(d, method="evenly_spaced", test=0.3)
    on = slice_settings(d, method="evenly_spaced", test=0.3, gap=1.3)
    for cfg in (off, on):
        c = Canvas(f, cfg)
        c.accept([below])
        one_side = c.near(mid)  # one neighbour only: the nearest distance
        assert one_side == pytest.approx(c.ras.sample(mid))
        assert one_side == pytest.approx([0.6 * d, 0.4 * d], abs=1e-3)
        c.accept([above])
        near = c.near(mid)
        if cfg.gap == 0:
            assert near == pytest.approx(c.ras.sample(mid))
        else:  # 1.2 d between the neighbours: test d + 1.2 d - 1.3 d (to the raster: a cell is d / 4)
            assert near == pytest.approx([0.2 * d, 0.2 * d], abs=0.05 * d) and np.all(near < cfg.test * d)


@pytest.mark.parametrize("starts", [0, 2])
def test_front_on_strip_follows_director_and_keeps_spacing(starts):
    f = strip("S+", W, 8.0)
    d = 0.2
    front = slice_settings(d, method="evenly_spaced", steer_max=0.0, starts=starts)
    paths = slicer.slice_field(f, front).layers[0]
    q = pq.layer_quality(f, paths, d)
    assert q["coverage"] > 0.9 and q["overlap"] < 0.3
    # pure streamlines: only the RK4 and simplification error is left
    assert q["mean_angle_error_deg"] < 0.7
    assert _min_gap(paths, d) > 0.85 * 0.55 * d
    inset = f.domain.buffer(-(0.5 - front.end_overhang) * d + 1e-6)
    assert all(shapely.contains_xy(inset, p[:, 0], p[:, 1]).all() for p in paths)
    assert min(slicer.path_length(p) for p in paths) >= 3 * d - 1e-9
    again = slicer.slice_field(f, front).layers[0]
    assert len(again) == len(paths) and all(np.array_equal(u, v) for u, v in zip(again, paths))


def test_front_on_general_domain_and_errors():
    f = cross(8.0, 24.0)
    a = slicer.slice_field(f, slice_settings(0.3, method="evenly_spaced"))
    assert pq.layer_quality(f, a.layers[0], 0.3)["coverage"] > 0.9
    with pytest.raises(SpecError, match="toolpath.method"):
        _recipe(method="spiral")
    with pytest.raises(SpecError, match="toolpath.test"):
        toolpath.check_settings(toolpath.Settings(method="evenly_spaced", test=0.9, seed=0.65))


def test_stagger_layers_differ_and_gaps_do_not_stack():
    f = strip("S+", W, 6.0)
    d = 0.25
    tp = slicer.slice_field(f, slice_settings(d, 4))  # the default layer mode: stagger
    assert tp.settings.layer_mode == "stagger" and len(tp.layers) == 4
    q = pq.quality(f, tp)
    assert len({pq._geometry_key(lay) for lay in tp.layers}) == 4
    assert all(lq["coverage"] > 0.93 for lq in q["layers"])
    alt = pq.quality(f, slicer.slice_field(f, slice_settings(d, 4, layer_mode="alternate")))
    # alternate repeats one layer: its gaps and overlaps go through the whole sheet
    assert alt["empty_all_layers"] == pytest.approx(1 - alt["coverage"])
    assert q["empty_all_layers"] < 0.5 * alt["empty_all_layers"]
    assert q["overlap_all_layers"] < 0.25 * alt["overlap_all_layers"]
    assert 0 < q["vs_objective"] < 0.01
    # a field seeded from neither outline nor interface (radial disk) is staggered beside layer 1
    disc = shapely.Point(0, 0).buffer(2.0, 64)
    radial = DirectorField(disc, lambda x, y: np.arctan2(y, x))
    two = slicer.slice_field(radial, slice_settings(d, 2))
    assert pq._geometry_key(two.layers[0]) != pq._geometry_key(two.layers[1])


def test_vs_objective_formula():
    # max(P^0.2, 1) (5 h^2 + o^2 + 40 q^2) / 46
    assert pq.vs_objective(0.1, 0.2, 0.01, 32) == pytest.approx(2.0 * (0.05 + 0.04 + 0.004) / 46)
    assert pq.vs_objective(0.0, 0.0, 0.0, 5) == 0.0


def test_interface_lines_set_the_spacing_beside_a_uniform_half():
    # A+: lines traced in from the top edge would cross the interface at any offset and leave close
    # pairs in the uniform half below; the interface seeds go first, so the lines there are one
    # spacing apart
    w, d = 4.0, 0.2
    f = strip("A+", w, 12.0)
    tp = slicer.slice_field(f, slice_settings(d, method="interface"))
    xs = []
    for p in tp.layers[0]:
        for i in np.nonzero(np.diff(np.sign(p[:, 1] + w / 2)))[0]:  # crossings of y = -w/2
            t = (-w / 2 - p[i, 1]) / (p[i + 1, 1] - p[i, 1])
            xs.append(p[i, 0] + t * (p[i + 1, 0] - p[i, 0]))
    gaps = np.diff(np.sort(xs)) / d
    assert len(xs) > 50 and gaps.min() > 0.95 and gaps.max() < 1.05
