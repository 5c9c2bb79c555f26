"""Polyline helpers: resampling, evenly spaced points, length and simplification."""

from __future__ import annotations

import numpy as np


def resample(path, spacing):
    """Polyline with every segment split so that no piece is longer than `spacing`."""
    path = np.asarray(path, float)
    if len(path) < 2:
        return path
    seg = path[1:] - path[:-1]
    n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / spacing).astype(int))
    t = np.concatenate([np.arange(k) / k for k in n]) if len(n) < 64 else _fractions(n)
    start = np.repeat(path[:-1], n, axis=0)
    return np.concatenate([start + np.repeat(seg, n, axis=0) * t[:, None], path[-1:]])


def _fractions(n):
    """[0, 1/n0, ..., (n0-1)/n0, 0, 1/n1, ...] without a Python loop."""
    tot = int(n.sum())
    first = np.repeat(np.cumsum(n) - n, n)
    return (np.arange(tot) - first) / np.repeat(n, n)


def arc_lengths(path):
    """Arc length from the first point at every point of a polyline (n, 2)."""
    path = np.asarray(path)
    seg = path[1:] - path[:-1]
    return np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])


def points_at(path, s, t):
    """Points at arc lengths t along a polyline whose points sit at arc lengths s."""
    return np.column_stack([np.interp(t, s, path[:, 0]), np.interp(t, s, path[:, 1])])


def even_points(path, spacing, phase=0.0):
    """Points every `spacing` of arc length along a polyline, centred (half a spacing of margin),
    moved along it by `phase` spacings (those past the end dropped)."""
    path = np.asarray(path, float)
    s = arc_lengths(path)
    if len(path) < 2 or s[-1] <= 0:
        return path[:1]
    n = max(1, int(s[-1] / spacing))
    t = 0.5 * (s[-1] - (n - 1) * spacing) + spacing * (np.arange(n) + phase)
    t = t[t <= s[-1]] if phase else t
    return points_at(path, s, t)


def path_length(p):
    if len(p) < 2:
        return 0.0
    p = np.asarray(p)
    seg = p[1:] - p[:-1]
    return float(np.sum(np.hypot(seg[:, 0], seg[:, 1])))


def simplify(path, tol):
    """Douglas-Peucker simplification to `tol` (mm); 0 keeps every point."""
    if tol <= 0 or len(path) < 3:
        return np.asarray(path, float)
    import shapely

    return np.asarray(shapely.simplify(shapely.linestrings(path), tol, preserve_topology=False).coords)
