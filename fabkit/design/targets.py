"""Target fold lines: arc-length samples l, points r(l), curvature kappa(l) > 0 and torsion tau(l).

Closed forms for the helix and the arc; plane curves from theta' = kappa by Gauss-Legendre quadrature,
space curves by Frenet-Serret integration, sampled points through a quintic spline by arc length
(geometry.curves.PointsSpline).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from fabkit.geometry.curves import PointsSpline, frenet_curve, plane_curve
from fabkit.parameters import ParameterError


@dataclass(frozen=True)
class Target:
    kind: str  # helix | arc | planar | curve | points
    l: np.ndarray  # (n,) arc length, 0 .. length
    r: np.ndarray  # (n, 3) points in the target's own frame, mm
    kappa: Callable[[np.ndarray], np.ndarray]  # vectorised, 1/mm
    tau: Callable[[np.ndarray], np.ndarray]
    constant: bool  # kappa and tau constant along the line
    fit_distance: float = 0.0  # points: largest distance of the spline from the given points, mm

    @property
    def length(self) -> float:
        return float(self.l[-1])

    @property
    def planar(self) -> bool:
        return bool(np.all(self.tau(self.l) == 0.0))


def _const(v: float):
    return lambda s, v=float(v): np.full(np.shape(s), v)


def helix(radius: float, pitch: float, length: float, n: int) -> Target:
    """Circular helix about z: r = (R cos t, R sin t, c t), c = pitch / (2 pi), arc length
    l = t sqrt(R^2 + c^2)."""
    R, c = float(radius), float(pitch) / (2 * np.pi)
    s = np.hypot(R, c)
    l = np.linspace(0.0, float(length), n)
    t = l / s
    r = np.stack([R * np.cos(t), R * np.sin(t), c * t], axis=-1)
    kind = "helix" if c != 0 else "arc"
    return Target(kind, l, r, _const(R / s**2), _const(c / s**2), True)


def arc(radius: float, length: float, n: int) -> Target:
    return helix(radius, 0.0, length, n)


def intrinsic(kappa: Callable, tau: Callable | None, length: float, n: int, kind: str) -> Target:
    """A line from its curvature (> 0 everywhere) and torsion (None: a plane curve)."""
    l = np.linspace(0.0, float(length), n)
    fine = np.linspace(0.0, float(length), max(4 * n, 2001))
    k = np.asarray(kappa(fine), float)
    if not np.all(np.isfinite(k)) or np.any(k <= 0):
        j = int(np.argmax(~np.isfinite(k) | (k <= 0)))
        raise ParameterError(
            "kappa", f"is {k[j]:.6g} /mm at l = {fine[j]:.6g} mm; a fold line needs kappa > 0 everywhere"
        )
    if tau is None:
        pc = plane_curve(kappa, float(length), l=l)
        r = np.concatenate([pc.xy, np.zeros((n, 1))], axis=1)
        return Target(kind, l, r, kappa, _const(0.0), False)
    t = np.asarray(tau(fine), float)
    if not np.all(np.isfinite(t)):
        raise ParameterError("tau", "is not finite everywhere on the line")
    sc = frenet_curve(kappa, tau, l)
    return Target(kind, l, sc.r, kappa, tau, False)


def from_points(points: np.ndarray, n: int, smoothing: float = 0.0) -> Target:
    """The line through ordered 3D points: geometry.curves.PointsSpline (a quintic spline by exact arc
    length; through every point, or within an rms distance `smoothing` of them). The target *is* that
    spline: its points, kappa(l) and tau(l) are the spline's own, so a design's deviation is measured from
    it; Target.fit_distance says how far the spline passes from the given points."""
    p = np.asarray(points, float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 6:
        raise ParameterError("points", f"got an array of shape {p.shape}; expected at least 6 rows x, y, z")
    if np.any(np.linalg.norm(np.diff(p, axis=0), axis=1) == 0):
        raise ParameterError("points", "two consecutive points coincide")
    try:
        sp = PointsSpline(p, smoothing)
        sc = sp.curve(np.linspace(0.0, sp.length, n))
    except ValueError as exc:
        raise ParameterError("points", str(exc)) from None
    return Target("points", sc.l, sc.r, sp.kappa, sp.tau, False, sp.fit_distance)
