"""The slicer's independent slices in worker processes: the same paths as in one process, and a clean
fall-back to one process when the pool cannot be used."""

from __future__ import annotations

import dataclasses
import pickle
import threading

import numpy as np
import pytest
from toolpath_fields import slice_settings, strip

from fabkit.lce import slicer
from fabkit.lce.slicer import workers
from fabkit.parameters import ParameterError


def _cfg(workers_: int, **kw):
    return dataclasses.replace(slice_settings(0.25, 4, **kw), workers=workers_)


def _same(a, b) -> bool:
    return len(a.layers) == len(b.layers) and all(
        len(la) == len(lb) and all(np.array_equal(p, q) for p, q in zip(la, lb))
        for la, lb in zip(a.layers, b.layers)
    )


@pytest.fixture
def every_job_forks(monkeypatch):
    monkeypatch.setattr(workers, "MIN_CELLS", 0.0)
    monkeypatch.setattr(workers, "cores", lambda: 2)
    monkeypatch.setattr(workers, "free_cores", lambda: 2.0)


def test_worker_processes_give_the_paths_of_one_process(every_job_forks, monkeypatch):
    f = strip("A-", 1.5, 3.0)  # method auto: three candidates, then three staggered layers
    here = slicer.slice_field(f, _cfg(1))
    told, started, start = [], [], workers.Pool._start
    monkeypatch.setattr(workers.Pool, "_start", lambda self, n: started.append(n) or start(self, n))
    there = slicer.slice_field(f, _cfg(3), progress=told.append)
    # the candidates' first and second layers (six jobs: five to the workers), the tighter variant's
    # two layers, then the last two staggered layers: one of each pair here, one in a worker
    assert started == [5, 1, 1]
    assert _same(here, there) and here.iterations == there.iterations
    assert here.settings.method == there.settings.method
    assert len(told) == 4 and told[-1].startswith("layer 4 of 4")


def _unpicklable(fld, k):
    return lambda: k  # a result no pipe can carry


def _fails(fld, k):
    raise ParameterError("line_width", f"job {k}")


def _field_name(fld, k):
    return (fld.fold_class, k)


def test_the_pool_hands_the_field_over_by_fork_and_falls_back_here(every_job_forks):
    f = strip("S+", 1.0, 2.0)
    with pytest.raises(Exception):
        pickle.dumps(f.angle)  # a closure: only fork can hand it over
    with workers.Pool(f, 3) as pool:
        assert pool.map(_field_name, [(1,), (2,), (3,)]) == [("S+", 1), ("S+", 2), ("S+", 3)]
        out = pool.map(_unpicklable, [(1,), (2,), (3,)])
        assert [g() for g in out] == [1, 2, 3] and pool.workers == 1  # ran here, and stays here
    for k in (1, 2):  # a job's own error, here or in a worker (then from the run here)
        with workers.Pool(f, 3) as pool, pytest.raises(ParameterError, match=f"job {k}"):
            pool.map(_fails, [(k,), (k,)])


def test_one_core_a_busy_machine_a_small_shape_or_one_process_runs_here(monkeypatch):
    f = strip("S+", 1.0, 2.0)
    started = []
    monkeypatch.setattr(workers.Pool, "_start", lambda self, n: started.append(n))
    monkeypatch.setattr(workers, "cores", lambda: 1)
    assert workers.Pool(f, 2).map(_field_name, [(1,), (2,)]) == [("S+", 1), ("S+", 2)]
    monkeypatch.setattr(workers, "cores", lambda: 2)
    monkeypatch.setattr(workers, "free_cores", lambda: 1.0)  # a busy machine
    assert workers.Pool(f, 3).map(_field_name, [(1,), (2,)]) == [("S+", 1), ("S+", 2)]
    monkeypatch.setattr(workers, "free_cores", lambda: 2.0)
    assert not workers.worth_forking(f, 0.25) and workers.worth_forking(strip("S+"), 0.2)
    assert workers.Pool(f, 1).map(_field_name, [(1,), (2,)]) == [("S+", 1), ("S+", 2)]
    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:  # another thread running: a fork would copy it half-way, so the jobs run here
        assert workers.Pool(f, 3).map(_field_name, [(1,), (2,)]) == [("S+", 1), ("S+", 2)]
    finally:
        release.set()
        other.join()
    assert started == []


def test_free_cores_counts_the_processes_running_now_not_the_load_average(monkeypatch):
    import io
    import os

    monkeypatch.setattr(workers, "cores", lambda: 4)
    monkeypatch.setattr(os, "getloadavg", lambda: (3.9, 3.0, 2.0))  # lags: the work has ended
    monkeypatch.setattr(workers, "open", lambda *a, **k: io.StringIO("3.90 3.00 2.00 1/130 4242\n"), raising=False)
    assert workers.free_cores() == 4  # only this process runs
    monkeypatch.setattr(workers, "open", lambda *a, **k: io.StringIO("0.10 0.10 0.10 3/130 4242\n"), raising=False)
    assert workers.free_cores() == 2  # two others run now

    def unreadable(*a, **k):
        raise OSError("no /proc here")

    monkeypatch.setattr(workers, "open", unreadable, raising=False)
    assert workers.free_cores() == pytest.approx(4 - 2.9)  # the load average, this process not counted
