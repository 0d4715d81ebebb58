"""The shared pool of hand motions every action is made of.

Free moves follow the minimum-jerk profile (Flash & Hogan 1985) along a path that bulges to
a random side; the peak speed ``v`` of a move of length ``L`` gives its duration
``T = 1.875 L / v`` (the profile's peak speed is 1.875 times its mean). A grasp is a free
move to a pre-grasp point beside the object, perhaps a hesitation, and a slow final
approach to contact; now and then the hand lets go and grasps again. Carrying lifts the
object clear of everything on a smooth arc and sets it down, either in one move or with a
slow last descent. A retreat backs off and moves back to rest beyond arm's reach, where
the hand started; sometimes the hand leaves the tracked area. All parameters come from
the scene's :class:`~esec.sim.style.Style`, the same ranges for every action.
"""

from __future__ import annotations

from collections.abc import Sequence
from math import comb

import numpy as np
import numpy.typing as npt

from esec.sim.build import UP, Build, Retry, side
from esec.sim.motion import loop_offsets, minimum_jerk, quat_about_axis, rotate
from esec.sim.timeline import PathFn

__all__ = [
    "carry_to",
    "enter",
    "fine_move",
    "free_move",
    "grasp",
    "grasp_centre",
    "let_go",
    "loops",
    "pause",
    "push_off",
    "retreat",
    "saw",
    "strike_through",
    "tip_over",
]

FloatArray = npt.NDArray[np.float64]

#: How far a grasping hand presses into the object's box (a hand closing on an object).
_SQUEEZE = (0.0, 0.002)
#: Shortest move the engine makes (s).
_MIN_T = 0.12


def _bezier(points: Sequence[FloatArray]) -> PathFn:
    """The Bézier curve through control ``points`` under the minimum-jerk time scaling."""
    pts = np.array(points, dtype=np.float64)
    n = pts.shape[0] - 1
    coef = np.array([comb(n, k) for k in range(n + 1)], dtype=np.float64)

    def path(tau: FloatArray) -> FloatArray:
        s = minimum_jerk(tau)[:, None]
        k = np.arange(n + 1)[None, :]
        basis = coef * s**k * (1.0 - s) ** (n - k)
        out: FloatArray = basis @ pts
        return out

    return path


def _length(path: PathFn) -> float:
    p = path(np.linspace(0.0, 1.0, 65))
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def _timed(b: Build, path: PathFn, speed: float) -> None:
    b.tl.move(path, max(_MIN_T, 1.875 * _length(path) / speed))


def free_move(b: Build, goal: npt.ArrayLike, lift: float = 0.0, slow: float = 1.0) -> None:
    """A free move of the hand to ``goal``, bulging sideways by the style's curvature and
    up by ``lift``; ``slow`` divides the peak speed (carrying)."""
    p0 = b.tl.pos[b.hand].copy()
    p1 = np.asarray(goal, dtype=np.float64)
    d = p1 - p0
    length = float(np.linalg.norm(d))
    if length < 1e-6:
        return
    lateral = np.cross(d, UP)
    norm = float(np.linalg.norm(lateral))
    lateral = lateral / norm if norm > 1e-9 else side(0, 1.0)
    bulge = b.u(b.style.curvature) * length * (1.0 if b.chance(0.5) else -1.0)
    control = 0.5 * (p0 + p1) + lateral * bulge + UP * (2.0 * lift)
    _timed(b, _bezier([p0, control, p1]), b.u(b.style.peak_speed) / slow)


def _blended(b: Build, via: FloatArray, goal: FloatArray) -> None:
    """One minimum-jerk movement along the quadratic Bézier from the hand through the
    control point ``via`` to ``goal``: it arrives along ``goal - via`` without stopping on
    the way (a reach that bends into the object's face, a release that backs off and
    sweeps away)."""
    p0 = b.tl.pos[b.hand].copy()
    _timed(b, _bezier([p0, via, goal]), b.u(b.style.peak_speed))


def fine_move(b: Build, goal: npt.ArrayLike) -> None:
    """A short straight move at the style's fine speed (approach, set down, push)."""
    p0 = b.tl.pos[b.hand].copy()
    _timed(b, _bezier([p0, np.asarray(goal, dtype=np.float64)]), b.u(b.style.fine_speed))


def pause(b: Build) -> None:
    b.tl.hold(b.u(b.style.pause))


def _hesitate(b: Build) -> None:
    if b.chance(b.style.hesitate_p):
        b.tl.hold(b.u(b.style.hesitation))


#: Where a resting hand is: this far (m) from the table's centre and from every object of
#: the action, beyond arm's reach (the thesis' VR scenes start and end with the hand away
#: from the blocks, thesis ch. 5).
_REST = (1.05, 1.5)


def _rest_point(b: Build, near: Sequence[int], toward: FloatArray | None = None) -> FloatArray:
    """A point where the hand rests, away from the blocks: above the table (5 cm in from
    its edge), ``_REST`` from its centre and from the objects ``near``, 8-45 cm above
    its top; with ``toward`` (a horizontal direction), on that side of the table's centre
    when possible."""
    centre = b.tl.pos[b.table]
    edge = b.tl.half(b.table)[:2] - 0.05
    for attempt in range(400):
        ang = b.u((0.0, 2.0 * np.pi))
        r = b.u(_REST)
        off = r * np.array([np.cos(ang), np.sin(ang)])
        if np.any(np.abs(off) > edge):
            continue
        if toward is not None and attempt < 200 and float(off @ toward[:2]) <= 0.0:
            continue
        p = np.array([centre[0] + off[0], centre[1] + off[1], b.table_top + b.u((0.08, 0.45))])
        if all(np.linalg.norm(p - b.tl.pos[i]) > _REST[0] for i in near):
            return p
    raise Retry


def enter(b: Build, near: Sequence[int]) -> None:
    """Start the hand at rest beside the person, beyond arm's reach of the objects ``near``
    and of the table's centre (:func:`_rest_point`)."""
    p = _rest_point(b, near)
    b.tl.place(b.hand, p)
    b.tl.pos[b.hand] = p
    b.tl.hold(b.u(b.style.pause))


def grasp_centre(b: Build, obj: int, axis: int, sign: float, overlap: float) -> FloatArray:
    """Hand centre with a hand face on the ``sign``·``axis`` face of ``obj`` (``axis`` 2 with
    sign +1: on top), reaching ``overlap`` below the object's top for a side grasp."""
    h = b.tl.half(b.hand)
    c = b.tl.pos[obj].copy()
    squeeze = b.u(_SQUEEZE)
    if axis == 2:
        c[2] = b.tl.top(obj) + h[2] - squeeze - overlap
        return c
    c[axis] += sign * (b.tl.half(obj)[axis] + h[axis] - squeeze)
    c[2] = b.tl.top(obj) - overlap + h[2]
    return c


def grasp(b: Build, obj: int, axis: int, sign: float, overlap: float, carry: bool = True) -> None:
    """Reach ``obj`` on its ``sign``·``axis`` face and take hold of it (``carry``: rigidly;
    otherwise the hand only touches it): a free move to a pre-grasp point off the face, a
    hesitation now and then, the slow last part, and sometimes a regrasp. From above
    (``axis`` 2) the hand lands on the object's top and its fingers close ``overlap`` down
    its sides, touching it on the way (:func:`let_go` opens them the same way)."""
    goal = grasp_centre(b, obj, axis, sign, overlap)
    if axis == 2 and overlap > 0:
        b.finger_depth[obj] = overlap
        land = goal + UP * overlap
        _reach(b, land, side(axis, sign))
        _close(b, obj, goal, carry)
        if b.chance(b.style.regrasp_p):
            b.tl.hold(b.u((0.1, 0.3)))
            _open(b, obj)
            b.tl.release(obj)
            fine_move(b, land + UP * b.u((0.01, 0.03)))
            b.tl.hold(b.u((0.1, 0.4)))
            fine_move(b, land)
            _close(b, obj, goal, carry)
        pause(b)
        return
    b.finger_depth.pop(obj, None)
    out = side(axis, sign)
    _reach(b, goal, out)
    _take(b, obj, carry)
    if b.chance(b.style.regrasp_p):
        b.tl.hold(b.u((0.1, 0.3)))
        b.tl.release(obj)
        fine_move(b, goal + out * b.u((0.01, 0.03)) + UP * b.u((0.0, 0.01)))
        b.tl.hold(b.u((0.1, 0.4)))
        fine_move(b, goal)
        _take(b, obj, carry)
    pause(b)


def _reach(b: Build, goal: FloatArray, out: FloatArray) -> None:
    """The hand's way to ``goal`` on a face whose outward normal is ``out``: to a pre-grasp
    point off the face, a hesitation now and then, the slow last part; or one movement
    that bends into the normal near its end."""
    pre = goal + out * b.u(b.style.standoff) + UP * b.u((0.0, 0.04))
    if b.chance(0.5):
        # Two phases: transport to the pre-grasp point, (perhaps) a hesitation, the slow
        # last part.
        free_move(b, pre, lift=b.u((0.0, 0.08)))
        _hesitate(b)
        fine_move(b, goal)
    else:
        # One movement that bends into the face's normal near its end.
        _blended(b, pre, goal)


def _close(b: Build, obj: int, goal: FloatArray, carry: bool) -> None:
    """From the object's top, the fingers close down its sides to ``goal``: touching from
    the first contact, carrying once closed (``carry``)."""
    b.tl.touch(obj)
    fine_move(b, goal)
    if carry:
        b.tl.grip(obj)


def _open(b: Build, obj: int) -> None:
    """The fingers of a grasp from above open up the object's sides back to its top, still
    touching it; nothing to do for a side grasp."""
    depth = b.finger_depth.get(obj, 0.0)
    if depth > 0:
        b.tl.loosen(obj)
        fine_move(b, b.tl.pos[b.hand] + UP * depth)


def _take(b: Build, obj: int, carry: bool) -> None:
    if carry:
        b.tl.grip(obj)
    else:
        b.tl.touch(obj)


def _clearance(b: Build, obj: int, xy0: FloatArray, xy1: FloatArray) -> float:
    """The height of the highest object top near the straight line from ``xy0`` to ``xy1``."""
    top = b.table_top
    d = xy1 - xy0
    for i in range(len(b.objects)):
        if i in (b.hand, b.table, obj) or not b.tl.is_shown(i) or i in b.tl.held_objects():
            continue
        p = b.tl.pos[i][:2]
        s = float(np.clip((p - xy0) @ d / max(float(d @ d), 1e-12), 0.0, 1.0))
        reach = float(np.max(b.tl.half(i)[:2])) + float(np.max(b.tl.half(obj)[:2])) + 0.05
        if np.linalg.norm(xy0 + s * d - p) < reach:
            top = max(top, b.tl.top(i))
    return top


def carry_to(
    b: Build, obj: int, rest: npt.ArrayLike, lift: float | None = None, hover: float = 0.0
) -> None:
    """Carry the held ``obj`` so that its centre ends at ``rest``: a smooth arc that
    clears everything on the way by at least the style's lift (``lift`` overrides it),
    ending on the spot in one move, or (half the time, or when ``hover`` > 0) above it,
    then down slowly."""
    start = b.tl.pos[obj].copy()
    goal = np.asarray(rest, dtype=np.float64)
    hand_off = b.tl.pos[b.hand] - start
    clear = _clearance(b, obj, start[:2], goal[:2])
    up = b.u(b.style.lift) if lift is None else lift
    two_stage = hover > 0 or b.chance(0.5)
    over = goal + UP * (hover if hover > 0 else b.u((0.01, 0.04))) if two_stage else goal
    p0 = start + hand_off
    p3 = over + hand_off
    half = float(b.tl.half(obj)[2])
    # The arc's top clears the highest thing on the way by ``up``: the inner points of a
    # cubic Bézier at height H above both ends lift its middle by 0.75 H.
    low_end = max(start[2], over[2]) - half
    rise = max(0.0, max(clear, goal[2] - half) + up - low_end) / 0.75
    z_in = max(p0[2], p3[2]) + rise
    path = _bezier([p0, np.array([p0[0], p0[1], z_in]), np.array([p3[0], p3[1], z_in]), p3])
    _timed(b, path, b.u(b.style.peak_speed) * 0.7)
    if two_stage:
        _hesitate(b)
        fine_move(b, goal + hand_off)


def let_go(b: Build, obj: int) -> None:
    """A pause, then the hand lets go of ``obj`` (fingers around it open first)."""
    pause(b)
    _open(b, obj)
    b.finger_depth.pop(obj, None)
    b.tl.release(obj)


#: Where along a push (share of its minimum-jerk time) the hand lets go: the block is
#: still sliding, and friction stops it within a millimetre.
_LET_GO = (0.75, 0.9)


def push_off(b: Build, obj: int, direction: FloatArray, length: float) -> None:
    """Push ``obj``, held against the hand's face, ``length`` along the horizontal unit
    ``direction`` at the style's fine speed, letting go while it still slides (friction
    stops it where the hand lets go), and pull back from it at once, at the speed of a
    free move, by the style's back-off (and up to 4 cm up): thesis Fig. 5.26, the hand
    untouches the block while pushing it, with no Halting together before. A hand that
    stops with the block and then lets go pushes it "from x to y", a class of its own."""
    p0 = b.tl.pos[b.hand].copy()
    cut = b.u(_LET_GO)
    path = _bezier([p0, p0 + direction * length / float(minimum_jerk(np.array([cut]))[0])])
    total = max(_MIN_T, 1.875 * _length(path) / b.u(b.style.fine_speed))
    b.tl.move(lambda u: path(np.asarray(u) * cut), cut * total)
    b.tl.release(obj)
    hand = b.tl.pos[b.hand].copy()
    back = hand - direction * b.u(b.style.backoff) + UP * b.u((0.0, 0.04))
    _timed(b, _bezier([hand, back]), b.u(b.style.peak_speed))


def retreat(b: Build, last: int, upward: bool = False, backed_off: bool = False) -> None:
    """Back off from ``last`` (up, or away from it and up) by the style's back-off, then
    move back to rest beside the person, beyond arm's reach as at the start, on the side
    the hand backed off to (:func:`_rest_point`); with the style's probability the hand
    then leaves the tracked area. ``backed_off``: the hand has already backed off
    (:func:`push_off`) and moves to rest at once."""
    hand = b.tl.pos[b.hand]
    away = hand - b.tl.pos[last]
    away[2] = 0.0
    norm = float(np.linalg.norm(away))
    away = away / norm if norm > 1e-6 else side(0, 1.0)
    # (The back-off is drawn before the rest point, whose draws follow it.)
    back = None if backed_off else (
        hand + UP * b.u(b.style.backoff) if upward
        else hand + away * b.u(b.style.backoff) + UP * b.u((0.0, 0.04)))
    near = [
        i for i in range(len(b.objects)) if i not in (b.hand, b.table) and b.tl.is_shown(i)
    ]
    far = _rest_point(b, near, toward=away)
    if back is None:
        free_move(b, far)
    elif b.chance(0.5):
        fine_move(b, back)
        free_move(b, far)
    else:
        _blended(b, back, far)
    if b.chance(b.style.absent_p):
        b.tl.hold(b.u((0.0, 0.1)))
        b.tl.show(b.hand, False)
        b.tl.hold(b.u((0.3, 0.8)))
    else:
        b.tl.hold(b.u((0.3, 1.0)))


def loops(
    b: Build,
    u: FloatArray,
    v: FloatArray,
    cycles: float,
    freq: float,
) -> None:
    """Loops of the hand (and what it holds) on the ellipse with axes ``u``, ``v`` at
    ``freq`` loops per second (shaking, stirring; sawing is :func:`saw`)."""
    p0 = b.tl.pos[b.hand].copy()

    def path(tau: FloatArray) -> FloatArray:
        out: FloatArray = p0 + loop_offsets(tau, cycles, u, v)
        return out

    b.tl.move(path, max(_MIN_T, cycles / freq))


def _legs(heights: Sequence[tuple[float, float]]) -> tuple[PathFn, float]:
    """The depth below the start over time (a path of one coordinate) through ``heights``:
    pairs (metres below the start, seconds to get there), each leg a minimum-jerk move, a
    leg to the same depth a stay; and the total time. One move through the legs, so that
    what runs alongside (strokes) does not stop where a leg ends."""
    ends = np.cumsum([max(_MIN_T, float(d)) for _, d in heights])
    total = float(ends[-1])
    depths = np.array([0.0] + [float(h) for h, _ in heights])
    starts = np.concatenate(([0.0], ends[:-1])) / total
    stops = ends / total

    def depth(tau: FloatArray) -> FloatArray:
        t = np.clip(np.asarray(tau, dtype=np.float64), 0.0, 1.0)
        z = np.zeros_like(t)
        for k in range(len(stops)):
            share = minimum_jerk(np.clip((t - starts[k]) / (stops[k] - starts[k]), 0.0, 1.0))
            z = z + share * (depths[k + 1] - depths[k])
        return z

    return depth, total


def saw(b: Build, stroke: FloatArray, freq: float, heights: Sequence[tuple[float, float]]
        ) -> None:
    """Sawing strokes ``stroke`` (a vector: the blade's half stroke) at about ``freq``
    strokes per second while the hand's height goes through ``heights``: pairs (metres
    below where it started, seconds to get there), each leg a minimum-jerk move and a leg
    to the same depth a stay. The strokes go on through every leg, the turns included, as
    a hand saws, rather than stopping at each end as separate moves would; the frequency
    is adjusted to whole strokes so that the blade ends where its strokes began. The
    stroke dips 4 mm at its middle (never rises): the blade stays in its cut."""
    p0 = b.tl.pos[b.hand].copy()
    depth, total = _legs(heights)
    cycles = max(1.0, round(total * freq))

    def path(tau: FloatArray) -> FloatArray:
        out: FloatArray = p0 - UP * depth(tau)[:, None] + loop_offsets(
            tau, cycles, stroke, -UP * 0.002)
        return out

    b.tl.move(path, total)


def strike_through(b: Build, depth: float, share: float) -> None:
    """A chopping stroke through ``depth`` from where the blade rests on top: a quick
    strike ``share`` of the way in (the blade wedges), a stall, a slower press on through
    to the bottom, a pause, and a quick draw back up to where it started."""
    top = b.tl.pos[b.hand].copy()
    wedge = top - UP * depth * share
    _timed(b, _bezier([top, wedge]), b.u(b.style.peak_speed) * 0.6)
    # The wedged blade stalls for as long as blade and target take, whoever holds the
    # knife: not the style's deliberate pause (up to 0.9 s in style b, a halt in the
    # target where Fig. 5.19 has the blade moving in, FMT).
    b.tl.hold(b.u((0.15, 0.35)))
    fine_move(b, top - UP * depth)
    b.tl.hold(b.u((0.05, 0.3)))
    _timed(b, _bezier([top - UP * depth, top]), b.u(b.style.peak_speed) * 0.5)


def tip_over(b: Build, obj: int, axis: int, sign: float) -> None:
    """Tip the touched ``obj`` by a quarter turn about its bottom edge away from the hand
    (on the ``sign``·``axis`` side), the hand staying on the face it pushes."""
    e = -side(axis, sign)
    k = np.cross(UP, e)
    half = b.tl.half(obj)
    c0 = b.tl.pos[obj].copy()
    pivot = c0 + e * half[axis] - UP * half[2]
    rel_c = c0 - pivot
    # The hand does not turn: it pushes with the lower edge of its face (the edge on the
    # block's face at grasp height), and that edge stays on the same point of the turning
    # face. Everything of the block in the hand's height lies beyond that point (the face
    # leans away from the hand, the top face further still), so the hand keeps touching
    # it without sinking in: a push does not lose contact half-way.
    hh = b.tl.half(b.hand)
    corner = hh[axis] * e - hh[2] * UP
    rel_edge = b.tl.pos[b.hand] + corner - pivot

    def span(tau: FloatArray, hand: FloatArray) -> tuple[FloatArray, FloatArray]:
        q = quat_about_axis(k, 0.5 * np.pi * minimum_jerk(tau))
        return pivot + rotate(q, rel_c), q

    def hand_path(tau: FloatArray) -> FloatArray:
        q = quat_about_axis(k, 0.5 * np.pi * minimum_jerk(tau))
        out: FloatArray = pivot + rotate(q, rel_edge) - corner
        return out

    arc = 0.5 * np.pi * float(np.linalg.norm(rel_edge))
    b.tl.drive(obj, span, hand_path, max(_MIN_T, 1.875 * arc / b.u(b.style.peak_speed) * 1.5))
