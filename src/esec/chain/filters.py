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
    Not in the thesis: spec-notes "temporal filter". One block through :class:`HoldFilter`.
    """
    return HoldFilter(min_hold).push_block(raw)


_PACK: Final = 32  # > the number of symbols: three codes pack into one int16


def _pack(touch: npt.ArrayLike, static: npt.ArrayLike, dynamic: npt.ArrayLike
          ) -> npt.NDArray[np.int16]:
    t = np.asarray(touch, dtype=np.int16)
    return (t * _PACK + np.asarray(static, dtype=np.int16)) * _PACK + np.asarray(
        dynamic, dtype=np.int16
    )


def _unpack(packed: npt.NDArray[np.integer[Any]]) -> tuple[Codes, Codes, Codes]:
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
    return _unpack(hold_filter(_pack(touch, static, dynamic), min_hold))


class HoldFilter:
    """The hold filter, causal and resumable: ``push(codes)`` one frame's codes, or
    ``push_block(codes)`` several frames ``(K, ...)`` at once (the batch path pushes the
    whole recording as one block); both return the filtered codes and give the same result
    however the frames are split into blocks."""

    def __init__(self, min_hold: int) -> None:
        self.min_hold = min_hold
        self._last: npt.NDArray[Any] | None = None  # raw codes of the last frame
        self._run: npt.NDArray[np.int64] | None = None  # how long they have held
        self._out: npt.NDArray[Any] | None = None  # filtered codes of the last frame

    def push(self, codes: npt.ArrayLike) -> npt.NDArray[Any]:
        out: npt.NDArray[Any] = self.push_block(np.asarray(codes)[None])[0]
        return out

    def push_block(self, codes: npt.ArrayLike) -> npt.NDArray[Any]:
        r = np.asarray(codes)
        k = r.shape[0]
        if k == 0:
            return r.copy()
        if self.min_hold <= 1:
            self._last = self._out = r[-1].copy()
            return r.copy()
        if k == 1 and self._out is not None and self._last is not None \
                and self._run is not None:
            # One streamed frame: the block rule below, without its (K, ...) machinery.
            x = r[0]
            run1 = np.where(x != self._last, 1, self._run + 1)
            out1 = np.where(run1 >= self.min_hold, x, self._out).astype(r.dtype, copy=False)
            self._last, self._run, self._out = x.copy(), run1, out1
            return out1[None].copy()
        idx = np.arange(k).reshape((k,) + (1,) * (r.ndim - 1))
        change = np.ones(r.shape, dtype=np.bool_)
        change[1:] = r[1:] != r[:-1]
        if self._last is not None:
            change[0] = r[0] != self._last
        run_start = np.maximum.accumulate(np.where(change, idx, 0), axis=0)
        run = idx - run_start + 1
        if self._run is not None:
            # A run that began before this block goes on while nothing has changed.
            going_on = ~np.logical_or.accumulate(change, axis=0)
            run = run + np.where(going_on, self._run, 0)
        stable = run >= self.min_hold
        if self._out is None:
            stable[0] = True  # the first frame is taken as it is
        last_stable = np.maximum.accumulate(np.where(stable, idx, -1), axis=0)
        out = np.take_along_axis(r, np.maximum(last_stable, 0), axis=0)
        if self._out is not None:
            out = np.where(last_stable >= 0, out, self._out)
        out = out.astype(r.dtype, copy=False)
        self._last, self._run, self._out = r[-1].copy(), run[-1].copy(), out[-1].copy()
        return out


def event_columns(
    per_frame: npt.ArrayLike, window: int, settle: int = 1,
    settle_rows: npt.ArrayLike | None = None, date_rows: npt.ArrayLike | None = None,
    date_code: int = 1,
) -> tuple[list[int], list[int]]:
    """Columns of a per-frame matrix ``(F, rows)`` grouped into events.

    The first frame opens the first column. A frame that differs from the current column
    opens an event that spans ``window`` frames; the column takes the symbols of the
    event's last frame (the end of the recording if it comes first) and is dropped if they
    equal the current column (a change undone within the window). Returns each column's
    first frame and the frame at which it is known (its accepted frame: the last frame of
    its window, or the frame whose change cut a settling event short). ``window == 1`` is
    the thesis' rule: a column at every change (§4.2). Not in the thesis: spec-notes "Event
    window".

    ``settle`` (frames, at least ``window``) lets the event go on past its window while
    only the rows marked in ``settle_rows`` change (the dynamic rows, whose relation is
    known only a dynamic window after the event): it ends before the first frame at which
    any other row changes, or after ``settle`` frames (spec-notes "Settling").

    ``date_rows`` (the touch rows) and ``date_code`` (T) date an event: a column in which
    some of those rows hold the code where the last column has another (touches begin)
    starts at the first frame of its event at which one of *those* rows held it, not at
    the change that opened the event (a cube slowing down 0.2 s before it lands is one
    event with its landing, dated at the landing; spec-notes "Event date"). One block
    through :class:`EventGrouper`.
    """
    m = np.asarray(per_frame)
    if m.shape[0] == 0:
        return [], []
    grouper = EventGrouper(window, settle, settle_rows, date_rows, date_code)
    events = grouper.push_block(m)
    last = grouper.finish()
    if last is not None:
        events.append(last)
    return [e[0] for e in events], [e[1] for e in events]


#: An event column: its first frame, the frame at which it is known, the symbols.
Event = tuple[int, int, npt.NDArray[Any]]
#: An open event as a stream knows it before its column is handed out: the frame its
#: window closed (from then on its touch and static rows are final: a change of one would
#: cut it), how many columns were known then, and that frame's symbols (its provisional
#: column). Recorded for every event that goes on settling past its window with symbols
#: other than the last column's, also one that is later dropped.
Opening = tuple[int, int, npt.NDArray[Any]]


class EventGrouper:
    """The event window, causal and resumable: ``push(column)`` one frame's symbols returns
    the event ``(first frame, frame at which it is known, symbols)`` once its window has
    closed, else ``None``; ``push_block(columns)`` takes several frames ``(K, rows)`` and
    returns their events; ``finish()`` closes a window left open at the end. ``settle``,
    ``settle_rows``, ``date_rows`` and ``date_code``: see :func:`event_columns`.

    :attr:`openings` lists the events that went on settling past their window, as known
    when the window closed (:data:`Opening`; none without settling, where a column is
    handed out when its window closes): what a live stream knows of a column before it
    is handed out (``docs/spec-notes.md``, "The open column")."""

    def __init__(
        self, window: int, settle: int = 1, settle_rows: npt.ArrayLike | None = None,
        date_rows: npt.ArrayLike | None = None, date_code: int = 1,
    ) -> None:
        self.window = max(1, window)
        self.settle = max(self.window, settle)
        # Rows whose changes never end a settling event (None: no row may settle).
        settling = None if settle_rows is None else np.asarray(settle_rows, dtype=bool)
        if settling is None or not settling.any():
            self.settle = self.window
        #: The rows that may not settle: a change of one ends a settling event.
        self._fixed: npt.NDArray[np.bool_] | None = None if settling is None else ~settling
        self._f = -1  # the last frame pushed
        self._current: npt.NDArray[Any] | None = None  # symbols of the last column
        self._open: int | None = None  # first frame of the open event
        self._last: npt.NDArray[Any] | None = None  # the last frame's symbols
        self._n = 0  # columns handed out so far
        self._snapped = -1  # the open event whose window-end symbols were recorded
        #: Every open event known so far (:data:`Opening`), in order.
        self.openings: list[Opening] = []
        #: The rows that date an event (None: every event starts at its first change).
        self._dating: npt.NDArray[np.bool_] | None = (
            None if date_rows is None or not np.asarray(date_rows, dtype=bool).any()
            else np.asarray(date_rows, dtype=bool))
        self._date_code = date_code
        #: Per dating row, the open event's first frame at which it took the dating code
        #: where the last column has another (-1: not yet).
        self._onset = np.full(0 if self._dating is None else int(self._dating.sum()), -1,
                              dtype=np.int64)

    def _begun(self, rows: npt.NDArray[Any]) -> npt.NDArray[np.bool_]:
        """Per frame of ``rows (K, n)`` (or one frame) and dating row: whether it holds the
        dating code where the last column does not."""
        assert self._dating is not None and self._current is not None
        code = self._date_code
        out: npt.NDArray[np.bool_] = ((rows[..., self._dating] == code)
                                      & (self._current[self._dating] != code))
        return out

    def _scan_date(self, m: npt.NDArray[Any], g0: int, lo: int, hi: int) -> None:
        """Records, per dating row not yet begun in the open event, the first frame among
        block rows ``lo..hi`` (inclusive) at which it began."""
        if self._dating is None or self._current is None:
            return
        lo = max(lo, 0)
        if hi < lo:
            return
        hit = self._begun(m[lo:hi + 1])
        new = (self._onset < 0) & hit.any(axis=0)
        self._onset[new] = g0 + lo + np.argmax(hit[:, new], axis=0)

    def _window_closed(self, frame: int, symbols: npt.NDArray[Any]) -> None:
        """The open event's window closed at ``frame`` and it goes on settling: its touch
        and static rows are final (a change of one would cut it), so a stream knows them
        now; recorded unless equal to the last column."""
        if self._current is not None and not np.array_equal(symbols, self._current):
            self.openings.append((frame, self._n, symbols.copy()))

    def push(self, column: npt.ArrayLike) -> Event | None:
        events = self.push_block(np.asarray(column)[None])
        return events[0] if events else None

    def _fixed_changed(self, a: npt.NDArray[Any], b: npt.NDArray[Any]) -> npt.NDArray[np.bool_]:
        """Per frame: whether a row that may not settle differs between ``a`` and ``b``."""
        assert self._fixed is not None
        out: npt.NDArray[np.bool_] = np.any((a != b)[..., self._fixed], axis=-1)
        return out

    def push_block(self, columns: npt.ArrayLike) -> list[Event]:
        m = np.asarray(columns)
        k = m.shape[0]
        out: list[Event] = []
        if k == 0:
            return out
        g0 = self._f + 1
        if k == 1 and self._current is not None:
            return self._push_one(m[0], g0)
        changed = np.ones(k, dtype=np.bool_)
        changed[1:] = np.any(m[1:] != m[:-1], axis=1)
        if self._last is not None:
            changed[0] = not np.array_equal(m[0], self._last)
        at = np.flatnonzero(changed)
        settling = self.settle > self.window
        if settling:
            fixed = np.ones(k, dtype=np.bool_)
            fixed[1:] = self._fixed_changed(m[1:], m[:-1])
            if self._last is not None:
                fixed[0] = bool(self._fixed_changed(m[0], self._last))
            at_fixed = np.flatnonzero(fixed)
        pos = 0
        if self._current is None:
            self._current = m[0].copy()
            out.append((0, 0, m[0].copy()))
            self._n = 1
            pos = 1
        if self.window == 1 and not settling:
            # Every change is a column of its own (thesis §4.2): no window to wait for.
            at = at[at >= pos]
            out.extend((g0 + int(j), g0 + int(j), row) for j, row in zip(at, m[at], strict=True))
            self._n += int(at.size)
            if at.size:
                self._current = m[at[-1]].copy()
            pos = k
        while pos < k:
            if self._open is None:
                # Frames since the last column hold its symbols, so the next event opens
                # at the first change from here on.
                i = int(np.searchsorted(at, pos))
                if i == at.size:
                    break
                self._open = g0 + int(at[i])
            end = self._open + self.window - 1 - g0
            if end >= k:
                break
            if settling:
                if end >= 0 and self._snapped != self._open:
                    self._snapped = self._open
                    self._window_closed(g0 + end, m[end])
                # Past the window the event goes on while only settling rows change.
                last = self._open + self.settle - 1 - g0
                i = int(np.searchsorted(at_fixed, max(end + 1, 0)))
                if i < at_fixed.size and at_fixed[i] <= last:
                    cut = int(at_fixed[i])
                    row = m[cut - 1] if cut > 0 else self._last
                    assert row is not None
                    self._scan_date(m, g0, self._open - g0, cut - 1)
                    # the column holds the frame before the cut, but is known only at the
                    # cut: its accepted frame is when an observer could have it
                    event = self._close(row, g0 + cut)
                    if event is not None:
                        out.append(event)
                    self._open = g0 + cut
                    pos = cut
                    continue
                if last >= k:
                    break
                end = last
            self._scan_date(m, g0, self._open - g0, end)
            event = self._close(m[end], g0 + end)
            if event is not None:
                out.append(event)
            pos = end + 1
        if self._open is not None:
            self._scan_date(m, g0, self._open - g0, k - 1)
        self._f = g0 + k - 1
        self._last = m[-1].copy()
        return out

    def _push_one(self, row: npt.NDArray[Any], g: int) -> list[Event]:
        """``push_block`` of one frame ``g`` after the first (the streaming hot path)."""
        out: list[Event] = []
        assert self._last is not None
        last = self._last
        if row.dtype == last.dtype and row.shape == last.shape and row.dtype.kind in "biu":
            changed = row.tobytes() != last.tobytes()  # integer codes: the same test, cheaper
        else:
            changed = not np.array_equal(row, last)
        if self.window == 1 and self.settle == 1:
            if changed:
                self._current = row.copy()
                out.append((g, g, row.copy()))
                self._n += 1
        else:
            if (self.settle > self.window and self._open is not None
                    and g > self._open + self.window - 1 and changed
                    and bool(self._fixed_changed(row, self._last))):
                # A row that may not settle changed after the window: the settling event
                # ends with the frame before (its symbols), known at this frame (its
                # accepted frame), and this frame opens the next one.
                event = self._close(self._last, g)
                if event is not None:
                    out.append(event)
                self._open = g
            if self._open is None and changed:
                self._open = g
            if self._open is not None and self._dating is not None:
                self._onset[(self._onset < 0) & self._begun(row)] = g
            if (self.settle > self.window and self._open is not None
                    and self._open + self.window - 1 == g):
                self._snapped = self._open
                self._window_closed(g, row)
            if self._open is not None and self._open + self.settle - 1 == g:
                event = self._close(row, g)
                if event is not None:
                    out.append(event)
        self._f = g
        self._last = row.copy()
        return out

    def _close(self, column: npt.NDArray[Any], f: int) -> Event | None:
        start, onset = self._open, self._onset.copy()
        self._open = None
        self._onset[:] = -1
        assert start is not None and self._current is not None
        if np.array_equal(column, self._current):
            return None
        if self._dating is not None:
            # The touches the column begins are dated by when they began.
            begun = self._begun(column) & (onset >= 0)
            if begun.any():
                start = int(onset[begun].min())
        self._current = column.copy()
        self._n += 1
        return (start, f, column.copy())

    def finish(self) -> Event | None:
        if self._open is None or self._last is None:
            return None
        return self._close(self._last, self._f)
