"""Quasi-static load ramps on an actuated shell: tensile tests, holding tests, force ramps.

A ramp starts from an actuated equilibrium (a `predict` result), clamps the `hold` nodes where they are
and then, step by step, either moves the `grip` nodes (a clamp: their positions are prescribed, so the
grip also holds their rotation), moves an obstacle (a sphere pulled out of a gripper), or raises a
force spread over the grip nodes; after each increment the sheet is brought back to equilibrium at full
actuation by the same Newton solver. Displacement control follows a curve through its peak (a force-
controlled ramp jumps at a limit point), so tensile and holding tests move things and read forces.

A moved sphere can grip by friction (`friction` > 0): lagged smoothed Coulomb (contact.Friction), the
normal forces and tangent planes taken from the equilibrium before each increment, the slip measured from
there; friction saturates over a slip of `SLIP` times the thickness.

A grip or force ramp follows the stable branch: an equilibrium that is a saddle (the Hessian with the
clamps held has a negative eigenvalue, `solver.unstable_mode`) is left along its unstable mode, pushed
`KICK` thicknesses, and solved again; such a state is marked `buckled`. (Not a sphere ramp: its lagged
friction is not the Hessian of one potential.)

Forces: the reaction on clamped nodes is the gradient of the total energy there (N, energies in mJ with
positions in mm); the force to hold a moved sphere is minus the gradient of its contact penalty summed
over the sheet. Both are reported along the ramp's direction, positive when the sheet resists.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fabkit.parameters import ParameterError
from fabkit.results import Outcome
from fabkit.shell import contact as ct
from fabkit.shell import energy as en
from fabkit.shell import solver

MOVES = ("grip", "sphere", "force")
SLIP = 0.05  # slip (in sheet thicknesses) over which the smoothed friction force rises to mu * normal force
LAGS = 2  # re-solves of a friction increment with the normal forces updated at its last solution
KICK = 1.0  # the push off a saddle along its unstable mode, in sheet thicknesses (largest node move)


@dataclass(frozen=True)
class Ramp:
    """move 'grip': the grip nodes travel `distance` mm along `direction`; 'sphere': the first sphere
    obstacle does; 'force': a total force rising to `distance` N along `direction` is shared by the grip
    nodes. hold, grip: (x, y, r) discs on the reference sheet. direction: unit vector, or empty for the
    default: grip away from hold (the chord of the actuated sheet), or sphere away from hold."""

    move: str
    distance: float
    steps: int = 10
    hold: tuple = ()
    grip: tuple = ()
    direction: tuple = ()
    tol: float = 1e-6
    max_newton: int = 200
    bisections: int = 2  # halvings of a step whose solve fails
    friction: float = 0.0  # Coulomb coefficient between the sheet and a moved sphere (0 = frictionless)
    stop_below: float = 0.0  # end once the force has fallen below this fraction of an earlier peak (0: never)


@dataclass(kw_only=True)
class LoadCurve(Outcome):
    """Per ramp state (the actuated start first): the travel along the direction (mm; for a force ramp,
    the grip's mean displacement), the force along it (N), whether that state converged and the number
    of contacts, and whether the ramp reached it by leaving a saddle (buckled). A level with no
    equilibrium ends the ramp as a last row with force nan. X: the last equilibrium; direction: the unit
    ramp direction; states: positions of every equilibrium (if kept)."""

    move: str
    displacement: np.ndarray
    force: np.ndarray
    converged: np.ndarray
    contacts: np.ndarray
    buckled: np.ndarray
    direction: np.ndarray
    X: np.ndarray
    states: list = field(default_factory=list)  # positions of every state (kept when asked)

    @property
    def peak(self) -> int:
        """Index of the largest force among the equilibria."""
        return int(np.argmax(np.where(self.converged, self.force, -np.inf)))

    def stiffness(self) -> float:
        """Initial slope dF/du (N/mm), from the first ramp step."""
        du = self.displacement[1] - self.displacement[0] if len(self.force) > 1 else 0.0
        return float((self.force[1] - self.force[0]) / du) if du else float("nan")


def region(points, disc, name: str) -> np.ndarray:
    """Nodes within r of (x, y) on the reference sheet, as a mask; at least one."""
    x, y, r = (float(v) for v in disc)
    mask = np.hypot(points[:, 0] - x, points[:, 1] - y) <= r
    if not np.any(mask):
        raise ParameterError(name, f"no node within {r:g} mm of ({x:g}, {y:g})")
    return mask


def _unit(v, name: str) -> np.ndarray:
    v = np.asarray(v, float)
    n = float(np.linalg.norm(v))
    if not n > 0:
        raise ParameterError(name, "the direction must be nonzero (give one, or a hold region apart from it)")
    return v / n


class _Setup:
    """The fixed parts of a ramp: masks, direction, the sphere moved, the External of the solves."""

    def __init__(self, pred, ramp: Ramp, extra):
        pts, X = pred.mesh.points, pred.result.X
        if ramp.move not in MOVES:
            raise ParameterError("move", f"got {ramp.move!r}; allowed: {', '.join(MOVES)}")
        n = len(pts)
        self.hold = region(pts, ramp.hold, "hold") if ramp.hold else np.zeros(n, bool)
        self.grip = region(pts, ramp.grip, "grip") if ramp.grip else np.zeros(n, bool)
        if ramp.move != "sphere" and not np.any(self.grip):
            raise ParameterError("grip", f"move {ramp.move!r} needs a grip region")
        if np.any(self.hold & self.grip):
            raise ParameterError("grip", "the grip and hold regions overlap")
        contact = extra.contact if extra is not None else None
        spheres = [o for o in (contact.obstacles if contact else ()) if isinstance(o, ct.Sphere)]
        if ramp.move == "sphere" and not spheres:
            raise ParameterError("move", "move 'sphere' needs a sphere obstacle")
        if ramp.friction and ramp.move != "sphere":
            raise ParameterError("friction", "friction acts between the sheet and a moved sphere only")
        self.sphere = spheres[0] if ramp.move == "sphere" else None
        self.direction = self._direction(ramp, X)
        pinned = self.hold | (self.grip if ramp.move == "grip" else False)
        if extra is not None and extra.pinned is not None:
            pinned = pinned | extra.pinned
        base = None if extra is None else extra.forces
        self.base_forces = np.zeros((n, 3)) if base is None else np.array(base, float)
        self.extra = ct.External(n, contact, self.base_forces.copy(), pinned)
        self.grip_start = X[self.grip].copy()
        self.sphere_start = None if self.sphere is None else np.array(self.sphere.centre, float)
        self.slip = SLIP * float(pred.thickness)

    def _direction(self, ramp: Ramp, X) -> np.ndarray:
        if ramp.direction:
            return _unit(ramp.direction, "direction")
        if not np.any(self.hold):
            raise ParameterError("direction", "give a direction or a hold region")
        start = X[self.hold].mean(axis=0)
        end = self.sphere.centre if self.sphere is not None else X[self.grip].mean(axis=0)
        return _unit(end - start, "direction")


def _solve(pred, lam, mu, X0, extra, ramp: Ramp):
    m = pred.mesh
    return solver.solve(
        pred.result.model,
        lam[0],
        lam[1],
        pred.thickness,
        mu,
        load_steps=1,
        tol=ramp.tol,
        max_newton=ramp.max_newton,
        points=m.points,
        X0=X0,
        extra=extra,
    )


def _reaction(pred, setup: _Setup, X) -> float:
    """Force along the ramp direction that holds the moved item where it is (N)."""
    if setup.sphere is not None:
        contact = setup.extra.contact
        g = contact.obstacle_terms(X, setup.sphere)[2].sum(axis=0)
        if contact.friction is not None:  # the tangential forces the sheet puts on the sphere
            g = g + contact.friction.terms(X)[2].sum(axis=0)
        return float(-g @ setup.direction)
    _, gs = en.gradient(pred.result.model, pred.result.target, X)
    _, gx = setup.extra.gradient(X)
    return float((gs + gx)[setup.grip].sum(axis=0) @ setup.direction)


def _apply(setup: _Setup, ramp: Ramp, X, level: float):
    """Positions with the moved item at ramp level `level` (mm or N), from the state X."""
    X = X.copy()
    if ramp.move == "grip":
        X[setup.grip] = setup.grip_start + level * setup.direction
    elif ramp.move == "sphere":
        setup.sphere.centre = setup.sphere_start + level * setup.direction
    else:
        share = level / int(setup.grip.sum())
        setup.extra.forces = setup.base_forces + np.outer(setup.grip, share * setup.direction)
    return X


def _contacts(setup: _Setup, X) -> int:
    """Nodes touching the moved sphere; else self-contact pairs plus nodes touching an obstacle."""
    c = setup.extra.contact
    if c is None:
        return 0
    if setup.sphere is not None:
        return int(len(c.obstacle_terms(X, setup.sphere)[0]))
    rep = c.report(X)
    return int(len(rep.pairs) + np.count_nonzero(np.linalg.norm(rep.forces, axis=1)))


def _advance(pred, lam, mu, setup, ramp, X, lo: float, hi: float, depth: int):
    """Equilibrium at level hi from the equilibrium X at level lo, halving the step when a solve fails:
    (positions, converged)."""
    if ramp.friction:  # lagged at the equilibrium X, with the sphere where it was there
        contact = setup.extra.contact
        setup.sphere.centre = setup.sphere_start + lo * setup.direction
        contact.friction = ct.lag_friction(contact, X, setup.sphere, ramp.friction, setup.slip)
    r = _solve(pred, lam, mu, _apply(setup, ramp, X, hi), setup.extra, ramp)
    for _ in range(LAGS if ramp.friction else 0):
        if not r.success:
            break
        _relag(setup.extra.contact, r.X)
        r = _solve(pred, lam, mu, r.X, setup.extra, ramp)
    if r.success or depth >= ramp.bisections:
        return r.X, r.success
    mid = 0.5 * (lo + hi)
    Xm, ok = _advance(pred, lam, mu, setup, ramp, X, lo, mid, depth + 1)
    if not ok:
        return Xm, False
    return _advance(pred, lam, mu, setup, ramp, Xm, mid, hi, depth + 1)


def _stable(pred, lam, mu, setup: _Setup, ramp: Ramp, X):
    """X, or when X is a saddle the equilibrium reached from X pushed along its unstable mode if that has
    the lower energy: (positions, whether it left a saddle)."""
    if ramp.move == "sphere":
        return X, False
    model, tg = pred.result.model, pred.result.target
    mode = solver.unstable_mode(model, tg, X, setup.extra)
    if mode is None:
        return X, False
    push = KICK * float(pred.thickness) / float(np.max(np.linalg.norm(mode, axis=1)))
    r = _solve(pred, lam, mu, X + push * mode, setup.extra, ramp)
    if r.success and r.energy < en.energy(model, tg, X) + setup.extra.energy(X):
        return r.X, True
    return X, False


def _relag(contact, X) -> None:
    """The lagged friction's normal forces updated at X (same nodes, tangent planes and slip origins):
    a node that has left the sphere no longer rubs on it."""
    fr = contact.friction
    nodes, _, g, _ = contact.obstacle_terms(X, fr.sphere)
    lam = np.zeros(len(X))
    lam[nodes] = np.linalg.norm(g, axis=1)
    fr.lam = lam[fr.nodes]


def run_ramp(
    pred, lam_par: float, lam_perp: float, mu: float, ramp: Ramp, extra=None, *, keep=False, progress=None
):
    """Ramp from the actuated prediction `pred` (mesh, result); extra: the prediction's External (contact,
    loads) or None; a moved sphere is extra's own obstacle and is left where the ramp ends. Stops early
    when a moved sphere has escaped (no contact and no force after a peak) or, with `stop_below`, once the
    force has fallen below that fraction of its peak. keep: also return every
    state's positions; progress(msg), when given, is told each state."""
    import time

    t0 = time.perf_counter()
    if not ramp.steps >= 1:
        raise ParameterError("steps", f"got {ramp.steps!r}; must be >= 1")
    setup = _Setup(pred, ramp, extra)
    X = pred.result.X.copy()
    lam = (lam_par, lam_perp)
    levels = np.linspace(0.0, ramp.distance, ramp.steps + 1)
    X, kicked = _stable(pred, lam, mu, setup, ramp, X)
    rows = [(0.0, _reaction(pred, setup, X), True, _contacts(setup, X), kicked)]
    states = [X.copy()] if keep else []
    ok, ended = True, "converged"
    for lo, hi in zip(levels[:-1], levels[1:]):
        Xn, ok = _advance(pred, lam, mu, setup, ramp, X, lo, hi, 0)
        if not ok:
            # no equilibrium: the level is recorded with no force (an unconverged iterate's reaction
            # means nothing) and the ramp ends at the last equilibrium
            rows.append((_travel(setup, ramp, Xn, hi), np.nan, False, _contacts(setup, Xn), False))
            break
        X, kicked = _stable(pred, lam, mu, setup, ramp, Xn)
        rows.append((_travel(setup, ramp, X, hi), _reaction(pred, setup, X), ok, _contacts(setup, X), kicked))
        if progress is not None:
            progress(f"state {len(rows) - 1} of {ramp.steps}: level {hi:.4g}, force {rows[-1][1]:.4g} N")
        if keep:
            states.append(X.copy())
        if _escaped(setup, rows):
            break
        if _past_peak(rows, ramp.stop_below):
            ended = f"converged; ended past the peak (force below {ramp.stop_below:g} of it)"
            break
    if setup.extra.contact is not None:
        setup.extra.contact.friction = None
    u, f, conv, nc, kicked = (np.array(c) for c in zip(*rows))
    if ramp.move == "force":
        f = np.where(conv, levels[: len(u)], np.nan)
    return LoadCurve(
        success=bool(ok),
        message=ended if ok else f"no equilibrium at ramp level {levels[len(u) - 1]:.4g}",
        iterations=len(u) - 1,
        seconds=time.perf_counter() - t0,
        move=ramp.move,
        displacement=u,
        force=f,
        converged=conv.astype(bool),
        contacts=nc.astype(int),
        buckled=kicked.astype(bool),
        direction=setup.direction,
        X=X,
        states=states,
    )


def _travel(setup: _Setup, ramp: Ramp, X, level: float) -> float:
    """How far the moved item has gone along the direction: its level, or the grip's mean displacement
    under a force ramp."""
    if ramp.move != "force":
        return float(level)
    return float((X[setup.grip] - setup.grip_start).mean(axis=0) @ setup.direction)


def _escaped(setup: _Setup, rows) -> bool:
    """A moved sphere has left the sheet: it touched earlier and now neither touches nor is held."""
    if setup.sphere is None or len(rows) < 2:
        return False
    peak = max(abs(r[1]) for r in rows)
    return rows[-1][3] == 0 and peak > 0 and abs(rows[-1][1]) <= 1e-9 * max(peak, 1e-300)


def _past_peak(rows, fraction: float) -> bool:
    """The force has fallen below `fraction` of an earlier positive peak: under a dead load that large the
    hold has already failed, so the rest of a displacement-controlled ramp only follows the release."""
    forces = [r[1] for r in rows]
    peak = int(np.argmax(forces))
    after = peak < len(forces) - 1
    return fraction > 0 and forces[peak] > 0 and after and forces[-1] < fraction * forces[peak]


def wrap_angle(X, sphere, direction, reach: float) -> float:
    """How far round a sphere the sheet reaches, as seen from the pull: the largest angle (deg) between
    -direction and (x - centre) over the nodes within `reach` of the sphere's surface. Frictionless
    contact pushes along the surface normal, so the sheet can hold the sphere against a pull along
    `direction` only with contacts past 90 deg (beyond the equator facing the pull); nan if no node is
    that near."""
    r = X - np.asarray(sphere.centre, float)
    d = np.linalg.norm(r, axis=1)
    near = d <= sphere.radius + reach
    if not np.any(near):
        return float("nan")
    cos = -(r[near] @ np.asarray(direction, float)) / np.maximum(d[near], 1e-300)
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max())


def pressing_force(contact, X, sphere) -> float:
    """Sum of the magnitudes of the contact forces between the sheet and `sphere` (one of contact's
    obstacles) at X (N): the normal load a Coulomb friction of coefficient mu would turn into at most
    mu times as much tangential hold."""
    g = contact.obstacle_terms(X, sphere)[2]
    return float(np.linalg.norm(g, axis=1).sum())


def summary(curve: LoadCurve) -> dict:
    """The figures of a load curve: peak force and where, initial stiffness, the end, where it first
    left a saddle (buckled_at, None if it never did)."""
    i = curve.peak
    last = int(np.flatnonzero(curve.converged)[-1])
    drop = float(curve.force[last]) < 0.9 * float(curve.force[i]) and i < last
    return {
        "move": curve.move,
        "states": int(len(curve.force)),
        "success": bool(curve.success),
        "message": curve.message,
        "peak_force": float(curve.force[i]),
        "peak_displacement": float(curve.displacement[i]),
        "stiffness": curve.stiffness(),
        "final_force": float(curve.force[last]),
        "final_displacement": float(curve.displacement[last]),
        "force_drops_after_peak": bool(drop),
        "buckled_at": float(curve.displacement[curve.buckled][0]) if np.any(curve.buckled) else None,
        "seconds": round(curve.seconds, 3),
    }


# ----------------------------------------------------------------------------- tensile test of a fold strip
def _line_nodes(pred) -> np.ndarray:
    """Nodes of the first interface (the fold line) in order along it."""
    chain = np.asarray(pred.mesh.interfaces[0])
    pts = pred.mesh.points[chain]
    return (
        chain[np.argsort(pts[:, 0])]
        if np.ptp(pts[:, 0]) >= np.ptp(pts[:, 1])
        else chain[np.argsort(pts[:, 1])]
    )


def line_figures(X, line) -> tuple[float, float, float, float]:
    """(length, end-to-end chord, out-of-plane deviation: rms distance to the best-fit plane, curvature of
    the best-fit circle) of the fold line at positions X."""
    from fabkit.shell.measure import fit_circle

    P = X[line]
    length = float(np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1)))
    chord = float(np.linalg.norm(P[-1] - P[0]))
    _, radius, _, dev = fit_circle(P)
    return length, chord, dev, 1.0 / radius if radius > 0 else float("inf")


def tensile(pred, lam_par, lam_perp, mu, *, tether: float = 1.0, overshoot: float = 0.05, steps: int = 10):
    """Pull a fold strip end to end, as the paper's tensile tests on paper folds did: discs of radius
    `tether` at the two ends of the fold line (reference) are held and moved apart along their chord
    until the fold line is straight plus `overshoot` of its length. Returns the load curve and per state
    the fold line's (length, chord, out-of-plane deviation, curvature)."""
    line = _line_nodes(pred)
    a, b = pred.mesh.points[line[0]], pred.mesh.points[line[-1]]
    length, chord, _, _ = line_figures(pred.result.X, line)
    travel = length - chord + overshoot * length
    ramp = Ramp("grip", travel, steps, hold=(a[0], a[1], tether), grip=(b[0], b[1], tether))
    curve = run_ramp(pred, lam_par, lam_perp, mu, ramp, pred.external, keep=True)
    return curve, np.array([line_figures(X, line) for X in curve.states])


def _crossing(x, y, level: float) -> float:
    """y where x first reaches `level` (x moving up through it or down through it), interpolated; nan if
    it never does."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    side = np.sign(x - level)
    j = np.flatnonzero(side != side[0])
    if side[0] == 0:
        return float(y[0])
    if not len(j):
        return float("nan")
    i = j[0]
    w = (level - x[i - 1]) / (x[i] - x[i - 1])
    return float(y[i - 1] + w * (y[i] - y[i - 1]))


def tensile_figures(curve: LoadCurve, line: np.ndarray, bound: float, buckle: float = 0.02) -> dict:
    """Figures of a tensile test (line from `tensile`; bound: the kinematic bound max |kappa_g| of the
    fold): initial stiffness (N/mm); the lock, where the fold line's curvature reaches the bound (an
    isometry can unbend no further: travel and force there, and the stiffness from there to the end);
    the force at the end; the buckling load: the force at the first state the ramp reached by leaving a
    saddle or whose fold line leaves its plane by more than `buckle` of its length (rms) beyond where it
    started, None if none does."""
    u, f = curve.displacement[curve.converged], curve.force[curve.converged]  # the states of `line`
    kb = line[:, 3] / bound
    lock_u = _crossing(kb, u, 1.0) if kb[0] > 1.0 else 0.0
    lock_f = _crossing(kb, f, 1.0) if kb[0] > 1.0 else 0.0
    after = np.isfinite(lock_u) and u[-1] > lock_u
    dev = (line[:, 2] - line[0, 2]) / line[:, 0]
    out = np.flatnonzero((dev > buckle) | curve.buckled[curve.converged])
    return {
        "stiffness": curve.stiffness(),
        "kappa_over_bound": float(kb[0]),
        "lock_travel": lock_u,
        "lock_force": lock_f,
        "locked_stiffness": float((f[-1] - lock_f) / (u[-1] - lock_u)) if after else float("nan"),
        "end_force": float(f[-1]),
        "end_travel": float(u[-1]),
        "end_straightness": float(line[-1, 1] / line[-1, 0]),
        "max_out_of_plane": float(dev.max()),
        "buckling_load": float(f[out[0]]) if len(out) else None,
    }
