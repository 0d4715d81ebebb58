"""The scene model: what the simulator knows about a scene before any tracker sees it.

Everything here is world truth in the simulator's own frame (metres, seconds, ``+z`` up,
the table top at ``table_top``): per frame the oriented box of every object, which objects
are in view, and which object the hand holds when. Trackers (:mod:`esec.sim.trackers`)
turn it into what a recording would show; :func:`esec.sim.recording_from_scene` writes it
in world axes (``up``).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
import numpy.typing as npt

from esec.geometry import aabb_from_cube

__all__ = ["Cast", "Hold", "Scene", "SimObject"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


class Cast(StrEnum):
    """What an object is for the action (thesis roles: the tool is 1, the target 2)."""

    HAND = "hand"
    GROUND = "ground"
    TOOL = "tool"
    TARGET = "target"
    PIECE = "piece"
    DISTRACTOR = "distractor"


@dataclass(frozen=True)
class SimObject:
    """One object of a scene: its id, its cast, display colour and, for a fragment, the id
    of the object it came from."""

    id: str
    cast: Cast
    color: str
    parent: str | None = None


@dataclass(frozen=True)
class Hold:
    """The hand touches ``obj`` (an object index) from ``start`` to ``end`` seconds: it
    grips, pushes or tips it. Trackers use it for the faults that happen at contacts."""

    obj: int
    start: float
    end: float


@dataclass(frozen=True, eq=False)
class Scene:
    """A simulated scene before noise.

    ``centres (F, N, 3)``, ``sizes (N, 3)`` full edge lengths, ``quats (F, N, 4)`` w x y z,
    ``visible (F, N)`` (in the tracked area and not hidden); ``oriented[n]``: the object
    rotates and is written as a ``cube``. ``up`` is the world axis that the simulator's
    ``+z`` becomes in the written recording.
    """

    action: str
    style: str
    fps: float
    up: str
    table_top: float
    objects: tuple[SimObject, ...]
    times: FloatArray
    centres: FloatArray
    sizes: FloatArray
    quats: FloatArray
    visible: BoolArray
    oriented: BoolArray
    holds: tuple[Hold, ...] = ()

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(o.id for o in self.objects)

    def index(self, cast: Cast | str) -> int:
        """Index of the first object cast as ``cast``."""
        for i, o in enumerate(self.objects):
            if o.cast == cast:
                return i
        raise KeyError(str(cast))

    def boxes(self) -> FloatArray:
        """Axis-aligned boxes ``(F, N, 6)`` around the oriented boxes, NaN where not visible."""
        sizes = np.broadcast_to(self.sizes, self.centres.shape)
        out = aabb_from_cube(self.centres, sizes, self.quats)
        out[~self.visible] = np.nan
        return out

    def held(self) -> BoolArray:
        """``(F, N)``: whether the hand touches object ``n`` in frame ``f``."""
        out = np.zeros(self.visible.shape, dtype=bool)
        for h in self.holds:
            out[(self.times >= h.start) & (self.times < h.end), h.obj] = True
        return out
