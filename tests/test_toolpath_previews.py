"""The toolpath stage's previews: the defect raster drawn at screen size by block means, the angle
error drawn as runs of one colour bin, the director table evaluated in chunks, and the same files
drawn in worker processes as in one."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from shapely.geometry import box
from toolpath_fields import strip

from fabkit import spec
from fabkit.io import plots_paths as pp
from fabkit.lce.slicer import tracing, workers
from fabkit.runner import run_stage


def test_block_colours_are_the_mean_colour_of_each_block():
    rng = np.random.default_rng(5)
    for ny, nx, b in ((7, 10, 3), (9, 9, 3), (40, 31, 4), (5, 4, 1)):
        cls = rng.integers(0, len(pp.PALETTE), (ny, nx)).astype(np.uint8)
        my, mx = -(-ny // b), -(-nx // b)
        padded = np.zeros((my * b, mx * b), np.uint8)  # past the edge: outside (class 0)
        padded[:ny, :nx] = cls
        ref = pp.PALETTE[padded].reshape(my, b, mx, b, 3).mean(axis=(1, 3))
        assert np.allclose(pp.block_colours(cls, b), ref, atol=1e-12)
    one_gap = np.ones((4, 4), np.uint8)
    one_gap[1, 2] = 3
    tint = pp.block_colours(one_gap, 4)[0, 0]  # a gap of 1/16 of the pixel tints it by 1/16
    assert np.allclose(tint, (15 * np.array(pp.ONE) + np.array(pp.GAP)) / 16)


def test_error_runs_join_a_path_s_segments_of_one_colour_bin():
    p = np.array([[0.0, 0], [1, 0], [2, 0], [3, 0], [4, 0]])
    q = np.array([[0.0, 1], [1, 1], [2, 1]])
    seg = np.concatenate([np.stack([r[:-1], r[1:]], axis=1) for r in (p, q)])
    err = np.array([1.0, 1.1, 5.0, 5.2, 1.0, 1.0])
    lines, mean = pp.error_runs(seg, err)
    assert [len(line) for line in lines] == [3, 3, 3]  # p in two bins, then q: another path
    assert np.array_equal(lines[0], p[:3]) and np.array_equal(lines[1], p[2:]) and np.array_equal(lines[2], q)
    assert np.allclose(mean, [1.05, 5.1, 1.0])
    assert pp.error_runs(np.zeros((0, 2, 2)), np.zeros(0))[0] == []


def test_the_defect_map_shows_the_raster(tmp_path):
    cell = 0.01
    cls = np.ones((400, 1000), np.uint8)  # 10 x 4 mm covered once, the left quarter a gap
    cls[:, :250] = 3
    pp.plot_defects(tmp_path / "d.png", box(0, 0, 10, 4), cls, cell, title="t")
    img = np.asarray(Image.open(tmp_path / "d.png").convert("RGB")).reshape(-1, 3).astype(int)
    share = [np.mean(np.all(np.abs(img - 255 * np.array(c)) <= 2, axis=1)) for c in (pp.GAP, pp.ONE)]
    assert share[1] > 0.1 and 0.25 < share[0] / share[1] < 0.45  # 1 : 3, less the legend's cover


def test_the_director_table_in_chunks_is_the_field_at_its_nodes(monkeypatch):
    f = strip("S+", 2.0, 4.0)
    monkeypatch.setattr(tracing, "TABLE_CHUNK", 1000)
    tab = tracing.DirectorTable(f, 0.025, 0.1)
    ny, nx = tab.n.shape[:2]
    assert ny * nx > 10 * 1000  # many chunks, the last one short
    X, Y = np.meshgrid((tab.j0 + np.arange(nx)) / tab.per_mm, (tab.i0 + np.arange(ny)) / tab.per_mm)
    psi = f.angle(X, Y)
    assert np.array_equal(tab.n[..., 0], np.cos(psi)) and np.array_equal(tab.n[..., 1], np.sin(psi))


@pytest.fixture
def every_job_forks(monkeypatch):
    import threading

    monkeypatch.setattr(workers, "MIN_CELLS", 0.0)
    monkeypatch.setattr(workers, "cores", lambda: 2)
    monkeypatch.setattr(workers, "free_cores", lambda: 2.0)
    # an idle thread an earlier test left (dask's offload thread, after the sweep tests) holds no lock
    monkeypatch.setattr(threading, "active_count", lambda: 1)


def test_previews_drawn_in_worker_processes_are_those_of_one(tmp_path, every_job_forks, monkeypatch):
    r = spec.build(
        {
            "name": "tp",
            "fold": {"lce": {"pattern": "S+", "width": 1.0}, "length": 3.0},
            "print": {"layers": 2, "line_width": 0.2},
            "stages": ["director", "toolpath"],
        }
    )
    started, start = [], workers.Pool._start
    monkeypatch.setattr(workers.Pool, "_start", lambda self, n: started.append(n) or start(self, n))
    out = {}
    for forks in (True, False):
        if not forks:
            monkeypatch.setattr(workers, "_usable", lambda n: False)
        d = tmp_path / str(forks)
        d.mkdir()
        res = run_stage("toolpath", r, d, {"director": run_stage("director", r, d, {})})
        out[forks] = {f: (d / f).read_bytes() for f in res.files if f.endswith(".png")}
    assert started[-1] == 4  # the five previews: one here, four to the workers
    assert sorted(out[True]) == sorted(out[False]) and len(out[True]) == 5
    assert all(out[True][f] == out[False][f] for f in out[True])
