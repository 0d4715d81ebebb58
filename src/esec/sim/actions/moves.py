"""Actions that move one object without a second: lay, push, shake (thesis ch. 5)."""

from __future__ import annotations

import numpy as np

from esec.sim import primitives as p
from esec.sim.actions.common import grip_face, side_overlap, top_p
from esec.sim.build import UP, Build, Retry, side
from esec.sim.layout import BRUSH, work_spot
from esec.sim.model import Cast

__all__ = ["lay", "push", "shake"]


def lay(b: Build) -> None:
    """Tip a standing block over onto its side: it turns about its bottom edge, away from
    the hand, and keeps touching the table."""
    w = b.u(b.style.size)
    h = min(max(w * b.u((1.6, 2.4)), float(b.tl.size[b.hand][2]) + 0.03), 0.25)
    tool = b.add(Cast.TOOL, [w, b.u(b.style.size), h], oriented=True)
    b.put(tool, work_spot(b, tool))
    p.enter(b, [tool])
    axis, sign = grip_face(b, tool)
    p.grasp(b, tool, axis, sign, side_overlap(b, tool), carry=False)
    p.tip_over(b, tool, axis, sign)
    # The hand stops with the block lying before it lets go (the printed lay: "the hand
    # stops moving object 1", a column of its own, before "the hand untouches object 1").
    b.tl.hold(b.u((0.4, 1.0)))
    p.let_go(b, tool)
    p.retreat(b, tool, upward=True)


def push(b: Build) -> None:
    """Push a block along the table with the hand on one of its sides."""
    tool = b.add(Cast.TOOL, b.cube())
    b.put(tool, work_spot(b, tool))
    p.enter(b, [tool])
    axis, sign = grip_face(b, tool)
    # Low on the side, clear of the table.
    overlap = side_overlap(b, tool)
    p.grasp(b, tool, axis, sign, overlap)
    length = b.u((0.08, 0.3))
    end = b.tl.pos[tool][:2] - side(axis, sign)[:2] * length
    tx, ty = b.tl.half(b.table)[:2]
    if abs(end[0]) > tx - 0.1 or abs(end[1]) > ty - 0.1:
        raise Retry
    p.push_off(b, tool, -side(axis, sign), length)
    p.retreat(b, tool, backed_off=True)


def shake(b: Build) -> None:
    """Lift a block, shake it in the air and put it back down near where it was."""
    tool = b.add(Cast.TOOL, b.cube())
    b.put(tool, work_spot(b, tool))
    p.enter(b, [tool])
    axis, sign = grip_face(b, tool, top_p=top_p(b, tool, 0.2))
    p.grasp(b, tool, axis, sign, side_overlap(b, tool, top=axis == 2))
    home = b.tl.pos[tool].copy()
    p.free_move(b, b.tl.pos[b.hand] + UP * (BRUSH + b.u(b.style.lift) * 1.5))
    ang = b.u((0.0, 2.0 * np.pi))
    across = np.array([np.cos(ang), np.sin(ang), 0.0])
    amp = b.u(b.style.loop_amp) * 1.5
    u = across * amp
    v = UP * amp * b.u((0.3, 0.8))
    p.loops(b, u, v, cycles=float(b.rng.integers(2, 6)), freq=b.u(b.style.loop_freq))
    xy = home[:2] + b.rng.uniform(-0.03, 0.03, size=2)
    p.carry_to(b, tool, b.rest_on(tool, xy), lift=b.u((0.0, 0.02)))
    p.let_go(b, tool)
    p.retreat(b, tool, upward=axis == 2)
