"""toolpath stage: director-following print paths per layer, their quality, CSVs and previews."""

from __future__ import annotations

import math
from dataclasses import dataclass

from fabkit.errors import SpecError
from fabkit.settings import setting
from fabkit.stages.base import Run, StageResult, recipe_keys

DOC = "director-following print paths per layer (paths.csv, Vector Slicer CSV, PNG, quality)"
REQUIRES = ("director",)
OPTIONAL: tuple[str, ...] = ()
READS = ("print",)
READS_FILES: tuple[str, ...] = ()
NEEDS_FOLD = True


@dataclass(frozen=True, kw_only=True)
class Settings:
    step: float = setting(0.05, lo=0.001, hi=1.0, unit="mm", doc="streamline integration step")
    min_length_widths: float = setting(
        3.0, lo=0, hi=100, doc="prune paths shorter than this many line widths"
    )
    layer_mode: str = setting(
        "stagger",
        choices=("stagger", "alternate", "shift", "same"),
        doc="stagger: up to 4 distinct layers seeded 0, 1/2, 1/4, 3/4 spacing apart (gaps under lines); "
        "alternate: one layer reversed every other layer; shift: odd layers half a spacing aside",
    )
    plot: bool = setting(True, doc="write per-layer PNG previews")
    grid: float = setting(0.25, lo=0.02, hi=1.0, doc="spacing-control distance raster cell, in line widths")
    stop: float = setting(
        0.55, gt=0, hi=1.0, doc="end a path where it comes within stop x line width of another"
    )
    seed: float = setting(
        0.6, gt=0, hi=2.0, doc="start paths only where the free distance is >= seed x line width"
    )
    steer_max: float = setting(
        8.0,
        lo=0,
        hi=45,
        unit="deg",
        doc="largest turn off the director for spacing control (0: pure streamlines)",
    )
    steer_leash: float = setting(
        0.0,
        lo=0,
        hi=100,
        doc="the spacing control's turns move a line at most this many line widths to either side of its "
        "streamline (0: no limit; method auto then tries 1 and 1.25 where over a quarter of the line "
        "length runs at steer_max, and keeps the lowest angle error within 9 % of the lowest objective)",
    )
    stride: int = setting(
        8, lo=1, hi=64, doc="interleaved batches of interface seeds (each path steered against its neighbour)"
    )
    edge: float = setting(
        10.0,
        lo=0,
        hi=45,
        unit="deg",
        doc="seed lines along the outline inset where the director is within this of the outline, and let "
        "line ends run on beside it there (0: off)",
    )
    tolerance: float = setting(0.002, lo=0, hi=0.1, unit="mm", doc="path simplification tolerance")
    method: str = setting(
        "auto",
        choices=("auto", "interface", "evenly_spaced"),
        doc="interface: seed along the interfaces; evenly_spaced: grow a Jobard-Lefer front of lines one "
        "spacing apart; auto: slice the first layer (staggered: the first two) each way, keep the lowest "
        "Vector Slicer objective, then try it again with the spacing steered harder and short lines in "
        "the gaps 0.4 line widths wide or more, kept where the objective is lower",
    )
    test: float = setting(
        0.55, gt=0, hi=1.0, doc="evenly_spaced: a front line stops within test x line width of another"
    )
    gap: float = setting(
        0.0,
        lo=0,
        hi=3.0,
        doc="evenly_spaced: a front line also stops where the space between its neighbours on both "
        "sides is below gap x line width (0: off; method auto also tries test 0.3, gap 1.3, paths down "
        "to 1.5 line widths)",
    )
    end_reach_widths: float = setting(
        1.5,
        lo=0,
        hi=10,
        doc="move every open line end along its line by up to this many line widths (traced on along "
        "the director or trimmed back) to where the layer's Vector Slicer objective is lowest (0: off)",
    )
    end_overhang_widths: float = setting(
        0.1,
        lo=0,
        hi=0.5,
        doc="those ends may run on until the printed line reaches this many line widths past the outline, "
        "closing most of the notches that round line ends leave along the edge (0: the line ends on the "
        "outline; 0.5: its centre line may reach the outline, and the ends no longer run on beside it)",
    )
    end_gap_weight: float = setting(
        1.0,
        gt=0,
        hi=100,
        doc="how much more a gap cell closed counts than an overlap cell made, against the Vector Slicer "
        "objective, when the line ends are placed and the gaps filled (above 1: more coverage for more "
        "overlap; benchmarks/bench_toolpath.py --tradeoff)",
    )
    through_gap_weight: float = setting(
        3.0,
        lo=0,
        hi=100,
        doc="with distinct layers (stagger, shift), the line ends of each layer are placed once more with "
        "a gap cell that is empty in every other layer gaining 1 + this many times as much: a hole through "
        "the whole sheet (0: off)",
    )
    starts: int = setting(
        2, lo=0, hi=256, doc="evenly_spaced: start lines per interface (0: edge lines only)"
    )
    front_seed: float = setting(
        0.95,
        gt=0,
        hi=1.0,
        doc="evenly_spaced: seed a line beside another only this many line widths from all others",
    )
    spiral_ramp_widths: float = setting(
        10.0,
        lo=0,
        hi=100,
        doc="join nested closed loops into one spiral, each loop ramping onto the next over this many "
        "line widths (0: print the loops)",
    )
    quality_grid: float = setting(
        0.125, lo=0.02, hi=0.5, doc="raster cell of the coverage/overlap measurement, in line widths"
    )
    vs_print_diameter: int = setting(
        20, lo=1, hi=1000, doc="pixels per line width in the Vector Slicer path CSV"
    )


PATHS_CSV = "paths.csv"
VS_CSV = "paths_vector_slicer.csv"


def check(recipe, settings: Settings) -> None:
    check_settings(settings)


def check_settings(settings: Settings) -> None:
    """Cross-field limits of the toolpath settings (each key's own range is checked on loading)."""
    tp = settings
    if not 0 < tp.stop <= tp.seed:
        raise SpecError("toolpath.stop", f"got {tp.stop!r}; allowed 0 < stop <= seed ({tp.seed:g})")
    if tp.method != "interface" and not 0 < tp.test <= tp.seed:
        raise SpecError("toolpath.test", f"got {tp.test!r}; allowed 0 < test <= seed ({tp.seed:g})")


def slice_settings(settings: Settings, print_settings):
    """The slicer's settings from the toolpath and print settings (mm, radians)."""
    from fabkit.lce.slicer import SliceSettings

    tp, d = settings, print_settings.line_width
    return SliceSettings(
        line_width=d,
        layers=print_settings.layers,
        layer_mode=tp.layer_mode,
        method=tp.method,
        step=tp.step,
        grid=tp.grid,
        stop=tp.stop,
        seed=tp.seed,
        min_length=tp.min_length_widths * d,
        tolerance=tp.tolerance,
        steer_max=tp.steer_max,
        steer_leash=tp.steer_leash if tp.steer_leash > 0 else math.inf,
        stride=tp.stride,
        edge=tp.edge,
        test=tp.test,
        gap=tp.gap,
        starts=tp.starts,
        front_seed=tp.front_seed,
        ramp=tp.spiral_ramp_widths,
        end_reach=tp.end_reach_widths,
        end_overhang=tp.end_overhang_widths,
        end_gap_weight=tp.end_gap_weight,
        through_gap_weight=tp.through_gap_weight,
    )


def _previews(ctx, fld, paths, q, counts, cell, workers):
    """paths_layer<k>.png (the paths in print order), paths_layer<k>_defects.png (gaps, overlaps,
    angle error) and paths_defects_all.png (empty and overlapped in every layer, orange where some
    layer only is empty), drawn in up to `workers` processes (the slicer's pool: forked, the same
    files as in one)."""
    import numpy as np

    from fabkit.io import plots_paths as pp
    from fabkit.io.plots import pyplot
    from fabkit.lce.path_quality import segment_errors, stack_masks
    from fabkit.lce.slicer.workers import Pool, worth_forking

    name, jobs, maps = ctx.recipe.name, [], []
    for k, (lay, (count, inside, _)) in enumerate(zip(paths.layers, counts)):
        lq = q["layers"][k]
        figures = f"overlap {100 * lq['overlap']:.1f} %, angle error {lq['mean_angle_error_deg']:.2f} deg"
        title = f"{name} layer {k + 1}: {len(lay)} paths, coverage {100 * lq['coverage']:.1f} %, {figures}"
        out = ctx.out / f"paths_layer{k + 1}.png"
        jobs.append((pp.plot_layer, (out, fld.domain, lay, fld.interfaces, title)))
        seg, err = segment_errors(fld, lay)
        title = f"{name} layer {k + 1}: gaps {100 * (1 - lq['coverage']):.1f} %, {figures}"
        out = ctx.out / f"paths_layer{k + 1}_defects.png"
        classes = pp.defect_classes(count, inside)
        maps.append((pp.plot_defects, (out, fld.domain, classes, cell, seg, np.degrees(err), title)))
    inside = counts[0][1]
    empty_any = np.logical_or.reduce([c[0] == 0 for c in counts])
    empty_all, over_all = stack_masks(counts)
    union = np.where(empty_all, 0, np.where(over_all, 2, 1))
    title = (
        f"{name}, all {len(paths.layers)} layers: empty in every layer "
        f"{100 * q['empty_all_layers']:.2f} %,\noverlapped in every layer "
        f"{100 * q['overlap_all_layers']:.2f} %"
    )
    classes = pp.defect_classes(union, inside, empty_any)
    out = ctx.out / "paths_defects_all.png"
    maps.append((pp.plot_defects, (out, fld.domain, classes, cell, None, None, title, pp.UNION_LABELS)))
    pyplot()  # imported before the fork: the workers inherit it
    with Pool(fld, workers if worth_forking(fld, paths.line_width) else 1) as pool:
        return pool.map(_draw, jobs + maps)


def _draw(_fld, plot, args):
    """A pool job: one preview (`plot(*args)`); returns its file name."""
    return plot(*args)


def prefixed(progress, stage: str):
    """`progress` with each message led by the stage name, or None."""
    if progress is None:
        return None
    return lambda msg: progress(f"{stage}: {msg}")


def run(ctx: Run, settings: Settings) -> StageResult:
    from fabkit.io import paths_io
    from fabkit.lce import path_quality, slicer

    fld = ctx.result("director")
    if fld is None:
        raise SpecError("stages", "toolpath needs the director stage: add director before toolpath")
    pr, tp = ctx.settings("print"), settings
    d = pr.line_width
    tell = prefixed(ctx.progress, "toolpath")
    if tell:
        tell(f"slicing {pr.layers} layers at {d:g} mm")
    with recipe_keys({"line_width": "print.line_width", "grid": "toolpath.grid"}):
        paths = slicer.slice_field(fld, slice_settings(tp, pr), progress=tell)
    if not paths.success:
        raise SpecError(
            "print.line_width", f"got {d!r}; no path fits the shape (or raise toolpath.min_length_widths)"
        )
    with recipe_keys({"quality_grid": "toolpath.quality_grid"}):
        counts = path_quality.layer_counts(fld, paths, tp.quality_grid)
    q = path_quality.quality(fld, paths, tp.quality_grid, counts)
    files = [paths_io.write_paths_csv(ctx.out / PATHS_CSV, paths.layers)]
    x0, y0 = fld.domain.bounds[:2]
    files.append(
        paths_io.write_vector_slicer_csv(
            ctx.out / VS_CSV, paths.layers, d, tp.vs_print_diameter, origin=(x0 - d, y0 - d)
        )
    )
    if tp.plot:
        files += _previews(ctx, fld, paths, q, counts, tp.quality_grid * d, paths.settings.workers)
    summary = {
        "toolpath": {
            "distinct_layers": len({path_quality._geometry_key(lay) for lay in paths.layers}),
            **q,
            "line_width": d,
            "layer_mode": tp.layer_mode,
            "method": paths.settings.method,
            "vs_origin": [x0 - d, y0 - d],
            "vs_print_diameter": tp.vs_print_diameter,
        }
    }
    return StageResult(files=files, summary=summary, data=paths)
