"""Streaming latency: relations + chain update (``ChainBuilder.push``) per frame, as boxes.

Table-top scenes (``scenes.table_scene``: a table, cubes resting on it, a hand visiting and
pushing them) with 5, 10, 20 and 50 objects, and a cluttered scene of 10 active objects
among 40 distractors more than 1 m away. Every frame's ``push`` is timed on its own; the
table gives the median and the 99th percentile. Usage:
``python benchmarks/bench_stream.py [--frames 3000] [--objects 5 10 20 50] [--clock cpu]``
(``cpu``: the thread's CPU time instead of the wall clock, which other processes on a busy
machine lengthen).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from esec.chain import ChainBuilder
from esec.params import DEFAULT_PROFILE, PROFILES, Params
from esec.recording import Frame
from scenes import Scene, table_scene
from timing import latency_stats, print_table

__all__ = ["SIZES", "run", "workload"]

SIZES = (5, 10, 20, 50)
_WARMUP = 30


_CLOCKS: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": time.thread_time}


def _push_times(scene: Scene, params: Params | None = None, clock_name: str = "wall"
                ) -> tuple[list[float], int]:
    builder = ChainBuilder(scene.objects, fps=scene.fps, up="+z",
                           params=params if params is not None else PROFILES[DEFAULT_PROFILE])
    visible = np.ones(scene.boxes.shape[1], dtype=bool)
    times = []
    clock = _CLOCKS[clock_name]
    for f in range(scene.n_frames):
        frame = Frame(f / scene.fps, scene.boxes[f], visible)
        t0 = clock()
        builder.push(frame)
        times.append(clock() - t0)
    return times[_WARMUP:], builder.finish().n_columns


def workload(key: str, frames: int = 1500, profile: str = DEFAULT_PROFILE
             ) -> Callable[[], object]:
    """A callable that streams one scene (for profiling): ``key`` is an object count or
    ``cluttered``."""
    scene = (
        table_scene(10, frames, distractors=40) if key == "cluttered"
        else table_scene(int(key), frames)
    )
    return lambda: _push_times(scene, PROFILES[profile])


def run(frames: int = 3000, sizes: tuple[int, ...] = SIZES,
        profile: str = DEFAULT_PROFILE, cluttered: bool = True, clock: str = "wall"
        ) -> dict[str, Any]:
    """Latency figures: ``{"boxes": {n: {"median_ms", "p99_ms", "columns", "pairs"}},
    "cluttered": {...}}``; ``clock`` "wall" or "cpu" (the thread's CPU time)."""
    params = PROFILES[profile]
    out: dict[str, Any] = {"boxes": {}, "frames": frames, "profile": profile, "clock": clock}
    for n in sizes:
        times, cols = _push_times(table_scene(n, frames + _WARMUP), params, clock)
        out["boxes"][str(n)] = {**latency_stats(times), "columns": cols, "pairs": n * (n - 1) // 2}
    if cluttered:
        times, cols = _push_times(table_scene(10, frames + _WARMUP, distractors=40), params,
                                  clock)
        out["cluttered"] = {**latency_stats(times), "columns": cols, "pairs": 50 * 49 // 2}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--frames", type=int, default=3000)
    parser.add_argument("--objects", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--profile", choices=sorted(PROFILES), default=DEFAULT_PROFILE)
    parser.add_argument("--clock", choices=sorted(_CLOCKS), default="wall",
                        help="wall clock (default) or the thread's CPU time")
    args = parser.parse_args()
    res = run(args.frames, tuple(args.objects), args.profile, clock=args.clock)
    named = [(f"{n} objects", r) for n, r in res["boxes"].items()]
    named.append(("10 + 40 distractors", res["cluttered"]))
    rows: list[list[object]] = [
        [name, r["pairs"], f"{r['median_ms']:.3f}", f"{r['p99_ms']:.3f}",
         f"{1000.0 / r['median_ms']:.0f}", r["columns"]]
        for name, r in named
    ]
    print(f"streaming ChainBuilder.push, {args.frames} frames per scene, "
          f"profile {args.profile}, {args.clock} clock")
    print_table(["scene", "pairs", "median ms/frame", "p99 ms/frame", "frames/s", "columns"],
                rows)


if __name__ == "__main__":
    main()
