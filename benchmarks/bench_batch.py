"""Batch throughput: object-pair-frames per second of ``relations_from_recording``.

A long table-top recording (``scenes.table_scene``, boxes, 30 fps) is built once; the full
relation extraction (touch, static, dynamic, absent/destroyed masks) runs over it on one
core. Usage: ``python benchmarks/bench_batch.py [--frames 20000] [--objects 20]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from esec.params import DEFAULT_PROFILE, PROFILES
from esec.recording import Recording, recording_from_boxes
from esec.relations import relations_from_recording
from scenes import table_scene
from timing import best_of, print_table

__all__ = ["run", "workload"]


def _recording(n_objects: int, frames: int) -> Recording:
    scene = table_scene(n_objects, frames)
    return recording_from_boxes(
        [o.id for o in scene.objects], scene.boxes, fps=scene.fps, up="+z",
        roles={"hand": "hand", "ground": "table"},
    )


def workload(n_objects: int = 20, frames: int = 5000, profile: str = DEFAULT_PROFILE
             ) -> Callable[[], object]:
    """A callable running the batch extraction once (for profiling)."""
    rec = _recording(n_objects, frames)
    return lambda: relations_from_recording(rec, PROFILES[profile])


def run(n_objects: int = 20, frames: int = 20000, repeat: int = 3,
        profile: str = DEFAULT_PROFILE) -> dict[str, Any]:
    """``{"pair_frames_per_s", "seconds", "pairs", "frames", "objects"}`` (median of
    ``repeat`` runs)."""
    rec = _recording(n_objects, frames)
    seconds, _ = best_of(lambda: relations_from_recording(rec, PROFILES[profile]), repeat)
    pairs = n_objects * (n_objects - 1) // 2
    return {
        "pair_frames_per_s": pairs * frames / seconds,
        "seconds": seconds,
        "pairs": pairs,
        "frames": frames,
        "objects": n_objects,
        "profile": profile,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--frames", type=int, default=20000)
    parser.add_argument("--objects", type=int, default=20)
    parser.add_argument("--profile", choices=sorted(PROFILES), default=DEFAULT_PROFILE)
    args = parser.parse_args()
    r = run(args.objects, args.frames, profile=args.profile)
    print(f"batch relations_from_recording: {r['objects']} objects ({r['pairs']} pairs), "
          f"{r['frames']} frames, profile {args.profile}")
    print_table(["pair-frames/s", "seconds"],
                [[f"{r['pair_frames_per_s'] / 1e6:.2f} M", f"{r['seconds']:.3f}"]])


if __name__ == "__main__":
    main()
