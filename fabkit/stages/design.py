"""design stage: inverse design from a target fold line (isometric) or fold curvature (lce) to the pieces
that make it, each design checked by building it forward. Writes design.yaml (the forward recipe),
target_line.csv, achieved_line.csv and design.png."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fabkit.errors import SpecError
from fabkit.settings import setting
from fabkit.stages.base import Run, StageResult, recipe_keys

DOC = "inverse design: target fold line or LCE curvature -> pieces (design.yaml), checked forward"
REQUIRES: tuple[str, ...] = ()
OPTIONAL: tuple[str, ...] = ()
READS = ("name", "fold", "material")
READS_FILES = ("design.target.points",)
NEEDS_FOLD = False
TARGETS = ("helix", "arc", "planar", "curve", "points", "kappa")
LCE_STAGES = ("director", "toolpath", "gcode", "shape", "simulate")


@dataclass(frozen=True, kw_only=True)
class Helix:
    radius: float = setting(gt=0, hi=10_000, unit="mm", doc="helix radius")
    pitch: float = setting(lo=-10_000, hi=10_000, unit="mm", doc="rise per turn (negative: left-handed)")
    length: float = setting(gt=0, hi=10_000, unit="mm", doc="arc length of the fold line")


@dataclass(frozen=True, kw_only=True)
class Arc:
    radius: float = setting(gt=0, hi=10_000, unit="mm", doc="arc radius")
    length: float = setting(gt=0, hi=10_000, unit="mm", doc="arc length")


@dataclass(frozen=True, kw_only=True)
class Planar:
    kappa: str = setting(doc="curvature (1/mm, > 0) as an expression in l and L")
    length: float = setting(gt=0, hi=10_000, unit="mm", doc="arc length")


@dataclass(frozen=True, kw_only=True)
class Curve:
    kappa: str = setting(doc="curvature (1/mm, > 0) as an expression in l and L")
    tau: str = setting("0", doc="torsion (1/mm) as an expression in l and L")
    length: float = setting(gt=0, hi=10_000, unit="mm", doc="arc length")


@dataclass(frozen=True, kw_only=True)
class Target:
    helix: Helix | None = setting(None, doc="circular helix")
    arc: Arc | None = setting(None, doc="circular arc")
    planar: Planar | None = setting(None, doc="plane curve from its curvature")
    curve: Curve | None = setting(None, doc="space curve from curvature and torsion")
    points: str = setting("", doc="CSV of ordered x,y,z points in mm (relative to the recipe)")
    kappa: float | None = setting(None, gt=0, hi=10, doc="lce: target fold-line curvature, 1/mm")


@dataclass(frozen=True, kw_only=True)
class Settings:
    target: Target = setting(Target(), doc="the shape wanted: exactly one of its keys")
    mode: str = setting(
        "isometric",
        choices=("isometric", "equilibrium", "lce"),
        doc="isometric: exact at the fold angle; equilibrium: the pieces' free-hinge equilibrium is the "
        "target (plane lines exactly by the locked asymmetric state, twisted lines by a fitted cosine "
        "series of kappa_g_i(l), the deviation reported); lce: strip width for a target kappa",
    )
    fold_angle: float = setting(100.0, gt=0, hi=179.9, unit="deg", doc="isometric: fold angle a1 - a2")
    split: str = setting(
        "symmetric",
        choices=("symmetric", "lock"),
        doc="isometric: alpha1 = -alpha2 = angle/2, or flank 1 flat in the osculating plane (plane lines)",
    )
    widths: tuple[float, ...] = setting((8.0, 8.0), gt=0, hi=10_000, items=2, unit="mm", doc="flank widths")
    thickness: float = setting(0.25, gt=0, hi=10, unit="mm", doc="isometric: sheet thickness in design.yaml")
    samples: int = setting(401, lo=11, hi=20001, doc="samples along the line for the design and its check")
    table_points: int = setting(2001, lo=11, hi=10_000, doc="points of a kappa_g table (points targets)")
    smoothing: float = setting(
        0.0,
        lo=0,
        hi=100,
        unit="mm",
        doc="points: rms distance allowed between the points and the quintic spline through them (0: the "
        "spline passes through every point); the target line is that spline",
    )
    lce_fold_angle: float | None = setting(
        None,
        lo=-179.9,
        hi=179.9,
        unit="deg",
        doc="lce: target fold angle a1 - a2 (negative: folding the other way) beside the target kappa; "
        "chooses the pattern class (S+, S-, A+, A-) whose exact-width fold comes closest, replacing "
        "fold.lce.pattern",
    )
    plot: bool = setting(True, doc="write design.png")


def _given(target: Target) -> list[str]:
    return [k for k in TARGETS if getattr(target, k) not in (None, "")]


def check(recipe, settings: Settings) -> None:
    from fabkit.spec import expr

    given = _given(settings.target)
    if len(given) != 1:
        raise SpecError(
            "design.target", f"got {', '.join(given) or 'nothing'}; give exactly one of {', '.join(TARGETS)}"
        )
    kind = given[0]
    if settings.mode == "lce":
        if kind != "kappa":
            raise SpecError("design.target", f"got {kind}; mode lce designs a target kappa")
        lce = recipe.fold.lce if recipe.fold is not None else None
        if lce is None or lce.pattern not in ("S+", "S-", "A+", "A-"):
            raise SpecError("fold.lce.pattern", "mode lce needs fold.lce with pattern S+, S-, A+ or A-")
    elif kind == "kappa":
        raise SpecError("design.target.kappa", "a target curvature alone is for mode lce; give a line")
    for key in ("planar", "curve"):
        block = getattr(settings.target, key)
        if block is not None:
            expr.parse(block.kappa, f"design.target.{key}.kappa")
            if key == "curve":
                expr.parse(block.tau, "design.target.curve.tau")


def run(ctx: Run, settings: Settings) -> StageResult:
    check(ctx.recipe, settings)
    ctx.out.mkdir(parents=True, exist_ok=True)
    if settings.mode == "lce":
        return _run_lce(ctx, settings)
    return _run_isometric(ctx, settings)


# ------------------------------------------------------------------------------------------------
# isometric
# ------------------------------------------------------------------------------------------------
def _expression(src: str, key: str):
    from fabkit.spec import expr

    tree = expr.parse(src, key)
    return lambda l, L: expr.evaluate(tree, l, L)


def _points(ctx: Run, name: str):
    """Rows x,y,z (or l,x,y,z) of a CSV, a header line and # comments skipped."""
    import numpy as np

    base = Path(ctx.recipe.source).parent if ctx.recipe.source else Path.cwd()
    p = Path(name) if Path(name).is_absolute() else base / name
    try:
        rows = [r for r in p.read_text().splitlines() if r.strip() and not r.lstrip().startswith("#")]
    except OSError as exc:
        raise SpecError("design.target.points", f"cannot read {name}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise SpecError("design.target.points", f"{name} is not a text CSV of points") from None
    if rows and any(c.isalpha() and c not in "eE" for c in rows[0]):
        rows = rows[1:]
    try:
        data = np.array([[float(x) for x in r.split(",")] for r in rows], ndmin=2)
    except ValueError:
        raise SpecError("design.target.points", f"{name}: expected rows of numbers x,y,z") from None
    if data.ndim != 2 or data.shape[1] not in (3, 4) or not np.isfinite(data).all():
        raise SpecError("design.target.points", f"{name}: expected rows of 3 finite numbers x,y,z")
    return data[:, -3:]


def target_line(ctx: Run, settings: Settings):
    """(Target, the kappa expression source or None) of the recipe's target block."""
    from fabkit.design import targets

    t, n = settings.target, settings.samples
    keys = {"kappa": "design.target", "tau": "design.target.curve.tau", "points": "design.target.points"}
    with recipe_keys(keys):
        if t.helix is not None:
            return targets.helix(t.helix.radius, t.helix.pitch, t.helix.length, n), None
        if t.arc is not None:
            return targets.arc(t.arc.radius, t.arc.length, n), None
        if t.points:
            return targets.from_points(_points(ctx, t.points), n, settings.smoothing), None
        block = t.planar if t.planar is not None else t.curve
        key = "planar" if t.planar is not None else "curve"
        L = block.length
        k = _expression(block.kappa, f"design.target.{key}.kappa")
        tau = None
        if key == "curve":
            tf = _expression(block.tau, "design.target.curve.tau")
            tau = lambda s: tf(s, L) + 0.0 * s  # noqa: E731 - a constant tau broadcasts to s
        keys["kappa"] = f"design.target.{key}.kappa"
        with recipe_keys(keys):
            return targets.intrinsic(lambda s: k(s, L) + 0.0 * s, tau, L, n, key), block.kappa


def _flank_forms(design, target, source, settings):
    """What design.yaml says of each flank's kappa_g (a number, an expression, a table) and the
    vectorised kappa_g(l) read back from exactly that."""
    import numpy as np

    from fabkit.spec import expr

    forms, fns = [], []
    L = target.length
    for i, f in enumerate(design.flanks):
        if target.constant:
            v = float(f.factor * target.kappa(np.array(0.0)))
            forms.append(v)
            fns.append(lambda s, v=v: np.full(np.shape(s), v))
        elif source is not None:
            src = f"({source})" if f.factor == 1.0 else f"({source}) * {f.factor!r}"
            tree = expr.parse(src, f"design.flanks.{i}")
            forms.append(src)
            fns.append(lambda s, tree=tree: np.broadcast_to(expr.evaluate(tree, s, L), np.shape(s)))
        else:
            lt = np.linspace(0.0, L, settings.table_points)
            kt = f.factor * np.asarray(target.kappa(lt), float)
            forms.append({"l": lt.tolist(), "kappa_g": kt.tolist()})
            fns.append(lambda s, lt=lt, kt=kt: np.interp(s, lt, kt))
    return forms, fns


def _curve_state(settings: Settings, target, source) -> dict:
    """state {mode: curve}: the target's kappa(l), tau(l) as numbers (constant), its expressions, or
    tables (points), and the fold angle, so that the forward recipe follows the target on its own."""
    import math

    import numpy as np

    if target.constant:
        curve: dict = {"kappa": float(target.kappa(np.array(0.0))), "tau": float(target.tau(np.array(0.0)))}
    elif source is not None:
        tau = settings.target.curve.tau if settings.target.curve is not None else 0.0
        curve = {"kappa": f"({source})", "tau": tau}
    else:
        lt = np.linspace(0.0, target.length, settings.table_points)
        curve = {
            "l": lt.tolist(),
            "kappa": np.asarray(target.kappa(lt), float).tolist(),
            "tau": np.asarray(target.tau(lt), float).tolist(),
        }
    return {"mode": "curve", "curve": curve, "fold_angle_deg": math.degrees(settings.fold_angle)}


def _forward_recipe(ctx: Run, settings: Settings, target, forms, source, widths=None) -> tuple[dict, str]:
    w = settings.widths if widths is None else widths
    if settings.mode == "equilibrium":
        state = {"mode": "equilibrium"}
    else:
        state = _curve_state(settings, target, source)
    data = {
        "name": f"{ctx.recipe.name}_design",
        "fold": {
            "length": target.length,
            "flanks": [{"shape": "curve", "kappa_g": forms[i], "width": float(w[i])} for i in range(2)],
            "hinge": {"model": "free"},
            "thickness": settings.thickness,
        },
        "material": {"preset": "paper"},
        "state": state,
        "stages": ["shape", "paper"],
    }
    note = (
        f"Designed by `fabkit run` of {ctx.recipe.name} "
        f"(design stage, {settings.mode}, target {target.kind})."
    )
    return data, note


def _run_isometric(ctx: Run, settings: Settings) -> StageResult:
    import time

    import numpy as np

    from fabkit.design import forward, isometric
    from fabkit.io.common import write_csv
    from fabkit.io.design_io import write_recipe_yaml

    t0 = time.perf_counter()
    target, source = target_line(ctx, settings)
    keys = {
        "w1": "design.widths.0",
        "w2": "design.widths.1",
        "split": "design.split",
        "fold_angle": "design.fold_angle_deg",
    }
    split = settings.split
    if settings.mode == "equilibrium":
        if not target.planar:
            return _run_space_equilibrium(ctx, settings, target, t0)
        split = "lock"
    with recipe_keys(keys):
        d = isometric.design(target, settings.fold_angle, split)
        isometric.refuse_wider(d, settings.widths)
    forms, fns = _flank_forms(d, target, source, settings)
    _check_pieces(ctx, fns, settings.widths, target.length, not target.constant)
    lock = split == "lock"
    if settings.mode == "equilibrium":
        fc = _equilibrium_check(ctx, settings, target, fns)
    else:
        fc = forward.check(fns, settings.widths, target.l, target.r, target.tau, settings.fold_angle, lock)
    data, note = _forward_recipe(ctx, settings, target, forms, source)
    out = ctx.out
    files = [write_recipe_yaml(out / "design.yaml", data, note)]
    files += _line_files(out, target.l, target.r, fc.achieved, write_csv)
    if settings.plot:
        files.append(_plot(out, ctx.recipe.name, target, fc))
    L = target.length
    fa_err = float(np.max(np.abs(fc.fold_angle - settings.fold_angle)))
    summary = {
        "mode": settings.mode,
        "target": target.kind,
        "length": L,
        "split": split,
        "fold_angle": settings.fold_angle,
        "widths": list(settings.widths),
        "width_limits": [f.max_width if f.max_width < float("inf") else None for f in d.flanks],
        "kappa_g_factors": [f.factor for f in d.flanks],
        "max_deviation": fc.max_deviation,
        "rms_deviation": fc.rms_deviation,
        "max_deviation_relative": fc.max_deviation / L,
        "rms_deviation_relative": fc.rms_deviation / L,
        "fold_angle_error": fa_err,
        "rulings_clamped_fraction": list(fc.clamped_fraction),
        "isometry_chord_error": fc.isometry_chord_error,
        "iterations": fc.iterations,
        "seconds": round(time.perf_counter() - t0, 4),
    }
    summary.update(_points_info(target))
    return StageResult(files, {"design": summary}, d)


def _points_info(target) -> dict:
    """For a points target: the deviations are measured from the spline through the points (the target
    line written to target_line.csv), which passes this far from the points themselves."""
    if target.kind != "points":
        return {}
    return {"deviation_from": "quintic spline through the points", "points_fit_distance": target.fit_distance}


def _run_space_equilibrium(ctx: Run, settings: Settings, target, t0: float) -> StageResult:
    """A twisted target through the pieces' free-hinge equilibrium: kappa_g_i(l) fitted (design.equilibrium)
    and checked by the shape stage's own equilibrium solve on the fine grid; where the rulings cannot reach
    the requested free edge the pieces are narrowed to the width limit and fitted again; the deviation and
    the widths are reported as found."""
    import time

    from fabkit.io.common import write_csv
    from fabkit.io.design_io import write_recipe_yaml

    requested = tuple(float(w) for w in settings.widths)
    fit, fns, fc, widths, iterations = _admissible_fit(ctx, settings, target, requested)
    _check_pieces(ctx, fns, widths, target.length, True)
    forms = list(fit.expressions)
    data, note = _forward_recipe(ctx, settings, target, forms, None, widths)
    files = [write_recipe_yaml(ctx.out / "design.yaml", data, note)]
    files += _line_files(ctx.out, target.l, target.r, fc.achieved, write_csv)
    if settings.plot:
        files.append(_plot(ctx.out, ctx.recipe.name, target, fc))
    L = target.length
    reached = bool(fc.max_deviation <= 0.01 * L)
    summary = {
        "mode": "equilibrium",
        "target": target.kind,
        "length": L,
        "widths_requested": list(requested),
        "widths": list(widths),
        "kappa_g": forms,
        "max_deviation": fc.max_deviation,
        "rms_deviation": fc.rms_deviation,
        "max_deviation_relative": fc.max_deviation / L,
        "rms_deviation_relative": fc.rms_deviation / L,
        "reached_1_percent": reached,
        "verdict": "target reached within 1 % of the length"
        if reached
        else "target not reached: achieved_line.csv is the closest equilibrium line found",
        "rulings_clamped_fraction": list(fc.clamped_fraction),
        "ruling_width_limits": [v if v < float("inf") else None for v in fc.width_limit],
        "pieces_admissible": _admissible(widths, fc.width_limit),
        "fit": {
            "message": fit.message,
            "coarse_max_deviation": fit.max_deviation,
            "energy_evaluations": fit.evaluations,
        },
        "iterations": iterations,
        "seconds": round(time.perf_counter() - t0, 4),
    }
    summary.update(_points_info(target))
    return StageResult(files, {"design": summary}, fit)


def _admissible_fit(ctx: Run, settings: Settings, target, requested):
    """The fit at the requested widths (rulings kept steep by the fit's penalty rows); if its pieces are
    not admissible, also the fit without them when that admits wider pieces, then the pieces narrowed to
    the width limit (not below the sheet thickness) and fitted again there. (fit, fns, check, widths,
    iterations)."""
    from fabkit.design.equilibrium import ADMISSIBLE_WEIGHT

    weight = ADMISSIBLE_WEIGHT
    fit, fns, fc = _fit_and_check(ctx, settings, target, requested, None, weight)
    iterations = fit.iterations
    if _admissible(requested, fc.width_limit):
        return fit, fns, fc, requested, iterations
    floor = settings.thickness
    if min(fc.width_limit) < floor:
        free = _fit_and_check(ctx, settings, target, requested, None, 0.0)
        iterations += free[0].iterations
        if min(free[2].width_limit) > min(fc.width_limit):
            (fit, fns, fc), weight = free, 0.0
    narrower = tuple(min(w, 0.95 * v) for w, v in zip(requested, fc.width_limit))
    if min(narrower) < floor:
        return fit, fns, fc, requested, iterations
    refit = _fit_and_check(ctx, settings, target, narrower, fit.coefficients, weight)
    return (*refit, narrower, iterations + refit[0].iterations)


def _admissible(widths, limits) -> bool:
    return bool(all(w <= v for w, v in zip(widths, limits)))


def _fit_and_check(ctx: Run, settings: Settings, target, widths, start, weight: float):
    """The fitted pieces at these widths, their kappa_g(l) as design.yaml writes them, and the check."""
    import numpy as np

    from fabkit.design import equilibrium as eqd

    keys = {"w1": "design.widths.0", "w2": "design.widths.1", "fold_angle": "design.fold_angle_deg"}
    with recipe_keys(keys):
        fit = eqd.fit(
            target,
            widths,
            settings.fold_angle,
            "free",
            settings.thickness,
            _paper(ctx),
            start=start,
            admissible_weight=weight,
        )
    fns = [_expression(f, f"design.flanks.{i}") for i, f in enumerate(fit.expressions)]
    fns = [lambda s, f=f: f(s, target.length) + 0.0 * np.asarray(s, float) for f in fns]
    return fit, fns, _equilibrium_check(ctx, settings, target, fns, widths, (fit.l, fit.kappa))


def _paper(ctx: Run):
    from fabkit.mechanics.energy import Material

    m = ctx.recipe.material
    return Material(m.shear_modulus, m.young_modulus, m.poisson, lce=False)


def _equilibrium_check(ctx: Run, settings: Settings, target, fns, widths=None, warm=None):
    """The line the designed pieces settle at (free hinge, the shape stage's equilibrium energy and node
    count), built and measured against the target. Without `warm` the shape stage's own solver; with warm
    = (l, kappa) of a coarser solve, projected Newton steps on the same energy from there
    (design.equilibrium.equilibrium: quadratic convergence where L-BFGS-B takes thousands of steps)."""
    import numpy as np

    from fabkit.design import equilibrium as eqd
    from fabkit.design import forward
    from fabkit.mechanics import equilibrium as eqm

    paper = _paper(ctx)
    widths = settings.widths if widths is None else widths
    nodes = ctx.settings("shape").equilibrium_nodes
    L, t = target.length, settings.thickness
    with recipe_keys({"w1": "design.widths.0", "w2": "design.widths.1"}):
        if warm is not None:
            k0 = np.interp(np.linspace(0.0, L, nodes), *warm)
            l, kappa, tau, steps, _ = eqd.equilibrium(fns, widths, L, "free", t, paper, nodes, k0)
            return forward.check_line(fns, widths, target.l, target.r, l, kappa, tau, steps)
        eq = eqm.inhomogeneous(*fns, *widths, L, "free", t, paper, n=nodes)
    if not eq.success:
        raise SpecError("design.mode", f"the designed pieces' equilibrium was not found: {eq.message}")
    return forward.check_line(fns, widths, target.l, target.r, eq.l, eq.kappa, eq.tau, eq.iterations)


def _check_pieces(ctx: Run, fns, widths, L: float, varying: bool) -> None:
    """The paper stage's outline checks on the designed pieces: no free edge folding over itself, no
    outline overlapping itself (a seam curling back within one width)."""
    from fabkit.paper.pieces import Flank, build_piece

    tol = ctx.settings("paper").chord_tolerance
    for i in range(2):
        flank = Flank(fns[i], float(widths[i]), "curve", not varying)
        with recipe_keys({f"flanks.{i}.width": f"design.widths.{i}"}):
            build_piece(flank, L, i, ctx.recipe.name, tol)


def _line_files(out, l, target_r, achieved, write_csv) -> list[str]:
    cols = ["l", "x", "y", "z"]
    return [
        write_csv(out / "target_line.csv", cols, [l, *target_r.T], fmt="%.12g"),
        write_csv(out / "achieved_line.csv", cols, [l, *achieved.T], fmt="%.12g"),
    ]


def _plot(out, name, target, fc) -> str:
    from fabkit.io.plots_design import write_design_png

    title = (
        f"{name}: {target.kind}; max deviation {fc.max_deviation:.3g} mm "
        f"({fc.max_deviation / target.length:.2g} of the length)"
    )
    return write_design_png(out / "design.png", target.r, fc.achieved, title)


# ------------------------------------------------------------------------------------------------
# lce
# ------------------------------------------------------------------------------------------------
def _lce_recipe(ctx: Run, width: float, pattern: str) -> dict:
    """The recipe's fold with fold.lce.width set to the design, its state, material and print settings,
    and the LCE stages."""
    import copy

    raw = ctx.recipe.raw
    fold = copy.deepcopy(raw["fold"])
    fold["lce"]["width"] = width
    fold["lce"]["pattern"] = pattern
    data = {"name": f"{ctx.recipe.name}_design", "fold": fold}
    if raw.get("state") is not None:
        data["state"] = copy.deepcopy(raw["state"])
    data["material"] = _material(ctx)
    data["print"] = dict(raw["print"])
    data["stages"] = list(LCE_STAGES)
    return data


def _material(ctx: Run) -> dict:
    m = ctx.recipe.material
    out = {"preset": m.preset}
    if m.preset == "custom":
        out.update(lambda_par=m.lambda_par, lambda_perp=m.lambda_perp)
    return out


def _lce_design(ctx: Run, settings: Settings):
    """(the design, every class's design when a fold angle chooses the class, else None)."""
    from fabkit.design.lce import choose_pattern, strip_width
    from fabkit.mechanics.energy import Material

    f, m = ctx.recipe.fold, ctx.recipe.material
    material = Material(m.shear_modulus, m.young_modulus, m.poisson, lce=m.preset != "paper")
    args = (settings.target.kappa, f.thickness, ctx.recipe.lambdas(), material, f.hinge.model)
    with recipe_keys({"pattern": "fold.lce.pattern", "hinge": "fold.hinge.model"}):
        if settings.lce_fold_angle is not None:
            return choose_pattern(args[0], settings.lce_fold_angle, *args[1:])
        return strip_width(f.lce.pattern, *args), None


def _run_lce(ctx: Run, settings: Settings) -> StageResult:
    from fabkit.design.lce import wrapped
    from fabkit.io.design_io import write_recipe_yaml

    f = ctx.recipe.fold
    res, candidates = _lce_design(ctx, settings)
    data = _lce_recipe(ctx, res.width, res.pattern)
    note = (
        f"Designed by `fabkit run` of {ctx.recipe.name} (design stage, mode lce): strip width for a fold-line"
        f"\ncurvature of {settings.target.kappa!r} /mm at thickness {f.thickness:g} mm. Its simulate stage"
        "\nreports the shell's fold curvature (simulate.folds) beside the 1D theory's (simulate.theory)."
    )
    files = [write_recipe_yaml(ctx.out / "design.yaml", data, note)]
    fold_angle = wrapped(res.alpha[0] - res.alpha[1])
    summary = {
        "mode": "lce",
        "target": "kappa",
        "pattern": res.pattern,
        "target_kappa": res.target,
        "width": res.width,
        "kappa": res.kappa,
        "kappa_relative_error": res.relative_error,
        "kappa_g": list(res.kappa_g),
        "actuated_widths": list(res.actuated_widths),
        "alpha": list(res.alpha),
        "fold_angle": fold_angle,
        "at_bound": res.at_bound,
        "iterations": res.iterations,
        "seconds": round(res.seconds, 4),
    }
    if candidates is not None:
        summary["target_fold_angle"] = settings.lce_fold_angle
        summary["fold_angle_error"] = abs(wrapped(fold_angle - settings.lce_fold_angle))
        summary["candidates"] = [
            {"pattern": d.pattern, "width": d.width, "fold_angle": wrapped(d.alpha[0] - d.alpha[1])}
            for d in candidates
        ]
        summary["iterations"] = sum(d.iterations for d in candidates)
        summary["seconds"] = round(sum(d.seconds for d in candidates), 4)
    return StageResult(files, {"design": summary}, res)
