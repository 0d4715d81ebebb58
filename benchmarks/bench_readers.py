"""Figures of the bounded reading layer: the parent-cycle check on long chains, a gzip
bomb against the size limit, a KIT take with a far frame number, and what the JSON
checks cost on a large recording. Usage: ``python benchmarks/bench_readers.py``."""

from __future__ import annotations

import json
import tempfile
import time
import tracemalloc
import zlib
from pathlib import Path

import numpy as np

from esec.bounded import load_json
from esec.errors import LimitError
from esec.readers.kit import read_kit_take
from esec.recording import ObjectInfo, read_recording, recording_from_boxes, write_recording
from esec.recording.validate import _check_objects


def _seconds(fn: object) -> float:
    start = time.perf_counter()
    fn()  # type: ignore[operator]
    return time.perf_counter() - start


def parent_chains() -> None:
    for n in (500, 1000, 2000, 20000):
        objs = [ObjectInfo(f"o{i}", parent=f"o{i + 1}" if i + 1 < n else None)
                for i in range(n)]
        start = time.perf_counter()
        _check_objects(objs, "chain")
        print(f"parent chain of {n} objects: {time.perf_counter() - start:.4f} s")


def gzip_bomb(tmp: Path) -> None:
    member = zlib.compressobj(9, zlib.DEFLATED, 31)
    block = member.compress(b" " * (64 << 20)) + member.flush()
    path = tmp / "bomb.json.gz"
    path.write_bytes(block * 16)  # 1 GiB of spaces
    tracemalloc.start()
    start = time.perf_counter()
    try:
        read_recording(path)
    except LimitError as exc:
        message = str(exc)
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(f"gzip bomb ({path.stat().st_size / 2**20:.2f} MiB holding 1 GiB): {elapsed:.2f} s, "
          f"peak {peak / 2**20:.0f} MiB traced: {message.split(': ', 1)[1]}")


def far_frame(tmp: Path) -> None:
    sub = tmp / "take" / "3d_objects"
    sub.mkdir(parents=True)
    obj = {"bounding_box": {"x0": 0, "x1": 0.1, "y0": 0, "y1": 0.1, "z0": 1, "z1": 1.1},
           "class_name": "cup", "instance_name": "cup_1"}
    for n in (0, 1, 2, 3, 4, 1_000_000_000):
        (sub / f"frame_{n}.json").write_text(json.dumps([obj]))
    tracemalloc.start()
    elapsed = _seconds(lambda: read_kit_take(sub.parent, infer_ground=False))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(f"KIT take with frame_1000000000 beside frames 0-4: {elapsed:.3f} s, "
          f"peak {peak / 2**20:.1f} MiB traced")


def json_overhead(tmp: Path) -> None:
    rng = np.random.default_rng(3)
    lo = rng.uniform(-1, 1, size=(10_000, 20, 3))
    path = tmp / "big.json"
    write_recording(recording_from_boxes([f"o{i}" for i in range(20)],
                                         np.concatenate([lo, lo + 0.05], axis=-1)), path)
    raw = path.read_bytes()
    plain = min(_seconds(lambda: json.loads(raw)) for _ in range(3))
    bounded = min(_seconds(lambda: load_json(raw, str(path))) for _ in range(3))
    print(f"JSON of 10000 frames x 20 objects ({len(raw) / 2**20:.1f} MiB): json.loads "
          f"{plain:.2f} s, bounded load_json {bounded:.2f} s (+{bounded / plain - 1:.0%})")


def main() -> None:
    parent_chains()
    with tempfile.TemporaryDirectory() as tmp:
        gzip_bomb(Path(tmp))
        far_frame(Path(tmp))
        json_overhead(Path(tmp))


if __name__ == "__main__":
    main()
