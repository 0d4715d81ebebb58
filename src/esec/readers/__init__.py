"""Readers of real tracker output: the KIT Bimanual Actions layout, MANIAC point clouds and
PCD files. Each returns a :class:`~esec.readers.take.Take` (a recording in metres plus what
the reader learnt), which extract/classify/predict/evaluate/episodes/convert accept."""

from __future__ import annotations

from esec.readers.take import Take

__all__ = ["FORMATS", "Take"]

#: The ``--from`` names of the readers.
FORMATS: tuple[str, ...] = ("kit-bimanual", "maniac", "maniac-graph")
