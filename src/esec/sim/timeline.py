"""The motion engine: a scene as a timeline of hand moves and object states.

The hand's path is a sequence of segments (a function of the local time ``τ`` in [0, 1]
each); every object is, piece by piece, at rest, carried rigidly by the hand, or moved by
a function of time (a tipping cube). Nothing is sampled until :meth:`Timeline.render`,
which evaluates all of it at the frame times, vectorised per segment, so that the same
scene at 15 or 90 frames per second is the same motion.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from esec.sim.model import Hold

__all__ = ["IDENTITY", "PathFn", "SpanFn", "Timeline"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: The identity rotation, w x y z.
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])

#: A hand path segment: local times ``τ (n,)`` → hand centres ``(n, 3)``.
PathFn = Callable[[FloatArray], FloatArray]
#: An object state: times ``(n,)`` and hand centres ``(n, 3)`` → centres and quaternions.
SpanFn = Callable[[FloatArray, FloatArray], tuple[FloatArray, FloatArray]]


@dataclass(frozen=True)
class _Segment:
    start: float
    duration: float
    path: PathFn


def _at_rest(centre: FloatArray, quat: FloatArray) -> SpanFn:
    c = centre.copy()
    q = quat.copy()

    def fn(times: FloatArray, hand: FloatArray) -> tuple[FloatArray, FloatArray]:
        n = times.shape[0]
        return np.broadcast_to(c, (n, 3)), np.broadcast_to(q, (n, 4))

    return fn


def _carried(offset: FloatArray, quat: FloatArray) -> SpanFn:
    off = offset.copy()
    q = quat.copy()

    def fn(times: FloatArray, hand: FloatArray) -> tuple[FloatArray, FloatArray]:
        return hand + off, np.broadcast_to(q, (times.shape[0], 4))

    return fn


class Timeline:
    """Builds one scene's motion. ``hand`` is the index of the hand among the objects added."""

    def __init__(self) -> None:
        self.now = 0.0
        self.hand = -1
        self.pos: list[FloatArray] = []
        self.quat: list[FloatArray] = []
        self.size: list[FloatArray] = []
        self._segments: list[_Segment] = []
        self._spans: list[list[tuple[float, SpanFn]]] = []
        self._shown: list[list[tuple[float, bool]]] = []
        #: Objects the hand touches now: index → (since when, carried rigidly).
        self._carry: dict[int, tuple[float, bool]] = {}
        self.holds: list[Hold] = []

    # -- objects
    def add(self, centre: npt.ArrayLike, size: npt.ArrayLike, visible: bool = True) -> int:
        c = np.asarray(centre, dtype=np.float64).copy()
        self.pos.append(c)
        self.quat.append(IDENTITY.copy())
        self.size.append(np.asarray(size, dtype=np.float64).copy())
        self._spans.append([(0.0, _at_rest(c, IDENTITY))])
        self._shown.append([(0.0, bool(visible))])
        return len(self.pos) - 1

    def remove_last(self) -> None:
        """Take back the object added last (a layout that did not fit)."""
        for seq in (self.pos, self.quat, self.size, self._spans, self._shown):
            seq.pop()

    def place(self, i: int, centre: npt.ArrayLike) -> None:
        """Put object ``i`` at ``centre`` from the start (layout, before any motion)."""
        c = np.asarray(centre, dtype=np.float64).copy()
        self.pos[i] = c
        self._spans[i] = [(0.0, _at_rest(c, self.quat[i]))]

    def half(self, i: int) -> FloatArray:
        return 0.5 * self.size[i]

    def top(self, i: int) -> float:
        return float(self.pos[i][2] + 0.5 * self.size[i][2])

    def bottom(self, i: int) -> float:
        return float(self.pos[i][2] - 0.5 * self.size[i][2])

    def show(self, i: int, visible: bool) -> None:
        self._shown[i].append((self.now, visible))

    def is_shown(self, i: int) -> bool:
        return self._shown[i][-1][1]

    # -- hand motion
    def move(self, path: PathFn, duration: float) -> None:
        """The hand follows ``path`` for ``duration`` seconds; carried objects go with it."""
        d = max(float(duration), 1e-3)
        self._segments.append(_Segment(self.now, d, path))
        self.now += d
        end = np.asarray(path(np.array([1.0])), dtype=np.float64)[0]
        shift = end - self.pos[self.hand]
        self.pos[self.hand] = end
        for i, (_, carried) in self._carry.items():
            if carried:
                self.pos[i] = self.pos[i] + shift

    def hold(self, duration: float) -> None:
        p = self.pos[self.hand].copy()
        self.move(lambda tau: np.broadcast_to(p, (tau.shape[0], 3)), duration)

    def grip(self, i: int) -> None:
        """The hand touches object ``i`` from now on (or since it began touching it) and
        carries it rigidly."""
        start = self._carry[i][0] if i in self._carry else self.now
        self._carry[i] = (start, True)
        self._spans[i].append((self.now, _carried(self.pos[i] - self.pos[self.hand], self.quat[i])))

    def touch(self, i: int) -> None:
        """The hand touches object ``i`` from now on without carrying it (see :meth:`drive`)."""
        self._carry[i] = (self.now, False)

    def loosen(self, i: int) -> None:
        """The hand stops carrying object ``i`` but still touches it: it rests where it is."""
        start, carried = self._carry[i]
        if carried:
            self._spans[i].append((self.now, _at_rest(self.pos[i], self.quat[i])))
        self._carry[i] = (start, False)

    def release(self, i: int) -> None:
        """The hand lets go of object ``i``: it rests where it is."""
        start, _ = self._carry.pop(i)
        self._spans[i].append((self.now, _at_rest(self.pos[i], self.quat[i])))
        self.holds.append(Hold(i, start, self.now))

    def drive(self, i: int, span: SpanFn, hand_path: PathFn, duration: float) -> None:
        """Object ``i`` follows ``span`` (a function of absolute time) while the hand follows
        ``hand_path``, for ``duration`` seconds (a cube tipped about its edge)."""
        t0 = self.now
        d = max(float(duration), 1e-3)

        def local(times: FloatArray, hand: FloatArray) -> tuple[FloatArray, FloatArray]:
            return span(np.clip((times - t0) / d, 0.0, 1.0), hand)

        self._spans[i].append((t0, local))
        c, q = span(np.array([1.0]), np.zeros((1, 3)))
        touched = self._carry.pop(i, None)
        self.move(hand_path, d)
        self.pos[i], self.quat[i] = np.asarray(c[0]).copy(), np.asarray(q[0]).copy()
        self._spans[i].append((self.now, _at_rest(self.pos[i], self.quat[i])))
        if touched is not None:
            self._carry[i] = (touched[0], False)

    def held_objects(self) -> tuple[int, ...]:
        return tuple(self._carry)

    # -- sampling
    def render(self, fps: float) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray]:
        """Frame times and per-frame centres ``(F, N, 3)``, quaternions and visibility."""
        total = self.now
        n_frames = int(np.floor(total * fps + 1e-9)) + 1
        times = np.arange(n_frames, dtype=np.float64) / fps
        starts = np.array([s.start for s in self._segments])
        seg = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1)
        hand = np.empty((n_frames, 3))
        for k, s in enumerate(self._segments):
            sel = np.flatnonzero(seg == k)
            if sel.size:
                tau = np.clip((times[sel] - s.start) / s.duration, 0.0, 1.0)
                hand[sel] = s.path(tau)
        n = len(self.pos)
        centres = np.empty((n_frames, n, 3))
        quats = np.empty((n_frames, n, 4))
        visible = np.empty((n_frames, n), dtype=bool)
        for i in range(n):
            if i == self.hand:
                centres[:, i] = hand
                quats[:, i] = IDENTITY
            else:
                t_on = np.array([t for t, _ in self._spans[i]])
                which = np.searchsorted(t_on, times, side="right") - 1
                for k, (_, fn) in enumerate(self._spans[i]):
                    sel = np.flatnonzero(which == k)
                    if sel.size:
                        c, q = fn(times[sel], hand[sel])
                        centres[sel, i] = c
                        quats[sel, i] = q
            t_vis = np.array([t for t, _ in self._shown[i]])
            flags = np.array([v for _, v in self._shown[i]], dtype=bool)
            visible[:, i] = flags[np.searchsorted(t_vis, times, side="right") - 1]
        return times, centres, quats, visible
