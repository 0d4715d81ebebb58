"""The progress callback of long library functions: ``progress(done, total)`` after each
unit of work. Library code never prints; the CLI turns the calls into a bar on a terminal."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["ProgressCallback", "no_progress"]

ProgressCallback = Callable[[int, int], None]


def no_progress(done: int, total: int) -> None:
    """The default callback: report nothing."""
