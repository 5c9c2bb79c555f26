"""One call from a director pattern to its predicted actuated shape: mesh, solve, measure.

`predict` is a pure function of its arguments (no files, no global state), so a sweep can run it in
a worker process.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fabkit.parameters import ParameterError
from fabkit.shell import energy as en
from fabkit.shell import measure, solver
from fabkit.shell import mesh as meshmod


@dataclass
class Prediction:
    mesh: meshmod.Mesh
    result: solver.ShellResult
    fields: dict  # per-triangle output fields (energy.cell_fields)
    folds: list  # per interface: measured figures (measure.fold_figures) or None
    thickness: float  # thickness used (mm)
    contact: object = None  # contact.ContactReport at the end state, or None without contact or loads
    external: object = None  # the solver's contact.External (contact, forces, pins), or None


@dataclass(frozen=True)
class Actions:
    """Contact and loads of a prediction. self_contact: penalty between non-neighbouring parts at the
    thickness; stiffness: contact pressure stiffness in mu t / t^2 (continued tenfold up to 1000x while
    a contact sinks deeper than a quarter of t); exclusion: neighbours on the flat sheet within
    exclusion * t / min(lambda) never touch; plane: (point, normal) 6 numbers per plane; sphere: (centre,
    radius) 4 numbers per sphere; density: g/cm^3 for gravity along -z (0 = none); force: (x, y, fx, fy,
    fz) per force, at the node nearest the reference point (x, y), N; pin: (x, y, r) per disc, the nodes
    within r of (x, y) held. Several items are given one after the other in the same flat tuple."""

    self_contact: bool = False
    stiffness: float = 1.0
    exclusion: float = 1.5
    plane: tuple = ()
    sphere: tuple = ()
    density: float = 0.0
    force: tuple = ()
    pin: tuple = ()

    @property
    def any(self) -> bool:
        return bool(self.self_contact or self.plane or self.sphere or self.density or self.force or self.pin)


def _side_polygons(field, j):
    """(polygon of side 1, polygon of side 2, names) of interface j, from the field's sides or its two
    regions."""
    regions = dict(field.regions or ())
    sides = field.sides
    if sides and j < len(sides) and all(s in regions for s in sides[j]):
        return regions[sides[j][0]], regions[sides[j][1]], tuple(sides[j])
    if len(field.regions or ()) == 2:
        return field.regions[0][1], field.regions[1][1], (field.regions[0][0], field.regions[1][0])
    return None, None, None


def _measure_folds(field, m, res) -> list:
    """Per interface of the mesh, its measured figures (measure.fold_figures) or None."""
    folds = []
    for j, chain in enumerate(m.interfaces):
        p1, p2, names = _side_polygons(field, j)
        fig = None
        if p1 is not None:
            fig = measure.fold_figures(m.points, m.triangles, res.X, chain, sides=(p1, p2))
            if fig is not None:
                fig["sides"] = list(names)
        folds.append(fig)
    return folds


def predict(
    field,
    lam_par: float,
    lam_perp: float,
    thickness: float,
    mu: float,
    *,
    mesh_size: float = 0.5,
    interface_size: float = 0.5,
    edge_size: float = 1.0,
    load_steps: int = 3,
    tol: float = 1e-6,
    perturbation: float = 1e-2,
    max_newton: int = 200,
    thickness_scaling: str = "none",
    step_tol: float = 1e-1,
    schedules=(),
    actions: Actions | None = None,
    actuation_gradient: float = 0.0,
    progress=None,
) -> Prediction:
    """Actuated shape of a DirectorField (lambdas, thickness t in mm, shear modulus mu in MPa).

    thickness_scaling 'incompressible' uses t / (lam_par lam_perp) (volume conserved on actuation);
    'none' takes t as the actuated thickness, as the fold theory does. schedules: load-step counts
    to try (default (load_steps,)); the converged result of lowest energy is kept. actuation_gradient:
    stimulus of the top face (+z) minus the bottom's, as a fraction of the mid-surface's (which takes the
    lambdas): a natural curvature bbar (energy.target), so the sheet curls towards the face that shrinks
    more. progress(msg), when given, is told the mesh size and each Newton iteration of each schedule."""
    if not (0 < abs(perturbation) <= 1):
        raise ParameterError(
            "perturbation",
            f"got {perturbation!r}; allowed 0 < |p| <= 1 (the flat sheet is a "
            "saddle: a nonzero signed start amplitude picks the up or down branch)",
        )
    _check_gradient(actuation_gradient, lam_par, lam_perp)
    t = float(thickness) / (lam_par * lam_perp) if thickness_scaling == "incompressible" else float(thickness)
    m = meshmod.triangulate(
        field.domain, mesh_size, field.interfaces, interface_size=interface_size, edge_size=edge_size
    )
    if progress is not None:
        progress(f"meshed: {len(m.triangles)} triangles, {len(m.points)} nodes")
    model = en.build_model(m.points, m.triangles, field.angle)
    model.actuation_gradient = float(actuation_gradient)
    extra = _external(actions, m, t, mu, min(lam_par, lam_perp, 1.0)) if actions and actions.any else None
    # thin sheets with folds are multistable (the fold line can roll up more or less): each load
    # schedule is one deterministic continuation path; the lowest-energy converged end state wins
    res = None
    tries = schedules or (load_steps,)
    for j, steps in enumerate(tries):
        r = solver.solve(
            model,
            lam_par,
            lam_perp,
            t,
            mu,
            load_steps=int(steps),
            tol=tol,
            perturbation_amplitude=perturbation,
            max_newton=max_newton,
            step_tol=step_tol,
            points=m.points,
            interfaces=[m.points[c] for c in m.interfaces if len(c) >= 2],
            extra=extra,
            progress=_schedule_progress(progress, j, len(tries)),
        )
        if res is None or (r.success, -r.energy) > (res.success, -res.energy):
            res = r
    fields = en.cell_fields(model, res.target, res.X)
    report = extra.contact.report(res.X) if extra is not None and extra.contact is not None else None
    return Prediction(m, res, fields, _measure_folds(field, m, res), t, report, extra)


def _check_gradient(g: float, lam_par: float, lam_perp: float) -> None:
    """Both faces' stretches 1 + (1 +- g / 2)(lambda - 1) must stay positive."""
    face = 1 + (1 + abs(g) / 2) * (np.array([lam_par, lam_perp]) - 1)
    if not (np.isfinite(g) and np.all(face > 0)):
        raise ParameterError(
            "actuation_gradient", f"got {g!r}; a face's stretch 1 + (1 + |g|/2)(lambda - 1) must stay > 0"
        )


def _schedule_progress(progress, j: int, n: int):
    """`progress` led by "schedule j+1 of n: " when several load schedules are tried."""
    if progress is None or n == 1:
        return progress
    return lambda msg: progress(f"schedule {j + 1} of {n}: {msg}")


def _chunks(values, n: int):
    """A flat list of numbers as consecutive items of n numbers (several planes, spheres, forces, pins)."""
    return np.asarray(values, float).reshape(-1, n)


def _obstacles(a: Actions) -> list:
    from fabkit.shell import contact as ct

    obstacles = []
    for pl in _chunks(a.plane, 6):
        nrm = pl[3:]
        if not np.linalg.norm(nrm) > 0:
            raise ParameterError("plane", "the normal must be nonzero")
        obstacles.append(ct.Plane(pl[:3].copy(), nrm / np.linalg.norm(nrm)))
    for sp in _chunks(a.sphere, 4):
        obstacles.append(ct.Sphere(sp[:3].copy(), float(sp[3])))
    return obstacles


def _nodal_forces(a: Actions, m, t: float):
    """Gravity on the sheet plus the point forces (each at the node nearest its reference point), or None."""
    from fabkit.shell import contact as ct

    forces = ct.gravity_forces(m.points, m.triangles, t, a.density) if a.density else None
    for fo in _chunks(a.force, 5):
        i = int(np.argmin(np.hypot(*(m.points - fo[:2]).T)))
        forces = np.zeros((len(m.points), 3)) if forces is None else forces
        forces[i] += fo[2:]
    return forces


def _pins(a: Actions, m):
    from fabkit.shell.experiments import region

    pinned = None
    for disc in (region(m.points, xyr, "pin") for xyr in _chunks(a.pin, 3)):
        pinned = disc if pinned is None else pinned | disc
    return pinned


def _external(a: Actions, m, t: float, mu: float, lam_min: float):
    """The solver's External (contact, forces, pins) for the actions a on mesh m."""
    from fabkit.shell import contact as ct

    obstacles = _obstacles(a)
    contact = None
    if a.self_contact or obstacles:
        contact = ct.Contact(
            m.points,
            m.triangles,
            t,
            a.stiffness * mu / t,
            exclusion=a.exclusion * t / lam_min,
            self_contact=a.self_contact,
            obstacles=obstacles,
        )
    return ct.External(len(m.points), contact, _nodal_forces(a, m, t), _pins(a, m))
