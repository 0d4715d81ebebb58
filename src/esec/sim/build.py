"""A scene under construction: the timeline, the objects' casts, the random generator and
the style its draws come from. Actions and primitives take one :class:`Build`."""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from esec.sim.model import Cast, SimObject
from esec.sim.style import Style
from esec.sim.timeline import Timeline

__all__ = ["UP", "Build", "Retry", "side"]

FloatArray = npt.NDArray[np.float64]

UP = np.array([0.0, 0.0, 1.0])


class Retry(Exception):  # noqa: N818 - a control-flow signal, not an error
    """The sampled layout does not work; draw another from the same generator."""


def side(axis: int, sign: float) -> FloatArray:
    """The unit vector ``sign`` along ``axis``."""
    v = np.zeros(3)
    v[axis] = sign
    return v


def colour(rng: np.random.Generator) -> str:
    # Any hue but red's: the hand is the only red cube (thesis ch. 5).
    hue = float(rng.uniform(0.08, 0.92))
    r, g, b = colorsys.hsv_to_rgb(hue, float(rng.uniform(0.4, 0.9)), float(rng.uniform(0.45, 0.95)))
    return f"#{round(r * 255):02x}{round(g * 255):02x}{round(b * 255):02x}"


@dataclass
class Build:
    """One scene being built. ``table_top`` is the height of the table's top face."""

    rng: np.random.Generator
    style: Style
    table_top: float
    tl: Timeline = field(default_factory=Timeline)
    objects: list[SimObject] = field(default_factory=list)
    oriented: list[bool] = field(default_factory=list)
    #: Pairs of object indices allowed to touch or interpenetrate besides the hand's grips
    #: (a knife in its target, a spoon in its container, a cover over its target).
    allowed: set[frozenset[int]] = field(default_factory=set)
    hand: int = -1
    table: int = -1
    #: How far the fingers of a grasp from above reach down the sides of each object the
    #: hand holds that way (metres).
    finger_depth: dict[int, float] = field(default_factory=dict)

    def u(self, r: tuple[float, float]) -> float:
        """A uniform draw from the range ``r``."""
        return float(self.rng.uniform(r[0], r[1]))

    def chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    def add(
        self,
        cast: Cast,
        size: npt.ArrayLike,
        centre: npt.ArrayLike = (0.0, 0.0, -5.0),
        visible: bool = True,
        oriented: bool = False,
        parent: int | None = None,
    ) -> int:
        i = self.tl.add(
            np.round(np.asarray(centre, dtype=np.float64), 5),
            np.round(np.asarray(size, dtype=np.float64), 4),
            visible,
        )
        col = "#ff0000" if cast == Cast.HAND else "#8b6b4a" if cast == Cast.GROUND else None
        if parent is not None:
            col = self.objects[parent].color
        self.objects.append(
            SimObject(
                str(i), cast, col or colour(self.rng), None if parent is None else str(parent)
            )
        )
        self.oriented.append(oriented)
        if cast == Cast.HAND:
            self.tl.hand = i
            self.hand = i
        elif cast == Cast.GROUND:
            self.table = i
        return i

    def remove_last(self) -> None:
        """Take back the object added last."""
        self.objects.pop()
        self.oriented.pop()
        self.tl.remove_last()

    def rest_on(self, i: int, xy: npt.ArrayLike, on: int | None = None) -> FloatArray:
        """The centre at which object ``i`` rests at ``xy`` on the table or on ``on``'s top."""
        base = self.table_top if on is None else self.tl.top(on)
        xy = np.asarray(xy, dtype=np.float64)
        return np.round(np.array([xy[0], xy[1], base + self.tl.half(i)[2]]), 5)

    def put(self, i: int, xy: npt.ArrayLike, on: int | None = None) -> None:
        """Lay out object ``i`` at rest at ``xy`` (before any motion)."""
        self.tl.place(i, self.rest_on(i, xy, on))

    def cube(self, lo_scale: float = 1.0, hi_scale: float = 1.0) -> FloatArray:
        """Edge lengths of a cube of the style's size range, scaled."""
        lo, hi = self.style.size
        return np.round(self.rng.uniform(lo * lo_scale, hi * hi_scale, size=3), 4)
