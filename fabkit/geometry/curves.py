"""Plane curves from geodesic curvature and space curves from curvature and torsion.

Both integrators are exact for constant curvature (closed forms) and high order otherwise:
nested Gauss-Legendre quadrature per grid interval for the plane curve (theta' = kappa_g,
r' = (cos theta, sin theta)), and an 8th-order adaptive Runge-Kutta (scipy DOP853) for the
Frenet-Serret frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

_GL_X, _GL_W = np.polynomial.legendre.leggauss(6)
_GL_X = 0.5 * (_GL_X + 1.0)  # nodes on (0, 1)
_GL_W = 0.5 * _GL_W  # weights summing to 1


@dataclass(frozen=True)
class PlaneCurve:
    """Arc-length sampled plane curve. normal_in is the left normal: a piece with kappa_g > 0 lies on
    the side its curvature vector points to, i.e. on the left when theta' = kappa_g > 0."""

    l: np.ndarray
    xy: np.ndarray  # (n, 2)
    theta: np.ndarray  # tangent angle

    @property
    def tangent(self) -> np.ndarray:
        return np.stack([np.cos(self.theta), np.sin(self.theta)], axis=-1)

    @property
    def normal_in(self) -> np.ndarray:
        return np.stack([-np.sin(self.theta), np.cos(self.theta)], axis=-1)


def plane_curve(
    kappa_g: Callable[[np.ndarray], np.ndarray] | float, L: float, n: int = 401, l: np.ndarray | None = None
) -> PlaneCurve:
    """Integrate theta' = kappa_g(l), (x, y)' = (cos theta, sin theta) from the origin along +x.

    kappa_g: float (closed form) or vectorised callable. l: optional sample points (increasing,
    starting at 0); by default n evenly spaced points on [0, L]. Error per interval is O(h^12) for smooth
    kappa_g; put table breakpoints into `l` for piecewise-linear kappa_g.
    """
    l = np.linspace(0.0, L, n) if l is None else np.asarray(l, dtype=float)
    if not callable(kappa_g):
        k = float(kappa_g)
        theta = k * l
        if abs(k) * L < 1e-8:  # series of sin(x)/k, (1-cos x)/k: no 0/0
            x = l - k**2 * l**3 / 6
            y = k * l**2 / 2 - k**3 * l**4 / 24
        else:
            x, y = np.sin(theta) / k, (1 - np.cos(theta)) / k
        return PlaneCurve(l, np.stack([x, y], axis=-1), theta)
    h = np.diff(l)
    a = l[:-1]
    # theta at grid points: Gauss-Legendre on each interval, then cumulative sum
    nodes = a[:, None] + h[:, None] * _GL_X[None, :]  # (m, q)
    dtheta = h * (np.asarray(kappa_g(nodes), float) @ _GL_W)
    theta = np.concatenate([[0.0], np.cumsum(dtheta)])
    # theta at the quadrature nodes: nested quadrature from the interval start
    inner = a[:, None, None] + (h[:, None, None] * _GL_X[None, :, None]) * _GL_X[None, None, :]  # (m, q, q)
    theta_nodes = theta[:-1, None] + h[:, None] * _GL_X[None, :] * (np.asarray(kappa_g(inner), float) @ _GL_W)
    dx = h * (np.cos(theta_nodes) @ _GL_W)
    dy = h * (np.sin(theta_nodes) @ _GL_W)
    xy = np.stack([np.concatenate([[0.0], np.cumsum(dx)]), np.concatenate([[0.0], np.cumsum(dy)])], axis=-1)
    return PlaneCurve(l, xy, theta)


@dataclass(frozen=True)
class SpaceCurve:
    """Arc-length sampled space curve with its Frenet frame (each (n, 3)) and curvature, torsion."""

    l: np.ndarray
    r: np.ndarray
    t: np.ndarray
    n: np.ndarray
    b: np.ndarray
    kappa: np.ndarray
    tau: np.ndarray


def circle(kappa: float, l: np.ndarray) -> SpaceCurve:
    """Planar circle of curvature kappa in the xy-plane, starting at the origin along +x, centre +y/kappa."""
    l = np.asarray(l, float)
    ph = kappa * l
    R = 1.0 / kappa
    r = np.stack([R * np.sin(ph), R * (1 - np.cos(ph)), np.zeros_like(l)], axis=-1)
    t = np.stack([np.cos(ph), np.sin(ph), np.zeros_like(l)], axis=-1)
    n = np.stack([-np.sin(ph), np.cos(ph), np.zeros_like(l)], axis=-1)
    b = np.broadcast_to([0.0, 0.0, 1.0], r.shape).copy()
    return SpaceCurve(l, r, t, n, b, np.full(l.shape, kappa), np.zeros_like(l))


def frenet_curve(kappa, tau, l: np.ndarray, rtol: float = 1e-11) -> SpaceCurve:
    """Integrate the Frenet-Serret equations t' = k n, n' = -k t + tau b, b' = -tau n.

    kappa, tau: floats or vectorised callables of l (kappa > 0). Constant kappa with zero torsion uses
    the closed-form circle. Same starting frame as circle(): t = x, n = y, b = z at the origin.
    """
    l = np.asarray(l, float)
    kf = kappa if callable(kappa) else (lambda s, k=float(kappa): np.full(np.shape(s), k))
    tf = tau if callable(tau) else (lambda s, k=float(tau): np.full(np.shape(s), k))
    if not callable(kappa) and not callable(tau) and float(tau) == 0.0:
        return circle(float(kappa), l)
    from scipy.integrate import solve_ivp

    def rhs(s, y):
        k, tt = float(kf(np.array(s))), float(tf(np.array(s)))
        t, n, b = y[3:6], y[6:9], y[9:12]
        return np.concatenate([t, k * n, -k * t + tt * b, -tt * n])

    y0 = np.array([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1], float)
    sol = solve_ivp(rhs, (l[0], l[-1]), y0, method="DOP853", t_eval=l, rtol=rtol, atol=rtol * 1e-2)
    if not sol.success:
        raise RuntimeError(f"Frenet-Serret integration failed: {sol.message}")
    Y = sol.y.T
    return SpaceCurve(
        l, Y[:, :3], Y[:, 3:6], Y[:, 6:9], Y[:, 9:12], np.asarray(kf(l), float), np.asarray(tf(l), float)
    )


class PointsSpline:
    """A smooth line through ordered 3D points: a quintic spline (interpolating, or smoothing within an rms
    distance) in the chord-length parameter u, re-parametrised by its exact arc length l.

    Curvature and torsion come from the spline's own derivatives in u by the parameter-free formulas
    kappa = |r' x r''| / |r'|^3, tau = (r' x r'') . r''' / |r' x r''|^2, so kappa(l), tau(l) are exactly
    those of the line r(l) (a quintic has continuous third derivatives: tau is continuous). The arc length
    s(u) is Gauss-Legendre quadrature of |r'| between the knots (exact to round-off); u(l) is found by
    Newton's method on dense samples and interpolated by a quintic for any l.
    """

    def __init__(self, points: np.ndarray, smoothing: float = 0.0):
        from scipy.interpolate import BSpline, make_interp_spline, splprep

        p = np.asarray(points, float)
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        if smoothing > 0:
            (t, c, k), _ = splprep(p.T, u=u, k=5, s=len(p) * smoothing**2, quiet=2)
            self._r = BSpline(t, np.asarray(c).T, k)
        else:
            self._r = make_interp_spline(u, p, k=5)
        self.fit_distance = float(np.max(np.linalg.norm(self._r(u) - p, axis=1)))  # mm
        knots = np.unique(self._r.t[(self._r.t >= u[0]) & (self._r.t <= u[-1])])
        self._g = np.linspace(knots[:-1], knots[1:], 5, axis=1)[:, :-1].ravel()
        self._g = np.append(self._g, knots[-1])  # quadrature panels: 4 per knot interval
        seg = self._arc(self._g[:-1], self._g[1:])
        self._s = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(self._s[-1])
        dense = np.linspace(0.0, self.length, 8 * len(p) + 1)
        self._u = make_interp_spline(dense, self._invert(dense), k=5)

    def _arc(self, a, b):
        """Arc length of the spline from u = a to u = b (arrays), 8-point Gauss-Legendre."""
        x, w = np.polynomial.legendre.leggauss(8)
        a, b = np.asarray(a, float), np.asarray(b, float)
        nodes = 0.5 * (a + b)[..., None] + 0.5 * (b - a)[..., None] * x
        speed = np.linalg.norm(self._r(nodes, 1), axis=-1)
        return 0.5 * (b - a) * (speed @ w)

    def _arc_to(self, u):
        j = np.clip(np.searchsorted(self._g, u, side="right") - 1, 0, len(self._g) - 2)
        return self._s[j] + self._arc(self._g[j], u)

    def _invert(self, l):
        """u(l) by Newton's method (s' = |r'|), from the linear interpolant of the panel ends."""
        u = np.interp(l, self._s, self._g)
        for _ in range(20):
            step = (self._arc_to(u) - l) / np.linalg.norm(self._r(u, 1), axis=-1)
            u = np.clip(u - step, self._g[0], self._g[-1])
            if np.max(np.abs(step)) <= 1e-15 * self._g[-1]:
                break
        return u

    def _derivatives(self, l):
        u = self._u(np.clip(np.asarray(l, float), 0.0, self.length))
        return u, self._r(u, 1), self._r(u, 2), self._r(u, 3)

    def kappa(self, l) -> np.ndarray:
        _, d1, d2, _ = self._derivatives(l)
        return np.linalg.norm(np.cross(d1, d2), axis=-1) / np.linalg.norm(d1, axis=-1) ** 3

    def tau(self, l) -> np.ndarray:
        _, d1, d2, d3 = self._derivatives(l)
        c = np.cross(d1, d2)
        return np.einsum("...i,...i->...", c, d3) / np.einsum("...i,...i->...", c, c)

    def curve(self, l: np.ndarray) -> SpaceCurve:
        """Points, Frenet frame, curvature and torsion at arc lengths l."""
        u, d1, d2, d3 = self._derivatives(l)
        c = np.cross(d1, d2)
        cn = np.linalg.norm(c, axis=-1)
        if np.any(cn <= 1e-12 * np.linalg.norm(d1, axis=-1) * np.linalg.norm(d2, axis=-1) + 1e-300):
            raise ValueError(
                "sampled fold line has an inflection (zero curvature): the Frenet frame is undefined there"
            )
        t = d1 / np.linalg.norm(d1, axis=-1, keepdims=True)
        b = c / cn[..., None]
        kappa = cn / np.linalg.norm(d1, axis=-1) ** 3
        tau = np.einsum("...i,...i->...", c, d3) / cn**2
        return SpaceCurve(np.asarray(l, float), self._r(u), t, np.cross(b, t), b, kappa, tau)


def curve_from_points(points: np.ndarray, n: int | None = None) -> SpaceCurve:
    """Frenet frame, curvature and torsion of a sampled space curve at n points evenly spaced in arc
    length (PointsSpline through the points)."""
    sp = PointsSpline(points)
    return sp.curve(np.linspace(0.0, sp.length, n or len(points)))
