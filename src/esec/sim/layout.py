"""Layout: the table and the hand, free spots for the action's objects, distractors, and
the check that a sampled scene is physically clean.

A scene is rejected (and redrawn from the same generator) when the hand comes within
``BRUSH`` of an object it does not hold, or a carried object comes within it of anything
it is not meant to touch: a person does not brush other blocks on the way. These are the
simulator's own clearances, not the extractor's thresholds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from esec.geometry import aabb_from_cube, box_gap
from esec.sim.build import Build, Retry
from esec.sim.model import Cast

__all__ = ["BRUSH", "add_distractors", "is_clean", "spot_near", "stage", "work_spot"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: Closest the hand or a carried object passes anything it is not meant to touch.
BRUSH = 0.015
#: Free space around a distractor (from everything the action sweeps).
_DISTRACTOR_ROOM = 0.04
#: Deepest a hand presses into an object's box (a closing hand; primitives squeeze 0-2 mm).
_PRESS = 0.0025
#: Distances of the action's objects from the table's centre.
_AREA = (0.1, 0.42)


def stage(b: Build) -> None:
    """The table (the Ground; its top at ``b.table_top``) and the hand cube."""
    rng = b.rng
    size = np.round([rng.uniform(2.3, 3.2), rng.uniform(0.9, 1.6), 0.04], 4)
    b.add(Cast.GROUND, size, [0.0, 0.0, b.table_top - 0.02])
    hs = b.u(b.style.hand_size)
    b.add(Cast.HAND, [hs, hs, hs], [0.0, 0.0, b.table_top + 1.0])


def _fits(b: Build, xy: FloatArray, half: FloatArray, avoid: Sequence[int], room: float) -> bool:
    tx, ty = b.tl.half(b.table)[:2]
    if abs(xy[0]) + half[0] > tx - 0.05 or abs(xy[1]) + half[1] > ty - 0.05:
        return False
    for o in avoid:
        gap = np.abs(xy - b.tl.pos[o][:2]) - (half[:2] + b.tl.half(o)[:2])
        if np.all(gap < room):
            return False
    return True


def work_spot(b: Build, obj: int, avoid: Sequence[int] = (), room: float = 0.12) -> FloatArray:
    """A table spot for ``obj`` within reach (10-42 cm from the table's centre), its
    footprint ``room`` away from each of ``avoid``."""
    for _ in range(200):
        r = b.u(_AREA)
        a = b.u((0.0, 2.0 * np.pi))
        xy = np.array([r * np.cos(a), r * np.sin(a)])
        if _fits(b, xy, b.tl.half(obj), avoid, room):
            return xy
    raise Retry


def spot_near(
    b: Build, obj: int, ref: int, gap: tuple[float, float], avoid: Sequence[int] = ()
) -> FloatArray:
    """A table spot for ``obj`` beside ``ref``: apart from it by ``gap`` along one axis,
    overlapping it along the other, and clear of ``avoid``."""
    for _ in range(200):
        axis = int(b.rng.integers(0, 2))
        sign = 1.0 if b.chance(0.5) else -1.0
        xy = b.tl.pos[ref][:2].copy()
        xy[axis] += sign * (b.tl.half(ref)[axis] + b.tl.half(obj)[axis] + b.u(gap))
        other = 1 - axis
        slack = float(b.tl.half(ref)[other] + b.tl.half(obj)[other]) * 0.6
        xy[other] += b.u((-slack, slack))
        if _fits(b, xy, b.tl.half(obj), [o for o in avoid if o != ref], 0.06):
            return xy
    raise Retry


def _boxes(b: Build, centres: FloatArray, quats: FloatArray, visible: BoolArray) -> FloatArray:
    size = np.broadcast_to(np.array(b.tl.size), centres.shape)
    out = aabb_from_cube(centres, size, quats)
    out[~visible] = np.nan
    return out


def is_clean(
    b: Build, times: FloatArray, centres: FloatArray, quats: FloatArray, visible: BoolArray
) -> bool:
    """Whether the hand keeps ``BRUSH`` from all it does not hold and every object keeps it
    from all it is not meant to touch (resting on the table or on a support is meant)."""
    boxes = _boxes(b, centres, quats, visible)
    held = np.zeros(visible.shape, dtype=bool)
    for h in b.tl.holds:
        # Around a grip the hand is near its object by definition.
        held[(times >= h.start - 1.0) & (times <= h.end + 1.0), h.obj] = True
    touching = np.zeros(visible.shape, dtype=bool)
    for h in b.tl.holds:
        touching[(times >= h.start) & (times <= h.end), h.obj] = True
    hand = b.hand
    n = len(b.objects)
    for i in range(n):
        if i in (hand, b.table):
            continue
        both = visible[:, i] & visible[:, hand] & ~held[:, i]
        if np.any(box_gap(boxes[both, hand], boxes[both, i]) < BRUSH):
            return False
        # Near a grip, the hand may touch its object but never pass through it.
        near = visible[:, i] & visible[:, hand] & held[:, i] & ~touching[:, i]
        a, o = boxes[near, hand], boxes[near, i]
        depth = np.min(np.minimum(a[:, 3:], o[:, 3:]) - np.maximum(a[:, :3], o[:, :3]), axis=1)
        if np.any(depth > _PRESS):
            return False
    return bool(times[-1] <= 20.0)


def add_distractors(
    b: Build, times: FloatArray, centres: FloatArray, quats: FloatArray, visible: BoolArray
) -> list[int]:
    """Cubes of random size and colour on the table, clear of everything the action
    sweeps by 4 cm; sometimes two stacked (take down starts from a stack, so a stack must
    not tell the action, thesis ch. 5)."""
    boxes = _boxes(b, centres, quats, visible)
    active = [i for i in range(len(b.objects)) if i != b.table]
    swept = boxes[:, active].reshape(-1, 6)
    swept = swept[~np.isnan(swept[:, 0])]
    lo, hi = b.style.distractors
    want = int(b.rng.integers(lo, hi + 1))
    placed: list[int] = []
    stack = b.chance(0.5)
    for _ in range(300):
        if len(placed) >= want:
            break
        size = b.cube()
        i = b.add(Cast.DISTRACTOR, size)
        on = (
            placed[int(b.rng.integers(len(placed)))] if stack and placed and b.chance(0.5) else None
        )
        if on is not None:
            xy = b.tl.pos[on][:2] + b.rng.uniform(-0.01, 0.01, size=2)
        else:
            r = b.u((0.1, 0.75))
            a = b.u((0.0, 2.0 * np.pi))
            xy = np.array([r * np.cos(a), r * np.sin(a)])
        b.put(i, xy, on)
        c = b.tl.pos[i]
        box = np.concatenate((c - b.tl.half(i), c + b.tl.half(i)))
        ok = _fits(b, xy, b.tl.half(i), [p for p in placed if p != on], 0.02)
        if ok and swept.size:
            ok = float(np.min(box_gap(box[None, :], swept))) >= _DISTRACTOR_ROOM
        if not ok:
            b.remove_last()
            continue
        if on is not None:
            stack = False
        placed.append(i)
    return placed
