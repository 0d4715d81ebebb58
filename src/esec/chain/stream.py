"""Streaming ESEC assembly: roles, rows and event columns one frame at a time (thesis
§4.2-4.3). The batch path (``esec.chain.batch``) runs the same classes over a whole
recording."""

from __future__ import annotations

import dataclasses
import itertools
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Final, NamedTuple

import numpy as np
import numpy.typing as npt

from esec.chain.filters import (
    Codes,
    EventGrouper,
    HoldFilter,
    _pack,
    _unpack,
)
from esec.chain.model import (
    N_PAIRS,
    N_ROWS,
    PAIRS,
    Chain,
    Opening,
)
from esec.errors import ChainError, ParameterError, RecordingError
from esec.geometry import aabb_from_cube
from esec.params import Params, default_params
from esec.recording.model import Frame
from esec.recording.objects import ObjectLike, objects_with_roles
from esec.recording.validate import (
    check_finite_boxes,
    check_frame_cubes,
    cube_rows,
    positive_fps,
)
from esec.relations import RelationTracker, converse
from esec.roles import (
    RoleAssignment,
    RoleTracker,
    declared_roles_from_objects,
    ground_from_frame,
    pair_lookup,
    parent_indices,
)
from esec.symbols import Symbol, spell

_ROLE_KEY: Final = {"H": "hand", "G": "ground", "1": "1", "2": "2", "3": "3"}


class Column(NamedTuple):
    """One ESEC column: 30 symbol codes, the frame where its change began and the frame
    where the temporal filter accepted it (the same when the filter is off)."""

    symbols: Codes
    frame: int
    accepted_frame: int

    @property
    def labels(self) -> tuple[str, ...]:
        """The 30 symbols spelled as in the thesis' figures (``"N"``, ``"To"``, ``"MT"``)."""
        return tuple(spell(int(s)) for s in self.symbols)




def _role_pair_columns(roles: RoleAssignment) -> list[tuple[int, int, bool] | None]:
    """Per thesis pair (in ``PAIRS`` order): ``(pair column, start frame, converse?)`` or
    ``None`` while a role is missing. A pair's static code is stored from the lower object
    index's point of view, so a role pair whose first object has the higher index is read
    through the converse (Ab<->Be, To<->Bo, In<->Sa)."""
    lut = pair_lookup(len(roles.ids))
    out: list[tuple[int, int, bool] | None] = []
    for a, b in PAIRS:
        oa, ob = roles.index(_ROLE_KEY[a]), roles.index(_ROLE_KEY[b])
        if oa is None or ob is None or oa == ob:
            out.append(None)
            continue
        start = max(roles.starts.get(_ROLE_KEY[a], 0), roles.starts.get(_ROLE_KEY[b], 0))
        out.append((int(lut[oa, ob]), start, oa > ob))
    return out




_U: Final = int(Symbol.U)
#: The dynamic rows of a column: the rows that settle (``Params.dynamic_settling``).
_DYNAMIC_ROWS: Final = np.arange(N_ROWS) >= 2 * N_PAIRS
#: The touch rows of a column: the rows that date an event (``Params.event_date``).
_TOUCH_ROWS: Final = np.arange(N_ROWS) < N_PAIRS
_BLANK: Final = np.full(N_ROWS, _U, dtype=np.int8)  # a column before any pair is written
#: Per live pair: thesis row, pair column, read through the converse, start frame.
_PairSpecs = tuple[
    npt.NDArray[np.intp], npt.NDArray[np.intp], npt.NDArray[np.bool_], npt.NDArray[np.int64]
]


#: Hand index, Ground index, and how each was decided (an empty ``how``: still to infer).
Anchors = tuple[int | None, int | None, str, str]


def _checked_objects(objects: Sequence[ObjectLike], source: str) -> tuple[ObjectLike, ...]:
    """``objects`` as a tuple, each with a string ``id`` (plain id strings are a mistake
    that would otherwise surface as an AttributeError deep in the relations)."""
    out = tuple(objects)
    for k, o in enumerate(out):
        if not isinstance(getattr(o, "id", None), str):
            raise ParameterError(
                f"{source}: objects[{k}]: expected an object with an id, such as "
                f"esec.ObjectInfo('hand', role='hand') or a recording's objects, got "
                f"{type(o).__name__} {o!r}"[:300]
            )
    return out


def _anchor_roles(
    objects: Sequence[ObjectLike], roles: Mapping[str, str] | None, source: str
) -> Anchors:
    """Hand and Ground given by the caller (``roles``) or declared in the recording; an
    empty ``how`` means "infer it"."""
    hand, ground = declared_roles_from_objects(objects, source)
    hand_how = "declared in the recording" if hand is not None else ""
    ground_how = "declared in the recording" if ground is not None else ""
    if roles:
        index = {o.id: k for k, o in enumerate(objects)}
        for key in roles:
            if key not in ("hand", "ground"):
                raise ChainError(f"{source}: roles: unknown role {key!r}; expected hand, ground")
        for key, oid in roles.items():
            if oid not in index:
                raise ChainError(f"{source}: roles.{key}: unknown object id {oid!r}")
        if "hand" in roles:
            hand, hand_how = index[roles["hand"]], "given by the caller"
        if "ground" in roles:
            ground, ground_how = index[roles["ground"]], "given by the caller"
    if hand is not None and hand == ground:
        raise ChainError(f"{source}: roles: the hand and the ground are the same object")
    return hand, ground, hand_how, ground_how


class ChainCore:
    """Streaming ESEC from per-frame relation codes (the pure core of :class:`ChainBuilder`).

    ``push(touch, static, dynamic, visible, boxes)`` takes one frame's ``(P,)`` codes,
    ``(N,)`` visibility and ``(N, 6)`` canonical boxes and returns the columns that became
    final with it. Gives the same chain as :func:`esec_from_relations` (tested).
    """

    def __init__(
        self,
        objects: Sequence[ObjectLike],
        params: Params | None = None,
        roles: Mapping[str, str] | None = None,
        name: str = "",
        source: str = "<stream>",
        fps: float | None = None,
        *,
        anchors: Anchors | None = None,
    ) -> None:
        self.objects = _checked_objects(objects, source)
        self.params = params if params is not None else default_params()
        self.name = name
        self.source = source
        n = len(self.objects)
        self.n = n
        if anchors is None:
            anchors = _anchor_roles(self.objects, roles, source)
        hand, ground, self._hand_how, self._ground_how = anchors
        if hand is None:
            raise ChainError(
                f"{source}: no hand: declare role 'hand' in the recording's objects, or "
                "give roles={'hand': id} to ChainBuilder, FramePredictor or "
                "extraction_from_recording"
            )
        self._hand = hand
        self._ground = ground
        m = self.params.min_hold_frames
        self._filters = [HoldFilter(m) for _ in range(2)]  # pair triples, visibility
        self._tracker: RoleTracker | None = None
        self._columns: list[Column] = []
        self._specs: tuple[int, _PairSpecs] | None = None
        #: _live_pairs' specs with the rows of the three aspects and the latest start.
        self._column_specs: tuple[
            _PairSpecs, npt.NDArray[np.intp], npt.NDArray[np.intp], npt.NDArray[np.intp],
            npt.NDArray[np.intp], npt.NDArray[np.bool_], int] | None = None
        if (self.params.event_window > 0 or self.params.dynamic_settling > 0) and fps is None:
            raise ChainError(f"{source}: an event window needs the frame rate (fps)")
        self._events = EventGrouper(
            self.params.event_frames(fps) if fps else 1,
            self.params.settling_frames(fps) if fps else 1,
            _DYNAMIC_ROWS,
            _TOUCH_ROWS if self.params.event_date == "touch" else None,
            int(Symbol.T),
        )
        self._f = 0
        self._finished = False
        self._parents = parent_indices(self.objects)

    @property
    def frame_count(self) -> int:
        return self._f

    @property
    def finished(self) -> bool:
        return self._finished

    def push(
        self,
        touch: npt.ArrayLike,
        static: npt.ArrayLike,
        dynamic: npt.ArrayLike,
        visible: npt.ArrayLike,
        boxes: npt.ArrayLike | None = None,
    ) -> list[Column]:
        """One frame: ``(P,)`` codes, ``(N,)`` visibility, ``(N, 6)`` canonical boxes."""
        tracker = self._tracker
        if (tracker is not None and tracker.full and not self._finished
                and self._filters[0].min_hold <= 1):
            # Every role given and no hold filter: the frame's column directly (what
            # push_block does for one frame, without its blocks and role steps).
            return self._push_column(touch, static, dynamic)
        return self.push_block(
            np.asarray(touch)[None], np.asarray(static)[None], np.asarray(dynamic)[None],
            np.asarray(visible)[None], None if boxes is None else np.asarray(boxes)[None],
        )

    def push_block(
        self,
        touch: npt.ArrayLike,
        static: npt.ArrayLike,
        dynamic: npt.ArrayLike,
        visible: npt.ArrayLike,
        boxes: npt.ArrayLike | None = None,
    ) -> list[Column]:
        """Several frames at once: ``(K, P)`` codes, ``(K, N)`` visibility, ``(K, N, 6)``
        canonical boxes. The result does not depend on how the frames are split into
        blocks; the batch path pushes a whole recording as one block."""
        if self._finished:
            raise ChainError(f"{self.source}: push after finish()")
        f0 = self._f
        if self._filters[0].min_hold <= 1:
            # No hold filter: the codes as they come (packing them would change nothing).
            t, s, d = (np.asarray(x, dtype=np.int8) for x in (touch, static, dynamic))
            vis = np.asarray(visible, dtype=np.bool_)
        else:
            t, s, d = _unpack(self._filters[0].push_block(_pack(touch, static, dynamic)))
            vis = self._filters[1].push_block(
                np.asarray(visible, dtype=np.int8)).astype(np.bool_)
        k = t.shape[0]
        if k == 0:
            return []
        bx = None if boxes is None else np.asarray(boxes, dtype=np.float64)
        if self._tracker is None:
            if self._ground is None and not self._ground_how:
                if bx is None:
                    raise ChainError(f"{self.source}: the ground is not declared and no boxes")
                self._ground, self._ground_how = ground_from_frame(
                    bx[0], vis[0], t[0], exclude=self._hand
                )
            self._tracker = RoleTracker(
                [o.id for o in self.objects], self._parents, self._hand, self._ground
            )
        # Roles change only where touch or visibility does, and only until 1, 2, 3 are given.
        segments: list[int] = []  # block frames at which roles were handed out
        if not self._tracker.full:
            volume = (
                np.zeros((k, self.n)) if bx is None
                else np.prod(bx[..., 3:] - bx[..., :3], axis=-1)
            )
            steps = np.ones(k, dtype=np.bool_)
            steps[1:] = np.any(t[1:] != t[:-1], axis=1) | np.any(vis[1:] != vis[:-1], axis=1)
            for g in np.flatnonzero(steps):
                if self._tracker.full:
                    break
                if self._tracker.step(f0 + int(g), t[g], vis[g], volume[g]):
                    segments.append(int(g))
        rows_all, pcol_all, flip_all, start_all = self._live_pairs()
        columns = np.full((k, N_ROWS), _U, dtype=np.int8)
        for a, b in itertools.pairwise([0, *segments, k]):
            live = start_all <= f0 + a
            if a == b or not live.any():
                continue
            rows, pcol, flip = rows_all[live], pcol_all[live], flip_all[live]
            columns[a:b, rows] = t[a:b, pcol]
            st = s[a:b, pcol]
            columns[a:b, rows + N_PAIRS] = np.where(flip, converse(st), st)
            columns[a:b, rows + 2 * N_PAIRS] = d[a:b, pcol]
        self._f += k
        return [self._append(event) for event in self._events.push_block(columns)]

    def _push_column(
        self, touch: npt.ArrayLike, static: npt.ArrayLike, dynamic: npt.ArrayLike
    ) -> list[Column]:
        f0 = self._f
        specs = self._live_pairs()
        if self._column_specs is None or self._column_specs[0] is not specs:
            rows, pcol, flip, start = specs
            self._column_specs = (specs, rows, rows + N_PAIRS, rows + 2 * N_PAIRS, pcol, flip,
                                  int(start.max()) if start.size else -1)
        _, rows_t, rows_s, rows_d, pcol, flip, latest = self._column_specs
        column = _BLANK.copy()
        if latest > f0:  # a pair whose roles are not both given yet at this frame
            live = specs[3] <= f0
            rows_t, rows_s, rows_d = rows_t[live], rows_s[live], rows_d[live]
            pcol, flip = pcol[live], flip[live]
        if pcol.size:
            column[rows_t] = np.asarray(touch, dtype=np.int8).take(pcol)
            st = np.asarray(static, dtype=np.int8).take(pcol)
            column[rows_s] = np.where(flip, converse(st), st)
            column[rows_d] = np.asarray(dynamic, dtype=np.int8).take(pcol)
        self._f += 1
        return [self._append(event) for event in self._events.push_block(column[None])]

    def _append(self, event: tuple[int, int, Codes]) -> Column:
        start, end, symbols = event
        m = self.params.min_hold_frames
        new = Column(symbols, start if start == 0 else start - (m - 1), end)
        self._columns.append(new)
        return new

    def _live_pairs(self) -> _PairSpecs:
        """Thesis rows, pair columns, converse flags and start frames of every pair whose
        roles both exist; cached while no new role is given (a few times per recording)."""
        n_roles = -1 if self._tracker is None else len(self._tracker.assigned)
        if self._specs is None or self._specs[0] != n_roles:
            live = [(k, sp) for k, sp in enumerate(_role_pair_columns(self.roles))
                    if sp is not None]
            self._specs = (n_roles, (
                np.array([k for k, _ in live], dtype=np.intp),
                np.array([sp[0] for _, sp in live], dtype=np.intp),
                np.array([sp[2] for _, sp in live], dtype=np.bool_),
                np.array([sp[1] for _, sp in live], dtype=np.int64),
            ))
        return self._specs[1]

    @property
    def roles(self) -> RoleAssignment:
        if self._tracker is None:
            return RoleTracker(
                [o.id for o in self.objects], self._parents, self._hand, self._ground
            ).assignment(self._ground_how, self._hand_how)
        return self._tracker.assignment(self._ground_how, self._hand_how)

    @property
    def chain(self) -> Chain:
        cols = self._columns
        matrix = (
            np.stack([c.symbols for c in cols], axis=1)
            if cols else np.zeros((N_ROWS, 0), dtype=np.int8)
        )
        return Chain(
            matrix,
            tuple(c.frame for c in cols),
            tuple(c.accepted_frame for c in cols),
            self.roles.as_ids(),
            self.name,
            openings=self.openings,
        )

    @property
    def openings(self) -> tuple[Opening, ...]:
        """Every event opened so far as the stream knew it then (:class:`Opening`)."""
        return self.openings_from(0)

    def openings_from(self, start: int) -> tuple[Opening, ...]:
        """The events opened so far from the ``start``-th on (counted from 0)."""
        return tuple(Opening(f, a, s) for f, a, s in self._events.openings[start:])

    def finish(self) -> Chain:
        """End of the stream: changes not yet held long enough are never accepted (as in
        the batch path); returns the final chain."""
        if not self._finished:
            event = self._events.finish()
            if event is not None:
                self._append(event)
        self._finished = True
        return self.chain




def _boxes_from_cubes(f: Frame) -> Frame:
    """The frame with the box around each visible object's cube where its box is NaN (a
    live source that gives only cubes, as a VR engine does)."""
    if f.cubes is None:
        return f
    c = np.asarray(f.cubes)
    rows = np.asarray(f.visible, dtype=bool) & cube_rows(c) & np.isnan(f.boxes).any(axis=1)
    if not rows.any():
        return f
    boxes = np.array(f.boxes, dtype=np.float64)
    boxes[rows] = aabb_from_cube(c[rows, :3], c[rows, 3:6], c[rows, 6:])
    return dataclasses.replace(f, boxes=boxes)


class ChainBuilder:
    """Streaming ESEC: ``push(frame)`` one :class:`~esec.recording.Frame` at a time (boxes in
    the recording's coordinates, visibility, oriented cubes and point clouds, exactly what
    the batch path reads) returns the columns that became final with this frame; with the
    temporal filter on, a column is returned ``min_hold_frames - 1`` frames after it began.
    ``finish()`` ends the stream; ``.chain`` is the chain so far. Gives the same chain as
    :func:`~esec.chain.batch.chain_from_recording` (tested with Hypothesis). The Hand must be
    declared in ``objects`` or given in ``roles`` (its inference needs the whole recording);
    the Ground is inferred from the first frame when not given, as in the batch path.
    """

    def __init__(
        self,
        objects: Sequence[ObjectLike],
        fps: float,
        up: str = "+z",
        params: Params | None = None,
        roles: Mapping[str, str] | None = None,
        name: str = "",
    ) -> None:
        objects = _checked_objects(objects, "ChainBuilder")
        fps = positive_fps(fps, "ChainBuilder")
        self.params = params if params is not None else default_params()
        self.up = up
        # The relations read who the hand is from the objects: roles= declares it there.
        self._tracker = RelationTracker(objects_with_roles(objects, roles), fps, up,
                                        self.params)
        self._ids = tuple(o.id for o in self._tracker.objects)
        self._core = ChainCore(objects, self.params, roles, name, fps=fps)
        self.fps = fps
        self._last_time = -math.inf

    def push(
        self,
        frame: Frame | npt.ArrayLike,
        visible: npt.ArrayLike | None = None,
        cubes: npt.ArrayLike | None = None,
        points: Mapping[int, npt.NDArray[np.float64] | None] | None = None,
    ) -> list[Column]:
        """The columns that became final with ``frame``. The old form ``push(boxes,
        visible, cubes=None, points=None)`` still works but warns: it lets a caller drop
        the cubes or clouds without a word."""
        f = frame_of(frame, visible, cubes, points, "ChainBuilder.push",
                     time=self._core.frame_count / self.fps)
        if self._core.finished:
            raise ChainError(f"{self._core.source}: push after finish()")
        t = check_frame_time(f.time, self._last_time, self._core.frame_count)
        if f.n_objects == len(self._ids):  # (a wrong count is the tracker's error below)
            # Cubes first: an object given by its cube alone gets the box around it, as
            # the file reader gives it (recording format, "cube").
            check_frame_cubes(f.cubes, f.visible, "<stream>", self._core.frame_count,
                              self._ids)
            f = _boxes_from_cubes(f)
            check_finite_boxes(f.boxes, f.visible, self._ids, "<stream>", self._core.frame_count)
        rel = self._tracker.push(f.boxes, f.visible, f.cubes, f.points)
        # Only a frame that passed every check advances the stream: after a refused frame
        # the caller may push a corrected one (or the next) as if it had never come.
        self._last_time = t
        # The tracker already holds this frame's canonical boxes (NaN where invisible).
        return self._core.push(
            rel.touch, rel.static, rel.dynamic, f.visible, self._tracker.canonical
        )

    def finish(self) -> Chain:
        """End of the stream: changes not yet held long enough are never accepted (as in
        the batch path); returns the final chain. Pushing after it is an error."""
        return self._core.finish()

    @property
    def chain(self) -> Chain:
        return self._core.chain

    @property
    def openings(self) -> tuple[Opening, ...]:
        """Every event opened so far, as the stream knew it when it opened."""
        return self._core.openings

    def openings_from(self, start: int) -> tuple[Opening, ...]:
        """The events opened so far from the ``start``-th on (counted from 0)."""
        return self._core.openings_from(start)

    @property
    def roles(self) -> RoleAssignment:
        return self._core.roles


def check_frame_time(t: float, last: float, index: int) -> float:
    """``t`` if it is a finite time after ``last``: a stream takes the frames a recording
    file may hold (strictly increasing times, format ``frames[].t``), no others."""
    if not math.isfinite(t):
        raise RecordingError("<stream>", f"frame {index}: t", f"expected a finite time, got {t!r}")
    if t <= last:
        raise RecordingError(
            "<stream>", f"frame {index}: t",
            f"expected frames in strictly increasing t, got {t!r} after {last!r}",
        )
    return t


def frame_of(
    frame: Frame | npt.ArrayLike,
    visible: npt.ArrayLike | None,
    cubes: npt.ArrayLike | None,
    points: Mapping[int, npt.NDArray[np.float64] | None] | None,
    where: str,
    time: float,
) -> Frame:
    """``frame`` itself, or a :class:`Frame` at ``time`` of the deprecated ``(boxes,
    visible, cubes, points)`` form, with a :class:`DeprecationWarning`."""
    if isinstance(frame, Frame):
        if visible is not None or cubes is not None or points is not None:
            raise TypeError(f"{where}: pass a Frame alone (it already holds all the geometry)")
        return frame
    if visible is None:
        raise TypeError(f"{where}: expected a Frame (such as recording.frame(f))")
    warnings.warn(
        f"{where}(boxes, visible, cubes, points) is deprecated: push a Frame "
        "(recording.frame(f)), which carries every kind of geometry",
        DeprecationWarning,
        stacklevel=3,
    )
    return Frame(time, np.asarray(frame), np.asarray(visible), cubes, points)  # type: ignore[arg-type]
