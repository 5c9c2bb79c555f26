"""design from sampled points: the target is the quintic spline through the points by exact arc length;
an isometric design reproduces that spline to 1e-6 of its length, and its curvature and torsion are the
spline's own."""

import json

import numpy as np
import pytest
from cli_helpers import write

from fabkit import api
from fabkit.geometry import curves

POINTS = """name: dpts
design:
  target:
    points: pts.csv
  fold_angle_deg: 90
  widths: [5, 5]
  SMOOTHING
  plot: false
stages: [design]
"""


def _helix_points(n=300, noise=0.0):
    t = np.linspace(0, 1.6 * np.pi, n)
    r = np.stack([20 * np.cos(t), 20 * np.sin(t), 8 * t + 0.2 * t**2], 1)
    return r + noise * np.random.default_rng(1).standard_normal(r.shape)


def _design(tmp_path, points, smoothing="smoothing: 0"):
    np.savetxt(tmp_path / "pts.csv", points, delimiter=",", header="x,y,z", comments="")
    api.run(write(tmp_path, POINTS.replace("SMOOTHING", smoothing), "dpts.yaml"), out=tmp_path / "out")
    return json.loads((tmp_path / "out" / "dpts" / "summary.json").read_text())["design"]


def test_points_design_reproduces_the_spline(tmp_path):
    d = _design(tmp_path, _helix_points())
    assert d["max_deviation_relative"] <= 1e-6
    assert d["points_fit_distance"] <= 1e-9
    assert d["deviation_from"] == "quintic spline through the points"


def test_smoothed_points_stay_within_the_requested_distance(tmp_path):
    d = _design(tmp_path, _helix_points(noise=0.01), "smoothing: 0.02")  # noise rms 0.017 mm
    assert 0.0 < d["points_fit_distance"] <= 0.1
    assert d["max_deviation_relative"] <= 1e-6


def test_spline_arc_length_curvature_and_torsion_of_a_sampled_helix():
    R, c = 20.0, 5.0
    t = np.linspace(0, 3 * np.pi, 200)
    sp = curves.PointsSpline(np.stack([R * np.cos(t), R * np.sin(t), c * t], 1))
    assert sp.length == pytest.approx(3 * np.pi * np.hypot(R, c), rel=1e-9)
    inner = np.linspace(0.1, 0.9, 50) * sp.length
    assert np.allclose(sp.kappa(inner), R / (R**2 + c**2), rtol=1e-7)
    assert np.allclose(sp.tau(inner), c / (R**2 + c**2), rtol=1e-6)
    pc = sp.curve(np.linspace(0, sp.length, 101))
    step = np.linalg.norm(np.diff(pc.r, axis=0), axis=1)  # chords of equal arcs are equal on a helix
    assert np.ptp(step) <= 1e-8 * step.mean()
