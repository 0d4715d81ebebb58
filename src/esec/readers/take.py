"""A take read from a tracker's own layout: the recording plus what the reader learnt."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from esec.ground import Ground
from esec.recording import Recording

__all__ = ["Take", "repairs_over_takes"]


@dataclass(frozen=True, eq=False)
class Take:
    """One take of a real data set, converted to metres.

    ``recording`` has every tracked object plus, where the data has no table, the inferred
    Ground (``role: ground``); no object carries ``role: hand`` (a bimanual take has two:
    ``hands`` maps ``"right"``/``"left"`` to their object ids and the episode analysis makes
    each in turn the Hand). Extracting ``recording`` itself infers a Hand by the thesis'
    Table 1 rule; :func:`esec.episodes.recording_of_take` gives the take with one hand
    declared, as the commands read it. ``frame_numbers[f]`` is the data set's frame
    number of recording frame ``f`` (frames missing from the data leave gaps).
    ``classes`` maps object ids to the data set's class name (``None`` for an unknown
    class). ``notes`` lists what the reader tolerated (misspelled classes, missing frames,
    unit and axis decisions).
    """

    recording: Recording
    frame_numbers: npt.NDArray[np.int64]
    hands: Mapping[str, str] = field(default_factory=dict)
    classes: Mapping[str, str | None] = field(default_factory=dict)
    ground: Ground | None = None
    units: str = "m"
    notes: tuple[str, ...] = ()

    @property
    def source(self) -> str:
        return self.recording.source

    def frame_number(self, f: int) -> int:
        """The data set's frame number of recording frame ``f``."""
        return int(self.frame_numbers[f])

    def describe(self) -> str:
        """Lines saying what was read and decided (hands, ground, units, notes)."""
        rec = self.recording
        units = "m" if self.units == "m" else f"{self.units} (converted to m)"
        lines = [f"{rec.source}: {rec.n_frames} frames at {rec.fps:g} fps, "
                 f"{rec.n_objects} objects, units {units}, up {rec.up}"]
        hands = ", ".join(f"{k}: {v}" for k, v in self.hands.items()) or "none recognised"
        lines.append(f"hands: {hands}")
        if self.ground is not None:
            lines.append(f"ground: {self.ground.how}")
        lines.extend(f"note: {n}" for n in self.notes)
        return "\n".join(lines)


def repairs_over_takes(takes: Sequence[Take]) -> dict[str, int]:
    """Each repair the reader made (``Take.notes``) with the number of takes it was made
    in, the numbers in it read as N: the same repair in several takes is one entry."""
    counts: dict[str, int] = {}
    for take in takes:
        for note in take.notes:
            key = re.sub(r"\d+", "N", note)
            counts[key] = counts.get(key, 0) + 1
    return counts
