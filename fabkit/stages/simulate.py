"""simulate stage: the actuated 3D shape of the director pattern, predicted by the active-shell model
(fabkit/shell): VTK with director/strain/curvature cell fields, PLY/OBJ, a PNG render, and fold-line
curvature and fold angles measured on the deformed mesh (compared with the 1D LCE theory when the
pattern is a single homogeneous fold). With contact or loads, shell.vtk also carries the contact force
on every node and its self-contact pairs. simulate.ramp adds a quasi-static load ramp after actuation
(fabkit.shell.experiments): load_curve.csv (displacement, force, converged, contacts, buckled),
load_curve.png, load_end.vtk (the last state), simulate.load_curve and, when a sphere is pulled out,
simulate.held_weight."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from fabkit.errors import SpecError
from fabkit.settings import setting
from fabkit.stages.base import Run, StageResult, recipe_keys

DOC = "2D active-shell prediction of the actuated shape of a director pattern (VTK/PLY/PNG)"
REQUIRES = ("director",)
OPTIONAL: tuple[str, ...] = ()
READS = ("fold.thickness", "material")
READS_FILES: tuple[str, ...] = ()
NEEDS_FOLD = True


def _per_item(n: int, doc: str):
    """A list setting of up to four items of n numbers each, given one after the other."""
    return setting((), lo=-1e4, hi=1e4, items=tuple(range(0, 5 * n, n)), doc=doc)


@dataclass(frozen=True, kw_only=True)
class Obstacles:
    plane: tuple[float, ...] = _per_item(
        6, "rigid planes: point x, y, z and normal (towards the sheet), mm; 6 numbers per plane"
    )
    sphere: tuple[float, ...] = _per_item(
        4, "rigid spheres: centre x, y, z and radius, mm; 4 numbers per sphere"
    )


@dataclass(frozen=True, kw_only=True)
class Loads:
    density: float = setting(0.0, lo=0, hi=100, doc="sheet density for gravity along -z, g/cm^3 (0 = none)")
    force: tuple[float, ...] = _per_item(
        5, "point forces: reference x, y (mm; the nearest node) and fx, fy, fz (N); 5 numbers per force"
    )
    pin: tuple[float, ...] = _per_item(
        3, "hold the nodes within r of reference x, y: x, y, r (mm); 3 numbers per disc"
    )


@dataclass(frozen=True, kw_only=True)
class Ramp:
    move: str = setting(
        "none",
        choices=("none", "grip", "sphere", "force"),
        doc="after actuation: move the grip nodes (tensile test), the first sphere (holding test), or "
        "raise a force on the grip nodes; the hold nodes stay where actuation left them",
    )
    hold: tuple[float, ...] = setting(
        (), lo=-1e4, hi=1e4, items=(0, 3), doc="clamped region: reference x, y, r (mm)"
    )
    grip: tuple[float, ...] = setting(
        (), lo=-1e4, hi=1e4, items=(0, 3), doc="moved (grip) or loaded (force) region: reference x, y, r (mm)"
    )
    distance: float = setting(
        1.0, lo=-1e3, hi=1e3, doc="travel along the direction, mm (move: force: the largest total force, N)"
    )
    direction: tuple[float, ...] = setting(
        (),
        lo=-1,
        hi=1,
        items=(0, 3),
        doc="ramp direction; empty: from the hold region towards the grip region or the sphere",
    )
    steps: int = setting(10, lo=1, hi=200, doc="equilibria along the ramp")
    sheet_density: float = setting(
        1.2, gt=0, hi=100, doc="sheet density (g/cm^3) for its own weight in simulate.held_weight"
    )
    object_density: float = setting(
        0.0, lo=0, hi=100, doc="density of the moved sphere (g/cm^3): is its weight held? (0 = not asked)"
    )
    friction: float = setting(
        0.0,
        lo=0,
        hi=10,
        doc="Coulomb friction coefficient between the sheet and the moved sphere (lagged, smoothed; "
        "0 = frictionless)",
    )
    stop_below: float = setting(
        0.0,
        lo=0,
        hi=0.99,
        doc="end the ramp once its force has fallen below this fraction of an earlier peak (past the peak "
        "the largest held weight is known; 0 = ramp the whole distance)",
    )


@dataclass(frozen=True, kw_only=True)
class Settings:
    mesh_size: float = setting(0.5, lo=0.05, hi=100, unit="mm", doc="target triangle edge length")
    interface_refine: float = setting(
        0.5, lo=0.05, hi=1, doc="edge length on the interfaces, as a fraction of mesh_size"
    )
    edge_refine: float = setting(
        1.0, lo=0.05, hi=1, doc="edge length on the free edges, as a fraction of mesh_size"
    )
    stimulus: float = setting(
        1.0,
        gt=0,
        hi=1,
        doc="final stimulus as a fraction of full actuation: the stretches are 1 + s (lambda - 1) "
        "(e.g. a sheet warmed short of its full thermal strain; 1 = the material's lambdas)",
    )
    load_steps: int = setting(3, lo=1, hi=1000, doc="stimulus steps from 0 to the final stimulus")
    tol: float = setting(1e-6, lo=1e-12, hi=1.0, doc="force tolerance: max nodal force / (mu t h)")
    step_tol: float = setting(1e-1, lo=1e-12, hi=10.0, doc="force tolerance of the intermediate load steps")
    schedules: tuple[int, ...] = setting(
        (),
        lo=1,
        hi=1000,
        doc="load-step counts to try in turn, keeping the lowest-energy result (multistable folds); "
        "empty = [load_steps]",
    )
    perturbation: float = setting(
        1e-2,
        lo=-1,
        hi=1,
        doc="signed out-of-plane start amplitude, fraction of the domain diagonal (sign picks up/down)",
    )
    max_newton: int = setting(200, lo=1, hi=10000, doc="Newton iterations per load step")
    actuation_gradient: float = setting(
        0.0,
        lo=-1,
        hi=1,
        doc="stimulus of the top face (+z) minus the bottom face's, as a fraction of the mid-surface's "
        "(which takes the material's stretches), e.g. a sheet heated from one side: a natural curvature, "
        "so the sheet curls towards the face that shrinks more (0 = uniform through the thickness)",
    )
    thickness_scaling: str = setting(
        "none",
        choices=("none", "incompressible"),
        doc="fold.thickness is the actuated thickness, or the printed one (t / (lambda_par lambda_perp))",
    )
    formats: tuple[str, ...] = setting(
        ("vtk", "ply", "obj"), choices=("vtk", "ply", "obj"), doc="mesh formats"
    )
    plot: bool = setting(True, doc="write a PNG render")
    self_contact: bool = setting(
        False, doc="frictionless penalty contact between non-neighbouring parts at the sheet thickness"
    )
    contact_stiffness: float = setting(
        1.0, lo=1e-3, hi=1e6, doc="contact pressure stiffness in mu / t (raised tenfold while contacts sink)"
    )
    obstacles: Obstacles = setting(Obstacles(), doc="rigid frictionless obstacles (lists)")
    loads: Loads = setting(Loads(), doc="gravity, point forces, pinned nodes")
    ramp: Ramp = setting(Ramp(), doc="a quasi-static load ramp after actuation (load_curve.csv/png)")


def check(recipe, settings: Settings) -> None:
    ld, ob = settings.loads, settings.obstacles
    for j, (x, y, r) in enumerate(np.reshape(ld.pin, (-1, 3))):
        if not r > 0:
            raise SpecError("simulate.loads.pin", f"got radius {r!r} (disc {j + 1}); must be > 0")
    for j, sp in enumerate(np.reshape(ob.sphere, (-1, 4))):
        if not sp[3] > 0:
            raise SpecError(
                "simulate.obstacles.sphere", f"got radius {sp[3]!r} (sphere {j + 1}); must be > 0"
            )
    for j, pl in enumerate(np.reshape(ob.plane, (-1, 6))):
        if not np.any(pl[3:]):
            raise SpecError(
                "simulate.obstacles.plane", f"plane {j + 1}: the normal (last three numbers) must be nonzero"
            )
    if (ld.density or ld.force) and not (ld.pin or ob.plane):
        raise SpecError(
            "simulate.loads", "gravity or a force needs something to hold the sheet: a pin or a plane"
        )
    _check_ramp(settings)


def _check_ramp(settings: Settings) -> None:
    rp = settings.ramp
    if rp.move == "none":
        return
    if rp.move in ("grip", "force") and not rp.grip:
        raise SpecError("simulate.ramp.grip", f"move: {rp.move} needs a grip region [x, y, r]")
    if rp.move == "sphere" and not settings.obstacles.sphere:
        raise SpecError("simulate.ramp.move", "move: sphere needs a sphere in simulate.obstacles.sphere")
    for key in ("hold", "grip"):
        disc = getattr(rp, key)
        if disc and not disc[2] > 0:
            raise SpecError(f"simulate.ramp.{key}", f"got radius {disc[2]!r}; must be > 0")
    if rp.direction and not any(rp.direction):
        raise SpecError("simulate.ramp.direction", "must be nonzero")
    if not rp.direction and not rp.hold:
        raise SpecError(
            "simulate.ramp", "give a direction or a hold region (the default direction starts there)"
        )
    if rp.distance == 0:
        raise SpecError("simulate.ramp.distance", "must be nonzero")
    if rp.friction and rp.move != "sphere":
        raise SpecError("simulate.ramp.friction", "friction acts between the sheet and a moved sphere only")


def _theory(field, thickness: float, shear_modulus: float):
    """1D LCE equilibrium (fabkit.mechanics) of a single homogeneous fold, or None."""
    if field.fold_kappa_g is None or field.fold_widths is None:
        return None
    from fabkit.mechanics.energy import Material
    from fabkit.mechanics.equilibrium import homogeneous

    (kg1, kg2), (w1, w2) = field.fold_kappa_g, field.fold_widths
    r = homogeneous(kg1, kg2, w1, w2, "lce", thickness, Material(shear_modulus))
    a1, a2 = (float(np.ravel(a)[0]) for a in r.alpha)
    k = float(np.ravel(r.kappa)[0])
    return {"kappa": k, "alpha1": a1, "alpha2": a2, "fold_angle": a1 - a2}


def run(ctx: Run, settings: Settings) -> StageResult:
    spec, out = ctx.recipe, ctx.out
    if ctx.result("director") is None:
        raise SpecError("stages", "simulate needs the director stage: stages: [director, simulate]")
    field = ctx.result("director")
    st = settings
    lp, lt = actuated_stretches(spec.lambdas(), st.stimulus)
    mu = float(spec.material.shear_modulus)
    from fabkit.shell.predict import predict
    from fabkit.stages.toolpath import prefixed

    t0 = time.perf_counter()
    with recipe_keys(SHELL_KEYS):
        pred = predict(
            field,
            lp,
            lt,
            spec.fold.thickness,
            mu,
            mesh_size=st.mesh_size,
            interface_size=st.interface_refine,
            edge_size=st.edge_refine,
            load_steps=st.load_steps,
            tol=st.tol,
            step_tol=st.step_tol,
            perturbation=st.perturbation,
            max_newton=st.max_newton,
            thickness_scaling=st.thickness_scaling,
            schedules=tuple(st.schedules),
            actions=_actions(st),
            actuation_gradient=st.actuation_gradient,
            progress=prefixed(ctx.progress, "simulate"),
        )
    seconds = time.perf_counter() - t0
    res, X, tri = pred.result, pred.result.X, pred.mesh.triangles
    files = _write_meshes(out, spec.name, pred, st.formats)
    folds = _fold_rows(pred)
    summary = {
        "triangles": int(len(tri)),
        "nodes": int(len(X)),
        "newton_iterations": int(res.iterations),
        "residual": float(res.residual),
        "energy": float(res.energy),
        "seconds": round(seconds, 3),
        "success": bool(res.success),
        "message": res.message,
        "thickness": float(pred.thickness),
        "max_strain": float(np.max(pred.fields["strain"])),
        "extent": [float(v) for v in (X.max(axis=0) - X.min(axis=0))],
        "folds": folds,
    }
    if st.stimulus != 1:
        summary["stretches"] = [lp, lt]
    if pred.contact is not None:
        summary["contact"] = _contact_summary(pred)
    if st.ramp.move != "none" and res.success:
        files += _load_ramp(ctx, st, pred, summary, (lp, lt, mu))
    elif st.ramp.move != "none":  # a ramp from a state out of equilibrium would measure nothing
        summary["load_curve"] = {"skipped": "the actuated shape did not converge: no load ramp"}
    # the pattern's fold law is for the material's full stretches
    theory = _theory(field, pred.thickness, mu) if st.stimulus == 1 else None
    if theory is not None:
        summary["theory"] = theory
        if folds:
            summary["kappa_rel_error"] = folds[0]["kappa"] / theory["kappa"] - 1.0
    if st.plot:
        files.append(_plot(out / "shell.png", spec.name, pred, folds))
    if not res.success:
        summary["warning"] = "the solver did not converge; shapes are the last iterate"
    return StageResult(files, {"simulate": _finite(summary)}, pred)


def actuated_stretches(lambdas, stimulus: float) -> tuple[float, float]:
    """The stretches at a final stimulus s (fraction of full actuation): 1 + s (lambda - 1); s = 1 gives
    the lambdas themselves, bit for bit."""
    if stimulus == 1:
        return tuple(float(v) for v in lambdas)
    return tuple(1.0 + stimulus * (float(v) - 1.0) for v in lambdas)


# physics parameter -> recipe key, for the shell prediction
SHELL_KEYS = {
    "size": "simulate.mesh_size",
    "domain": "fold.lce",
    "perturbation": "simulate.perturbation",
    "actuation_gradient": "simulate.actuation_gradient",
    "pin": "simulate.loads.pin",
    "plane": "simulate.obstacles.plane",
    "move": "simulate.ramp.move",
    "hold": "simulate.ramp.hold",
    "grip": "simulate.ramp.grip",
    "direction": "simulate.ramp.direction",
    "steps": "simulate.ramp.steps",
}


def _actions(st: Settings):
    from fabkit.shell.predict import Actions

    ob, ld = st.obstacles, st.loads
    return Actions(
        self_contact=st.self_contact,
        stiffness=st.contact_stiffness,
        plane=tuple(ob.plane),
        sphere=tuple(ob.sphere),
        density=ld.density,
        force=tuple(ld.force),
        pin=tuple(ld.pin),
    )


def _load_ramp(ctx: Run, st: Settings, pred, summary: dict, material) -> list[str]:
    """The load ramp after actuation: load_curve.csv/png, simulate.load_curve (and held_weight)."""
    from fabkit.io.common import write_csv
    from fabkit.shell import experiments as ex
    from fabkit.stages.toolpath import prefixed

    rp = st.ramp
    ramp = ex.Ramp(
        rp.move,
        rp.distance,
        rp.steps,
        tuple(rp.hold),
        tuple(rp.grip),
        tuple(rp.direction),
        tol=st.tol,
        max_newton=st.max_newton,
        friction=rp.friction,
        stop_below=rp.stop_below,
    )
    start = _moved_sphere(pred) if rp.move == "sphere" else None
    pressing = ex.pressing_force(pred.external.contact, pred.result.X, _sphere(pred)) if start else None
    with recipe_keys(SHELL_KEYS):
        curve = ex.run_ramp(pred, *material, ramp, pred.external, progress=prefixed(ctx.progress, "ramp"))
    out = ctx.out
    files = [
        write_csv(
            out / "load_curve.csv",
            ["displacement_mm", "force_N", "converged", "contacts", "buckled"],
            [
                curve.displacement,
                curve.force,
                *(a.astype(int) for a in (curve.converged, curve.contacts, curve.buckled)),
            ],
        )
    ]
    summary["load_curve"] = ex.summary(curve)
    if rp.move == "sphere":
        summary["held_weight"] = _held_weight(ctx, st, pred, curve)
        wrap = ex.wrap_angle(pred.result.X, start, curve.direction, pred.thickness)
        # friction at a contact wrap_deg round the sphere can outweigh its normal push only if mu > cot
        mu_min = 1.0 / np.tan(np.radians(wrap)) if 0 < wrap < 90 else (0.0 if wrap >= 90 else None)
        summary["held_weight"].update(wrap_deg=wrap, pressing_force=pressing, friction_needed=mu_min)
    if st.plot:
        from fabkit.io.plots_shell import plot_load_curve

        files.append(plot_load_curve(out / "load_curve.png", curve, f"{ctx.recipe.name}: {rp.move} ramp"))
    if "vtk" in st.formats:
        files.append(_write_vtk(out / "load_end.vtk", ctx.recipe.name, pred, curve.X, "end of the load ramp"))
    return files


def _sphere(pred):
    """The sphere a holding ramp moves (the first sphere obstacle)."""
    from fabkit.shell.contact import Sphere

    return next(o for o in pred.external.contact.obstacles if isinstance(o, Sphere))


def _moved_sphere(pred):
    """A copy of the sphere a holding ramp moves, where actuation left it (the ramp moves the original)."""
    from fabkit.shell.contact import Sphere

    ball = _sphere(pred)
    return Sphere(np.array(ball.centre, float), float(ball.radius))


def _held_weight(ctx: Run, st: Settings, pred, curve) -> dict:
    """Largest weight the sheet holds the sphere against (the ramp's peak force), and ratios."""
    from fabkit.shell.contact import node_areas

    g = 9.81
    sheet_g = st.ramp.sheet_density * float(node_areas(pred.mesh.points, pred.mesh.triangles).sum())
    sheet_g *= float(ctx.recipe.fold.thickness) * 1e-3  # g/cm^3 * mm^3 -> g
    peak = float(curve.force[curve.peak])
    held_g = max(peak, 0.0) / g * 1e3
    out = {
        "peak_force": peak,
        "held_grams": held_g,
        "sheet_grams": sheet_g,
        "ratio": held_g / sheet_g,
        "escaped": bool(curve.success and curve.contacts[-1] == 0),
        "model": _grip_model(st.ramp.friction),
    }
    if st.ramp.object_density:
        r = float(st.obstacles.sphere[3])
        obj = st.ramp.object_density * 4.0 / 3.0 * np.pi * r**3 * 1e-3
        out.update(object_grams=obj, object_held=bool(held_g >= obj), object_ratio=obj / sheet_g)
    return out


def _grip_model(friction: float) -> str:
    """How simulate.held_weight's grip is modelled."""
    if friction:
        return (
            f"contact with Coulomb friction mu = {friction:g} (lagged, smoothed): the sphere is held by "
            "the closed geometry (wrap_deg > 90) and by friction, which can outweigh a contact's normal "
            "push only where mu > friction_needed = cot(wrap_deg); pressing_force: the sum of the contact "
            "forces' magnitudes on the sphere after actuation"
        )
    return (
        "frictionless contact: the sphere is held only by the closed geometry and the sheet's "
        "elasticity (caging), which needs the sheet past the sphere's equator facing the pull "
        "(wrap_deg > 90); a Coulomb friction mu would add at most mu * pressing_force (N, the "
        "sum of the contact forces' magnitudes on the sphere after actuation; not simulated), and "
        "only with mu > friction_needed = cot(wrap_deg)"
    )


def _contact_summary(pred) -> dict:
    c = pred.contact
    return {
        "pairs": int(len(c.pairs)),
        "min_distance": float(c.gaps.min()) if len(c.gaps) else None,
        "total_force": float(np.linalg.norm(c.forces, axis=1).sum()),
    }


def _write_meshes(out, name: str, pred, formats) -> list[str]:
    """The deformed mesh in each format (VTK with the cell fields and the reference positions)."""
    X, m = pred.result.X, pred.mesh
    files = []
    for fmt in formats:
        if fmt == "vtk":
            files.append(_write_vtk(out / "shell.vtk", name, pred, X, None))
        else:
            from fabkit.io.mesh import write_mesh

            files.append(write_mesh(out / f"shell.{fmt}", X, m.triangles, fmt))
    return files


def _write_vtk(path, name: str, pred, X, state) -> str:
    """VTK of the sheet at X: cell fields, reference positions and, with contact or loads, the contact
    force on every node (N) and its number of self-contact pairs (as the vertex of a pair).
    state: None for the actuated shape (pred's fields), else a title for another state of the mesh."""
    from fabkit.io.vtk import write_vtk

    m = pred.mesh
    points = {"reference": np.column_stack([m.points, np.zeros(len(m.points))])}
    fields = pred.fields
    rep = pred.contact
    if state is not None:
        from fabkit.shell.energy import cell_fields

        fields = cell_fields(pred.result.model, pred.result.target, X)
        ext = pred.external
        rep = ext.contact.report(X) if ext is not None and ext.contact is not None else None
    if rep is not None:
        points["contact_force"] = rep.forces
        points["contact_pairs"] = np.bincount(rep.pairs[:, 0], minlength=len(X)).astype(float)
    title = f"fabkit simulate {name}" + (f": {state}" if state else "")
    return write_vtk(path, X, m.triangles, fields, points, title=title)


def _fold_rows(pred) -> list[dict]:
    """The measured figures of every interface that could be measured, as JSON-ready rows."""

    def plain(v):
        return float(v) if isinstance(v, (float, np.floating)) else v

    rows = enumerate(pred.folds)
    return [{"interface": j, **{k: plain(v) for k, v in f.items()}} for j, f in rows if f is not None]


def _plot(path, name: str, pred, folds) -> str:
    from fabkit.io.plots_shell import plot_shell

    res, m = pred.result, pred.mesh
    title = f"{name}: {len(m.triangles)} triangles, E = {res.energy:.4g} mJ"
    if folds:
        title += f", fold kappa = {folds[0]['kappa']:.4g} /mm"
    interfaces = [res.X[c] for c in m.interfaces if len(c) >= 2]
    return plot_shell(path, res.X, m.triangles, pred.fields["mean_curvature"], interfaces, title)


def _finite(x):
    """JSON never carries NaN/inf: a figure that could not be measured becomes null."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x
