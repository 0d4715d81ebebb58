"""Actions with a tool on a target: chop, cut (the target falls apart in two pieces) and
stir (a spoon in a container), thesis ch. 5."""

from __future__ import annotations

import numpy as np

from esec.sim import primitives as p
from esec.sim.actions.common import grip_face, side_overlap
from esec.sim.build import UP, Build, Retry, side
from esec.sim.layout import spot_near, work_spot
from esec.sim.model import Cast

__all__ = ["chop", "cut", "stir"]


def _knife_and_target(b: Build) -> tuple[int, int, int]:
    """A board-like target and a thin knife, both on the table; the cut axis is the
    knife's thin one."""
    lo, hi = b.style.size
    t_size = [
        max(0.06, b.u((1.4 * lo, 1.8 * hi))),
        max(0.06, b.u((1.4 * lo, 1.8 * hi))),
        b.u((0.025, 0.06)),
    ]
    target = b.add(Cast.TARGET, t_size)
    cut_axis = int(b.rng.integers(0, 2))
    k = np.zeros(3)
    k[cut_axis] = b.u((0.01, 0.02))
    k[1 - cut_axis] = b.u((0.03, 0.06))
    k[2] = float(b.tl.size[target][2]) + b.u((0.05, 0.09))
    knife = b.add(Cast.TOOL, k)
    b.allowed.add(frozenset((knife, target)))
    b.put(knife, work_spot(b, knife))
    b.put(target, work_spot(b, target, [knife], room=0.12))
    return knife, target, cut_axis


def _over_target(b: Build, knife: int, target: int, cut_axis: int) -> np.ndarray:
    """Where the knife goes down: off the target's middle along the cut axis (one piece
    larger than the other), inside its footprint along the blade."""
    half_t = b.tl.half(target)
    half_k = b.tl.half(knife)
    xy = b.tl.pos[target][:2].copy()
    lim = half_t[cut_axis] - half_k[cut_axis] - 0.012
    if lim <= 0.01:
        raise Retry
    xy[cut_axis] += (1.0 if b.chance(0.5) else -1.0) * b.u((0.01, lim))
    blade = 1 - cut_axis
    room = max(half_t[blade] - half_k[blade] - 0.01, 0.0)
    xy[blade] += b.u((-room, room))
    return xy


def _split(b: Build, knife: int, target: int, cut_axis: int) -> None:
    """The target falls apart at the knife into two pieces; the smaller slides away a
    little."""
    c = b.tl.pos[target]
    lo = c[cut_axis] - b.tl.half(target)[cut_axis]
    hi = c[cut_axis] + b.tl.half(target)[cut_axis]
    cut = float(b.tl.pos[knife][cut_axis])
    pieces = []
    for a, z in ((lo, cut), (cut, hi)):
        size = b.tl.size[target].copy()
        size[cut_axis] = z - a
        centre = c.copy()
        centre[cut_axis] = 0.5 * (a + z)
        i = b.add(Cast.PIECE, size, centre, visible=False, parent=target)
        pieces.append(i)
    small = (
        pieces[0] if b.tl.size[pieces[0]][cut_axis] < b.tl.size[pieces[1]][cut_axis] else pieces[1]
    )
    away = -1.0 if small == pieces[0] else 1.0
    b.tl.place(small, b.tl.pos[small] + side(cut_axis, away) * b.u((0.003, 0.015)))
    for i in pieces:
        b.allowed.add(frozenset((knife, i)))
        b.tl.show(i, True)
    b.tl.show(target, False)


def _take_knife(b: Build, knife: int, target: int, sink: float) -> None:
    axis, sign = grip_face(b, knife, [target])
    p.grasp(b, knife, axis, sign, side_overlap(b, knife, below=sink))


def _put_aside(b: Build, knife: int, ref: int) -> None:
    hand = b.tl.pos[b.hand]
    rise = max(0.0, b.tl.top(ref) - b.tl.bottom(knife)) + b.u((0.01, 0.04))
    p.fine_move(b, hand + UP * rise)
    spot = spot_near(
        b,
        knife,
        ref,
        (0.04, 0.15),
        [i for i in range(len(b.objects)) if b.objects[i].cast == Cast.PIECE],
    )
    p.carry_to(b, knife, b.rest_on(knife, spot))
    p.let_go(b, knife)
    p.retreat(b, knife)


def chop(b: Build) -> None:
    """Chop: the knife is set on the target, strikes into it and is pressed on through to
    the table, comes back up to the target's top, and the target falls apart under it; the
    knife is lifted off the pieces and put aside (thesis ch. 5, "Chop": once the target is
    divided the tool untouches the pieces; Fig. 5.19: the blade is inside the target, on
    the table, back on the target's top, and only then is the target divided)."""
    knife, target, cut_axis = _knife_and_target(b)
    p.enter(b, [knife, target])
    _take_knife(b, knife, target, float(b.tl.size[target][2]))
    xy = _over_target(b, knife, target, cut_axis)
    on_top = b.rest_on(knife, xy, on=target)
    p.carry_to(b, knife, on_top)
    # The knife rests on the target before the strike (Fig. 5.19: object 1 touches object
    # 2, then starts to penetrate it): a rest of its own, not a passing touch.
    b.tl.hold(b.u((0.4, 1.0)))
    depth = float(b.tl.size[target][2])
    p.strike_through(b, depth, b.u((0.3, 0.7)))
    p.pause(b)
    _split(b, knife, target, cut_axis)
    b.tl.hold(b.u((0.05, 0.3)))
    _put_aside(b, knife, target)


def cut(b: Build) -> None:
    """Cut: the knife is set on the target, saws its way down into it and is drawn back up
    to its top, and the target falls apart under it; the knife is lifted off the pieces and
    put aside (thesis ch. 5, "Cut"; Fig. 5.20: the blade is inside the target, back on its
    top, and only then is the target divided)."""
    knife, target, cut_axis = _knife_and_target(b)
    depth = float(b.tl.size[target][2]) * b.u((0.4, 0.7))
    p.enter(b, [knife, target])
    _take_knife(b, knife, target, depth)
    xy = _over_target(b, knife, target, cut_axis)
    # The blade lands sawing: the first touch is already a stroke along the target's
    # surface (Fig. 5.20: object 1 starts moving on the surface of object 2), unlike the
    # chop, whose knife rests on the target before it strikes. So the carry ends a little
    # above the top and the strokes begin there: every carry comes to rest where it ends,
    # and one that ended on the top would set the blade down at rest.
    hover = b.u((0.01, 0.03))
    p.carry_to(b, knife, b.rest_on(knife, xy, on=target) + UP * hover)
    blade = side(1 - cut_axis, 1.0)
    # The blade saws along its length within the target's footprint.
    along = 1 - cut_axis
    room = float(b.tl.half(target)[along] - b.tl.half(knife)[along]) - abs(
        float(xy[along] - b.tl.pos[target][along])
    )
    amp = min(b.u(b.style.loop_amp), 0.5 * room - 0.001)
    if amp < 0.003:
        raise Retry
    freq = b.u(b.style.loop_freq) * 0.6
    # Fig. 5.20, Fixed-moving together throughout: the blade comes down stroking onto the
    # top and on into the target in one descent (a descent that stopped on the top would
    # halt the blade there: the chop's rest), is drawn back up to the top and saws there
    # until the target falls apart under it (on the top its strokes dip a few millimetres,
    # p.saw: the blade scores the surface).
    p.saw(b, blade * amp, freq, [
        (hover + depth, b.u((1.0, 2.0))),
        (hover, b.u((0.4, 0.8))),
        (hover, b.u((0.3, 0.6))),
    ])
    _split(b, knife, target, cut_axis)
    b.tl.hold(b.u((0.05, 0.3)))
    _put_aside(b, knife, target)


def stir(b: Build) -> None:
    """Stir: a spoon is put into a container, goes round in it and is put aside."""
    lo, hi = b.style.size
    cont = b.add(
        Cast.TARGET,
        [
            b.u((max(0.08, 1.5 * lo), max(0.1, 1.6 * hi))),
            b.u((max(0.08, 1.5 * lo), max(0.1, 1.6 * hi))),
            b.u((0.04, 0.09)),
        ],
    )
    depth = b.u((0.015, float(b.tl.size[cont][2]) - 0.01))
    spoon = b.add(
        Cast.TOOL,
        [b.u((0.012, 0.025)), b.u((0.012, 0.025)), float(b.tl.size[cont][2]) + b.u((0.06, 0.1))],
    )
    b.allowed.add(frozenset((spoon, cont)))
    b.put(spoon, work_spot(b, spoon))
    b.put(cont, work_spot(b, cont, [spoon], room=0.12))
    p.enter(b, [spoon, cont])
    axis, sign = grip_face(b, spoon, [cont])
    p.grasp(b, spoon, axis, sign, side_overlap(b, spoon, below=depth))
    room = b.tl.half(cont)[:2] - b.tl.half(spoon)[:2] - 0.004
    radius = min(b.u(b.style.loop_amp), 0.45 * float(np.min(room)))
    if radius < 0.004:
        raise Retry
    ang = b.u((0.0, 2.0 * np.pi))
    u = np.array([np.cos(ang), np.sin(ang), 0.0])
    v = np.cross(UP, u)
    # The loop sweeps ±radius along u and [0, 2 radius] along v from where it starts.
    start = b.tl.pos[cont][:2] - v[:2] * radius
    rest = np.array([*start, b.tl.top(cont) - depth + b.tl.half(spoon)[2]])
    # The spoon is set on the container's top and rests there before it goes in, and
    # rests there again when it comes out (the printed stir: "object 1 touches object 2
    # on top" and "object 1 rests on top of object 2", halting, around the stirring).
    rim = b.rest_on(spoon, start, on=cont)
    p.carry_to(b, spoon, rim)
    b.tl.hold(b.u((0.3, 0.6)))
    hand_off = b.tl.pos[b.hand] - b.tl.pos[spoon]
    p.fine_move(b, rest + hand_off)
    p.loops(
        b,
        u * radius,
        v * radius,
        cycles=float(b.rng.integers(2, 4)),
        freq=b.u(b.style.loop_freq) * 0.5,
    )
    p.fine_move(b, rim + hand_off)
    b.tl.hold(b.u((0.3, 0.6)))
    _put_aside(b, spoon, cont)
