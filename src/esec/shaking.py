"""The shaking test of the robust relations (spec-notes "Shaking"), as one state machine.

A pair's distance, sampled every ``oscillation_step`` over the last ``oscillation_window``,
is followed as a zigzag whose legs must exceed a tolerance ``h``: no leg until the samples
rise more than ``h`` above their least or fall more than ``h`` below their greatest (up
first when both happen at one sample; the leg starts from that extreme), then a turn once
a sample is more than ``h`` back from the leg's extreme, the extreme being where the next
leg starts. The distance is shaking when the zigzag has turned at least twice and its leg
of now is no longer than its longest earlier leg plus ``h``. A gap (NaN: the pair was no
candidate) changes nothing.

The state of one zigzag is four numbers (:data:`FIELDS`) and four flags (:data:`FLAGS`);
:func:`feed` takes one sample into any array of zigzags, so that

* the batch path (:func:`shaking`) follows every window of every pair at once, sample by
  sample (a handful of samples, thousands of columns);
* the stream (:class:`SlidingShaking`) keeps, per pair, the zigzag of every window start
  still to come and feeds each frame's sample to all of them: the oldest is the zigzag of
  the window of now, read and then restarted as the newest. Each window's zigzag is thus
  followed from its own first sample, as the batch follows it, with one sample of work per
  frame instead of the whole window.
"""

from __future__ import annotations

from typing import Final

import numpy as np
import numpy.typing as npt

__all__ = ["FIELDS", "FLAGS", "SlidingShaking", "Zigzags", "feed", "is_shaking", "shaking",
           "zigzags"]

Floats = npt.NDArray[np.float64]
Bools = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.intp]

#: A zigzag's numbers (axis 0 of its float array): the greatest of the samples and the
#: greatest of their negatives since its leg started (since its first sample, before the
#: first leg), the leg's start as a term to add to the greatest value it follows (minus
#: the start value on a leg up, plus it on a leg down; 0 before the first leg), so that
#: the leg is their sum, and the longest leg that ended.
FIELDS: Final = ("greatest", "greatest negative", "start", "longest")
#: And its flags (axis 0 of its boolean array): which of the two greatest values it
#: follows (both before the first leg; the greatest sample on a leg up, the greatest
#: negative on a leg down), whether it turned once, and twice.
FLAGS: Final = ("follows greatest", "follows greatest negative", "turned once",
                "turned twice")
_FRESH: Final = np.array([np.nan, np.nan, 0.0, 0.0])
_FRESH_FLAGS: Final = np.array([True, True, False, False])
_SIGN_VALUES: Final = np.array([1.0, -1.0])
_SIGNS: dict[int, Floats] = {}  # +1 and -1 on axis 0, shaped per number of dimensions

Zigzags = tuple[Floats, Bools]


def zigzags(shape: tuple[int, ...]) -> Zigzags:
    """Zigzags that have seen no sample: their numbers ``(4, *shape)`` (:data:`FIELDS`)
    and flags ``(4, *shape)`` (:data:`FLAGS`)."""
    num: Floats = np.empty((len(FIELDS), *shape))
    num[...] = _FRESH.reshape((-1,) + (1,) * len(shape))
    flags: Bools = np.empty((len(FLAGS), *shape), dtype=np.bool_)
    flags[...] = _FRESH_FLAGS.reshape((-1,) + (1,) * len(shape))
    return num, flags


def feed(zz: Zigzags, x: Floats, h: Floats | float) -> None:
    """Take one sample ``x`` (broadcasting over the zigzags' shape; NaN: none) into the
    zigzags ``zz`` in place, with the leg tolerance ``h`` (the same at every sample of a
    zigzag). At a frame's few dozen pairs the cost is the number of numpy calls: the
    common sample (no zigzag turns) makes six."""
    num, flags = zz
    signs = _SIGNS.get(num.ndim)
    if signs is None:
        signs = _SIGNS[num.ndim] = _SIGN_VALUES.reshape((2,) + (1,) * (num.ndim - 1))
    greatest, follows = num[:2], flags[:2]
    signed = signs * x  # the sample and its negative
    np.fmax(greatest, signed, out=greatest)
    # A followed greatest value more than h above the sample's: the zigzag turns there
    # (before the first leg: its first leg starts). NaN compares false.
    event = np.greater(greatest - signed, h)
    event &= follows
    if not np.count_nonzero(event):
        return
    down, up = event  # turning down, turning up
    np.greater(down, up, out=down)  # the first leg up when both come at one sample
    turn = down | up
    start, longest, once, twice = num[2], num[3], flags[2], flags[3]
    # The leg that ended (before the first leg: the extreme itself, from a start of 0);
    # the next starts at its extreme, as the term ``leg - start`` (the extreme's value
    # in the next way's sign, rounded as the leg and the start round it).
    leg = np.where(down, greatest[0], greatest[1])
    leg += start
    ended = follows[0] ^ follows[1]  # a leg ended (not the time before the first)
    ended &= turn
    np.subtract(leg, start, out=start, where=turn)
    np.maximum(longest, leg, out=longest, where=ended)
    twice |= once & ended
    once |= ended
    # The other greatest value is followed from now on, starting at this sample.
    follows ^= event
    follows |= event[::-1]
    np.copyto(greatest, signed, where=event[::-1])


def is_shaking(zz: Zigzags, h: Floats | float) -> Bools:
    """Whether each zigzag of ``zz`` shakes: turned at least twice, and its leg of now no
    longer than its longest earlier leg plus ``h``."""
    num, flags = zz
    now = np.where(flags[0], num[0], num[1])
    now += num[2]
    out: Bools = flags[3] & (now <= num[3] + h)
    return out


def shaking(x: Floats, h: Floats | float) -> Bools:
    """The shaking test of each column of ``x (samples, ...)``, oldest sample first, with
    the tolerance ``h`` (broadcasting over the columns)."""
    zz = zigzags(x.shape[1:])
    for sample in x:
        feed(zz, sample, h)
    return is_shaking(zz, h)


class SlidingShaking:
    """The shaking test of a stream, per pair: at frame ``f`` the window of the samples
    ``f - samples·step, ..., f - step, f`` (frames before 0 are no samples).

    The frames of one phase (``f % step``) form a sequence of their own; per phase and
    pair, ``samples + 1`` zigzags are kept, one per window start still to come (a ring:
    the zigzag of the window starting at the phase's sample ``t`` is at ``t % (samples +
    1)``). Each frame restarts the zigzag of its own sample as the newest and feeds the
    sample to all of its phase's zigzags; the oldest, which started at the window's first
    sample, is the window's answer. The answers equal :func:`shaking` of the window while
    the tolerance was the same at the window's frames (:meth:`ready`); the caller
    recomputes the others.

    Frames that give samples of some pairs only (the others have none: NaN, which changes
    nothing) feed those pairs' zigzags, gathered once while the same pairs come; the other
    pairs' zigzags that restarted meanwhile are restarted when they are written back.
    """

    def __init__(self, step: int, samples: int, n_pairs: int) -> None:
        self.step = step
        self.samples = samples
        self._zz = [zigzags((samples + 1, n_pairs)) for _ in range(step)]
        self._h = [np.nan] * step
        self._h_since = [0] * step  # per phase, the sample from which h was the same
        # The pairs gathered (None: all), per phase their zigzags and the first and last
        # of the phase's samples since they were gathered.
        self._cols: Ints | None = None
        self._part = self._zz
        self._span: list[tuple[int, int] | None] = [None] * step
        self._now: tuple[Zigzags, int, float, bool] = (self._zz[0], 0, np.nan, False)

    def _gather(self, cols: Ints | None) -> None:
        """Write the gathered pairs' zigzags back (and restart the others' that restarted
        since) and gather those of ``cols``."""
        n = self.samples + 1
        if self._cols is not None:
            for phase, ((num, flags), (p_num, p_flags)) in enumerate(
                    zip(self._zz, self._part, strict=True)):
                span = self._span[phase]
                if span is not None:
                    slots = np.arange(span[0], min(span[1] + 1, span[0] + n)) % n
                    num[:, slots] = _FRESH[:, None, None]
                    flags[:, slots] = _FRESH_FLAGS[:, None, None]
                num[:, :, self._cols], flags[:, :, self._cols] = p_num, p_flags
        self._cols = cols
        self._span = [None] * self.step
        self._part = (self._zz if cols is None else
                      [(num.take(cols, axis=2), flags.take(cols, axis=2))
                       for num, flags in self._zz])

    def push(self, f: int, x: Floats, cols: slice | Ints, h: float) -> None:
        """Frame ``f``'s samples ``x`` of the pairs ``cols`` (``slice(None)``: all; NaN: no
        sample; the other pairs have none). Frames come one by one from 0; :meth:`answer`
        then reads the window of ``f``."""
        phase, t = f % self.step, f // self.step
        n = self.samples + 1
        if h != self._h[phase]:
            self._h[phase], self._h_since[phase] = h, t
        some = None if isinstance(cols, slice) else cols
        if some is not self._cols:
            if (some is not None and self._cols is not None
                    and np.array_equal(some, self._cols)):
                self._cols = some
            else:
                self._gather(some)
        if self._cols is not None:
            span = self._span[phase]
            self._span[phase] = (t, t) if span is None else (span[0], t)
        # The zigzag of the window starting now.
        num, flags = zz = self._part[phase]
        num[:, t % n] = _FRESH[:, None]
        flags[:, t % n] = _FRESH_FLAGS[:, None]
        feed(zz, x, h)
        self._now = (zz, (t + 1) % n, h, self._h_since[phase] <= max(t - self.samples, 0))

    def ready(self) -> bool:
        """Whether :meth:`answer` holds for the window of the frame just pushed (the same
        tolerance at every frame of the window)."""
        return self._now[3]

    def answer(self) -> Bools:
        """Whether each pair of the frame just pushed (its ``cols``) shakes over the
        frame's window."""
        (num, flags), slot, h, _ = self._now
        return is_shaking((num[:, slot], flags[:, slot]), h)
