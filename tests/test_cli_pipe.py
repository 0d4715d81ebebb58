"""A reader that stops reading (``esec ... | head``): the command ends quietly with exit
status 0 every time, whether the closed pipe is met by the command or at the final flush
(run as a real process)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

import esec


def _bouncing_hand(path: Path) -> Path:
    """A hand that taps a cube on a table 150 times: a chain of hundreds of columns, whose
    JSON form is far larger than a pipe's buffer."""
    n = 1200
    t = np.arange(n)
    table = np.tile([-1.0, -1.0, -0.05, 1.0, 1.0, 0.0], (n, 1))
    cube = np.tile([-0.05, -0.05, 0.0, 0.05, 0.05, 0.1], (n, 1))
    lift = np.where((t // 4) % 2 == 0, 0.0, 0.05)  # on the cube's top, then 5 cm above
    hand = np.stack([np.full(n, -0.04), np.full(n, -0.04), 0.1 + lift,
                     np.full(n, 0.04), np.full(n, 0.04), 0.18 + lift], axis=1)
    rec = esec.recording_from_boxes(
        ["table", "hand", "cube"], np.stack([table, hand, cube], axis=1), fps=30.0,
        roles={"hand": "hand", "ground": "table"},
    )
    esec.write_recording(rec, path)
    return path


def test_a_closed_pipe_ends_the_command_quietly(tmp_path: Path) -> None:
    rec = _bouncing_hand(tmp_path / "taps.json")
    whole = subprocess.run([sys.executable, "-m", "esec", "extract", "--json",
                            "--profile", "thesis", str(rec)],
                           capture_output=True, timeout=120, check=True)
    assert len(whole.stdout) > 2 * 65536  # the pipe fills: the writer meets the closed end
    for _ in range(3):
        proc = subprocess.Popen(
            [sys.executable, "-m", "esec", "extract", "--json", "--profile", "thesis",
             str(rec)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
        )
        assert proc.stdout is not None and proc.stderr is not None
        assert proc.stdout.read(10)  # the first bytes, then the reader goes away
        proc.stdout.close()
        err = proc.stderr.read()
        assert proc.wait(timeout=120) == 0
        assert err == b""


def test_a_progress_label_keeps_the_end_of_a_long_path() -> None:
    from esec.cli._common import _short_label

    long = "reading /work/zed/zed_data/zed_derived_data/subject_3/task_1_k_cooking/take_0"
    short = _short_label(long)
    assert len(short) <= 32 and short.startswith("reading .../") and short.endswith("take_0")
    assert _short_label("checking ep_all") == "checking ep_all"
