"""Actions that move one object onto, off or over another: put on top, take down, hide,
uncover (thesis ch. 5, "Action Types")."""

from __future__ import annotations

import numpy as np

from esec.sim import primitives as p
from esec.sim.actions.common import grip_face, side_overlap, top_p
from esec.sim.build import UP, Build
from esec.sim.layout import BRUSH, spot_near, work_spot
from esec.sim.model import Cast

__all__ = ["hide", "put_on_top", "take_down", "uncover"]

#: Share of scenes in which a cube is grasped from the top rather than from a side.
_TOP_P = 0.2


def _face(b: Build, obj: int, avoid: list[int]) -> tuple[int, float, float]:
    """Face and grip depth for lifting ``obj``: small cubes are taken from the top when
    the hand's fingers can close around them."""
    axis, sign = grip_face(b, obj, avoid, top_p=top_p(b, obj, _TOP_P))
    overlap = side_overlap(b, obj, top=axis == 2)
    return axis, sign, overlap


def put_on_top(b: Build) -> None:
    """Put a cube on top of another: grasp, carry over, set down on its top, let go."""
    tool = b.add(Cast.TOOL, b.cube())
    target = b.add(Cast.TARGET, b.cube())
    b.put(tool, work_spot(b, tool))
    b.put(target, work_spot(b, target, [tool], room=0.12))
    p.enter(b, [tool, target])
    axis, sign, overlap = _face(b, tool, [target])
    p.grasp(b, tool, axis, sign, overlap)
    room = np.maximum(b.tl.half(target)[:2] - 0.3 * b.tl.half(tool)[:2], 0.0)
    xy = b.tl.pos[target][:2] + b.rng.uniform(-room, room)
    p.carry_to(b, tool, b.rest_on(tool, xy, on=target))
    p.let_go(b, tool)
    p.retreat(b, tool, upward=axis == 2)


def take_down(b: Build) -> None:
    """Take a cube down from a stack and put it on the table beside it."""
    target = b.add(Cast.TARGET, b.cube())
    tool = b.add(Cast.TOOL, b.cube())
    b.put(target, work_spot(b, target))
    room = np.maximum(b.tl.half(target)[:2] - 0.3 * b.tl.half(tool)[:2], 0.0)
    b.put(tool, b.tl.pos[target][:2] + b.rng.uniform(-room, room), on=target)
    p.enter(b, [tool, target])
    axis, sign, overlap = _face(b, tool, [])
    p.grasp(b, tool, axis, sign, overlap)
    spot = spot_near(b, tool, target, (0.03, 0.15))
    p.carry_to(b, tool, b.rest_on(tool, spot))
    p.let_go(b, tool)
    p.retreat(b, tool, upward=axis == 2)


def _cover_for(b: Build, target: int) -> int:
    """A cover: a box larger than the target by 2-5 cm across and 1.5-4 cm in height."""
    t = b.tl.size[target]
    size = t + np.array([*b.rng.uniform(0.02, 0.05, size=2), b.u((0.015, 0.04))])
    return b.add(Cast.TOOL, size)


def hide(b: Build) -> None:
    """Put a cover over a cube: the cube is out of sight once the cover is down."""
    target = b.add(Cast.TARGET, b.cube())
    cover = _cover_for(b, target)
    b.allowed.add(frozenset((cover, target)))
    b.put(cover, work_spot(b, cover))
    b.put(target, work_spot(b, target, [cover], room=0.12))
    p.enter(b, [cover, target])
    axis, sign = grip_face(b, cover, [target])
    p.grasp(b, cover, axis, sign, side_overlap(b, cover))
    room = np.maximum(b.tl.half(cover)[:2] - b.tl.half(target)[:2] - 0.004, 0.0)
    xy = b.tl.pos[target][:2] + b.rng.uniform(-room, room)
    # Down over the target from straight above it.
    clear = float(b.tl.size[target][2]) + b.u((0.02, 0.05))
    p.carry_to(b, cover, b.rest_on(cover, xy), hover=clear)
    p.let_go(b, cover)
    p.retreat(b, cover, upward=b.chance(0.5))


def uncover(b: Build) -> None:
    """Lift a cover off a cube and put it down beside it: the cube comes into sight."""
    target = b.add(Cast.TARGET, b.cube())
    cover = _cover_for(b, target)
    b.allowed.add(frozenset((cover, target)))
    b.put(target, work_spot(b, target))
    room = np.maximum(b.tl.half(cover)[:2] - b.tl.half(target)[:2] - 0.004, 0.0)
    b.put(cover, b.tl.pos[target][:2] + b.rng.uniform(-room, room))
    p.enter(b, [cover, target])
    axis, sign = grip_face(b, cover, [])
    p.grasp(b, cover, axis, sign, side_overlap(b, cover))
    # Straight up until the cover's rim clears the target's top.
    hand = b.tl.pos[b.hand]
    up = float(b.tl.size[target][2]) + BRUSH + b.u((0.01, 0.05))
    p.fine_move(b, hand + UP * up)
    spot = spot_near(b, cover, target, (0.03, 0.15))
    p.carry_to(b, cover, b.rest_on(cover, spot))
    p.let_go(b, cover)
    p.retreat(b, cover, upward=b.chance(0.5))
