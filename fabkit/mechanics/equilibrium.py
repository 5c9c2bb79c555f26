"""Shape selection: the fold-line curvature (and torsion) an unloaded ICF settles at (SI sec. 3).

Homogeneous folds (constant kappa_g_i): the minimiser is a planar circle (tau = 0, beta = pi/2) and the
total energy per unit length is rho(k) = rho_r(k) + D/2 sum_i (k^2 - kg_i^2) ell_i with
ell_i = -log(1 - kg_i w_i)/kg_i > 0, on k >= bound = max|kg_i|.
  free hinge:  rho' = D k (ell_1 + ell_2) > 0, so k = bound.
  LCE ridge:   rho_r = c k^(-3/2), c = mu t^(5/2) S^2/(4 sqrt 6), S = kg1 + kg2, D = mu t^3/3;
               rho' = 0 gives k^(7/2) = (3/2) c / (D Lambda), Lambda = ell_1 + ell_2, i.e.
               k* = (9/(8 sqrt 6))^(2/7) |S|^(4/7) t^(-1/7) Lambda^(-2/7) = 3^(3/7)/2 ...
               (the paper's bracket log(1 - kg w)/kg is -ell: its sign is wrong). rho is convex in k
               (k^(-3/2) and k^2 are), so the constrained minimiser is max(k*, bound); origami (S = 0)
               has no ridge energy and sits at the bound.
  sprung hinge: rho_r = k_s/2 (phi(k) - gamma)^2 is not convex (phi is not monotone for mixed-sign
               kappa_g), so scan phi = arccos(bound/k) on [0, phi_max] and refine the best bracket;
               phi_max comes from rho(k) >= D/2 (k^2 Lambda - sum kg_i^2 ell_i) <= rho(bound).

Inhomogeneous folds: minimise int rho_r(k) + rho_1 + rho_2 dl over kappa(l) on a uniform seam grid,
with k = sqrt(bound^2 + u^2) (u >= 0 keeps the kinematic bound and makes the flank that attains it
smooth: its kappa_n = u). Flank energy: the narrow Wunderlich form D/2 w (kappa_n^2 + tau_g^2)^2/kappa_n^2
(main eq. 5) with w replaced by ell(kg, w) (exact for homogeneous flanks, same narrow limit). tau enters
only algebraically, so it is minimised pointwise (a monotone cubic with one root between the a_i') and the
envelope theorem gives the gradient in u; L-BFGS-B with the exact gradient of the discrete energy
(trapezoid rule, second-order differences for a'). Symmetric folds give tau = 0 exactly (the cubic is odd).
The full Wunderlich form (energy.flank_wunderlich) is not used here: with free ends its beta' term is a
boundary term that rewards fanning the end rulings (the swept flank area shrinks at first order while the
torsion costs only at second order), so its minimiser is an artefact of the area the rulings cover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fabkit.geometry import kinematics as kin
from fabkit.mechanics import energy as en
from fabkit.mechanics.energy import Material
from fabkit.parameters import ParameterError
from fabkit.results import Outcome

_C_LCE = (9.0 / (8.0 * math.sqrt(6.0))) ** (2.0 / 7.0)  # = 3^(3/7)/2
HINGES = ("free", "sprung", "lce")
_STRAIGHT = "both flanks are straight (kappa_g = 0): a straight crease, no curvature to select"


@dataclass(kw_only=True)
class EquilibriumResult(Outcome):
    """Equilibrium of a fold. Homogeneous: floats (l is None, tau = 0). Inhomogeneous: arrays on l,
    `iterations` of L-BFGS-B."""

    l: Any
    kappa: Any
    tau: Any
    alpha: tuple
    energy_density: Any  # total rho = rho_r + rho_f1 + rho_f2 (N), per node for inhomogeneous folds
    hinge: str
    energy: float = (
        0.0  # total energy (N mm): rho * L for homogeneous folds when L is known, else the integral
    )
    kappa_bound: Any = None
    at_bound: Any = None
    kappa_unconstrained: float | None = None  # homogeneous LCE hinge: the closed form before the bound
    bc: str | None = None  # inhomogeneous: "free" | "fold_angle"

    def summary(self) -> dict:
        """JSON-ready figures for summary.json["equilibrium"] (radians, 1/mm, N)."""
        if self.l is None:
            out = {
                "kappa": float(self.kappa),
                "alpha": [float(self.alpha[0]), float(self.alpha[1])],
                "fold_angle": float(self.alpha[0] - self.alpha[1]),
                "energy_density": float(self.energy_density),
                "hinge": self.hinge,
                "at_bound": bool(self.at_bound),
                "tau": 0.0,
            }
            if self.kappa_unconstrained is not None:
                out["kappa_unconstrained"] = self.kappa_unconstrained
            return out
        k, t = np.asarray(self.kappa), np.asarray(self.tau)
        return {
            "kappa": float(np.mean(k)),
            "kappa_min": float(k.min()),
            "kappa_max": float(k.max()),
            "tau_max_abs": float(np.max(np.abs(t))),
            "alpha": [float(np.mean(self.alpha[0])), float(np.mean(self.alpha[1]))],
            "energy_density": float(self.energy / (self.l[-1] - self.l[0])),
            "energy": float(self.energy),
            "hinge": self.hinge,
            "nodes": int(len(self.l)),
            "bc": self.bc,
            "iterations": self.iterations,
        }


def _check_hinge(hinge: str):
    if hinge not in HINGES:
        raise ParameterError("hinge", f"got {hinge!r}; allowed: {', '.join(HINGES)}")


def total_energy_homogeneous(
    kappa,
    kg1,
    kg2,
    w1,
    w2,
    hinge: str,
    thickness,
    material: Material,
    branch="paper",
    *,
    hinge_angle=None,
    hinge_stiffness=None,
):
    """rho(kappa) = rho_r + rho_f1 + rho_f2 of a homogeneous fold (vectorised in kappa >= bound).
    This is the function every closed form is checked against. hinge: "free" | "sprung" | "lce";
    hinge_angle (rad) and hinge_stiffness (N): the sprung hinge's rest angle and stiffness."""
    _check_hinge(hinge)
    D = en.bending_stiffness(material, thickness, hinge)
    k = np.asarray(kappa, float)
    rho = en.flank_conical(k, kg1, w1, D) + en.flank_conical(k, kg2, w2, D)
    if hinge == "lce":
        rho = rho + en.ridge_lce(k, kg1, kg2, thickness, material.shear_modulus)
    elif hinge == "sprung":
        a1, a2 = kin.alphas(kg1, kg2, k, branch)
        rho = rho + en.ridge_sprung(en.dihedral(a1, a2), hinge_angle, hinge_stiffness)
    return rho


def lce_kappa(kg1, kg2, w1, w2, thickness):
    """Unconstrained LCE equilibrium curvature k* = 3^(3/7)/2 t^(-1/7) |kg1+kg2|^(4/7) (ell_1+ell_2)^(-2/7)
    (vectorised; 0 for origami). Clip with the kinematic bound for the equilibrium."""
    lam = en.ell(kg1, w1) + en.ell(kg2, w2)
    S = np.abs(np.asarray(kg1, float) + np.asarray(kg2, float))
    return _C_LCE * np.asarray(thickness, float) ** (-1.0 / 7.0) * S ** (4.0 / 7.0) * lam ** (-2.0 / 7.0)


def _ell1(k: float, w: float) -> float:
    """Scalar energy.ell (math, no numpy overhead): the hot path of homogeneous()."""
    x = k * w
    if abs(x) < 1e-3:
        return w * (1.0 + x * (1 / 2 + x * (1 / 3 + x * (1 / 4 + x * (1 / 5 + x / 6)))))
    return -math.log1p(-x) / k


def _sprung_kappa(kg1, kg2, bound, D, l1, l2, gamma, ks, sgn):
    """Global minimiser of the sprung-hinge energy on k >= bound: scan phi = arccos(bound/k) on
    [0, phi_max], then golden-section search in the best bracket (pure floats)."""
    lam, c0 = l1 + l2, kg1**2 * l1 + kg2**2 * l2

    def dihedral(k):
        fa = math.acos(max(-1.0, min(1.0, kg1 / k))) - sgn * math.acos(max(-1.0, min(1.0, kg2 / k)))
        return fa + 2 * math.pi if fa < 0 else fa

    e0 = 0.5 * D * (bound * bound * lam - c0) + 0.5 * ks * (dihedral(bound) - gamma) ** 2
    kmax = math.sqrt((2 * e0 / D + c0) / lam)  # beyond it the flank energy alone exceeds rho(bound)
    if kmax <= bound * (1 + 1e-12):
        return bound
    phimax = math.acos(bound / kmax)
    phi = np.linspace(0.0, phimax, 129)
    k = bound / np.cos(phi)
    fa = np.arccos(np.clip(kg1 / k, -1, 1)) - sgn * np.arccos(np.clip(kg2 / k, -1, 1))
    e = 0.5 * D * (k * k * lam - c0) + 0.5 * ks * (np.where(fa < 0, fa + 2 * math.pi, fa) - gamma) ** 2
    i = int(np.argmin(e))
    lo, hi = float(phi[max(i - 1, 0)]), float(phi[min(i + 1, len(phi) - 1)])

    def f(p):
        kk = bound / math.cos(p)
        return 0.5 * D * (kk * kk * lam - c0) + 0.5 * ks * (dihedral(kk) - gamma) ** 2

    r = (math.sqrt(5) - 1) / 2
    a, b = lo + (1 - r) * (hi - lo), lo + r * (hi - lo)
    fa_, fb = f(a), f(b)
    while hi - lo > 1e-12 * phimax:
        if fa_ <= fb:
            hi, b, fb = b, a, fa_
            a = lo + (1 - r) * (hi - lo)
            fa_ = f(a)
        else:
            lo, a, fa_ = a, b, fb
            b = lo + r * (hi - lo)
            fb = f(b)
    best = min((0.5 * (lo + hi), float(phi[i])), key=f)  # the scan point wins at an endpoint minimum
    return bound / math.cos(best)


def _homogeneous_kappa(hinge, kg1, kg2, bound, D, l1, l2, t, sgn, hinge_angle, hinge_stiffness):
    """(|kappa|, kappa_unconstrained or None, message) of the hinge model's minimiser."""
    if hinge == "free":
        return bound, None, "free hinge: least-curved state |kappa| = max|kappa_g|"
    if hinge == "lce":
        kstar = _C_LCE * t ** (-1 / 7) * abs(kg1 + kg2) ** (4 / 7) * (l1 + l2) ** (-2 / 7)
        clipped = " clipped to the kinematic bound" if kstar < bound else ""
        return max(kstar, bound), kstar, "LCE ridge: closed form" + clipped
    k = _sprung_kappa(kg1, kg2, bound, D, l1, l2, float(hinge_angle), float(hinge_stiffness), sgn)
    return k, None, "sprung hinge: global minimum by scan and golden-section refinement"


def _homogeneous_ridge(hinge, k, kg1, kg2, a1, a2, t, mu, hinge_angle, hinge_stiffness) -> float:
    """Ridge energy per unit length at the minimiser."""
    if hinge == "lce":
        return mu * t**2.5 * k**-1.5 * abs(kg1 + kg2) ** 2 / (4.0 * math.sqrt(6.0))
    if hinge == "sprung":
        fa = a1 - a2
        return 0.5 * float(hinge_stiffness) * ((fa + 2 * math.pi if fa < 0 else fa) - float(hinge_angle)) ** 2
    return 0.0


def homogeneous(
    kg1,
    kg2,
    w1,
    w2,
    hinge: str,
    thickness,
    material: Material,
    branch: str = "paper",
    length: float | None = None,
    *,
    hinge_angle: float | None = None,
    hinge_stiffness: float | None = None,
) -> EquilibriumResult:
    """Equilibrium of a homogeneous fold: |kappa|, fold angles and energy density for the hinge model.

    kg_i: seam geodesic curvatures (1/mm), w_i: flank widths (mm), hinge: "free" | "sprung" | "lce"
    (sprung: rest angle hinge_angle in radians, stiffness hinge_stiffness in N), thickness t (mm),
    material: the sheet's elastic constants; length: seam length for the total energy.
    """
    kg1, kg2, w1, w2, t = float(kg1), float(kg2), float(w1), float(w2), float(thickness)
    _check_hinge(hinge)
    for name, kg, w in (("w1", kg1, w1), ("w2", kg2, w2)):
        if not w > 0 or kg * w >= 1.0:
            en.check_width(kg, w, name)  # raises with the full message
    bound = max(abs(kg1), abs(kg2))
    if bound == 0.0:
        raise ParameterError("kg1", _STRAIGHT)
    D = en.bending_stiffness(material, t, hinge)
    l1, l2 = _ell1(kg1, w1), _ell1(kg2, w2)
    sgn = 1.0 if kin.classify(kg1, kg2) == "origami" else -1.0
    sgn = sgn if branch == "paper" else -sgn
    spring = (hinge_angle, hinge_stiffness)
    k, kstar, msg = _homogeneous_kappa(hinge, kg1, kg2, bound, D, l1, l2, t, sgn, *spring)
    a1 = math.acos(max(-1.0, min(1.0, kg1 / k)))
    a2 = sgn * math.acos(max(-1.0, min(1.0, kg2 / k)))
    ridge = _homogeneous_ridge(hinge, k, kg1, kg2, a1, a2, t, float(material.shear_modulus), *spring)
    rho = 0.5 * D * ((k * k - kg1 * kg1) * l1 + (k * k - kg2 * kg2) * l2) + ridge
    return EquilibriumResult(
        success=True,
        message=msg,
        l=None,
        kappa=float(k),
        tau=0.0,
        alpha=(a1, a2),
        energy_density=rho,
        hinge=hinge,
        energy=rho * float(length) if length else 0.0,
        kappa_bound=bound,
        at_bound=bool(k <= bound * (1 + 1e-12)),
        kappa_unconstrained=kstar,
    )


# ----------------------------------------------------------------------------------------------
# Inhomogeneous folds
# ----------------------------------------------------------------------------------------------
def _diff(x, h):
    """Second-order first derivative on a uniform grid (central inside, one-sided at the ends)."""
    d = np.empty_like(x)
    d[1:-1] = (x[2:] - x[:-2]) / (2 * h)
    d[0] = (-3 * x[0] + 4 * x[1] - x[2]) / (2 * h)
    d[-1] = (3 * x[-1] - 4 * x[-2] + x[-3]) / (2 * h)
    return d


def _diff_t(y, h):
    """Transpose of _diff (for gradients)."""
    z = np.zeros_like(y)
    c = y / (2 * h)
    z[2:] += c[1:-1]
    z[:-2] -= c[1:-1]
    z[:3] += c[0] * np.array([-3.0, 4.0, -1.0])
    z[-3:] += c[-1] * np.array([1.0, -4.0, 3.0])
    return z


def _tau_pointwise(A, p, w):
    """Minimise sum_i w_i (A_i + (tau - p_i)^2)^2 / A_i over tau at every node (narrow form).

    The derivative is a monotone cubic, sum_i c_i (A_i e_i + e_i^3) with e_i = tau - p_i, c_i = w_i/A_i.
    With tau = p_0 + x, d = p_1 - p_0, r = c_1/(c_0 + c_1), s = 1 - r, x = t + r d reduces it to
    t^3 + P t + Q = 0 with P = s A_0 + r A_1 + 3 r s d^2 >= 0 and Q = r s d (d^2 (2r - 1) + A_0 - A_1)
    (expanded by hand so that nothing cancels); its one real root is the stable hyperbolic form
    t = -2 sqrt(P/3) sinh(asinh(3Q/(2P) sqrt(3/P))/3), polished by one Newton step."""
    c0, c1 = w[0] / A[0], w[1] / A[1]
    r = c1 / (c0 + c1)
    s = c0 / (c0 + c1)
    d = p[1] - p[0]
    P = s * A[0] + r * A[1] + 3 * r * s * d * d
    Q = r * s * d * (d * d * (2 * r - 1) + A[0] - A[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(P > 0, 1.5 * Q / P * np.sqrt(3 / np.where(P > 0, P, 1.0)), 0.0)
        t = np.where(P > 0, -2 * np.sqrt(P / 3) * np.sinh(np.arcsinh(z) / 3), -np.cbrt(Q))
    tau = p[0] + (t + r * d)
    e0, e1 = tau - p[0], tau - p[1]
    g = c0 * (A[0] + e0**2) * e0 + c1 * (A[1] + e1**2) * e1
    dg = c0 * (A[0] + 3 * e0**2) + c1 * (A[1] + 3 * e1**2)
    return tau - g / dg


def _seam_values(kg, l) -> np.ndarray:
    """kappa_g (a float or a vectorised callable of l) at the seam nodes l."""
    if callable(kg):
        return np.asarray(kg(l), float) * np.ones(len(l))
    return np.full(len(l), float(kg))


class _NarrowEnergy:
    """The discrete narrow-Wunderlich energy of an inhomogeneous fold as a function of u (kappa^2 =
    bound^2 + u^2) on a uniform seam grid, with its exact gradient."""

    def __init__(self, l, kg, w, hinge, thickness, material, branch, hinge_angle, hinge_stiffness):
        n = len(l)
        self.n, self.h, self.kg, self.hinge = n, l[1] - l[0], kg, hinge
        self.gamma, self.ks = hinge_angle, hinge_stiffness
        self.b = np.maximum(np.abs(kg[0]), np.abs(kg[1]))
        self.D = en.bending_stiffness(material, thickness, hinge)
        # effective widths (exact conical factor, -> w when narrow)
        self.we = [en.ell(kg[i], w[i]) for i in range(2)]
        self.sgn = np.array([1.0, kin.branch_sign(kg[0], kg[1], branch)])
        S = kg[0] + kg[1]
        mu = float(material.shear_modulus)
        self.c_lce = mu * float(thickness) ** 2.5 * S**2 / (4 * math.sqrt(6)) if hinge == "lce" else None
        self.q = np.full(n, self.h)
        self.q[[0, -1]] = self.h / 2  # trapezoid weights
        b = self.b
        # kappa^2 - kg_i^2 at u = 0 (>= 0 exactly)
        self.A0 = [(b - np.abs(kg[i])) * (b + np.abs(kg[i])) for i in range(2)]

    def geometry(self, u):
        kg, sgn, b = self.kg, self.sgn, self.b
        A = [self.A0[i] + u * u for i in range(2)]
        y = [np.sqrt(a) for a in A]
        k2 = b * b + u * u
        alpha = [sgn[i] * np.arctan2(y[i], kg[i]) for i in range(2)]
        dalpha_du = [sgn[i] * kg[i] / k2 * (u / y[i]) for i in range(2)]  # |u / y| <= 1: no singularity
        return A, y, np.sqrt(k2), alpha, dalpha_du

    def ridge(self, kappa, alpha, dalpha_du, u):
        """Ridge energy per node and its derivative in u."""
        if self.hinge == "lce":
            c = self.c_lce
            return c * kappa**-1.5, -1.5 * c * kappa**-2.5 * u / kappa
        if self.hinge == "sprung":
            ks = self.ks
            phi = en.dihedral(alpha[0], alpha[1]) - self.gamma
            return 0.5 * ks * phi**2, ks * phi * (dalpha_du[0] - dalpha_du[1])
        return np.zeros(self.n), np.zeros(self.n)

    def __call__(self, u):
        """(energy, gradient in u, tau, rho per node, alpha, kappa)."""
        h, q, D = self.h, self.q, self.D
        A, y, kappa, alpha, dadu = self.geometry(u)
        p = [_diff(alpha[i], h) for i in range(2)]
        tau = _tau_pointwise(A, p, self.we)
        rr, drr = self.ridge(kappa, alpha, dadu, u)
        rho, ubar = rr.copy(), q * drr
        for i in range(2):
            we, tg = self.we[i], tau - p[i]
            rho += 0.5 * D * we * (A[i] + 2 * tg**2 + tg**4 / A[i])
            dF_dA = 0.5 * D * we * (1 - tg**4 / A[i] ** 2)
            dF_dtg = 0.5 * D * we * (4 * tg + 4 * tg**3 / A[i])
            # tau_g = tau - a'; tau by the envelope theorem
            ubar += q * dF_dA * 2 * u - _diff_t(q * dF_dtg, h) * dadu[i]
        return float(q @ rho), ubar, tau, rho, alpha, kappa


def narrow_energy(l, kg1, kg2, w1, w2, hinge, thickness, material, branch: str = "paper") -> _NarrowEnergy:
    """The discrete energy `inhomogeneous` minimises (free or lce hinge), for codes that solve or
    differentiate the equilibrium themselves: kg_i are kappa_g_i at the uniform nodes l; calling it with u
    (kappa^2 = bound^2 + u^2, .b the bound) gives (energy, gradient in u, tau, rho, alpha, kappa)."""
    l, kg1, kg2 = (np.asarray(x, float) for x in (l, kg1, kg2))
    w = [float(w1), float(w2)]
    return _NarrowEnergy(l, [kg1, kg2], w, hinge, thickness, material, branch, None, None)


def _start_kappa(kg, w, b, us, hinge, thickness, material, branch, spring, kappa0):
    """Initial kappa: the given kappa0 (kept above the bound), else the local homogeneous equilibrium."""
    n = len(b)
    if kappa0 is not None:
        return np.maximum(np.broadcast_to(np.asarray(kappa0, float), (n,)), b)
    if hinge == "lce":
        return np.maximum(lce_kappa(kg[0], kg[1], w[0], w[1], thickness), b)
    if hinge == "sprung":
        angle, stiffness = spring
        spring_kw = dict(hinge_angle=angle, hinge_stiffness=stiffness)
        args = (w[0], w[1], hinge, thickness, material, branch)
        return np.array(
            [homogeneous(kg[0][j], kg[1][j], *args, **spring_kw).kappa if b[j] > 0 else us for j in range(n)]
        )
    return b * (1 + 1e-3)


def _pin_ends(u0, lo, hi, kg, b, umin, end_angles, branch):
    """bc fold_angle: fix u at both ends to the curvature of the given fold angle."""
    if end_angles is None or len(end_angles) != 2:
        raise ParameterError(
            "end_angles", f"got {end_angles!r}; bc fold_angle needs two angles (l = 0, l = L)"
        )
    for j, ang in zip((0, len(b) - 1), end_angles):
        try:
            kj = kin.kappa_for_fold_angle(kg[0][j], kg[1][j], float(ang), branch)
        except ValueError as exc:
            raise ParameterError("end_angles", str(exc)) from None
        u0[j] = lo[j] = hi[j] = max(math.sqrt(max(kj**2 - b[j] ** 2, 0.0)), umin)


def _seam_inputs(kg1, kg2, w1, w2, L, n):
    """Seam nodes, kappa_g of both flanks on them and the widths, checked."""
    l = np.linspace(0.0, float(L), n)
    kg = [_seam_values(kg1, l), _seam_values(kg2, l)]
    w = [float(w1), float(w2)]
    en.check_width(kg[0], w[0], "w1")
    en.check_width(kg[1], w[1], "w2")
    if np.all(np.maximum(np.abs(kg[0]), np.abs(kg[1])) == 0):
        raise ParameterError("kg1", _STRAIGHT)
    return l, kg, w


def inhomogeneous(
    kg1,
    kg2,
    w1,
    w2,
    L,
    hinge: str,
    thickness,
    material: Material,
    n: int = 201,
    bc: str = "free",
    end_angles=None,
    branch: str = "paper",
    tol: float = 1e-15,
    maxiter: int = 20000,
    kappa0=None,
    *,
    hinge_angle: float | None = None,
    hinge_stiffness: float | None = None,
) -> EquilibriumResult:
    """Equilibrium kappa(l), tau(l) of a fold whose flanks have seam curvatures kappa_g_i(l).

    kg_i: kappa_g of flank i (float or vectorised callable of l, 1/mm); w_i: widths (mm); L seam length
    (mm); hinge, hinge_angle, hinge_stiffness, thickness, material: as for `homogeneous`; n seam nodes.
    bc: 'free' (natural ends) or 'fold_angle' with end_angles = (angle at l=0, angle at l=L), radians,
    fold angle a1 - a2 as in fabkit.geometry.kinematics. kappa0: optional start (n values), by default the
    local homogeneous equilibrium.
    Energy: the narrow Wunderlich form (main eq. 5) with the conical width factor ell(kg_i, w_i) in place
    of w_i, so that it is exact for homogeneous flanks and has the paper's narrow limit.
    """
    from scipy.optimize import minimize

    _check_hinge(hinge)
    if bc not in ("free", "fold_angle"):
        raise ParameterError("bc", f"got {bc!r}; allowed: free, fold_angle")
    l, kg, w = _seam_inputs(kg1, kg2, w1, w2, L, int(n))
    energy = _NarrowEnergy(l, kg, w, hinge, thickness, material, branch, hinge_angle, hinge_stiffness)
    b = energy.b
    us = float(np.mean(b))
    Es = energy.D * float(np.mean(energy.we[0] + energy.we[1])) * us**2 * float(L)
    umin = 1e-7 * us
    spring = (hinge_angle, hinge_stiffness)
    k0 = _start_kappa(kg, w, b, us, hinge, thickness, material, branch, spring, kappa0)
    u0 = np.maximum(np.sqrt(np.maximum(k0**2 - b**2, 0.0)), umin)
    lo, hi = np.full(len(l), umin), np.full(len(l), np.inf)
    if bc == "fold_angle":
        _pin_ends(u0, lo, hi, kg, b, umin, end_angles, branch)
    bounds = list(zip(lo / us, hi / us))
    opts = {"maxiter": maxiter, "maxfun": 4 * maxiter, "ftol": tol, "gtol": 1e-12, "maxcor": 10}

    def scaled(x):
        e, g, *_ = energy(x * us)
        return e / Es, g * us / Es

    res = minimize(scaled, u0 / us, jac=True, method="L-BFGS-B", bounds=bounds, options=opts)
    u = np.clip(res.x * us, lo, hi)
    E, _, tau, rho, alpha, kappa = energy(u)
    return EquilibriumResult(
        success=bool(res.success),
        message=str(res.message),
        iterations=int(res.nit),
        l=l,
        kappa=kappa,
        tau=tau,
        alpha=(alpha[0], alpha[1]),
        energy_density=rho,
        hinge=hinge,
        energy=E,
        kappa_bound=b,
        at_bound=u <= umin * (1 + 1e-9),
        bc=bc,
    )
