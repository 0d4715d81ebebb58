"""Run every benchmark, print one summary table (each figure beside its target), write
``benchmarks/results.json`` and generate ``docs/performance.md``.

``make bench`` runs this. For every missed target the report includes the cProfile top
entries of that benchmark's workload. Usage:
``python benchmarks/run_all.py [--quick] [--profile-all] [--no-write]``.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import bench_batch
import bench_evaluate
import bench_points
import bench_recognition
import bench_stream
import cli_startup
from esec.fileio import atomic_write_text
from esec.params import DEFAULT_PROFILE
from timing import machine_info

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results.json"
REPORT = ROOT / "docs" / "performance.md"


@dataclass(frozen=True)
class Row:
    """One line of the summary: a figure, its unit, its target (``None``: no target) and
    whether lower is better."""

    name: str
    value: float
    unit: str
    target: float | None = None
    lower_is_better: bool = True
    profile: Callable[[], Callable[[], object]] | None = None

    @property
    def met(self) -> bool | None:
        if self.target is None:
            return None
        return self.value <= self.target if self.lower_is_better else self.value >= self.target

    def cells(self) -> list[str]:
        fmt = _fmt(self.value, self.unit)
        if self.target is None:
            return [self.name, fmt, "-", ""]
        sign = "<=" if self.lower_is_better else ">="
        return [self.name, fmt, f"{sign} {_fmt(self.target, self.unit)}",
                "met" if self.met else "MISSED"]


def _fmt(value: float, unit: str) -> str:
    if unit == "pair-frames/s":
        return f"{value / 1e6:.2f} M {unit}"
    if unit in ("ms", "ms/frame", "ms/column"):
        return f"{value:.3f} {unit}"
    return f"{value:.1f} {unit}"


def _table(rows: list[Row]) -> list[str]:
    header = ["figure", "measured", "target", ""]
    cells = [header, *(r.cells() for r in rows)]
    widths = [max(len(c[k]) for c in cells) for k in range(4)]
    lines = ["| " + " | ".join(c.ljust(w) for c, w in zip(cells[0], widths, strict=True)) + " |",
             "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    lines += ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |"
              for r in cells[1:]]
    return lines


def _profile(make: Callable[[], Callable[[], object]], top: int = 20) -> str:
    work = make()
    prof = cProfile.Profile()
    prof.enable()
    work()
    prof.disable()
    buf = io.StringIO()
    stats = pstats.Stats(prof, stream=buf)
    stats.strip_dirs().sort_stats("tottime").print_stats(top)
    text = buf.getvalue()
    start = text.find("   ncalls")
    return text[start:].rstrip() if start >= 0 else text.rstrip()


def _measure(quick: bool) -> tuple[dict[str, Any], list[Row]]:
    frames = 300 if quick else 3000
    print("streaming ...", file=sys.stderr, flush=True)
    stream = bench_stream.run(frames)
    print("point clouds ...", file=sys.stderr, flush=True)
    points = bench_points.run(20 if quick else 300)
    noisy = bench_points.run(15 if quick else 150, jitter=0.001)
    print("batch ...", file=sys.stderr, flush=True)
    batch = bench_batch.run(20, 1500 if quick else 20000)
    print("the thesis' rules ...", file=sys.stderr, flush=True)
    thesis_stream = bench_stream.run(frames, (10,), "thesis", cluttered=False)["boxes"]
    thesis_batch = bench_batch.run(20, 1500 if quick else 20000, profile="thesis")
    print("recognition ...", file=sys.stderr, flush=True)
    recog = bench_recognition.run(repeat=3 if quick else 15)
    print("evaluate ...", file=sys.stderr, flush=True)
    ev = bench_evaluate.run(3 if quick else 30, 2 if quick else 20)
    print("command-line start-up ...", file=sys.stderr, flush=True)
    startup = cli_startup.run(3 if quick else 9)
    sb = stream["boxes"]
    results: dict[str, Any] = {
        "stream_ms_per_frame": {n: sb[n]["median_ms"] for n in sb},
        "stream_ms_per_frame_cluttered": stream["cluttered"]["median_ms"],
        "pointcloud_fps": points["fps"],
        "batch_pair_frames_per_s": batch["pair_frames_per_s"],
        "nn_query_ms": recog["nn_query_ms"],
        "evaluate_300_s": ev["seconds"],
        # Extra keys beside the medians.
        "stream_p99_ms_per_frame": {n: sb[n]["p99_ms"] for n in sb},
        "stream_p99_ms_per_frame_cluttered": stream["cluttered"]["p99_ms"],
        "pointcloud_p99_ms_per_frame": points["p99_ms"],
        "pointcloud_fps_every_cloud_noisy": noisy["fps"],
        "pointcloud_p99_ms_per_frame_every_cloud_noisy": noisy["p99_ms"],
        "nn_query_p99_ms": recog["nn_query_p99_ms"],
        "nn_query_one_thread_ms": recog.get("nn_query_one_thread_ms", {}),
        "predictor_ms_per_column": recog["predictor"]["median_ms"],
        "predictor_p99_ms_per_column": recog["predictor"]["p99_ms"],
        "evaluate_recordings": ev["recordings"],
        "evaluate_accuracy": ev["accuracy"],
        "quick": quick,
        "extraction_profile": DEFAULT_PROFILE,
        "stream_ms_per_frame_thesis": {n: r["median_ms"] for n, r in thesis_stream.items()},
        "batch_pair_frames_per_s_thesis": thesis_batch["pair_frames_per_s"],
        "cli_startup_ms": {name: r["median_ms"] for name, r in startup.items()},
        "cli_startup_heavy_imports": {name: r["heavy_imports"]
                                      for name, r in startup.items()},
    }
    rows = [
        *(Row(f"stream, {n} objects as boxes (median)", sb[n]["median_ms"], "ms/frame",
              {"10": 0.5, "50": 2.0}.get(n), profile=lambda n=n: bench_stream.workload(n))
          for n in sb),
        *(Row(f"stream, {n} objects (p99)", sb[n]["p99_ms"], "ms/frame") for n in sb),
        *(Row(f"stream, {n} objects: multiple of real time at 30 fps",
              (1000.0 / 30.0) / sb[n]["median_ms"], "x real time") for n in sb),
        Row("stream, 10 active + 40 distractors (median)", stream["cluttered"]["median_ms"],
            "ms/frame", 0.5, profile=lambda: bench_stream.workload("cluttered")),
        Row("stream, 10 active + 40 distractors (p99)", stream["cluttered"]["p99_ms"],
            "ms/frame"),
        Row("point clouds, 10 objects x 20k points (median)", points["fps"], "frames/s", 60.0,
            lower_is_better=False, profile=bench_points.workload),
        Row("point clouds, every cloud noisy each frame (median)", noisy["fps"], "frames/s",
            60.0, lower_is_better=False, profile=lambda: bench_points.workload(jitter=0.001)),
        Row("batch relations, one core", batch["pair_frames_per_s"], "pair-frames/s", 2e6,
            lower_is_better=False, profile=bench_batch.workload),
        *(Row(f"NN query, {n} chains (median)", ms, "ms", 50.0 if n == "100000" else None,
              profile=lambda n=n: bench_recognition.workload(int(n)))
          for n, ms in recog["nn_query_ms"].items()),
        *(Row(f"NN query, {n} chains, one thread (median)", ms, "ms")
          for n, ms in recog.get("nn_query_one_thread_ms", {}).items()),
        Row("online predictor vs 10000 chains (median)", recog["predictor"]["median_ms"],
            "ms/column"),
        Row(f"esec evaluate, {ev['recordings']} recordings, --cv {ev['cv']}", ev["seconds"],
            "s"),
        *(Row(f"start-up: `{name}` (median)", r["median_ms"], "ms")
          for name, r in startup.items()),
    ]
    return results, rows


_METHOD = """\
## What is measured

Every figure comes from `benchmarks/` (plain programs; each prints its own table when run
alone, e.g. `.venv/bin/python benchmarks/bench_stream.py`). Scenes are synthetic with
fixed seeds (`benchmarks/scenes.py`): a table (the Ground), cubes resting on it and a hand
that flies to each cube, comes down on it, pushes it 3 cm and lifts off.

- **stream**: `ChainBuilder.push` per frame (relations, roles, hold filter, ESEC column),
  each frame timed on its own; median and 99th percentile over 3000 frames after 30
  warm-up frames. Cluttered: 10 active objects plus 40 distractors on a 1.5 m grid at least
  2.5 m from the table (1225 pairs, of which only the active ones can be neighbours).
- **point clouds**: every object (table, hand, 8 cubes) is a cloud of 20 000 surface
  points; an object that does not move keeps its identical cloud (as a tracker holding a
  model cloud reports it), a moving one's cloud is translated. Timed per frame: the AABBs
  of the ten clouds and `ChainBuilder.push` with the clouds. Frames/s = 1000 / median ms.
  The second figure gives every cloud of every frame fresh 1 mm sensor noise, so that no
  cloud, tree or pair answer can be reused (the worst case for the caches).
- **batch**: `relations_from_recording` over a 20 000-frame recording of 20 objects (190
  pairs), median of 3 runs, one process (numpy does not use more than one core here).
- **NN query**: `ChainClassifier.classify` of a 15-column query against 1 000 / 10 000 /
  100 000 ESECs: the theoretical library's 35 chains (package data) stretched to 10-30
  columns by inserted noisy columns, 2 % of cells changed (fixed seed; independent of the
  simulator); median of 15. From 8192 chains on, the similarity kernel splits the chains
  over the cores (threads; numpy releases the GIL); the one-thread figure is beside it.
- **online predictor**: `PredictionStream.push` per column of a noisy (`low`) recording
  against 10 000 chains.
- **evaluate**: wall time of a fresh `python -m esec evaluate DIR --json` process on 300
  simulated recordings (30 per class, noise `low`; simulation not timed), default
  `--cv 20`, extraction in worker processes (`--workers` default: all cores).
- **start-up**: wall time of a fresh process running `esec --help` and `esec extract
  --help` (`benchmarks/cli_startup.py`: interpreter start, imports, click), median of 9
  runs after one warm-up run. Command modules load lazily (`esec.cli.COMMANDS`), and
  scikit-learn, SciPy, hmmlearn and matplotlib only inside the commands that use them.

## Command-line start-up before lazy loading

`python benchmarks/cli_startup.py --runs 9 --src <export of b957140>/src` (every command
module and scikit-learn imported by every command) and then on the lazy code, one after the
other on the same machine, 2026-12-17 19:14 UTC, load average 4.3-4.9 on 2 cores (other
engineers' runs):

| command | before (b957140) | after | imports after |
|---|---|---|---|
| `esec --help` | 3965 ms (min 3283) | 101 ms (min 73) | no command module, no numpy |
| `esec extract --help` | 3602 ms (min 3251) | 110 ms (min 106) | no numpy, SciPy, scikit-learn |

## Before the speed work

The same benchmark programs run against the code of commit `ee79aa2` (before the speed work) on
this machine (`PYTHONPATH=<export of ee79aa2>/src`; `esec evaluate` timed with `time`):

| figure (before; the figures now are in the summary) | before |
|---|---|
| stream, 5 / 10 / 20 / 50 objects (median) | 0.19 / 0.20 / 0.24 / 0.46 ms/frame |
| stream, 10 active + 40 distractors (median) | 0.46 ms/frame (all pairs computed) |
| point clouds, 10 x 20k points (kept / every cloud noisy) | 25 / 24 frames/s |
| batch relations, one core | 4.0 M pair-frames/s |
| NN query, 1 000 / 10 000 / 100 000 chains | 1.4 / 6.3 / 79 ms |
| online predictor vs 10 000 chains | 7.9 ms/column |
| esec evaluate, 300 recordings, --cv 20 | 88.6 s (same JSON output as now) |

## Robust stream before the per-frame work

`python benchmarks/bench_stream.py --clock cpu --objects 10` (median per-frame CPU time of
the thread, 3000 frames after 30 warm-up frames) with `PYTHONPATH=<export of d6d7214>/src`
and then on the code of this work (`982d265`), three times each, one after the other, on this
machine on 2026-12-17 22:31 UTC, load average 5.5-5.8 on 2 cores (other engineers' runs; the
CPU time is less affected by them than the wall clock, but not immune):

| scene | before (d6d7214) | after (ms) |
|---|---|---|
| stream, 10 objects (median) | 0.513 / 0.521 / 0.518 ms | 0.338 / 0.338 / 0.336 |
| stream, 10 active + 40 distractors (median) | 0.656 / 0.659 / 0.658 ms | 0.415 / 0.406 / 0.408 |

## Shaking test before the carried zigzags

`python benchmarks/bench_stream.py --objects 10` and `python benchmarks/bench_batch.py`
(wall clock, as in the summary) with `PYTHONPATH=<export of 50e8d09>/src` (the shaking
test recomputed over the whole window at every frame) and then on the code of this work,
alternately, three times each, on this machine on 2026-12-18 08:44-08:46 UTC, load
average 4.3-4.8 on 2 cores (other engineers' runs); relations and chains identical
(sha1 of 800 simulated recordings), stream = batch:

| scene | before (50e8d09) | after |
|---|---|---|
| stream, 10 objects (median) | 0.758 / 0.763 / 0.763 ms | 0.482 / 0.481 / 0.484 ms |
| stream, 10 + 40 distractors (median) | 0.832 / 0.837 / 0.841 ms | 0.556 / 0.554 / 0.559 ms |
| batch relations, one core | 1.85 / 1.87 / 1.84 M pair-frames/s | 2.53 / 2.49 / 2.49 M |

Without the test (`Params.trend_oscillation=0`, same machine, 08:46 UTC, load 4.1, CPU
clock) the stream takes 0.418 / 0.491 ms (10 objects / cluttered), before and after alike:
the test now costs about 0.06 ms/frame instead of 0.35.

## Robust stream before the table lookups

`python benchmarks/bench_stream.py --objects 10` (wall clock, as in the summary) with
`PYTHONPATH=<main ccbde64>/src` and then on the code of this work (`0a25310` merged with
ccbde64), alternately, twice each, on this machine on 2026-12-18 11:42 UTC, load average
1.0 on 2 cores; relations and chains identical (sha1 of batch and stream relations and
chains of 600 simulated recordings, `esec simulate --per-class 10`: seed 0 noise
none/low/high, seed 1 low, `--tracker rgbd` and `--tracker mocap` low, and of the 12
benchmark scenes: 10 and 10 + 40 objects, exact, jittered, with drop-outs), stream = batch.
This machine ran main's stream about 15 % slower at that hour than when the summary's
figures were taken:

| scene | before (ccbde64) | after |
|---|---|---|
| stream, 10 objects (median) | 0.548 / 0.561 ms | 0.425 / 0.433 ms |
| stream, 10 + 40 distractors (median) | 0.635 / 0.678 ms | 0.508 / 0.528 ms |

Batch relations unchanged (the batch keeps its expressions): 1.85 / 1.90 before and
1.84 / 1.91 M pair-frames/s after (CPU time of the thread, best of 3, 20 objects, 8 000
frames, alternately, load 2.6-2.9).

## How it is fast

- Relations are vectorised over frames and pairs (batch) or pairs (stream); symbols are
  int8 codes; chains are int8 arrays compared cell by cell.
- Streaming neighbour prefilter (`RelationTracker.push`): one vectorised box gap and centre
  distance over all pairs; only pairs that can touch (box gap <= contact tolerance) or are
  neighbours (centre distance <= 1 m) get the touch refinement, static and dynamic rules;
  the others are N / O / Q by definition. Touching pairs always count (a big table).
- Robust stream (`RobustTracker.push`, the default profile): at a frame's few dozen pairs
  the cost is the number of numpy calls, not their size, so the per-frame machinery makes
  few: per pair, rings of the gap, centre offset and distance of the window's frames (a
  window's reference values are read, not recomputed: the same numbers, computed at that
  frame); while every object is seen and no visible run started inside a window, the
  visibility masks and per-pair reference rows are skipped; one gather of box, centre and
  displacement for both ends of the pairs, as planes (`take`, three times faster than fancy
  indexing; each row contiguous, which every later call reads faster than strided rows). The
  end of a frame is a table lookup (`evidence._PairCoder`): the static relation's
  conditions (`relations.static_bits`: per bound a > b and a < b, per axis the overlap, the
  shadows, the Inside margins), the motion codes' and the contact rules' are written as
  rows of one boolean buffer, one product with the rows' powers of two gives three indices
  per pair, and lookups in tables built once by the decision functions themselves
  (`static_category_table`, `_contact_rules`, `_codes`) give the packed (touch, static,
  dynamic) triple and the contact states: about forty numpy calls instead of the
  expressions' hundred and twenty. Cluttered scenes: the centre bound is redone only for the
  pairs of objects that moved (when one object moved, the hand among resting objects,
  from its partners' rows and the half diagonals kept per object), and only once such an
  object has gone, centre and half diagonal added up, a quarter of the distance between
  the two sides of the bound of one of its pairs (`RobustTracker._allow`: a hand moving a
  centimetre a frame redoes it about one frame in ten); once the same pairs have been
  computed for longer than the minimum duration and the trend window with every object
  seen, their states, minimum durations and accepted triples are kept apart (written back
  when that ends; the others' entries would be written as they are), and the codes are
  unpacked from the accepted triples in one lookup each. Codes and chains are
  bit-identical to the straightforward form (batch and stream, every profile).
- Robust batch (`evidence.robust_relations`): blocks of 2^15 pair-frames; the trend
  rule's window extremes only over the pairs whose rate test passes somewhere in the
  block; the movement ranges, when every visible run starts at frame 0, by the centres'
  planes shifted by each lag instead of a gather; the static decision of conditions of
  one shape (stream and blocks) by its table of the 128 combinations of its seven
  conditions (passes over bytes; the stream's 19-bit table of `static_bits` is three
  times slower than `static_from_planes` at a block's size).
- Shaking test (`esec.shaking`, the robust profile's trend rule): one state machine per
  zigzag (the greatest sample and the greatest negative since its leg began, the leg's
  start, the longest leg, four flags), fed one sample at a time with a handful of numpy
  calls over all zigzags at once. The batch feeds every window of every pair that needs
  the answer (where a trend may start or go on) sample by sample; the stream keeps per
  pair one zigzag per window start still to come and feeds each frame's sample to all of
  them: the oldest is the frame's answer and restarts as the newest, so a frame costs one
  sample instead of the window's sixteen (it recomputes the window from its rows only
  while the noise estimate, and so the tolerance, changed within the window).
- Canonical boxes by one cached gather and a product by +-1 instead of per-axis loops; the
  chain builder reuses the tracker's canonical boxes (and so does the robust tracker).
- Point clouds (`geometry.CloudCache`): AABBs by per-coordinate 1-D min/max (numpy's
  axis-0 reduction of (M, 3) arrays is about ten times slower), box prefilter, crop to the
  overlap of the boxes grown by the tolerance, kd-tree query of the smaller crop only;
  per object, the AABB once per frame, a whole-cloud kd-tree once its cloud is seen
  unchanged, and the contact answer of a pair whose two clouds did not change. Without a
  cached tree, a kd-tree of the smaller crop (unbalanced: twice as fast to build, answers
  exact) is queried with the larger crop in chunks of 512 points, stopping at the first
  contact (a resting contact is found in the first chunk).
- Similarity (`similarity_to_many`): chains stacked as one (rows, width, n) int8 array with
  the chain axis last; per block of 2048 chains (kept in cache) compare one aspect block
  at a time, count differing aspects per pair, pack the per-column counts into 4-bit
  fields of a uint16, zero the masked columns' words and decode them with one table
  lookup, skipping the columns past every chain's length in the block; large stacks run
  the blocks on all cores.
- Online prediction: the prefix similarity of k columns is a running sum of per-column
  terms, so each new column costs one column against all chains (it was the whole prefix:
  `esec evaluate` on 300 recordings went from 89 s to about 12 s with identical output).
"""


def _report(results: dict[str, Any], rows: list[Row], profiles: dict[str, str],
            seconds: float, quick: bool, load: str) -> str:
    m = machine_info()
    lines = [
        "# Performance",
        "",
        "Generated by `make bench` (`benchmarks/run_all.py`"
        + (", `--quick`: shorter runs" if quick else "") + f") on {time.strftime('%Y-%m-%d')}"
        f" in {seconds:.0f} s. Raw figures: `benchmarks/results.json`.",
        "",
        f"Relations and chains are extracted with the default profile, `{DEFAULT_PROFILE}` "
        "(what every command uses); the thesis' literal rules (`--profile thesis`, "
        "`esec.Params()`) are measured beside it: "
        f"stream, 10 objects {results['stream_ms_per_frame_thesis']['10']:.3f} ms/frame; "
        f"batch {results['batch_pair_frames_per_s_thesis'] / 1e6:.2f} M pair-frames/s. "
        "At 30 fps a frame arrives every 33.3 ms: the stream figures are also given as "
        "multiples of real time (33.3 ms / median).",
        "",
        "## Machine",
        "",
        f"- CPU: {m['cpu']}, {m['cores']} cores usable",
        f"- Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}",
        f"- {m['platform']}; OPENBLAS_CORETYPE={m['OPENBLAS_CORETYPE']}",
        f"- load average (1, 5, 15 min) when the run began: {load}; other processes on the"
        " machine slow every figure, so compare runs made on an idle machine",
        "",
        "## Summary",
        "",
        *_table(rows),
        "",
    ]
    missed = [r for r in rows if r.met is False]
    if missed:
        lines += ["## Missed targets: where the time goes", ""]
        for r in missed:
            lines += [f"### {r.name}", "", "cProfile, top entries by own time:", "", "```",
                      profiles.get(r.name, "(no profile)"), "```", ""]
    else:
        lines += ["All targets are met.", ""]
    extra = [name for name in profiles if name not in {r.name for r in missed}]
    if extra:
        lines += ["## Profiles", ""]
        for name in extra:
            lines += [f"### {name}", "", "```", profiles[name], "```", ""]
    lines.append(_METHOD)
    return "\n".join(lines).rstrip() + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs (a smoke test)")
    parser.add_argument("--profile-all", action="store_true",
                        help="add a profile of every benchmark, not only of missed targets")
    parser.add_argument("--no-write", action="store_true",
                        help="print only; do not write results.json and docs/performance.md")
    parser.add_argument("--results", type=Path, default=RESULTS, metavar="FILE",
                        help=f"where to write the JSON figures (default {RESULTS.name})")
    parser.add_argument("--report", type=Path, default=REPORT, metavar="FILE",
                        help="where to write the markdown report (default docs/performance.md)")
    args = parser.parse_args()
    t0 = time.perf_counter()
    load = machine_info()["load_average_1_5_15"]
    results, rows = _measure(args.quick)
    profiles: dict[str, str] = {}
    for r in rows:
        if r.profile is not None and (r.met is False or args.profile_all):
            print(f"profiling {r.name} ...", file=sys.stderr, flush=True)
            profiles[r.name] = _profile(r.profile)
    seconds = time.perf_counter() - t0
    results["machine"] = {**machine_info(), "load_average_1_5_15": load}
    print()
    print("\n".join(_table(rows)))
    if not args.no_write:
        atomic_write_text(args.results, json.dumps(results, indent=2) + "\n")
        atomic_write_text(
            args.report, _report(results, rows, profiles, seconds, args.quick, load)
        )
        print(f"\nwrote {args.results} and {args.report}")


if __name__ == "__main__":
    main()
