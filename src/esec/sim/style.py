"""Styles: how a person moves, as ranges of the motion primitives' parameters.

Two styles with disjoint ranges (``a``: small objects, slow, straight-ish moves and short
pauses; ``b``: large objects, brisk, curved moves and long pauses) make a domain shift for
the cross-domain experiment: a recogniser trained on one style and tested on the other
must rely on what the actions have in common. ``mixed`` draws one of the two per scene.
Every action draws its motion from the same ranges, so neither the timing nor the shape
of the hand's path tells the action.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import StrEnum
from typing import Final

from esec.errors import ParameterError

__all__ = ["STYLES", "Style", "StyleName", "style_named"]

Range = tuple[float, float]


class StyleName(StrEnum):
    """The names of ``esec simulate --style``."""

    A = "a"
    B = "b"
    MIXED = "mixed"


@dataclass(frozen=True)
class Style:
    """Ranges ``(low, high)`` of the primitives' parameters; lengths in metres, times in
    seconds, speeds in m/s. One value of each is drawn per move (per scene for sizes)."""

    name: str
    #: Peak speed of free hand moves (a minimum-jerk move of length L lasts 1.875 L / v).
    peak_speed: Range
    #: Peak speed of the last part of an approach, of a put down and of a push.
    fine_speed: Range
    #: Sideways bulge of a free move's path, as a share of its length (the side is random).
    curvature: Range
    #: Still pauses after a grasp, before a release and between phases.
    pause: Range
    #: Hesitations: a stop on the way to an object, taken with probability ``hesitate_p``.
    hesitation: Range
    hesitate_p: float
    #: Probability of letting go and grasping again right after the first grasp.
    regrasp_p: float
    #: Edge lengths of the manipulated cubes (containers, covers and targets are derived).
    size: Range
    #: Edge length of the hand cube.
    hand_size: Range
    #: Height by which a carried object clears everything on its way.
    lift: Range
    #: Distance of the pre-grasp point from the object's face.
    standoff: Range
    #: Frequency and amplitude of shaking, stirring and sawing loops.
    loop_freq: Range
    loop_amp: Range
    #: Number of distractor cubes.
    distractors: tuple[int, int]
    #: How far the hand backs off from the last object it touched before it moves away.
    backoff: Range
    #: Probability that the hand leaves the tracked area at the end (Absent).
    absent_p: float

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, tuple) and not (len(v) == 2 and 0 <= v[0] <= v[1]):
                raise ParameterError(f"style {self.name} {f.name}: expected (low, high), got {v}")


STYLES: Final[dict[StyleName, Style]] = {
    StyleName.A: Style(
        name="a",
        peak_speed=(0.35, 0.7),
        fine_speed=(0.06, 0.14),
        curvature=(0.02, 0.15),
        pause=(0.1, 0.35),
        hesitation=(0.1, 0.3),
        hesitate_p=0.3,
        regrasp_p=0.15,
        size=(0.02, 0.065),
        hand_size=(0.055, 0.07),
        lift=(0.05, 0.11),
        standoff=(0.02, 0.05),
        loop_freq=(1.2, 2.2),
        loop_amp=(0.012, 0.025),
        distractors=(2, 5),
        backoff=(0.015, 0.04),
        absent_p=0.3,
    ),
    StyleName.B: Style(
        name="b",
        peak_speed=(0.8, 1.5),
        fine_speed=(0.16, 0.35),
        curvature=(0.2, 0.45),
        pause=(0.4, 0.9),
        hesitation=(0.35, 0.7),
        hesitate_p=0.5,
        regrasp_p=0.3,
        size=(0.07, 0.12),
        hand_size=(0.075, 0.095),
        lift=(0.13, 0.28),
        standoff=(0.06, 0.12),
        loop_freq=(2.5, 4.0),
        loop_amp=(0.03, 0.05),
        distractors=(5, 9),
        backoff=(0.045, 0.09),
        absent_p=0.5,
    ),
}


def style_named(name: str | StyleName) -> StyleName:
    """The style of a name (``a``, ``b``, ``mixed``); anything else is an error."""
    try:
        return StyleName(name)
    except ValueError:
        raise ParameterError(
            f"unknown style {name!r}; expected one of {', '.join(s.value for s in StyleName)}"
        ) from None
