"""The slicer's shortcuts change no path: fill lanes halted where their cut ends, x/y component
steps against an (n, 2) RK4 written out here."""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely
from shapely.geometry import box
from toolpath_fields import slice_settings, strip

from fabkit.lce import slicer
from fabkit.lce.slicer import placement, tracing


def _same(a, b) -> bool:
    return len(a.layers) == len(b.layers) and all(
        len(la) == len(lb) and all(np.array_equal(p, q) for p, q in zip(la, lb))
        for la, lb in zip(a.layers, b.layers)
    )


def test_fill_lanes_halted_at_their_cut_give_the_paths_traced_to_the_end(monkeypatch):
    f = strip("S+", 1.5, 3.0)
    cfg = dataclasses.replace(slice_settings(0.25, 2, method="interface"), workers=1)
    traced, points = placement.Canvas.trace, {True: 0, False: 0}

    def fill(self, seeds, halt=None, untraced=None, to_the_end=False):
        # the fill rounds are the only callers that pass `untraced`
        if untraced is None:
            return traced(self, seeds, halt, untraced)
        out = traced(self, seeds, None if to_the_end else halt, untraced)
        points[to_the_end] += sum(map(len, out[0]))
        return out

    monkeypatch.setattr(placement.Canvas, "trace", fill)
    halted = slicer.slice_field(f, cfg)
    monkeypatch.setattr(placement.Canvas, "trace", lambda *a, **k: fill(*a, **k, to_the_end=True))
    assert _same(halted, slicer.slice_field(f, cfg)) and sum(map(len, halted.layers)) > 10
    assert points[False] < 0.8 * points[True]  # the halted lanes traced less


def _rk4_rows(fld, q, t, h):
    """One headless RK4 step on (n, 2) arrays."""

    def aligned(p, ref):
        n = fld.director(p[:, 0], p[:, 1])
        return np.where((n * ref).sum(axis=1)[:, None] < 0, -n, n)

    k1 = aligned(q, t)
    k2 = aligned(q + 0.5 * h * k1, k1)
    k3 = aligned(q + 0.5 * h * k2, k2)
    k4 = aligned(q + h * k3, k3)
    return h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_component_steps_are_the_row_steps():
    f = strip("A-", 2.0, 4.0)
    rng = np.random.default_rng(3)
    q = np.column_stack([rng.uniform(0.1, 3.9, 50), rng.uniform(-1.9, 1.9, 50)])
    t = f.director(q[:, 0], q[:, 1]) * rng.choice([-1.0, 1.0], 50)[:, None]
    dx, dy, _, _ = tracing._rk4(f, q[:, 0], q[:, 1], t[:, 0], t[:, 1], 0.05)
    assert np.array_equal(np.column_stack([dx, dy]), _rk4_rows(f, q, t, 0.05))
    poly = box(0, -2, 4, 2)
    shapely.prepare(poly)
    (p,), (i0,) = tracing.trace(f, poly, np.array([[2.0, -1.0]]), 0.05, 20.0)
    assert i0 > 0 and np.all(np.abs(p[:, 1] + 1.0) < 1e-12)  # A-'s uniform half: a straight line along x
    assert abs(p[0, 0]) < 1e-4 and abs(p[-1, 0] - 4.0) < 1e-4  # ends on the outline (bisection: h / 4096)
