"""Space-curve equilibrium design: flanks whose unloaded equilibrium traces a twisted target line.

kappa_g_i(l) = kappa0 * sum_j c_ij cos(j pi l / L), j < terms (kappa0 the target's mean curvature). The
coefficients minimise the distance of the pieces' equilibrium line from the target (rigidly aligned) by a
Levenberg-Marquardt iteration whose Jacobian is exact to first order and cheap:
  equilibrium  u*(c) minimises the discrete energy the forward solver minimises
               (mechanics.equilibrium.narrow_energy, kappa^2 = bound^2 + u^2, u >= 0) by projected
               Newton steps with its banded Hessian (finite differences of the exact gradient, 5 colours),
               warm-started from the last design;
  sensitivity  du*/dc = -H^-1 dg/dc on the nodes off the bound (implicit function theorem), so one
               equilibrium per iterate and no solve per Jacobian column;
  line         kappa(l), tau(l) -> points by exact per-interval Frenet rotations (constant Darboux vector
               on each interval), all Jacobian columns integrated together, each aligned onto the target.
Admissibility: each flank's rulings (cot beta = (alpha' - tau)/(kappa sin alpha)) must reach its free edge
(geometry.surface.ruling_width_limit). Rows penalising |cot beta| beyond the steepest ruling that reaches
the free edge at the requested width (ruling_reach_limit) join the least squares (admissible_weight), so
the fit trades a little deviation for rulings paper can make; the stage then checks the full width limit
on the fine forward surface and narrows the pieces to it where needed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from fabkit.design.forward import rigid_fit
from fabkit.design.targets import Target
from fabkit.parameters import ParameterError
from fabkit.results import Outcome

COLOURS = 5  # the gradient at node j depends on u at j-2 .. j+2
ADMISSIBLE_WEIGHT = 0.003  # ruling-slant rows against position rows (relative to the length)


@dataclass(kw_only=True)
class EquilibriumDesign(Outcome):
    kappa0: float
    coefficients: np.ndarray  # (2, terms)
    expressions: tuple[str, str]  # kappa_g_i(l) in l and L, as design.yaml writes them
    max_deviation: float  # mm, of the fit's own (coarse) equilibrium line
    width_limits: tuple[float, float]  # mm, narrowest admissible width along each flank (coarse grid)
    evaluations: int  # energy evaluations
    l: np.ndarray  # coarse nodes
    kappa: np.ndarray  # the fit's equilibrium curvature on them (a warm start for finer solves)


def expression(kappa0: float, c) -> str:
    terms = [repr(float(c[0]))] + [f"{float(v)!r} * cos({j} * pi * l / L)" for j, v in enumerate(c) if j]
    return f"{kappa0!r} * ({' + '.join(terms)})"


def frenet_points(kappa: np.ndarray, tau: np.ndarray, h: float) -> np.ndarray:
    """Points (B, n, 3) of lines with curvature and torsion (B, n) at nodes h apart: on each interval the
    frame turns about the mean Darboux vector (tau, 0, kappa) (exact for a helix), the point moving along
    the integral of the turning tangent."""
    k = 0.5 * (kappa[:, 1:] + kappa[:, :-1])
    t = 0.5 * (tau[:, 1:] + tau[:, :-1])
    B, m = k.shape
    A = np.zeros((B, m, 3, 3))
    A[..., 1, 0], A[..., 0, 1], A[..., 2, 1], A[..., 1, 2] = k, -k, t, -t
    th = np.hypot(k, t) * h
    small = th < 1e-4
    ths = np.where(small, 1.0, th)
    s1 = np.where(small, h * (1 - th**2 / 6), h * np.sin(ths) / ths)  # sin(th)/|w|
    c1 = np.where(small, h**2 * (0.5 - th**2 / 24), h**2 * (1 - np.cos(ths)) / ths**2)
    c2 = np.where(small, h**3 * (1 / 6 - th**2 / 120), h**3 * (ths - np.sin(ths)) / ths**3)
    A2 = A @ A
    eye = np.eye(3)
    rot = eye + s1[..., None, None] * A + c1[..., None, None] * A2
    step = (h * eye + c1[..., None, None] * A + c2[..., None, None] * A2)[..., :, 0]  # body frame
    frame = np.broadcast_to(eye, (B, 3, 3)).copy()
    r = np.zeros((B, m + 1, 3))
    for j in range(m):
        r[:, j + 1] = r[:, j] + np.einsum("bik,bk->bi", frame, step[:, j])
        frame = frame @ rot[:, j]
    return r


class _Newton:
    """Projected Newton minimisation of a narrow_energy over u >= umin, counting energy evaluations."""

    evaluations = 0
    steps = 0

    def call(self, E, u):
        self.evaluations += 1
        return E(u)

    def hessian(self, E, u, g):
        n = len(u)
        eps = 1e-7 * max(float(np.max(u)), float(np.mean(E.b)))
        H = np.zeros((n, n))
        for c in range(COLOURS):
            idx = np.arange(c, n, COLOURS)
            du = np.zeros(n)
            du[idx] = eps
            dg = (self.call(E, u + du)[1] - g) / eps
            for j in idx:
                lo, hi = max(j - 2, 0), min(j + 3, n)
                H[lo:hi, j] = dg[lo:hi]
        return 0.5 * (H + H.T)

    def solve(self, E, u0, maxiter: int = 60):
        """Projected Newton on the energy with u >= umin; returns (u, gradient, Hessian, free nodes)."""
        umin = 1e-7 * float(np.mean(E.b))
        u = np.maximum(u0, umin)
        e, g = self.call(E, u)[:2]
        # the gradient's natural size, h D w kappa per node: a warm start is not asked to gain 11 digits
        scale = E.h * E.D * float(np.mean(E.we[0] + E.we[1])) * float(np.mean(E.b))
        for _ in range(maxiter):
            H = self.hessian(E, u, g)
            free = (u > umin * (1 + 1e-9)) | (g < 0)
            step = np.zeros_like(u)
            Hf = H[np.ix_(free, free)]
            lam = 0.0
            for _ in range(30):  # Levenberg shift until the step descends
                try:
                    step[free] = -np.linalg.solve(Hf + lam * np.eye(len(Hf)), g[free])
                except np.linalg.LinAlgError:
                    step[free] = 0.0
                if g @ step < 0:
                    break
                lam = max(10 * lam, 1e-6 * float(np.max(np.abs(np.diag(Hf)))) + 1e-300)
            t, accepted = 1.0, False
            for _ in range(30):
                un = np.maximum(u + t * step, umin)
                en, gn = self.call(E, un)[:2]
                if en <= e + 1e-4 * (g @ (un - u)):
                    accepted = True
                    break
                t *= 0.5
            if not accepted:
                break
            done = np.max(np.abs(un - u)) <= 1e-13 * max(float(np.max(un)), umin)
            u, e, g = un, en, gn
            self.steps += 1
            free = (u > umin * (1 + 1e-9)) | (g < 0)
            if done or np.max(np.abs(g[free]), initial=0.0) <= 1e-10 * scale:
                break
        H = self.hessian(E, u, g)
        return u, g, H, (u > umin * (1 + 1e-9)) | (g < 0)


class _Problem(_Newton):
    """The fit on a coarse uniform grid: kappa_g from coefficients, the equilibrium, its line."""

    def __init__(self, target: Target, widths, hinge, thickness, material, nodes, terms):
        self.L = target.length
        self.l = np.linspace(0.0, self.L, nodes)
        self.h = self.l[1] - self.l[0]
        self.kappa0 = float(np.mean(target.kappa(target.l)))
        self.basis = np.cos(np.outer(self.l, np.arange(terms)) * np.pi / self.L)  # (nodes, terms)
        self.r = np.stack([np.interp(self.l, target.l, target.r[:, j]) for j in range(3)], axis=1)
        self.widths = [float(w) for w in widths]
        self.args = (hinge, thickness, material)
        self.terms = terms
        self.u = None  # warm start

    def kappa_g(self, p):
        c = np.asarray(p).reshape(2, self.terms)
        return self.kappa0 * (self.basis @ c[0]), self.kappa0 * (self.basis @ c[1])

    def energy(self, p):
        from fabkit.mechanics.equilibrium import narrow_energy

        kg1, kg2 = self.kappa_g(p)
        if np.any(np.abs(kg1) * self.widths[0] >= 0.95) or np.any(np.abs(kg2) * self.widths[1] >= 0.95):
            return None  # a piece folding over its own width: outside the design space
        return narrow_energy(self.l, kg1, kg2, *self.widths, *self.args)

    def state(self, p):
        """The equilibrium of coefficients p: (kappa, tau, alpha, the energy, u, Hessian, free) or None."""
        E = self.energy(p)
        if E is None:
            return None
        u0 = self.u if self.u is not None else np.sqrt(np.maximum((1.1 * E.b) ** 2 - E.b**2, 0.0))
        u, g, H, free = self.solve(E, u0)
        _, _, tau, _, alpha, kappa = self.call(E, u)
        return dict(kappa=kappa, tau=tau, alpha=alpha, E=E, u=u, H=H, free=free, p=np.array(p, float))

    def line(self, kappa, tau):
        """Points of lines (B, n) aligned onto the target's grid points."""
        pts = frenet_points(np.atleast_2d(kappa), np.atleast_2d(tau), self.h)
        return np.stack([rigid_fit(x, self.r) for x in pts])

    def rulings(self, p, st):
        """(kappa_g, ruling angle beta) per node of each flank for equilibrium st."""
        from fabkit.geometry import kinematics as kin

        for kg, a in zip(self.kappa_g(p), st["alpha"]):
            da = np.gradient(a, self.l, edge_order=2)
            yield kg, kin.ruling_angle(a, da, st["tau"], st["kappa"])

    def limits(self, p, st):
        """Admissible widths per node of each flank for equilibrium st."""
        from fabkit.geometry.surface import ruling_width_limit

        return [ruling_width_limit(self.l, kg, beta) for kg, beta in self.rulings(p, st)]

    def slant(self, p, st):
        """Per flank and node: how far |cot beta| exceeds the steepest ruling that still reaches the free
        edge at the requested width (geometry.surface.ruling_reach_limit), >= 0."""
        from fabkit.geometry.surface import ruling_reach_limit

        out = []
        for (kg, beta), w in zip(self.rulings(p, st), self.widths):
            need = np.minimum(ruling_reach_limit(np.abs(kg), w), np.radians(80.0))
            out.append(np.maximum(np.abs(1 / np.tan(beta)) - 1 / np.tan(need), 0.0))
        return out

    def residual(self, p, st, weight, pts=None):
        """Position rows of the line of st (its aligned points pts when already integrated), then the
        ruling-slant rows."""
        if pts is None:
            pts = self.line(st["kappa"], st["tau"])[0]
        rows = [((pts - self.r) / self.L).ravel()]
        if weight > 0:
            rows += [weight * np.sqrt(self.h / self.L) * x for x in self.slant(p, st)]
        return np.concatenate(rows)

    def jacobian(self, st, weight, base):
        """Columns d(residual)/dp_k (base: the residual at st): the equilibrium moved along du*/dp_k
        (implicit function theorem), kappa and tau re-evaluated there, the lines integrated together."""
        p, u, free, H = st["p"], st["u"], st["free"], st["H"]
        E = st["E"]
        g0 = self.call(E, u)[1]
        eps = 1e-6
        Hf = H[np.ix_(free, free)]
        ks, ts, sts = [], [], []
        for k in range(len(p)):
            dp = np.zeros_like(p)
            dp[k] = eps
            Ek = self.energy(p + dp)
            dg = (self.call(Ek, u)[1] - g0) / eps
            du = np.zeros_like(u)
            du[free] = -np.linalg.lstsq(Hf, dg[free], rcond=1e-12)[0]
            umin = 1e-7 * float(np.mean(Ek.b))
            _, _, tau, _, alpha, kappa = self.call(Ek, np.maximum(u + eps * du, umin))
            ks.append(kappa)
            ts.append(tau)
            sts.append(dict(kappa=kappa, tau=tau, alpha=alpha))
        pts = self.line(np.array(ks), np.array(ts))
        cols = []
        for k in range(len(p)):
            dp = np.zeros_like(p)
            dp[k] = eps
            cols.append((self.residual(p + dp, sts[k], weight, pts[k]) - base) / eps)
        return np.stack(cols, axis=1)


def equilibrium(kappa_g, widths, L: float, hinge: str, thickness: float, material, nodes: int, kappa0=None):
    """The pieces' equilibrium on `nodes` uniform seam nodes, the energy the forward solver
    (mechanics.equilibrium.inhomogeneous) minimises, found by projected Newton steps from kappa0 (default
    1.1 x the bound): (l, kappa, tau, Newton steps, energy evaluations)."""
    from fabkit.mechanics.equilibrium import narrow_energy

    l = np.linspace(0.0, float(L), int(nodes))
    E = narrow_energy(l, kappa_g[0](l), kappa_g[1](l), *widths, hinge, thickness, material)
    k0 = 1.1 * E.b if kappa0 is None else np.maximum(np.asarray(kappa0, float), E.b)
    solver = _Newton()
    u = solver.solve(E, np.sqrt(np.maximum(k0**2 - E.b**2, 0.0)))[0]
    _, _, tau, _, _, kappa = E(u)
    return l, kappa, tau, solver.steps, solver.evaluations


def _levenberg_marquardt(prob: _Problem, p, weight: float, maxiter: int):
    st = prob.state(p)
    if st is None:
        raise ParameterError("widths", "the starting pieces fold over their own width; use narrower widths")
    prob.u = st["u"]
    r = prob.residual(p, st, weight)
    lam, iterations = 1e-3, 0
    for iterations in range(1, maxiter + 1):
        J = prob.jacobian(st, weight, r)
        A, g = J.T @ J, J.T @ r
        improved = False
        for _ in range(12):
            try:
                step = -np.linalg.solve(A + lam * (np.diag(np.diag(A)) + 1e-12 * np.eye(len(p))), g)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            sn = prob.state(p + step)
            if sn is not None:
                rn = prob.residual(p + step, sn, weight)
                if rn @ rn < r @ r:
                    improved = True
                    break
            lam *= 4
        if not improved:
            break
        gain = 1 - (rn @ rn) / (r @ r)
        p, st, r = p + step, sn, rn
        prob.u = st["u"]
        lam = max(lam / 3, 1e-9)
        if gain < 1e-6:
            break
    return p, st, iterations


def fit(
    target: Target,
    widths,
    fold_angle: float,
    hinge: str,
    thickness: float,
    material,
    terms: int = 5,
    nodes: int = 61,
    max_iterations: int = 40,
    admissible_weight: float = ADMISSIBLE_WEIGHT,
    start=None,
) -> EquilibriumDesign:
    """The cosine-series pieces whose equilibrium line is closest to the target (see the module notes).
    admissible_weight: weight of the rows keeping the rulings steep enough to reach the free edge at the
    requested widths; start: coefficients (2, terms) to start from (default: homogeneous pieces at the
    fold angle, slightly graded)."""
    if not 0.0 < fold_angle < np.pi:
        raise ParameterError("fold_angle", f"got {np.degrees(fold_angle):.6g} deg; allowed 0 < angle < 180")
    t0 = time.perf_counter()
    prob = _Problem(target, widths, hinge, thickness, material, nodes, terms)
    p0 = np.zeros((2, terms))
    p0[0, 0], p0[1, 0] = 1.0, np.cos(fold_angle)
    p0[:, 1] = 0.05  # off the homogeneous (locked) state, whose equilibrium sits on the bound
    if start is not None:
        p0 = np.asarray(start, float).reshape(2, terms)
    p, st, iterations = _levenberg_marquardt(prob, p0.ravel(), admissible_weight, max_iterations)
    c = p.reshape(2, terms)
    pts = prob.line(st["kappa"], st["tau"])[0]
    dev = float(np.max(np.linalg.norm(pts - prob.r, axis=1)))
    lims = prob.limits(p, st)
    return EquilibriumDesign(
        success=bool(dev <= 0.01 * prob.L),
        message=f"Levenberg-Marquardt, {iterations} iterations",
        iterations=iterations,
        seconds=time.perf_counter() - t0,
        kappa0=prob.kappa0,
        coefficients=c,
        expressions=(expression(prob.kappa0, c[0]), expression(prob.kappa0, c[1])),
        max_deviation=dev,
        width_limits=(float(np.min(lims[0])), float(np.min(lims[1]))),
        evaluations=prob.evaluations,
        l=prob.l,
        kappa=st["kappa"],
    )
