"""The fuzz harness itself: it must notice each kind of failure it claims to count."""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Callable, Sequence

import numpy as np
import pytest

import esec.cli
from fuzz_harness import Sandbox, run_case


def _with_main(monkeypatch: pytest.MonkeyPatch, fake: Callable[[Sequence[str]], int]) -> None:
    monkeypatch.setattr(esec.cli, "main", fake)


def _traceback(argv: Sequence[str]) -> int:
    raise OverflowError("int too large to convert to float")


def _warning(argv: Sequence[str]) -> int:
    with np.errstate(over="warn"):
        np.float64(1e308) * 10
    return 0


def _two_lines(argv: Sequence[str]) -> int:
    print("esec: error: one\nesec: error: two", file=sys.stderr)
    return 2


def _slow(argv: Sequence[str]) -> int:
    time.sleep(5)
    return 0


def _memory(argv: Sequence[str]) -> int:
    raise MemoryError


def _exit_one(argv: Sequence[str]) -> int:
    return 1


@pytest.mark.parametrize(("fake", "outcome"), [
    (_traceback, "traceback"), (_warning, "warning"), (_two_lines, "bad-output"),
    (_memory, "memory"), (_exit_one, "bad-exit"),
])
def test_each_failure_is_noticed(monkeypatch: pytest.MonkeyPatch,
                                 fake: Callable[[Sequence[str]], int], outcome: str) -> None:
    _with_main(monkeypatch, fake)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the harness records them itself
        assert run_case(["validate", "x"], 30)["outcome"] == outcome


def test_a_slow_case_is_a_timeout(monkeypatch: pytest.MonkeyPatch) -> None:
    _with_main(monkeypatch, _slow)
    result = run_case(["validate", "x"], 0.2)
    assert result["outcome"] == "timeout" and result["seconds"] < 4


def test_the_sandbox_runs_the_real_command_line(tmp_path: object) -> None:
    box = Sandbox()
    try:
        bad = box.run(["validate", "/nonexistent/r.json"])
        assert bad["outcome"] == "ok" and bad["code"] == 2
        assert bad["stderr"] == "esec: error: /nonexistent/r.json: no such file\n"
        usage = box.run(["validate", "--no-such-option"])
        assert usage["outcome"] == "ok" and usage["code"] == 2
    finally:
        box.close()
