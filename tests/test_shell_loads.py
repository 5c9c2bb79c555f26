"""Load ramps on the actuated shell (fabkit.shell.experiments): reaction forces against a closed form,
force and displacement control agreeing, the tensile tests of the four fold classes, and the stage's
outputs (load_curve.csv/png, simulate.load_curve)."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import box

from fabkit.lce.field import DirectorField
from fabkit.shell.experiments import Ramp, run_ramp, summary
from fabkit.shell.predict import predict

LAM = (0.9, 1.2)  # a uniform director along x: the strip stays flat, lambda_par along it


def _flat_strip(L=30.0, W=2.0, h=0.7):
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    return predict(f, *LAM, 0.2, 1.0, mesh_size=h, perturbation=1e-6)


def _clamps(L=30.0, W=2.0):
    # discs centred beyond the ends: they take the end edges (the whole width) and little else
    r = float(np.hypot(20.0, W / 2)) + 1e-6
    return (-20.0, 0.0, r), (L + 20.0, 0.0, r)


def test_tension_of_a_flat_strip_matches_young_modulus_3_mu():
    p = _flat_strip()
    hold, grip = _clamps()
    c = run_ramp(p, *LAM, 1.0, Ramp("grip", 0.05, steps=2, hold=hold, grip=grip))
    assert c.success and len(c.force) == 3
    # small strain: F = Y w e, Y = 3 mu t, w and the length in the actuated metric
    strain = c.displacement[-1] / (LAM[0] * 30.0)
    expected = 3 * 1.0 * 0.2 * (LAM[1] * 2.0) * strain
    assert c.force[-1] == pytest.approx(expected, rel=0.05)
    assert c.force[1] == pytest.approx(0.5 * c.force[-1], rel=0.02)  # linear
    assert np.allclose(c.direction, [1, 0, 0], atol=1e-2)  # the chord of the actuated strip


def test_force_ramp_moves_the_grip_as_the_displacement_ramp_needs():
    p = _flat_strip()
    hold, grip = _clamps()
    c = run_ramp(p, *LAM, 1.0, Ramp("force", 0.01, steps=2, hold=hold, grip=grip))
    assert c.success
    k = c.force[-1] / c.displacement[-1]
    d = run_ramp(p, *LAM, 1.0, Ramp("grip", c.displacement[-1], steps=1, hold=hold, grip=grip))
    # a free grip under a shared force is softer than a clamped one; same order and linear
    assert 0.7 < k / d.stiffness() <= 1.0 + 1e-6
    s = summary(c)
    assert s["peak_force"] == pytest.approx(0.01) and s["move"] == "force"
