"""Slicer speed: seconds per layer of `slicer.slice_field` (recipe defaults, 4 layers, 0.20 mm lines)
on the S+, S-, A+, A- strips, the shipped gripper and an imported radial disk, with where the time
goes: the director tabulated for the streamline kernel (once per field), the tracing (the compiled
RK4 lanes with their steering, outline and halt tests, and the bookkeeping around them), stamping
accepted paths into the distance raster, the outline distance raster, the farthest-point seed
search, and everything else (cutting, the line-end pass, method choice, simplification, ordering),
and a hash of the paths (`paths_hash`: a speed change that keeps the paths keeps it).
Each case is sliced twice: in one process (wall, CPU and the breakdown) and with the independent
slices in `--workers` processes, this one too (the default SliceSettings.workers: wall, and CPU of
all processes; the breakdown would be of one process only, so it is not shown; forked even when the
load average leaves no core idle, where slice_field would not fork). Wall time grows when other
processes share the cores; the workers shorten it only when cores are free (with the kernel's
autogroup scheduling, all processes of one session share that session's slice of a busy machine).

    python benchmarks/bench_slicer_speed.py [CASE ...] [--workers N]   (N = 1: one process only)
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from toolpath_fields import slice_settings, strip  # noqa: E402

from fabkit.lce import slicer  # noqa: E402
from fabkit.lce.slicer import placement, raster, seeding, tracing  # noqa: E402
from fabkit.lce.slicer import workers as slicer_workers  # noqa: E402

LAYERS = 4
TARGET = {"S+": 1.0, "S-": 1.0, "A+": 1.0, "A-": 1.0, "gripper": 3.0}  # s per layer


class Clock:
    """Seconds spent inside the wrapped functions, by stage."""

    def __init__(self):
        self.spent = {}

    def wrap(self, stage, fn):
        def timed(*args, **kw):
            t = time.perf_counter()
            try:
                return fn(*args, **kw)
            finally:
                self.spent[stage] = self.spent.get(stage, 0.0) + time.perf_counter() - t

        return timed


WRAPPED = (  # (stage, module or class, attribute)
    ("director", tracing, "DirectorTable"),
    ("trace", placement, "trace"),
    ("stamp", raster.DistanceRaster, "stamp"),
    ("outline", placement, "outline_distance"),
    ("seeds", seeding, "farthest_seeds"),
)


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (the slicer's worker processes)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def timed_slice(fld, workers=1):
    """(wall s, CPU s, {stage: wall s}) of one slice_field call at the recipe defaults, with the
    independent slices in `workers` processes (the stages are timed in this process only)."""
    clock = Clock()
    saved = [getattr(owner, name) for _, owner, name in WRAPPED]
    for (stage, owner, name), fn in zip(WRAPPED, saved):
        setattr(owner, name, clock.wrap(stage, fn))
    fld = dataclasses.replace(fld, angle=lambda x, y, angle=fld.angle: angle(x, y))  # a new table each run
    cfg = dataclasses.replace(slice_settings(0.2, LAYERS), workers=workers)
    free = slicer_workers.free_cores
    slicer_workers.free_cores = lambda: float(slicer_workers.cores())  # fork even on a busy machine
    try:
        t, c = time.perf_counter(), _cpu()
        tp = slicer.slice_field(fld, cfg)
        wall, cpu = time.perf_counter() - t, _cpu() - c
    finally:
        for (_, owner, name), fn in zip(WRAPPED, saved):
            setattr(owner, name, fn)
        slicer_workers.free_cores = free
    return wall, cpu, clock.spent, paths_hash(tp)


def paths_hash(tp) -> str:
    """The first 12 hex digits of the SHA-1 of every layer's path coordinates (float64 bytes): a
    change that should leave the paths alone must leave this alone."""
    import hashlib

    h = hashlib.sha1()
    for layer in tp.layers:
        for p in layer:
            h.update(np.ascontiguousarray(p, float).tobytes())
        h.update(b"|")
    return h.hexdigest()[:12]


def cases():
    from bench_toolpath import gripper_field

    from fabkit.lce import vector_slicer_io

    out = [(c, lambda c=c: strip(c)) for c in ("S+", "S-", "A+", "A-")]
    out.append(("gripper", gripper_field))
    disk = ROOT / "tests" / "data" / "vector_slicer" / "radial"
    out.append(("radial disk", lambda: vector_slicer_io.read_pattern(disk, 0.1)))
    return out


def main(selected=(), workers=3):
    import scipy.ndimage  # noqa: F401  (imports outside the timing)
    import shapely  # noqa: F401

    print(f"slice_field, recipe defaults, {LAYERS} layers at 0.20 mm: seconds per layer")
    print(f"wall, cpu: one process; wall {workers}p, cpu {workers}p: {workers} processes (cpu of all)")
    head = ("case", "wall", "cpu", f"wall {workers}p", f"cpu {workers}p", "target")
    head += ("director", "tracing", "stamp", "outline", "seeds", "other")
    print(f"{head[0]:<12}" + "".join(f"{h:>9}" for h in head[1:]) + "  paths sha1")
    for name, make in cases():
        if selected and name not in selected:
            continue
        fld = make()
        wall, cpu, s, digest = timed_slice(fld)
        wall_n, cpu_n = timed_slice(fld, workers)[:2] if workers > 1 else (float("nan"), float("nan"))
        parts = [s.get(k, 0.0) for k in ("director", "trace", "stamp", "outline", "seeds")]
        parts.append(wall - sum(parts))
        target = f"{TARGET[name]:.1f}" if name in TARGET else "-"
        row = "".join(f"{v / LAYERS:9.2f}" for v in (wall, cpu, wall_n, cpu_n))
        parts_row = "".join(f"{p / LAYERS:9.2f}" for p in parts)
        print(f"{name:<12}{row}{target:>9}{parts_row}  {digest}", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", help="S+ S- A+ A- gripper 'radial disk' (default: all)")
    ap.add_argument("--workers", type=int, default=3, help="processes of the second run (1: no second run)")
    args = ap.parse_args()
    main(args.cases, args.workers)
