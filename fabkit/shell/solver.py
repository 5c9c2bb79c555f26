"""Static equilibrium of the active shell: Newton's method on the total energy, stimulus stepped 0 -> 1.

Per load step s the target stretches are 1 + s (lambda - 1). Each Newton iteration assembles the
element Hessians into a scipy.sparse CSR matrix with a pattern computed once (np.bincount onto the
fixed nonzeros; the elements give halves Y of Y + Y^T, so the matrix is exactly symmetric) and
factorises it by a sparse supernodal Cholesky (CHOLMOD, AMD ordering), whose ordering and symbolic
analysis are kept while the pattern stays (as it does without contact). Why CHOLMOD: on a gripper
matrix (8 271 unknowns) its numeric factorisation takes 0.02 s against 0.06 s for QDLDL's
non-supernodal LDL^T and 0.15 s for SuperLU, and a matrix that is not positive definite stops it at a
non-positive pivot, so definiteness is tested for free.
Far from equilibrium -- in particular near flat, where the compressed sheet sits at a saddle -- the
Hessian is regularised to its convex part (compressive geometric stiffness dropped, Gauss-Newton
bend: positive semi-definite, so every step descends). Below `switch` the exact Hessian is used,
shifted by sigma * I until its Cholesky factorisation exists (positive definite), which gives
quadratic convergence at the end. Backtracking (Armijo) line search on the energy; each trial point
is corrected by up to `corrections` chord steps with the same factors, which pull back the stiff
stretch modes a long step along a curved soft valley (rolling of the fold) excites.
Without contact or loads each load step starts from the secant prediction of the last two steps'
ends where that has the lower energy. Where the time goes (gripper, 5 252 triangles, 59 iterations,
CPU seconds per part): element Hessians ~25 %, energy and gradient evaluations (line search, residual)
~23 %, Cholesky factorisations ~17 % and solves ~6 %, assembly ~12 %, mesh ~11 %.
The start is flat plus a deterministic out-of-plane perturbation (a dome, and a crease along the
interfaces) whose sign -- up or down -- is the caller's choice; the solve is exactly mirror
symmetric in it. No dynamics.

Residual: max nodal force / (mu t h), h the mean reference edge length (dimensionless, like a strain).
Intermediate load steps stop at `step_tol`, the last at `tol`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from fabkit.results import Outcome
from fabkit.shell import energy as en


@dataclass(kw_only=True)
class ShellResult(Outcome):
    """iterations: Newton iterations over all load steps; residual: the last one (see module doc)."""

    residual: float
    energy: float
    X: np.ndarray  # (N, 3) deformed positions, mm
    model: en.Model
    target: en.Target
    steps: list = field(default_factory=list)  # per load step: (s, iterations, residual, energy)


class Assembler:
    """Global sparse Hessian from element blocks with a pattern computed once.

    The pattern is made of full 3 x 3 blocks, one per pair of nodes sharing an element (triangle or
    bending patch), so it is found on the node pairs (9x fewer than the nonzeros): the nonzero of
    dof (a, i), (b, j) sits at 9 off_a + 3 i deg_a + 3 rank_ab + j in the CSR arrays, with deg_a the
    number of partners of node a, off_a their cumulative count before a, rank_ab the place of b among
    a's partners (sorted)."""

    def __init__(self, model: en.Model):
        N = model.n_nodes
        self.n = 3 * N
        tri, patch, nodes = model.tri, model.patch, np.arange(N)
        pa = np.concatenate([np.repeat(tri, 3, axis=1).ravel(), np.repeat(patch, 6, axis=1).ravel(), nodes])
        pb = np.concatenate([np.tile(tri, (1, 3)).ravel(), np.tile(patch, (1, 6)).ravel(), nodes])
        pairs, pinv = np.unique(pa.astype(np.int64) * N + pb, return_inverse=True)
        a, b = pairs // N, pairs % N
        deg = np.bincount(a, minlength=N)
        off = np.concatenate([[0], np.cumsum(deg)[:-1]])
        rank = np.arange(len(pairs)) - off[a]
        ij = np.arange(3)

        def place(p, i, j):  # CSR position of dof entry (a_p, i), (b_p, j)
            return 9 * off[a[p]] + 3 * i * deg[a[p]] + 3 * rank[p] + j

        k9 = pinv[: 9 * len(tri)].reshape(-1, 3, 1, 3, 1)  # (T, k, i, l, j)
        k36 = pinv[9 * len(tri) : -N].reshape(-1, 6, 1, 6, 1)
        kd = pinv[-N:]
        self.inv = np.concatenate(
            [
                place(k9, ij[:, None, None], ij).ravel(),
                place(k36, ij[:, None, None], ij).ravel(),
                place(kd[:, None], ij, ij).ravel(),
            ]
        )
        self.nnz = 9 * len(pairs)
        self.vals = None
        P, I, J = np.arange(len(pairs))[:, None, None], ij[:, None], ij
        at = place(P, I, J).ravel()
        self.indices = np.empty(self.nnz, np.int32)
        self.indices[at] = np.broadcast_to(3 * b[:, None, None] + J, (len(pairs), 3, 3)).ravel()
        self.indptr = np.append(9 * off[:, None] + 3 * ij * deg[:, None], self.nnz).astype(np.int32)
        # the pattern is symmetric: position of the transposed entry of each nonzero
        Pt = np.searchsorted(pairs, b * N + a)[:, None, None]
        self.transposed = np.empty(self.nnz, np.int64)
        self.transposed[at] = place(Pt, J[None], I[None]).ravel()

    def matrix(self, Hs, Hb, shift):
        import scipy.sparse as sp

        if self.vals is None:  # one buffer for the element values, filled again each time
            self.vals = np.empty(len(self.inv))
        vals = np.concatenate([Hs.ravel(), Hb.ravel(), np.full(self.n, shift)], out=self.vals)
        data = np.bincount(self.inv, weights=vals, minlength=self.nnz)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def symmetric(self, Ys, Yb, shift):
        """A + A^T + shift I from element halves (energy.derivatives(halves=True)), A their assembly:
        exactly symmetric, so its CSR arrays are also its CSC arrays."""
        H = self.matrix(Ys, Yb, 0.5 * shift)
        H.data += H.data[self.transposed]
        return H


class _Cholesky:
    """Sparse supernodal Cholesky (CHOLMOD through cvxopt, AMD ordering) of the symmetric Newton
    matrices, the ordering and symbolic analysis kept while the sparsity pattern stays the same. Only
    the lower triangle of the CSR matrix is read: as CSC arrays it is the upper triangle, which CHOLMOD
    takes with uplo="U". A matrix that is not positive definite stops the factorisation at its first
    non-positive pivot, so the test of definiteness costs nothing extra."""

    def __init__(self, n: int):
        self.n, self.symbolic, self.indptr, self.indices = n, None, None, None

    def _pattern(self, H) -> bool:
        """Take H's pattern; True when it is the one already analysed."""
        if (
            self.symbolic is not None
            and np.array_equal(H.indptr, self.indptr)
            and np.array_equal(H.indices, self.indices)
        ):
            return True
        self.indptr, self.indices = H.indptr.copy(), H.indices.copy()
        rows = np.repeat(np.arange(self.n), np.diff(H.indptr))
        self.lower = H.indices <= rows
        self.diag = np.flatnonzero(H.indices[self.lower] == rows[self.lower])
        self.upper_rows, self.upper_cols = H.indices[self.lower], rows[self.lower]
        return False

    def factor(self, H, shift: float):
        """The factorisation of H + shift I (self, to solve with), or None when H + shift I is not
        positive definite."""
        import scipy.sparse as sp
        from cvxopt import cholmod, matrix, spmatrix

        H = H.tocsr()
        H.sort_indices()
        same = self._pattern(H)
        if shift > 0 and len(self.diag) < self.n:  # a zero diagonal entry left out of the pattern
            return self.factor(H + shift * sp.identity(self.n, format="csr"), 0.0)
        data = H.data[self.lower]
        if shift > 0:
            data[self.diag] += shift
        if same:
            self.U.V = matrix(data)
        else:
            rows, cols = (matrix(i.astype(np.int64)) for i in (self.upper_rows, self.upper_cols))
            self.U = spmatrix(matrix(data), rows, cols, (self.n, self.n))
            self.symbolic = cholmod.symbolic(self.U, uplo="U")
        try:
            cholmod.numeric(self.U, self.symbolic)
        except ArithmeticError:  # a non-positive pivot: not positive definite (or singular)
            return None
        return self

    def solve(self, b: np.ndarray) -> np.ndarray:
        from cvxopt import cholmod, matrix

        x = matrix(np.asarray(b, float))
        cholmod.solve(self.symbolic, x)
        return np.array(x).ravel()


def perturbation(points: np.ndarray, amplitude: float, interfaces=()) -> np.ndarray:
    """Out-of-plane start z = A (D (1 - (2 rho / D)^2) + 4 d): a dome of height A D (D the domain
    diagonal, rho the distance to the centroid) plus, when the pattern has interfaces, a crease
    growing with the distance d to the nearest interface, which seeds folding rather than doming."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    D = float(np.hypot(*(hi - lo)))
    rho = np.hypot(*(points - points.mean(axis=0)).T)
    z = D * (1.0 - (2 * rho / D) ** 2)
    if len(interfaces):
        from fabkit.shell.mesh import _seg_dist, _segments

        z = z + 4.0 * _seg_dist(points, _segments(interfaces, False))
    return amplitude * z


def _secant_start(newton, tg, X, prev):
    """Start of a load step: the secant prediction X + (X - prev) from the ends of the last two load
    steps (the first start for the second step), where it has the lower energy under the new target.
    Not with contact or loads: a jump could pass one part of the sheet through another unseen."""
    if prev is None or newton.extra is not None:
        return X
    Y = X + (X - prev)
    return Y if newton.energy(tg, Y) < newton.energy(tg, X) else X


def _stiffen(newton, tg, X, goal, s, last, rounds: int):
    """Continuation on the contact stiffness: while a contact sinks deeper than a quarter of the contact
    distance, stiffen the penalty tenfold and solve again from there."""
    contact = newton.extra.contact if newton.extra is not None else None
    X, it, res, E, failure = last
    for _ in range(rounds if contact is not None else 0):
        if failure or contact.penetration(X) <= 0.25:
            break
        contact.k *= 10.0
        X, it2, res, E, failure = newton.load_step(tg, X, goal, s)
        it += it2
    return X, it, res, E, failure


class _Newton:
    """Newton's method with line search on one mesh; sigma, the shift of the exact Hessian, carries over
    from one iteration and load step to the next."""

    sigma_max = 1e-3

    def __init__(self, model, asm, fscale, *, switch, corrections, max_newton, extra=None):
        self.model, self.asm, self.fscale = model, asm, fscale
        self.switch, self.corrections, self.max_newton = switch, corrections, max_newton
        self.sigma = 0.0
        self.ldl = _Cholesky(asm.n)
        self.extra = extra  # contact and loads (External) or None
        self.on_iteration = None  # called with (iteration, residual) at each Newton iterate
        self.kept = None  # (X, tg, (E, g)) of the last gradient taken, for the next iterate

    def energy(self, tg, X) -> float:
        E = en.energy(self.model, tg, X)
        return E + self.extra.energy(X) if self.extra is not None and np.isfinite(E) else E

    def gradient(self, tg, X):
        """Energy and gradient. The last ones are kept: a line search whose correction was refused ends
        on the point whose gradient it took, the next iterate's."""
        if self.kept is not None and self.kept[0] is X and self.kept[1] is tg:
            return self.kept[2]
        E, g = en.gradient(self.model, tg, X)
        if self.extra is not None and g is not None:
            Ex, gx = self.extra.gradient(X)
            E, g = E + Ex, self.extra.free(g + gx)
        self.kept = (X, tg, (E, g))
        return E, g

    def hessian(self, tg, X, exact: bool, shift_rel: float):
        """Assembled Hessian (shell + contact, pinned dofs replaced by the identity) and its scale."""
        _, _, Ys, Yb = en.derivatives(self.model, tg, X, exact, halves=True, gradient=False)
        scale = 2 * float(np.median(np.abs(np.einsum("tii->ti", Ys))))
        H = self.asm.symmetric(Ys, Yb, shift_rel * scale)
        if self.extra is not None:
            H = self.extra.hessian(X, H, exact, scale)
        return H, scale

    def _exact(self, tg, X, gv):
        """Step from the exact Hessian, shifted until positive definite (at most two shifts, then give
        up: factorisations cost); (None, None, scale) when it stays indefinite. The raised shift is
        kept for the next iterate, whose Hessian is most likely as indefinite."""
        H, scale = self.hessian(tg, X, True, 1e-10)
        for _ in range(2):
            lu = self.ldl.factor(H, self.sigma * scale)
            if lu is not None:
                return -lu.solve(gv), lu, scale
            self.sigma = min(max(100.0 * self.sigma, 1e-6), self.sigma_max)
        return None, None, scale

    def _convex(self, tg, X, gv):
        """Step from the convex (positive semi-definite) Hessian, or steepest descent if singular."""
        H, scale = self.hessian(tg, X, False, 1e-9)
        lu = self.ldl.factor(H, 0.0)
        p = -lu.solve(gv) if lu is not None else -gv / scale
        return p, lu, scale

    def direction(self, tg, X, gv, res):
        """Descent direction and the factorisation it came from (None for steepest descent)."""
        p = None
        if res < self.switch:  # near equilibrium: exact Hessian, shifted until positive definite
            p, lu, scale = self._exact(tg, X, gv)
        if p is None:  # far from equilibrium or strongly non-convex: convex Hessian
            p, lu, scale = self._convex(tg, X, gv)
        if not np.all(np.isfinite(p)) or gv @ p >= 0:
            p, lu = -gv / scale, None
        return p, lu

    def _corrected(self, tg, Y, En, lu):
        """Chord corrections with the same factorisation pull the stiff (stretch) modes back after a
        long step along a curved soft valley; kept while they lower the energy."""
        for _ in range(self.corrections if lu is not None and np.isfinite(En) else 0):
            _, gY = self.gradient(tg, Y)
            if gY is None:
                break
            Yc = Y - lu.solve(gY.ravel()).reshape(-1, 3)
            Ec = self.energy(tg, Yc)
            if not Ec < En:
                break
            Y, En = Yc, Ec
        return Y, En

    def line_search(self, tg, X, E, p, slope, lu):
        """Backtracking (Armijo) line search on a corrected path: (step length, new positions) or None."""
        alpha, P = 1.0, p.reshape(-1, 3)
        while alpha > 1e-10:
            Y = X + alpha * P
            Y, En = self._corrected(tg, Y, self.energy(tg, Y), lu)
            # near convergence the decrease drops below round-off of E: accept a full step
            if En <= E + 1e-4 * alpha * slope or (alpha == 1.0 and abs(En - E) <= 1e-13 * abs(E)):
                return alpha, Y
            alpha *= 0.5
        return None

    def load_step(self, tg, X, goal: float, s: float):
        """Iterate to residual <= goal: (positions, iterations, residual, energy, failure message or "")."""
        it, self.kept = 0, None  # the external terms may have changed since (contact stiffness)
        while True:
            E, g = self.gradient(tg, X)
            res = float(np.max(np.linalg.norm(g, axis=1)) / self.fscale)
            if self.on_iteration is not None:
                self.on_iteration(it, res)
            if res <= goal:
                return X, it, res, E, ""
            if it >= self.max_newton:
                return (
                    X,
                    it,
                    res,
                    E,
                    (
                        f"no convergence in {self.max_newton} Newton iterations at stimulus {s:.3g} "
                        f"(residual {res:.3g})"
                    ),
                )
            gv = g.ravel()
            p, lu = self.direction(tg, X, gv, res)
            found = self.line_search(tg, X, E, p, float(gv @ p), lu)
            if found is None:
                return X, it, res, E, f"line search failed at stimulus {s:.3g} (residual {res:.3g})"
            alpha, X = found
            it += 1
            # trust the exact model more after a full step
            self.sigma = (0.0 if self.sigma <= 1e-9 else 0.1 * self.sigma) if alpha == 1.0 else self.sigma


def unstable_mode(model, tg, X, extra=None, iterations: int = 40):
    """A unit direction (N, 3) of negative curvature of the total energy at the equilibrium X (pinned
    nodes held), or None when the exact Hessian there is positive definite. An equilibrium with such a
    direction is a saddle: a quasi-static path through it has a branch that buckles. The lowest mode comes
    from inverse iteration on H + s I, s doubled from 1e-8 of the Hessian's scale until H + s I is
    positive definite, so s < 2 |lowest eigenvalue| and each iteration at least halves the other modes."""
    newton = _Newton(model, Assembler(model), 1.0, switch=0.0, corrections=0, max_newton=0, extra=extra)
    H, scale = newton.hessian(tg, X, True, 0.0)
    chol = _Cholesky(H.shape[0])
    if chol.factor(H, 0.0) is not None:
        return None
    shift = 1e-8 * scale
    while chol.factor(H, shift) is None:
        shift *= 2.0
        if shift > 1e3 * scale:  # not an equilibrium's Hessian
            return None
    v = np.random.default_rng(0).standard_normal(H.shape[0])
    if extra is not None and extra.pinned is not None:
        v[np.repeat(extra.pinned, 3)] = 0.0
    for _ in range(iterations):
        v = chol.solve(v)
        v /= np.linalg.norm(v)
    return v.reshape(-1, 3) if v @ (H @ v) < 0 else None


def _reporter(progress, step: int, steps: int, t0: float):
    """The Newton iterate callback telling `progress` where load step `step` of `steps` is, or None."""
    if progress is None:
        return None

    def tell(it: int, res: float) -> None:
        progress(
            f"load step {step} of {steps}, Newton iteration {it}, residual {res:.2e}, "
            f"{time.perf_counter() - t0:.1f} s"
        )

    return tell


def solve(
    model: en.Model,
    lam_par: float,
    lam_perp: float,
    thickness: float,
    mu: float,
    *,
    load_steps: int = 3,
    tol: float = 1e-6,
    perturbation_amplitude: float = 1e-2,
    max_newton: int = 200,
    step_tol: float = 1e-1,
    points: np.ndarray | None = None,
    X0: np.ndarray | None = None,
    corrections: int = 2,
    interfaces=(),
    switch: float = 0.1,
    extra=None,
    contact_continuation: int = 3,
    progress=None,
) -> ShellResult:
    """Minimise stretch + bend from the flat (perturbed) sheet, or X0, to the fully actuated state.

    points: reference node positions (N, 2); interfaces: polylines for the crease perturbation;
    progress(msg), when given, is told the load step, Newton iteration, residual and time taken."""
    t0 = time.perf_counter()
    if points is None:
        raise ValueError("points (reference node positions) are required")
    points = np.asarray(points, float)
    e = np.sort(model.tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    h = float(np.mean(np.hypot(*(points[e[:, 0]] - points[e[:, 1]]).T)))
    newton = _Newton(
        model,
        Assembler(model),
        mu * thickness * h,
        switch=switch,
        corrections=corrections,
        max_newton=max_newton,
        extra=extra,
    )
    if X0 is None:
        X = np.column_stack([points, perturbation(points, perturbation_amplitude, interfaces)])
    else:
        X = np.array(X0, float)
    total_it, steps, failure, res, E, tg, prev = 0, [], "", np.inf, np.inf, None, None
    for k in range(1, load_steps + 1):
        s = k / load_steps
        tg = en.target(model, 1 + s * (lam_par - 1), 1 + s * (lam_perp - 1), thickness, mu)
        goal = tol if k == load_steps else max(tol, step_tol)
        newton.on_iteration = _reporter(progress, k, load_steps, t0)
        X, prev = _secant_start(newton, tg, X, prev), X
        X, it, res, E, failure = newton.load_step(tg, X, goal, s)
        last = (X, it, res, E, failure)
        X, it, res, E, failure = _stiffen(newton, tg, X, goal, s, last, contact_continuation)
        total_it += it
        steps.append((s, it, res, E))
        if failure:
            break
    return ShellResult(
        success=not failure,
        message=failure or "converged",
        iterations=total_it,
        seconds=time.perf_counter() - t0,
        residual=res,
        energy=float(E),
        X=X,
        model=model,
        target=tg,
        steps=steps,
    )
