"""Point clouds: frames per second of the streaming ESEC with 10 objects x 20 000 points.

The table-top scene of ``scenes.table_scene`` with every object (table, hand, eight cubes)
given as a cloud of 20 000 surface points. As a tracker holding a model cloud per object
would report them, an object that does not move keeps its identical cloud, and a moving
one's cloud is translated with it. Timed per frame: the AABBs of the clouds (vectorised
min/max) and ``ChainBuilder.push`` with the clouds (box prefilter, crop, kd-tree). Usage:
``python benchmarks/bench_points.py [--frames 300] [--points 20000]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from esec.chain import ChainBuilder
from esec.geometry import aabb_from_points
from esec.params import DEFAULT_PROFILE, PROFILES
from esec.recording import Frame
from scenes import Scene, cloud_of_box, table_scene
from timing import latency_stats, print_table

__all__ = ["run", "workload"]

Floats = npt.NDArray[np.float64]
_WARMUP = 5


def _clouds(
    scene: Scene, n_points: int, seed: int = 0, jitter: float = 0.0
) -> list[list[Floats]]:
    """Per frame, per object clouds; unchanged objects share the previous frame's array.
    With ``jitter`` > 0 every cloud of every frame gets fresh sensor noise of that standard
    deviation (metres) instead, so nothing can be reused between frames."""
    rng = np.random.default_rng(seed)
    first = [cloud_of_box(scene.boxes[0, k], n_points, rng) for k in range(len(scene.objects))]
    frames = [first]
    for f in range(1, scene.n_frames):
        prev = frames[-1]
        now = []
        for k, cloud in enumerate(prev):
            if scene.moving[f, k]:
                shift = scene.boxes[f, k, :3] - scene.boxes[f - 1, k, :3]
                now.append(cloud + shift)
            else:
                now.append(cloud)
        frames.append(now)
    if jitter > 0:
        frames = [[c + rng.normal(0.0, jitter, c.shape) for c in per] for per in frames]
    return frames


def _frame_times(scene: Scene, clouds: list[list[Floats]]) -> tuple[list[float], int]:
    n = len(scene.objects)
    builder = ChainBuilder(scene.objects, fps=scene.fps, up="+z",
                           params=PROFILES[DEFAULT_PROFILE])
    visible = np.ones(n, dtype=bool)
    times = []
    clock = time.perf_counter
    for f, per_object in enumerate(clouds):
        t0 = clock()
        boxes = np.array([aabb_from_points(c) for c in per_object])
        builder.push(Frame(f / scene.fps, boxes, visible, points=dict(enumerate(per_object))))
        times.append(clock() - t0)
    return times[_WARMUP:], builder.finish().n_columns


def workload(
    frames: int = 120, n_points: int = 20000, jitter: float = 0.0
) -> Callable[[], object]:
    """A callable that streams the scene once (for profiling)."""
    scene = table_scene(10, frames)
    clouds = _clouds(scene, n_points, jitter=jitter)
    return lambda: _frame_times(scene, clouds)


def run(frames: int = 300, n_points: int = 20000, jitter: float = 0.0) -> dict[str, Any]:
    """``{"fps", "mean_fps", "median_ms", "p99_ms", "points", "objects", "columns"}``."""
    scene = table_scene(10, frames + _WARMUP)
    clouds = _clouds(scene, n_points, jitter=jitter)
    times, cols = _frame_times(scene, clouds)
    stats = latency_stats(times)
    return {
        "fps": 1000.0 / stats["median_ms"],
        "mean_fps": len(times) / float(np.sum(times)),
        **stats,
        "points": n_points,
        "objects": 10,
        "frames": frames,
        "jitter": jitter,
        "columns": cols,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--jitter", type=float, default=0.001,
                        help="sensor noise (m) of the second run, where every cloud changes")
    args = parser.parse_args()
    rows = []
    for label, jitter in (("unchanged clouds kept", 0.0), ("every cloud noisy", args.jitter)):
        r = run(args.frames, args.points, jitter)
        rows.append([label, f"{r['fps']:.1f}", f"{r['mean_fps']:.1f}", f"{r['median_ms']:.2f}",
                     f"{r['p99_ms']:.2f}", r["columns"]])
    print(f"point clouds: 10 objects x {args.points} points, {args.frames} frames")
    print_table(
        ["clouds", "frames/s (median)", "frames/s (mean)", "median ms", "p99 ms", "columns"],
        rows,
    )


if __name__ == "__main__":
    main()
