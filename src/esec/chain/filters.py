"""Temporal filters over frames of relation codes: the hold filter (a change is accepted
once it has held ``min_hold`` frames) and the event window (changes within a window make
one column). Each is a streaming class; the batch functions run it over the frames."""

from __future__ import annotations

from typing import Any, Final

import numpy as np
import numpy.typing as npt

Codes = npt.NDArray[np.int8]
Bools = npt.NDArray[np.bool_]


def hold_filter(raw: npt.ArrayLike, min_hold: int) -> npt.NDArray[Any]:
    """Temporal filter over frames (axis 0) of integer codes ``(F, ...)``.

    A cell's change is accepted at the first frame at which the new value has held for
    ``min_hold`` consecutive frames (causal; frame 0 is taken as it is). Equivalently the
    filtered value at frame f is the raw value at the last frame g <= f whose run of equal
    raw values has reached ``min_hold`` frames. ``min_hold == 1`` returns the input.
    Not in the thesis: spec-notes "temporal filter".
    """
    r = np.asarray(raw)
    if min_hold <= 1 or r.shape[0] == 0:
        return r.copy()
    stream = HoldFilter(min_hold)
    return np.stack([stream.push(row) for row in r])


_PACK: Final = 32  # > the number of symbols: three codes pack into one int16


def _pack(touch: npt.ArrayLike, static: npt.ArrayLike, dynamic: npt.ArrayLike
          ) -> npt.NDArray[np.int16]:
    t = np.asarray(touch, dtype=np.int16)
    return (t * _PACK + np.asarray(static, dtype=np.int16)) * _PACK + np.asarray(
        dynamic, dtype=np.int16
    )


def _unpack(packed: npt.NDArray[np.int16]) -> tuple[Codes, Codes, Codes]:
    return (
        (packed // (_PACK * _PACK)).astype(np.int8),
        ((packed // _PACK) % _PACK).astype(np.int8),
        (packed % _PACK).astype(np.int8),
    )


def hold_filter_pairs(
    touch: npt.ArrayLike, static: npt.ArrayLike, dynamic: npt.ArrayLike, min_hold: int
) -> tuple[Codes, Codes, Codes]:
    """The temporal filter applied to each pair's (touch, static, dynamic) triple as one
    value: a change of any of the three is accepted when the whole new triple has held
    ``min_hold`` frames, so the accepted triples are triples that were observed and the
    consistency rules of Appendix A eq. 13 hold whenever they held in the input."""
    if min_hold <= 1:
        return (np.asarray(touch, dtype=np.int8).copy(), np.asarray(static, dtype=np.int8).copy(),
                np.asarray(dynamic, dtype=np.int8).copy())
    return _unpack(hold_filter(_pack(touch, static, dynamic), min_hold).astype(np.int16))


class HoldFilter:
    """Streaming form of :func:`hold_filter`: ``push(codes)`` returns the filtered codes."""

    def __init__(self, min_hold: int) -> None:
        self.min_hold = min_hold
        self._last: Codes | None = None
        self._run: npt.NDArray[np.int64] | None = None
        self._out: Codes | None = None

    def push(self, codes: npt.ArrayLike) -> npt.NDArray[np.integer[Any]]:
        c = np.asarray(codes)
        if self._last is None or self._run is None or self._out is None or self.min_hold <= 1:
            self._last = c.copy()
            self._run = np.ones(c.shape, dtype=np.int64)
            self._out = c.copy()
            return self._out.copy()
        same = c == self._last
        self._run = np.where(same, self._run + 1, 1)
        self._last = c.copy()
        self._out = np.where(self._run >= self.min_hold, c, self._out).astype(c.dtype)
        return self._out.copy()


def event_columns(per_frame: npt.ArrayLike, window: int) -> tuple[list[int], list[int]]:
    """Columns of a per-frame matrix ``(F, rows)`` grouped into events.

    The first frame opens the first column. A frame that differs from the current column
    opens an event that spans ``window`` frames; the column takes the symbols of the
    event's last frame (the end of the recording if it comes first) and is dropped if they
    equal the current column (a change undone within the window). Returns each column's
    first frame and the frame whose symbols it holds. ``window == 1`` is the thesis' rule:
    a column at every change (§4.2). Not in the thesis: spec-notes "Event window".
    """
    m = np.asarray(per_frame)
    starts: list[int] = []
    ends: list[int] = []
    grouper = EventGrouper(window)
    events = [grouper.push(row) for row in m.astype(np.int8, copy=False)]
    events.append(grouper.finish())
    for event in events:
        if event is not None:
            starts.append(event[0])
            ends.append(event[1])
    return starts, ends


class EventGrouper:
    """Streaming form of :func:`event_columns`: ``push(column)`` one frame's symbols;
    returns ``(first frame, symbols)`` once an event's window has closed, else ``None``;
    ``finish()`` closes a window left open at the end."""

    def __init__(self, window: int) -> None:
        self.window = max(1, window)
        self._f = -1
        self._current: Codes | None = None
        self._open: int | None = None  # first frame of the open event
        self._last: Codes = np.zeros(0, dtype=np.int8)

    def push(self, column: Codes) -> tuple[int, int, Codes] | None:
        self._f += 1
        f = self._f
        if self._current is None:
            self._current = column.copy()
            return (0, 0, column.copy())
        if self._open is None:
            if np.array_equal(column, self._current):
                return None
            self._open = f
        if f - self._open + 1 < self.window:
            self._last = column.copy()
            return None
        return self._close(column)

    def _close(self, column: Codes) -> tuple[int, int, Codes] | None:
        start = self._open
        self._open = None
        assert start is not None and self._current is not None
        if np.array_equal(column, self._current):
            return None
        self._current = column.copy()
        return (start, self._f, column.copy())

    def finish(self) -> tuple[int, int, Codes] | None:
        if self._open is None:
            return None
        return self._close(self._last)
