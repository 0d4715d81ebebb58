"""``benchmarks/run_all.py`` (``make bench``) writes the speed figures.

A smoke run with ``--quick`` (short runs, about a minute of CPU time): the JSON has the
issue's keys with positive medians and the report names the machine and every figure. No
timing is asserted: the figures depend on the machine.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_run_all_quick_writes_the_issue_keys_and_the_report(tmp_path: Path) -> None:
    results, report = tmp_path / "results.json", tmp_path / "performance.md"
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "run_all.py"), "--quick",
         "--results", str(results), "--report", str(report)],
        capture_output=True, text=True, check=False, cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    doc = json.loads(results.read_text())
    assert set(doc["stream_ms_per_frame"]) == {"5", "10", "20", "50"}
    assert set(doc["nn_query_ms"]) == {"1000", "10000", "100000"}
    scalars = ("stream_ms_per_frame_cluttered", "pointcloud_fps", "batch_pair_frames_per_s",
               "evaluate_300_s")
    values = [*doc["stream_ms_per_frame"].values(), *doc["nn_query_ms"].values(),
              *(doc[k] for k in scalars)]
    assert all(isinstance(v, float) and v > 0 for v in values)
    text = report.read_text()
    assert "## Machine" in text and "cores usable" in text
    rows = _summary(text)
    # Every figure of the summary is the JSON's figure, in its unit; a target row says
    # met exactly when the figure reaches the target.
    stream = doc["stream_ms_per_frame"]
    want = {
        "stream, 10 objects as boxes (median)": (f"{stream['10']:.3f} ms/frame", stream["10"],
                                                 0.5, True),
        "stream, 50 objects as boxes (median)": (f"{stream['50']:.3f} ms/frame", stream["50"],
                                                 2.0, True),
        "stream, 10 active + 40 distractors (median)": (
            f"{doc['stream_ms_per_frame_cluttered']:.3f} ms/frame",
            doc["stream_ms_per_frame_cluttered"], 0.5, True),
        "point clouds, 10 objects x 20k points (median)": (
            f"{doc['pointcloud_fps']:.1f} frames/s", doc["pointcloud_fps"], 60.0, False),
        "batch relations, one core": (
            f"{doc['batch_pair_frames_per_s'] / 1e6:.2f} M pair-frames/s",
            doc["batch_pair_frames_per_s"], 2e6, False),
        "NN query, 100000 chains (median)": (f"{doc['nn_query_ms']['100000']:.3f} ms",
                                             doc["nn_query_ms"]["100000"], 50.0, True),
    }
    for name, (shown, value, target, lower) in want.items():
        measured, _, status = rows[name]
        assert measured == shown, name
        assert status == ("met" if (value <= target if lower else value >= target)
                          else "MISSED"), name
    evaluate = next(k for k in rows if k.startswith("esec evaluate, "))
    assert evaluate.startswith(f"esec evaluate, {doc['evaluate_recordings']} recordings")
    assert rows[evaluate][0] == f"{doc['evaluate_300_s']:.1f} s"
    missed = [k for k, r in rows.items() if r[2] == "MISSED"]
    assert ("All targets are met." in text) == (not missed)
    for name in missed:
        assert f"### {name}" in text  # each missed target comes with its profile
    # The summary table is also printed.
    assert all(f"| {name}" in done.stdout for name in rows)


def _summary(text: str) -> dict[str, tuple[str, str, str]]:
    """figure -> (measured, target, status) of the report's summary table."""
    section = text.split("## Summary", 1)[1].split("\n## ", 1)[0]
    out = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0] not in ("figure", "") and not set(cells[0]) <= {"-"}:
            out[cells[0]] = (cells[1], cells[2], cells[3])
    return out


def test_the_diagnosis_aligns_an_extra_and_a_missed_column() -> None:
    import importlib.util

    import numpy as np

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "sim_vs_library.py"
    spec = importlib.util.spec_from_file_location("sim_vs_library", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    want = np.zeros((30, 4), dtype=np.int8)
    for c in range(4):
        want[c * 7 % 30:, c] = 1 + c  # four columns that differ in many cells
    # The same chain with one column seen twice (an extra, almost equal copy of column 1)
    # and without its last column.
    got = np.concatenate((want[:, :2], want[:, 1:2], want[:, 2:3]), axis=1)
    got[0, 2] = 9
    pairs = mod.alignment(got, want)
    assert pairs[:2] == [(0, 0), (1, 1)]
    assert set(pairs[2:]) == {(2, None), (3, 2), (None, 3)}
    assert mod.alignment(want, want) == [(c, c) for c in range(4)]


def test_sim_vs_library_param_changes_the_profile_and_refuses_a_bad_one() -> None:
    """``--param NAME=VALUE`` measures a changed rule on the same scenes: the summary names
    the change, and the chains differ from the profile's own (a GC/MA threshold of 1 mm
    turns every slow approach into Getting close); an unknown name or a bad value is one
    error line and exit 2, before any scene is simulated."""
    script = str(ROOT / "benchmarks" / "sim_vs_library.py")

    def run(*extra: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, script, "--per-class", "1", *extra],
                              capture_output=True, text=True, check=False, cwd=ROOT)

    own, changed = run(), run("--param", "trend_distance=0.001")
    assert own.returncode == 0 and changed.returncode == 0, changed.stderr
    assert "trend_distance=0.001" in changed.stdout
    assert "trend_distance" not in own.stdout
    # A value equal to the thesis' default is still a change of the profile.
    back = run("--param", "contact_release=0")
    assert back.returncode == 0 and "contact_release=0.0" in back.stdout

    def cols(out: str) -> list[str]:
        return [line.split()[6] for line in out.splitlines()[1:11]]

    assert cols(own.stdout) != cols(changed.stdout)
    for bad in ("bogus=1", "distance_threshold=x", "distance_threshold"):
        done = run("--param", bad)
        assert done.returncode == 2 and done.stdout == ""
        assert len(done.stderr.strip().splitlines()) == 1 and "--param" in done.stderr


def test_sim_vs_library_refuses_no_scenes() -> None:
    """``--per-class 0`` is one error line and exit 2 (it divided by zero at the end)."""
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "sim_vs_library.py"),
                           "--per-class", "0"], capture_output=True, text=True, check=False,
                          cwd=ROOT)
    assert done.returncode == 2 and done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1 and "--per-class" in done.stderr
