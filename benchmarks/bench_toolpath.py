"""Toolpath benchmark: quality and speed of the director-following slicer on the S+ strip
(30 x 10 mm, two 5 mm arc strips, 0.20 mm lines), measured by this file's own rasteriser (exact
point-to-segment distances on an offset grid, not the slicer's bookkeeping nor path_quality).

    python benchmarks/bench_toolpath.py [--quick
        | --patterns [--alternate] [--auto] [CASE ...] [KEY=VALUE ...] | --tradeoff [CASE ...] | --cli]

(--auto: the default method only; KEY=VALUE: toolpath settings for every row; --cli: the toolpath
stage of the shipped LCE recipes, seconds per layer, as `fabkit run` takes it)

Prints: the figures against the targets and Vector Slicer (default method and the
evenly_spaced front), the whole S+ recipe time
(director + toolpath, 4 layers), a determinism check, the other patterns (S-, A+, A- strips and
the shipped gripper; full run only), and a
runtime-against-error table over the slicer's resolution settings (step, grid, tolerance).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from toolpath_fields import slice_settings, strip  # noqa: E402

from fabkit.lce import slicer  # noqa: E402

D = 0.2
VS = {"coverage": 0.969, "overlap": 0.094, "mean_err": 5.0, "band_err": 10.0}
TARGET = {
    "coverage": 0.99,
    "overlap": 0.03,
    "mean_err": 1.5,
    "band_err": 1.5,
    "over10": 0.01,
    "s_layer": 2.0,
    "recipe": 4.0,
}


def raster_bands(domain, paths, d, cell):
    """(covered fraction, fraction covered by >= 2 distinct paths) of the shape (see raster_cells)."""
    cnt, inside = raster_cells(domain, paths, d, cell)
    n_in = inside.sum()
    return float(np.sum(inside & (cnt >= 1)) / n_in), float(np.sum(inside & (cnt >= 2)) / n_in)


def raster_cells(domain, paths, d, cell):
    """(distinct paths within d/2 of every cell, inside mask), flat arrays: every path split
    into pieces no longer than d/2, each piece marks the cells (centres offset by cell/3 from the
    bounding box) within d/2 of the segment, exactly."""
    import shapely

    r = 0.5 * d
    x0, y0, x1, y1 = domain.bounds
    x0 -= cell / 3
    y0 -= cell / 3
    nx, ny = int((x1 - x0) / cell) + 2, int((y1 - y0) / cell) + 2
    A, B, pid = [], [], []
    for k, p in enumerate(paths):
        p = np.asarray(p, float)
        seg = np.diff(p, axis=0)
        n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / (0.5 * d)).astype(int))
        for j in range(len(seg)):  # split long segments evenly
            t = np.linspace(0, 1, n[j] + 1)
            pts = p[j] + t[:, None] * seg[j]
            A.append(pts[:-1])
            B.append(pts[1:])
            pid.append(np.full(n[j], k))
    A, B, pid = np.vstack(A), np.vstack(B), np.concatenate(pid)
    w = int(math.ceil((0.5 * d + 2 * r) / cell)) + 2
    lo_i = np.floor((np.minimum(A[:, 1], B[:, 1]) - r - y0) / cell).astype(int)
    lo_j = np.floor((np.minimum(A[:, 0], B[:, 0]) - r - x0) / cell).astype(int)
    oi, oj = np.mgrid[0:w, 0:w]
    keys = []
    for c in range(0, len(A), 4000):  # chunks keep memory small
        s = slice(c, c + 4000)
        ii = lo_i[s, None] + oi.ravel()[None, :]
        jj = lo_j[s, None] + oj.ravel()[None, :]
        px, py = x0 + jj * cell, y0 + ii * cell
        a, b = A[s], B[s]
        ab = b - a
        L2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)[:, None]
        t = np.clip(((px - a[:, :1]) * ab[:, :1] + (py - a[:, 1:]) * ab[:, 1:]) / L2, 0, 1)
        dist = np.hypot(px - a[:, :1] - t * ab[:, :1], py - a[:, 1:] - t * ab[:, 1:])
        ok = (dist <= r) & (ii >= 0) & (ii < ny) & (jj >= 0) & (jj < nx)
        keys.append(((ii * nx + jj).astype(np.int64) * len(paths) + pid[s, None])[ok])
    keys = np.unique(np.concatenate(keys))
    cells = keys // len(paths)
    cnt = np.bincount(cells, minlength=nx * ny)
    X, Y = np.meshgrid(x0 + np.arange(nx) * cell, y0 + np.arange(ny) * cell)
    return cnt, shapely.contains_xy(domain, X.ravel(), Y.ravel())


def gauss_samples(fld, paths):
    """(weight x length, point, path angle - director angle) at 3-point Gauss-Legendre nodes of every segment."""
    g = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)]) * 0.5 + 0.5
    wg = np.array([5, 8, 5]) / 18.0
    for p in paths:
        p = np.asarray(p, float)
        seg = np.diff(p, axis=0)
        L = np.hypot(seg[:, 0], seg[:, 1])
        th = np.arctan2(seg[:, 1], seg[:, 0])
        for gi, wi in zip(g, wg):
            q = p[:-1] + gi * seg
            yield wi * L, q, th - fld.angle(q[:, 0], q[:, 1])


def angle_figures(fld, paths, band=None):
    """Length-weighted mean |angle error| (deg) by 3-point Gauss-Legendre on every segment,
    the same inside `band(x, y)` (mask function), and the length fraction > 10 deg."""
    tot = err = over = btot = berr = 0.0
    for w, q, d in gauss_samples(fld, paths):
        e = np.mod(d, np.pi)
        e = np.degrees(np.minimum(e, np.pi - e))
        tot += np.sum(w)
        err += np.sum(w * e)
        over += np.sum(w * (e > 10))
        if band is not None:
            m = band(q[:, 0], q[:, 1])
            btot += np.sum(w * m)
            berr += np.sum(w * e * m)
    return err / tot, (berr / btot if btot else float("nan")), over / tot


def measure(fld, band=None, cell=D / 10, **kw):
    t = time.perf_counter()
    tp = slicer.slice_field(fld, slice_settings(D, **kw))
    sec = time.perf_counter() - t
    paths = tp.layers[0]
    cov, ovl = raster_bands(fld.domain, paths, D, cell)
    me, be, o10 = angle_figures(fld, paths, band)
    return {
        "s_layer": sec,
        "coverage": cov,
        "overlap": ovl,
        "mean_err": me,
        "band_err": be,
        "over10": o10,
        "paths": len(paths),
        "length": sum(slicer.path_length(p) for p in paths),
        "tp": tp,
    }


def recipe_time():
    from fabkit import spec
    from fabkit.runner import run_stage

    r = spec.load_recipe(ROOT / "recipes" / "lce_s_plus.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        dr = run_stage("director", r, Path(tmp), {})
        t1 = time.perf_counter()
        res = run_stage("toolpath", r, Path(tmp), {"director": dr})
        t2 = time.perf_counter()
    return t1 - t, t2 - t1, res.summary["toolpath"]


def gripper_field():
    """The shipped gripper's director field (4 arms, 12 mm wide, 48 mm span, square centre)."""
    from fabkit import spec
    from fabkit.lce import director
    from fabkit.stages.director import pattern

    return director.build(pattern(spec.load_recipe(ROOT / "recipes" / "lce_gripper.yaml")))


def row(name, m):
    return (
        f"{name:<22} {m['s_layer']:7.2f} {100 * m['coverage']:8.2f} {100 * m['overlap']:8.2f} "
        f"{m['mean_err']:8.2f} {m['band_err']:8.2f} {100 * m['over10']:7.2f} {m['paths']:6d}"
    )


HEAD = f"{'case':<22} {'s/layer':>7} {'cover%':>8} {'overlap%':>8} {'err deg':>8} {'band deg':>8} {'>10% ':>7} {'paths':>6}"


def vs_objective(cov, ovl, fld, paths):
    """Vector Slicer's objective max(P^0.2, 1) (5 h^2 + o^2 + 40 q^2) / 46 from this file's figures
    (q = 1 - length-weighted mean |cos(angle error)| by 3-point Gauss-Legendre)."""
    tot = cs = 0.0
    for w, _, d in gauss_samples(fld, paths):
        tot += np.sum(w)
        cs += np.sum(w * np.abs(np.cos(d)))
    return max(len(paths) ** 0.2, 1.0) * (5 * (1 - cov) ** 2 + ovl**2 + 40 * (1 - cs / tot) ** 2) / 46


def stack_row(name, fld, layers=4, **kw):
    """(table row, Toolpaths): four staggered layers (or the mode given): per-layer means of this
    file's figures, the area empty in all layers and overlapped in all layers, paths and travel of
    the first layer."""
    from fabkit.lce import path_quality

    t = time.perf_counter()
    tp = slicer.slice_field(fld, slice_settings(D, layers, **kw))
    sec = (time.perf_counter() - t) / layers
    cells = [raster_cells(fld.domain, lay, D, D / 10) for lay in tp.layers]
    inside = cells[0][1]
    n_in = inside.sum()
    cov = [np.sum(inside & (c >= 1)) / n_in for c, _ in cells]
    ovl = [np.sum(inside & (c >= 2)) / n_in for c, _ in cells]
    empty = inside & np.logical_and.reduce([c == 0 for c, _ in cells])
    empty_all = np.sum(empty) / n_in
    depth = empty_depth(fld.domain, empty, D / 10)
    over_all = np.sum(inside & np.logical_and.reduce([c >= 2 for c, _ in cells])) / n_in
    me, _, o10 = angle_figures(fld, tp.layers[0])
    obj = np.mean([vs_objective(c, o, fld, lay) for c, o, lay in zip(cov, ovl, tp.layers)])
    travel = path_quality.travel_length(tp.layers[:1])
    line = (
        f"{name:<32} {sec:7.2f} {100 * np.mean(cov):7.2f} {100 * np.mean(ovl):7.2f} {me:6.2f} "
        f"{100 * o10:6.2f} {len(tp.layers[0]):5d} {travel:7.1f} {obj:8.5f} {100 * empty_all:7.2f} "
        f"{100 * over_all:7.2f} {1000 * depth:7.1f} {_leash(tp.settings):>6}"
    )
    return line, tp


def _leash(cfg):
    """The steering leash the slice used, in line widths ('-': none)."""
    return "-" if cfg.steer_leash == math.inf else f"{cfg.steer_leash:g}"


def empty_depth(domain, mask, cell):
    """Median distance (mm) from the outline of the cells in `mask` (raster_cells' grid); NaN if none."""
    import shapely

    if not mask.any():
        return float("nan")
    x0, y0, x1, y1 = domain.bounds
    x0 -= cell / 3
    y0 -= cell / 3
    nx = int((x1 - x0) / cell) + 2
    k = np.flatnonzero(mask)
    pts = shapely.points(x0 + (k % nx) * cell, y0 + (k // nx) * cell)
    return float(np.median(shapely.distance(domain.boundary, pts)))


STACK_HEAD = (
    f"{'case':<32} {'s/layer':>7} {'cover%':>7} {'ovl%':>7} {'err':>6} {'>10%':>6} {'paths':>5} "
    f"{'travel':>7} {'VS obj':>8} {'empty4%':>7} {'ovl4%':>7} {'e4 um':>7} {'leash':>6}"
)

# Vector Slicer's own figures on these patterns (the anchors, measured with an independent
# rasteriser): coverage %, overlap %, mean angle error deg, paths, its objective (None: not given)
VS_ANCHORS = {
    "S+": (96.9, 9.4, 5.0, 183, None),
    "S-": (96.4, 8.2, 4.4, 315, 0.0009),
    "A+": (98.3, 4.6, 2.2, 176, 0.0002),
    "radial": (96.7, 9.9, 3.7, 142, None),
    "azimuthal": (98.7, 5.0, 3.8, 1, None),
}


def vs_anchor_row(name):
    """Vector Slicer's row; an objective not given is estimated from the mean error (~: q taken as
    1 - cos(mean error), a lower bound of 1 - mean |cos|)."""
    cov, ovl, err, paths, obj = VS_ANCHORS[name]
    mark = ""
    if obj is None:
        q = 1 - math.cos(math.radians(err))
        obj, mark = max(paths**0.2, 1) * (5 * (1 - cov / 100) ** 2 + (ovl / 100) ** 2 + 40 * q * q) / 46, "~"
    return (
        f"{'  Vector Slicer':<32} {'':>7} {cov:7.2f} {ovl:7.2f} {err:6.2f} {'':>6} {paths:5d} {'':>7} "
        f"{mark + format(obj, '.5f'):>8}"
    )


def imported(kind, radius=5.0):
    """An imported Vector Slicer pattern at Vector Slicer's own pixel (0.2/9 mm; the cross 0.1 mm)."""
    from toolpath_fields import write_vs_pattern

    from fabkit.lce import vector_slicer_io

    px = 0.1 if kind == "cross" else D / 9
    d = write_vs_pattern(Path(tempfile.mkdtemp()) / kind, kind, px, radius)
    return vector_slicer_io.read_pattern(d, px)


def uniform_rectangle(deg=30.0):
    """A 20 x 10 mm rectangle with a uniform director at `deg` to its long side (no interface)."""
    from shapely.geometry import box

    from fabkit.lce.field import DirectorField

    return DirectorField(box(0, 0, 20, 10), lambda x, y: np.full(np.broadcast(x, y).shape, math.radians(deg)))


def analytic_disk(kind, radius=5.0):
    """A disk (r = `radius`, centred on the origin) with the director of a -1/2 defect (psi = -phi/2)
    or a spiral (psi = phi + 45 deg: splay and bend alike)."""
    from shapely.geometry import Point

    from fabkit.lce.field import DirectorField

    turn = {"minus_half": lambda phi: -0.5 * phi, "spiral45": lambda phi: phi + math.pi / 4}[kind]
    return DirectorField(Point(0, 0).buffer(radius, 256), lambda x, y: turn(np.arctan2(y, x)))


def fan_rectangle():
    """A 12 x 8 mm rectangle whose director fans out from a point 3 mm before its short side."""
    from shapely.geometry import box

    from fabkit.lce.field import DirectorField

    return DirectorField(box(0, -4, 12, 4), lambda x, y: np.arctan2(y, np.asarray(x) + 3.0))


def pattern_fields():
    """(name, field maker): the strips, the gripper, the imported disks and cross, and shapes no
    setting was tuned on (a smaller radial disk, a uniform 30 deg rectangle, strips of other sizes,
    a -1/2 defect, a spiral and a fan)."""
    fields = [(c, lambda c=c: strip(c)) for c in ("S+", "S-", "A+", "A-")]
    fields.append(("gripper", gripper_field))
    fields += [(k, lambda k=k: imported(k)) for k in ("radial", "azimuthal", "defect_half", "cross")]
    fields.append(("radial_r3.5", lambda: imported("radial", 3.5)))
    fields.append(("rect_30deg", uniform_rectangle))
    # strips of other widths and lengths (flank width w, length L in mm)
    sizes = (("S+", 8.0, 24.0), ("S-", 3.0, 15.0), ("S-", 3.0, 8.0), ("A+", 3.0, 20.0), ("A+", 6.0, 15.0))
    for cls, w, length in sizes:
        fields.append((f"{cls}_w{w:g}_L{length:g}", lambda c=cls, w=w, n=length: strip(c, w, n)))
    fields += [(k, lambda k=k: analytic_disk(k)) for k in ("minus_half", "spiral45")]
    fields.append(("fan", fan_rectangle))
    return fields


def patterns_table(cases=None, alternate=False, other=True, **kw):
    """Every pattern, 4 staggered layers: the default (method auto, the method it picked named) and
    the other method, Vector Slicer's figures below where known, measured with this file's
    rasteriser (cover, overlap, VS objective: per-layer means; e4 um: the median distance from the
    outline of the area empty in all layers; leash: the steering leash kept, in line widths);
    `alternate`: also layer_mode alternate with the default method; `other` False: the default only;
    `kw`: toolpath settings for every row."""
    print("\nevery pattern, 4 layers at 0.20 mm (own rasteriser; err, >10 %, paths, travel: layer 1)")
    if kw:
        print(f"settings: {kw}")
    print(STACK_HEAD)
    for name, make in pattern_fields():
        if cases and name not in cases:
            continue
        fld = make()
        line, tp = stack_row(f"{name} auto", fld, **kw)
        picked = tp.settings.method + (" gap" if tp.settings.gap > 0 else "")
        print(f"{name + ' auto=' + picked:<32}" + line[32:], flush=True)
        if other:
            method = "evenly_spaced" if picked == "interface" else "interface"
            print(stack_row(f"{name} {method}", fld, **{**kw, "method": method})[0], flush=True)
        if alternate:
            print(stack_row(f"{name} auto alternate", fld, layer_mode="alternate", **kw)[0], flush=True)
        if name in VS_ANCHORS:
            print(vs_anchor_row(name), flush=True)


TRADE_RATIOS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)


def tradeoff_table(cases=None):
    """The gap-against-overlap trade-off of the line ends, per pattern, measured with this file's
    rasteriser: layer 1 as method auto places it without the end pass, then its ends moved by the
    objective with the gain of a gap cell closed scaled by RATIO against the cost of an overlap cell
    made (trims may open gaps; reach 3 line widths; the ends reach as far past the outline and slide
    along it as the slicer's do): the curve those points trace, its lowest objective, and the default
    end pass (reach 1.5, no trim opening a gap) with the printed line reaching 0 (end_overhang_widths
    0), 0.1 (the default) and 0.5 line widths past the outline."""
    from fabkit.lce.slicer.ends import tune_ends
    from fabkit.lce.slicer.placement import end_bound, end_rule

    print("\nline-end trade-off, layer 1 at 0.20 mm (own rasteriser)")
    print(f"{'case':<34} {'cover%':>7} {'ovl%':>7} {'err':>6} {'paths':>5} {'VS obj':>8}")
    for name, make in pattern_fields():
        if cases and name not in cases:
            continue
        fld = make()
        tp = slicer.slice_field(fld, slice_settings(D, 1, end_reach_widths=0.0))
        cfg, base = tp.settings, tp.layers[0]
        bound = end_bound(fld, cfg)

        def ends(poly, reach, **kw):
            return tune_ends(fld, poly, base, D, cfg.step, reach * D, reach * D, cfg.min_length, **kw)

        slide = end_rule(cfg)["slide"]  # the slicer's slide along the outline the ends may reach
        rows = [(f"{name} {cfg.method}{' gap' if cfg.gap else ''}, no end pass", base)]
        rows += [
            (f"  ratio {r:g}", ends(bound, 3.0, ratio=r, keep_cover=False, slide=slide)) for r in TRADE_RATIOS
        ]
        for over in (0.0, cfg.end_overhang, 0.5):
            c = dataclasses.replace(cfg, end_overhang=over)
            label = f"  default end pass, overhang {over:g}"
            rows.append((label, ends(end_bound(fld, c), 1.5, slide=end_rule(c)["slide"])))
        best = None
        for label, paths in rows:
            cov, ovl = raster_bands(fld.domain, paths, D, D / 10)
            obj = vs_objective(cov, ovl, fld, paths)
            me = angle_figures(fld, paths)[0]
            if label.startswith("  ratio") and (best is None or obj < best[0]):
                best = (obj, label.strip())
            print(
                f"{label:<34} {100 * cov:7.2f} {100 * ovl:7.2f} {me:6.2f} {len(paths):5d} {obj:8.5f}",
                flush=True,
            )
        print(f"  lowest objective on the curve: {best[0]:.5f} ({best[1]})", flush=True)


CLI_RECIPES = ("lce_s_plus", "lce_s_minus", "lce_a_plus", "lce_a_minus", "lce_gripper")
CLI_TARGET = {"lce_gripper": 3.0}  # s per layer; the strips 1 s


def cli_table():
    """The toolpath stage of each shipped LCE recipe as the CLI runs it (`fabkit run --only
    director,toolpath`, a fresh process each: imports done, the compiled kernels loaded from their
    cache inside the stage): its seconds per layer from summary.json, with the previews and without
    (toolpath.plot=false), against the targets."""
    import json
    import subprocess

    from fabkit import spec

    print("\nwhole CLI: the toolpath stage of the shipped recipes, seconds per layer (fresh process each)")
    print(f"{'recipe':<14} {'layers':>6} {'s/layer':>8} {'no PNGs':>8} {'target':>7}")
    for name in CLI_RECIPES:
        recipe = spec.load_recipe(ROOT / "recipes" / f"{name}.yaml")
        layers = recipe.settings("print").layers
        run = [sys.executable, "-m", "fabkit", "run", str(ROOT / "recipes" / f"{name}.yaml"), "--quiet"]
        per = []
        for extra in ([], ["--set", "toolpath.plot=false"]):
            with tempfile.TemporaryDirectory() as tmp:
                subprocess.run([*run, "--only", "director,toolpath", "--out", tmp, *extra], check=True)
                summary = json.loads((Path(tmp) / name / "summary.json").read_text())
            per.append(summary["stages"]["toolpath"]["seconds"] / layers)
        target = CLI_TARGET.get(name, 1.0)
        print(f"{name:<14} {layers:6d} {per[0]:8.2f} {per[1]:8.2f} {target:7.1f}", flush=True)


def main(quick=False):
    fld = strip("S+")
    band = lambda x, y: np.abs(y) >= 4.0  # the 1 mm bands next to the free edges y = +-5
    print("S+ strip 30 x 10 mm, 0.20 mm lines (own rasteriser: cell d/10, exact segment distances)")
    print(HEAD)
    base = measure(fld, band)
    print(row("fabkit (defaults)", base))
    print(row("method=evenly_spaced", measure(fld, band, method="evenly_spaced")))
    print(
        f"{'Vector Slicer (anchor)':<22} {'180-600':>7} {100 * VS['coverage']:8.2f} {100 * VS['overlap']:8.2f} "
        f"{VS['mean_err']:8.2f} {VS['band_err']:8.2f} {'':>7} {183:6d}"
    )
    print(f"{'target':<22} {'<=2':>7} {'>=99':>8} {'<=3':>8} {'<=1.5':>8} {'<=1.5':>8} {'<=1':>7}")
    again = slicer.slice_field(fld, slice_settings(D))
    same = len(again.layers[0]) == len(base["tp"].layers[0]) and all(
        np.array_equal(a, b) for a, b in zip(again.layers[0], base["tp"].layers[0])
    )
    print(f"deterministic (two runs identical): {same}")
    beats = (
        base["coverage"] > VS["coverage"]
        and base["overlap"] < VS["overlap"]
        and base["mean_err"] < VS["mean_err"]
        and base["band_err"] < VS["band_err"]
    )
    print(f"beats Vector Slicer on every figure at once: {beats}")
    td, tt, s = recipe_time()
    print(
        f"whole S+ recipe, 4 layers: director {td:.2f} s + toolpath {tt:.2f} s = {td + tt:.2f} s "
        f"(summary: coverage {100 * s['coverage']:.2f} %, overlap {100 * s['overlap']:.2f} %, "
        f"error {s['mean_angle_error_deg']:.2f} deg, travel {s['travel_length']:.1f} mm)"
    )
    if not quick:
        print("\nother patterns (defaults)")
        print(HEAD)
        for cls in ("S-", "A+", "A-"):
            b = (lambda x, y: np.abs(y) >= 4.0) if cls != "A+" and cls != "A-" else (lambda x, y: y >= 4.0)
            print(row(cls, measure(strip(cls), b)))
            print(row(f"{cls} evenly_spaced", measure(strip(cls), b, method="evenly_spaced")))
        g = gripper_field()
        print(row("gripper (recipe)", measure(g, None)))
        print(row("gripper evenly_spaced", measure(g, None, method="evenly_spaced")))
    print("\nruntime against error over the resolution settings (S+, one layer; others at defaults)")
    print(HEAD)
    grid = [("step", [0.1, 0.025]), ("grid", [0.5, 0.125]), ("tolerance", [0.0, 0.01])]
    if quick:
        grid = [("step", [0.1]), ("grid", [0.5])]
    for key, vals in grid:
        for v in vals:
            print(row(f"{key}={v:g}", measure(fld, band, **{key: v})))


if __name__ == "__main__":
    if "--cli" in sys.argv:
        cli_table()
    elif "--tradeoff" in sys.argv:
        tradeoff_table(sys.argv[sys.argv.index("--tradeoff") + 1 :])
    elif "--patterns" in sys.argv:
        args = sys.argv[sys.argv.index("--patterns") + 1 :]
        kw = dict(a.split("=", 1) for a in args if "=" in a)  # toolpath settings: key=value
        kw = {k: v.lower() == "true" if v.lower() in ("true", "false") else float(v) for k, v in kw.items()}
        cases = [a for a in args if not a.startswith("--") and "=" not in a]
        patterns_table(cases, "--alternate" in args, "--auto" not in args, **kw)
    else:
        main("--quick" in sys.argv)
        if "--quick" not in sys.argv:
            patterns_table()
