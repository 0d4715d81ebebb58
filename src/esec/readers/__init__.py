"""Readers of real tracker output: the KIT Bimanual Actions layout, MANIAC point clouds and
PCD files. Each returns a :class:`~esec.readers.take.Take` (a recording in metres plus what
the reader learnt), which extract/classify/predict/evaluate/episodes/convert accept."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__all__ = ["FORMATS", "Take"]

#: The ``--from`` names of the readers.
FORMATS: tuple[str, ...] = ("kit-bimanual", "maniac", "maniac-graph")

if TYPE_CHECKING:
    from esec.readers.take import Take


def __getattr__(name: str) -> Any:
    # Take (and numpy under it) loads on first use: the command line reads FORMATS when it
    # declares its options, also for ``--help``.
    if name == "Take":
        from esec.readers.take import Take

        return Take
    raise AttributeError(f"module 'esec.readers' has no attribute {name!r}")
