"""LCE design: the printed strip width W of an S+/S-/A+/A- fold whose equilibrium curvature is a target.

Forward (lce.director.flank_closed_form, mechanics.equilibrium.homogeneous): the actuated flanks have
kappa_g_i = a_i / W and widths b_i W, so ell_i = c_i W, and the homogeneous equilibrium is
kappa(W) = max(k*(W), bound(W)) with k* = A W^(-6/7) (LCE ridge closed form) and bound = B / W. Both
decrease strictly, so each target kappa > 0 has exactly one width: W0 = max((A/kappa)^(7/6), B/kappa) from
the two power laws, refined by a bracketed root find (Brent) on the forward law itself to round-off.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from fabkit.mechanics.energy import Material
from fabkit.parameters import ParameterError
from fabkit.results import Outcome

PATTERNS = ("S+", "S-", "A+", "A-")


@dataclass(kw_only=True)
class LCEWidth(Outcome):
    pattern: str
    width: float  # printed strip width W of each flank, mm
    kappa: float  # forward equilibrium curvature at W, 1/mm
    target: float
    relative_error: float
    kappa_g: tuple[float, float]
    actuated_widths: tuple[float, float]
    alpha: tuple[float, float]
    at_bound: bool


def _equilibrium(pattern, W, lambdas, thickness, material, hinge):
    from fabkit.lce.director import STRIP_FLANKS, flank_closed_form
    from fabkit.mechanics.equilibrium import homogeneous

    (k1, t1), (k2, t2) = STRIP_FLANKS[pattern]
    c1 = flank_closed_form(k1, W, *lambdas, t1)
    c2 = flank_closed_form(k2, W, *lambdas, t2)
    return homogeneous(float(c1[0]), float(c2[0]), float(c1[2]), float(c2[2]), hinge, thickness, material), (
        (float(c1[0]), float(c2[0])),
        (float(c1[2]), float(c2[2])),
    )


def strip_width(
    pattern: str,
    kappa: float,
    thickness: float,
    lambdas: tuple[float, float],
    material: Material,
    hinge: str = "lce",
) -> LCEWidth:
    """The width W whose equilibrium fold-line curvature is `kappa` (1/mm) at this thickness and stimulus."""
    from scipy.optimize import brentq

    t0 = time.perf_counter()
    if pattern not in PATTERNS:
        raise ParameterError("pattern", f"got {pattern!r}; a width design needs one of {', '.join(PATTERNS)}")
    if hinge not in ("lce", "free"):
        raise ParameterError("hinge", f"got {hinge!r}; an LCE width design uses the lce or free hinge")
    eq1, _ = _equilibrium(pattern, 1.0, lambdas, thickness, material, hinge)
    A = eq1.kappa_unconstrained or 0.0
    W0 = max((A / kappa) ** (7.0 / 6.0), eq1.kappa_bound / kappa)
    calls = [0]

    def residual(logw):
        calls[0] += 1
        eq, _ = _equilibrium(pattern, math.exp(logw), lambdas, thickness, material, hinge)
        return math.log(eq.kappa / kappa)

    lo, hi = math.log(W0) - 0.1, math.log(W0) + 0.1
    logw = brentq(residual, lo, hi, xtol=1e-15, rtol=4 * 2.3e-16, maxiter=200)
    W = math.exp(logw)
    eq, (kg, widths) = _equilibrium(pattern, W, lambdas, thickness, material, hinge)
    return LCEWidth(
        success=True,
        message="closed-form power laws refined by Brent's method on the forward equilibrium",
        iterations=calls[0],
        seconds=time.perf_counter() - t0,
        pattern=pattern,
        width=W,
        kappa=float(eq.kappa),
        target=float(kappa),
        relative_error=abs(eq.kappa / kappa - 1.0),
        kappa_g=kg,
        actuated_widths=widths,
        alpha=tuple(eq.alpha),
        at_bound=bool(eq.at_bound),
    )


def choose_pattern(
    kappa: float,
    fold_angle: float,
    thickness: float,
    lambdas: tuple[float, float],
    material: Material,
    hinge: str = "lce",
) -> tuple[LCEWidth, list[LCEWidth]]:
    """For a target pair (fold-line curvature, fold angle a1 - a2 in (-pi, pi], negative: folding the other
    way): each class's exact width for kappa
    (strip_width) and the fold angle it then folds to; the class whose angle is closest is chosen (the
    width fixes kappa exactly, so the angle is what the class can offer, reported with its error)."""
    designs = [strip_width(p, kappa, thickness, lambdas, material, hinge) for p in PATTERNS]
    best = min(designs, key=lambda d: abs(wrapped(d.alpha[0] - d.alpha[1] - fold_angle)))
    return best, designs


def wrapped(angle: float) -> float:
    """An angle in (-pi, pi]: the minus classes fold to a1 - a2 past pi, i.e. the other way."""
    return float(math.pi - (math.pi - angle) % (2 * math.pi))
