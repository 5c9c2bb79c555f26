"""Independent slices (method candidates, staggered layers) and the toolpath stage's previews in
forked worker processes.

The field is handed to the workers by fork (its angle is often a closure, which cannot be pickled);
only the job arguments and results travel through pipes. Anything that keeps the pool from working
or from paying (no fork, one core, no idle core, already inside a worker process, other threads
running, a worker that dies, a result that does not pickle, an error in a job) falls back to
running the jobs in this process, so the results never depend on the path taken. Ctrl-C and
SIGTERM reach the parent, which stops the workers before it unwinds (the workers ignore Ctrl-C and
die on SIGTERM; the slices write no files, the previews only into the run's staging folder, which
goes with the run)."""

from __future__ import annotations

import multiprocessing
import os
import signal

from numba import njit

MIN_CELLS = 1000  # a domain of fewer line-width squares slices too fast to be worth a fork
MIN_FREE = 1.5  # idle cores (this process's own included) needed to fork workers

_FIELD = None  # the field of the running pool, inherited by its workers at fork


def cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def free_cores() -> float:
    """Cores not taken by other processes: those running now (/proc/loadavg's count of runnable
    threads, this one not counted), or where that is not to be had, the 1-minute load average (which
    lags: for a minute it still counts work that has ended, this process's own earlier stages too)."""
    try:
        with open("/proc/loadavg") as f:
            running = int(f.read().split()[3].split("/")[0])
        return cores() - max(running - 1, 0)
    except (OSError, ValueError, IndexError):
        pass
    try:
        busy = os.getloadavg()[0]
    except OSError:
        return 0.0
    return cores() - max(busy - 1.0, 0.0)


def _usable(workers: int) -> bool:
    """Whether worker processes can be forked here (`workers`: processes in all, this one too) and
    would have a core to run on: on a busy machine they only share this process's slice of it (and
    cost more CPU time, measured +5 to +25 %)."""
    import threading

    return (
        workers > 1
        and cores() > 1
        and free_cores() >= MIN_FREE
        and multiprocessing.parent_process() is None  # a worker of another pool: no second level
        and threading.active_count() == 1  # a fork copies no other thread (nor the locks they hold)
        and "fork" in multiprocessing.get_all_start_methods()
    )


@njit(cache=True)
def _trivial_kernel(x):
    return x + 1


def _load_before_fork() -> None:
    """Load here what every job would otherwise load again in each worker on its first use: numba's
    compiler, imported at the first call of a compiled function (about 0.5 s), and scipy's spatial and
    ndimage modules (the slicer imports them where it uses them)."""
    import scipy.ndimage  # noqa: F401
    import scipy.spatial  # noqa: F401

    _trivial_kernel(0)


def _init_worker(fld) -> None:
    global _FIELD
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _FIELD = fld


def _call(fn, args):
    return fn(_FIELD, *args)


def worth_forking(fld, line_width: float) -> bool:
    """Whether slicing `fld` takes long enough to gain from worker processes."""
    return fld.domain.area >= MIN_CELLS * line_width * line_width


class Pool:
    """Runs fn(fld, *args) for lists of argument tuples in up to `workers` processes: this one and
    forked ones (at most one per core), or only this one when forking is not possible; the
    processes are started at the first parallel map and stopped by close() (a context manager)."""

    def __init__(self, fld, workers: int):
        self.fld, self.workers, self._pool = fld, workers, None

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        self.close(kill=exc is not None)

    def map(self, fn, jobs):
        """[fn(fld, *a) for a in jobs], in order: the first job here while the workers run the others."""
        jobs = list(jobs)
        if len(jobs) < 2 or not (self._pool is not None or _usable(self.workers)):  # the pool has a thread
            return [fn(self.fld, *a) for a in jobs]
        try:
            pool = self._start(len(jobs) - 1)
            futures = [pool.submit(_call, fn, a) for a in jobs[1:]]
        except Exception:  # noqa: BLE001 -- no pool: every job here
            return self._here(fn, jobs)
        first = fn(self.fld, *jobs[0])  # its own error propagates (the context manager stops the workers)
        try:
            return [first] + [f.result() for f in futures]
        except Exception:  # noqa: BLE001 -- any failure: those jobs here (a job's own error recurs here)
            return [first] + self._here(fn, jobs[1:])

    def _here(self, fn, jobs):
        """The jobs in this process, the pool stopped for good."""
        self.close(kill=True)
        self.workers = 1
        return [fn(self.fld, *a) for a in jobs]

    def _start(self, jobs: int):
        """The pool, started for `jobs` jobs if not running yet."""
        from concurrent.futures import ProcessPoolExecutor

        if self._pool is None:
            _load_before_fork()
            ctx = multiprocessing.get_context("fork")
            n = min(self.workers - 1, cores(), jobs)
            self._pool = ProcessPoolExecutor(
                n, mp_context=ctx, initializer=_init_worker, initargs=(self.fld,)
            )
        return self._pool

    def close(self, kill: bool = False) -> None:
        """Stop the workers (at once when `kill`: an error or a signal is unwinding)."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if kill:
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                proc.terminate()
        pool.shutdown(wait=True, cancel_futures=True)
