"""The ESEC and SEC matrices: data model, JSON form and text layout.

An ESEC has 30 rows — ten fundamental-object pairs times three aspects (touch, static,
dynamic) — in the thesis order (thesis §4.3, Fig. 5.19-5.28) and a column for every event:
a frame at which any of the 30 values changes. A SEC is the ten touch rows alone with their
own event columns (thesis §4.2).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Final, NamedTuple, Protocol

import numpy as np
import numpy.typing as npt

from esec.errors import ChainError
from esec.geometry import canonical_boxes
from esec.params import Params
from esec.relations import RecordingLike, RelationTracker, converse, relations_from_recording
from esec.roles import (
    ObjectLike,
    RoleAssignment,
    RoleTracker,
    declared_roles_from_objects,
    ground_from_frame,
    hand_from_sequence,
    pair_lookup,
    parent_indices,
    roles_from_relations,
)
from esec.symbols import Aspect, Symbol, allowed, spell

__all__ = [
    "ASPECT_PREFIX",
    "N_PAIRS",
    "N_ROWS",
    "PAIRS",
    "ROLES",
    "ROW_LABELS",
    "Chain",
    "ChainBuilder",
    "ChainCore",
    "Column",
    "EventGrouper",
    "Extraction",
    "HoldFilter",
    "chain_from_json",
    "chain_from_recording",
    "dedupe_columns",
    "esec_from_relations",
    "event_columns",
    "extraction_from_recording",
    "hold_filter",
    "hold_filter_pairs",
    "matrix_from_codes",
    "row_index",
    "sec_from_chain",
]

#: The five fundamental roles (thesis §4.3, Table 1).
ROLES: Final = ("H", "1", "2", "3", "G")
#: The ten pairs in the thesis' row order.
PAIRS: Final[tuple[tuple[str, str], ...]] = (
    ("H", "1"), ("H", "2"), ("H", "3"), ("H", "G"),
    ("1", "2"), ("1", "3"), ("1", "G"),
    ("2", "3"), ("2", "G"),
    ("3", "G"),
)
N_PAIRS: Final = len(PAIRS)
N_ROWS: Final = 3 * N_PAIRS
ASPECT_PREFIX: Final = {Aspect.TOUCH: "tn", Aspect.STATIC: "ssr", Aspect.DYNAMIC: "dsr"}
#: Row labels as in the JSON form: "tn:H,1", ..., "ssr:1,G", ..., "dsr:3,G".
ROW_LABELS: Final[tuple[str, ...]] = tuple(
    f"{ASPECT_PREFIX[aspect]}:{a},{b}" for aspect in Aspect for a, b in PAIRS
)
_ROW_ALPHABET: Final = tuple(
    frozenset(int(s) for s in allowed(Aspect(r // N_PAIRS))) for r in range(N_ROWS)
)

Matrix = npt.NDArray[np.int8]


def row_index(aspect: Aspect, pair: tuple[str, str]) -> int:
    """Row of ``pair`` in the block of ``aspect`` (0-based)."""
    return int(aspect) * N_PAIRS + PAIRS.index(pair)


def dedupe_columns(matrix: Matrix) -> npt.NDArray[np.intp]:
    """Indices of the columns that differ from the column before (the first always counts)."""
    if matrix.shape[1] == 0:
        return np.zeros(0, dtype=np.intp)
    changed = np.any(matrix[:, 1:] != matrix[:, :-1], axis=0)
    return np.concatenate(([0], np.flatnonzero(changed) + 1)).astype(np.intp)


@dataclass(frozen=True, eq=False)
class Chain:
    """An event chain: ``matrix[row, column]`` holds a :class:`Symbol` code.

    ``frames[c]`` is the frame at which column ``c`` starts (the first frame of the change);
    ``accepted_frames[c]`` is the frame at which the temporal filter accepted it (equal to
    ``frames`` when the filter is off). ``roles`` maps "hand", "ground", "1", "2", "3" to
    object ids (``None`` where the role never got an object). ``rows`` is 30 for an ESEC and
    10 for a SEC. ``static_rows=False`` marks a chain whose static rows were not measured
    (key-frame graphs, :mod:`esec.keyframes`): they hold placeholders that keep eq. 13, and
    similarity compares the touch and dynamic rows only (:attr:`kind` ``"sec+dsr"``).
    """

    matrix: Matrix
    frames: tuple[int, ...] = ()
    accepted_frames: tuple[int, ...] = ()
    roles: Mapping[str, str | None] = field(default_factory=dict)
    name: str = ""
    sec: bool = False
    static_rows: bool = True

    def __post_init__(self) -> None:
        m = np.asarray(self.matrix)
        n_rows = N_PAIRS if self.sec else N_ROWS
        if m.ndim != 2 or m.shape[0] != n_rows:
            raise ChainError(f"chain {self.name!r}: expected {n_rows} rows, got shape {m.shape}")
        m = m.astype(np.int8, copy=True)
        m.setflags(write=False)
        object.__setattr__(self, "matrix", m)
        n = m.shape[1]
        frames = tuple(int(f) for f in self.frames) if self.frames else tuple(range(n))
        accepted = tuple(int(f) for f in self.accepted_frames) if self.accepted_frames else frames
        if len(frames) != n or len(accepted) != n:
            raise ChainError(
                f"chain {self.name!r}: {n} columns but {len(frames)} frames and "
                f"{len(accepted)} accepted frames"
            )
        object.__setattr__(self, "frames", frames)
        object.__setattr__(self, "accepted_frames", accepted)
        object.__setattr__(self, "roles", dict(self.roles))

    @property
    def n_columns(self) -> int:
        return int(self.matrix.shape[1])

    @property
    def kind(self) -> str:
        """``"sec"``, ``"esec"`` or ``"sec+dsr"`` (touch and dynamic rows, no static)."""
        return "sec" if self.sec else ("esec" if self.static_rows else "sec+dsr")

    @property
    def row_labels(self) -> tuple[str, ...]:
        return ROW_LABELS[:N_PAIRS] if self.sec else ROW_LABELS

    def column(self, c: int) -> tuple[str, ...]:
        return tuple(spell(v) for v in self.matrix[:, c])

    def prefix(self, n_columns: int) -> Chain:
        """The first ``n_columns`` columns (what an observer has seen so far)."""
        n = max(0, min(n_columns, self.n_columns))
        return Chain(
            self.matrix[:, :n], self.frames[:n], self.accepted_frames[:n],
            self.roles, self.name, self.sec, self.static_rows,
        )

    def invalid_cells(self) -> list[tuple[int, int]]:
        """(row, column) of every cell whose symbol is outside its aspect's alphabet."""
        bad: list[tuple[int, int]] = []
        for r in range(self.matrix.shape[0]):
            alphabet = _ROW_ALPHABET[r]
            for c in range(self.n_columns):
                if int(self.matrix[r, c]) not in alphabet:
                    bad.append((r, c))
        return bad

    def equals(self, other: Chain) -> bool:
        """Same shape and symbols (frames and roles are not compared)."""
        return self.matrix.shape == other.matrix.shape and bool(
            np.array_equal(self.matrix, other.matrix)
        )

    def to_json(self) -> dict[str, Any]:
        """The ``esec.chain/1`` JSON form (issue 2); ``static_rows`` only when false."""
        doc: dict[str, Any] = {
            "format": "esec.chain/1",
            "name": self.name,
            "sec": self.sec,
            "rows": list(self.row_labels),
            "columns": [list(self.column(c)) for c in range(self.n_columns)],
            "frames": list(self.frames),
            "accepted_frames": list(self.accepted_frames),
            "roles": {k: self.roles.get(k) for k in ("hand", "ground", "1", "2", "3")},
        }
        if not self.static_rows and not self.sec:
            doc["static_rows"] = False
        return doc

    def to_table(self) -> str:
        """Text layout like the thesis' figures: row labels left, column numbers below."""
        labels = [lab.replace(":", " ") for lab in self.row_labels]
        cells = [[spell(v) for v in self.matrix[r]] for r in range(self.matrix.shape[0])]
        width = max([3, *(len(c) for row in cells for c in row), len(str(self.n_columns))])
        lw = max(len(lab) for lab in labels)
        lines: list[str] = []
        for r, lab in enumerate(labels):
            if r and r % N_PAIRS == 0:
                lines.append("")
            lines.append(f"{lab:<{lw}}  " + " ".join(f"{c:<{width}}" for c in cells[r]).rstrip())
        lines.append(
            f"{'':<{lw}}  " + " ".join(f"{c + 1:<{width}}" for c in range(self.n_columns)).rstrip()
        )
        return "\n".join(lines)


def sec_from_chain(chain: Chain) -> Chain:
    """The SEC of an ESEC: its ten touch rows with repeated columns removed (thesis §4.2)."""
    if chain.sec:
        return chain
    touch = chain.matrix[:N_PAIRS]
    keep = dedupe_columns(touch)
    return Chain(
        touch[:, keep],
        tuple(chain.frames[i] for i in keep),
        tuple(chain.accepted_frames[i] for i in keep),
        chain.roles,
        chain.name,
        sec=True,
    )


def chain_from_json(doc: Mapping[str, Any], source: str = "<json>") -> Chain:
    """Parse the ``esec.chain/1`` JSON form; errors name ``source`` and the JSON path."""
    from esec.symbols import parse_symbol

    if doc.get("format") != "esec.chain/1":
        raise ChainError(f"{source}: format: expected 'esec.chain/1', got {doc.get('format')!r}")
    sec = bool(doc.get("sec", False))
    rows = doc.get("rows")
    expected = list(ROW_LABELS[:N_PAIRS] if sec else ROW_LABELS)
    if rows != expected:
        raise ChainError(f"{source}: rows: expected the {len(expected)} labels in thesis order")
    columns = doc.get("columns")
    if not isinstance(columns, Sequence):
        raise ChainError(f"{source}: columns: expected a list of columns")
    matrix = np.zeros((len(expected), len(columns)), dtype=np.int8)
    for c, col in enumerate(columns):
        if not isinstance(col, Sequence) or len(col) != len(expected):
            raise ChainError(f"{source}: columns[{c}]: expected {len(expected)} symbols")
        for r, text in enumerate(col):
            try:
                matrix[r, c] = parse_symbol(str(text))
            except KeyError:
                raise ChainError(
                    f"{source}: columns[{c}][{r}]: unknown symbol {text!r}"
                ) from None
    roles = doc.get("roles") or {}
    return Chain(
        matrix,
        tuple(doc.get("frames") or ()),
        tuple(doc.get("accepted_frames") or ()),
        {str(k): (None if v is None else str(v)) for k, v in roles.items()},
        str(doc.get("name", "")),
        sec,
        doc.get("static_rows", True) is not False,
    )


def _symbols_matrix(columns: Sequence[Sequence[Symbol | int]]) -> Matrix:
    return np.array(columns, dtype=np.int8).T


# ---------------------------------------------------------------------------------------------
# Builders: from per-pair relation codes to the ESEC (thesis §4.2-4.3).
# ---------------------------------------------------------------------------------------------

Codes = npt.NDArray[np.int8]
Bools = npt.NDArray[np.bool_]

_ROLE_KEY: Final = {"H": "hand", "G": "ground", "1": "1", "2": "2", "3": "3"}


class Column(NamedTuple):
    """One ESEC column: 30 symbol codes, the frame where its change began and the frame
    where the temporal filter accepted it (the same when the filter is off)."""

    symbols: Codes
    frame: int
    accepted_frame: int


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
    n = r.shape[0]
    idx = np.arange(n).reshape((n,) + (1,) * (r.ndim - 1))
    change = np.ones(r.shape, dtype=np.bool_)
    change[1:] = r[1:] != r[:-1]
    run_start = np.maximum.accumulate(np.where(change, idx, 0), axis=0)
    stable = (idx - run_start + 1) >= min_hold
    stable[0] = True
    last_stable = np.maximum.accumulate(np.where(stable, idx, 0), axis=0)
    return np.take_along_axis(r, last_stable, axis=0)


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
    n = m.shape[0]
    if n == 0:
        return [], []
    if window <= 1:
        keep = dedupe_columns(m.T)
        return [int(f) for f in keep], [int(f) for f in keep]
    # Frames whose row differs from the previous frame: the only places an event can open.
    changed = np.flatnonzero(np.any(m[1:] != m[:-1], axis=1)) + 1
    starts, ends = [0], [0]
    current = 0  # frame whose symbols the last column holds
    k = 0
    while k < changed.size:
        f = int(changed[k])
        if np.array_equal(m[f], m[current]):
            k += 1
            continue
        e = min(f + window - 1, n - 1)
        if not np.array_equal(m[e], m[current]):
            starts.append(f)
            ends.append(e)
            current = e
        # The next event opens at the first change after this window (frames in between
        # hold the symbols of frame e).
        k = int(np.searchsorted(changed, e + 1))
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


def matrix_from_codes(
    touch: Codes, static: Codes, dynamic: Codes, roles: RoleAssignment
) -> Codes:
    """Per-frame 30-value columns ``(F, 30)``: the role pairs' codes, U before both roles
    of a pair exist (thesis §4.3; Appendix A eq. 13: U holds in all three rows of a pair)."""
    n_frames = touch.shape[0]
    out = np.full((n_frames, N_ROWS), Symbol.U, dtype=np.int8)
    f = np.arange(n_frames)
    for k, spec in enumerate(_role_pair_columns(roles)):
        if spec is None:
            continue
        p, start, flip = spec
        live = f >= start
        st = converse(static[:, p]) if flip else static[:, p]
        out[live, k] = touch[live, p]
        out[live, N_PAIRS + k] = st[live]
        out[live, 2 * N_PAIRS + k] = dynamic[live, p]
    return out


def esec_from_relations(
    touch: npt.ArrayLike,
    static: npt.ArrayLike,
    dynamic: npt.ArrayLike,
    visible: npt.ArrayLike,
    objects: Sequence[ObjectLike],
    *,
    boxes: npt.ArrayLike | None = None,
    roles: Mapping[str, str] | None = None,
    params: Params | None = None,
    name: str = "",
    source: str = "<relations>",
    fps: float | None = None,
) -> tuple[Chain, RoleAssignment]:
    """The ESEC of per-pair relation codes (batch; thesis §4.2-4.3).

    ``touch``, ``static``, ``dynamic``: ``(F, P)`` codes over the pairs ``i < j`` of
    ``objects`` (static from ``i``'s point of view); ``visible (F, N)``; ``boxes (F, N, 6)``
    canonical boxes (axis 2 up), needed to infer Hand/Ground and to rank fragments. ``roles``
    may give ``{"hand": id, "ground": id}``; otherwise the recording's declared roles are
    used, else they are inferred (reported in the returned :class:`RoleAssignment`).
    The temporal filter (``params.min_hold_frames``) is applied to every pair's codes and to
    visibility *before* roles, so roles see the filtered touch.
    """
    p = params if params is not None else Params()
    t_raw = np.asarray(touch, dtype=np.int8)
    s_raw = np.asarray(static, dtype=np.int8)
    d_raw = np.asarray(dynamic, dtype=np.int8)
    vis_raw = np.asarray(visible, dtype=np.bool_)
    n = len(objects)
    n_frames = t_raw.shape[0]
    n_pairs = n * (n - 1) // 2
    for label, arr in (("touch", t_raw), ("static", s_raw), ("dynamic", d_raw)):
        if arr.shape != (n_frames, n_pairs):
            raise ChainError(
                f"{source}: {label}: expected shape {(n_frames, n_pairs)}, got {arr.shape}"
            )
    if vis_raw.shape != (n_frames, n):
        raise ChainError(f"{source}: visible: expected shape {(n_frames, n)}, got {vis_raw.shape}")
    if n_frames == 0:
        raise ChainError(f"{source}: no frames")
    bx = None if boxes is None else np.asarray(boxes, dtype=np.float64)
    m = p.min_hold_frames
    t, s, d = hold_filter_pairs(t_raw, s_raw, d_raw, m)
    vis = hold_filter(vis_raw.astype(np.int8), m).astype(np.bool_)
    hand, ground, hand_how, ground_how = _anchor_roles(objects, roles, source)
    if ground is None and not ground_how:
        if bx is None:
            raise ChainError(f"{source}: the ground is not declared and no boxes to infer it")
        ground, ground_how = ground_from_frame(bx[0], vis[0], t[0], exclude=hand)
    if hand is None and not hand_how:
        if bx is None:
            raise ChainError(f"{source}: the hand is not declared and no boxes to infer it")
        hand, hand_how = hand_from_sequence(bx, vis, t, exclude=ground)
    volumes = _volumes(bx, n_frames, n)
    assignment = roles_from_relations(
        objects, t, vis, volumes, hand, ground, hand_how=hand_how, ground_how=ground_how
    )
    per_frame = matrix_from_codes(t, s, d, assignment)
    if p.event_window > 0 and fps is None:
        raise ChainError(f"{source}: an event window needs the frame rate (fps)")
    starts, ends = event_columns(per_frame, p.event_frames(fps) if fps else 1)
    began = tuple(f if f == 0 else f - (m - 1) for f in starts)
    chain = Chain(per_frame[ends].T, began, tuple(ends), assignment.as_ids(), name)
    return chain, assignment


def _volumes(bx: npt.NDArray[np.float64] | None, n_frames: int, n: int) -> npt.NDArray[
    np.float64
]:
    if bx is None:
        return np.zeros((n_frames, n), dtype=np.float64)
    ext = bx[..., 3:] - bx[..., :3]
    return np.asarray(np.prod(ext, axis=-1), dtype=np.float64)


def _anchor_roles(
    objects: Sequence[ObjectLike], roles: Mapping[str, str] | None, source: str
) -> tuple[int | None, int | None, str, str]:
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
    ) -> None:
        self.objects = tuple(objects)
        self.params = params if params is not None else Params()
        self.name = name
        self.source = source
        n = len(self.objects)
        self.n = n
        hand, ground, self._hand_how, self._ground_how = _anchor_roles(
            self.objects, roles, source
        )
        if hand is None:
            raise ChainError(
                f"{source}: streaming needs the hand: declare role 'hand' in the recording "
                "or pass roles={'hand': id}"
            )
        self._hand = hand
        self._ground = ground
        m = self.params.min_hold_frames
        self._filters = [HoldFilter(m) for _ in range(2)]  # pair triples, visibility
        self._tracker: RoleTracker | None = None
        self._columns: list[Column] = []
        self._rows: tuple[npt.NDArray[np.intp], npt.NDArray[np.intp], Bools] | None = None
        self._empty_rows = (
            np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.bool_)
        )
        if self.params.event_window > 0 and fps is None:
            raise ChainError(f"{source}: an event window needs the frame rate (fps)")
        self._events = EventGrouper(self.params.event_frames(fps) if fps else 1)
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
        if self._finished:
            raise ChainError(f"{self.source}: push after finish()")
        f = self._f
        t, s, d = _unpack(
            self._filters[0].push(_pack(touch, static, dynamic)).astype(np.int16)
        )
        vis = self._filters[1].push(np.asarray(visible, dtype=np.int8)).astype(np.bool_)
        bx = None if boxes is None else np.asarray(boxes, dtype=np.float64)
        if self._tracker is None:
            if self._ground is None and not self._ground_how:
                if bx is None:
                    raise ChainError(f"{self.source}: the ground is not declared and no boxes")
                self._ground, self._ground_how = ground_from_frame(
                    bx, vis, t, exclude=self._hand
                )
            self._tracker = RoleTracker(
                [o.id for o in self.objects], self._parents, self._hand, self._ground
            )
        volume = (
            np.zeros(self.n) if bx is None else np.prod(bx[:, 3:] - bx[:, :3], axis=-1)
        )
        if self._tracker.step(f, t, vis, volume) or self._rows is None:
            self._update_rows()
        column = np.full(N_ROWS, Symbol.U, dtype=np.int8)
        rows, pcol, flip = self._rows if self._rows is not None else self._empty_rows
        column[rows] = t[pcol]
        st = s[pcol]
        column[rows + N_PAIRS] = np.where(flip, converse(st), st)
        column[rows + 2 * N_PAIRS] = d[pcol]
        self._f += 1
        event = self._events.push(column)
        return [] if event is None else [self._append(event)]

    def _append(self, event: tuple[int, int, Codes]) -> Column:
        start, end, symbols = event
        m = self.params.min_hold_frames
        new = Column(symbols, start if start == 0 else start - (m - 1), end)
        self._columns.append(new)
        return new

    def _update_rows(self) -> None:
        """Cache which thesis rows are live and which pair column feeds each (roles only
        change a few times per recording, so the per-frame work is three gathers)."""
        specs = _role_pair_columns(self.roles)
        live = [(k, sp) for k, sp in enumerate(specs) if sp is not None]
        self._rows = (
            np.array([k for k, _ in live], dtype=np.intp),
            np.array([sp[0] for _, sp in live], dtype=np.intp),
            np.array([sp[2] for _, sp in live], dtype=np.bool_),
        )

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
        )

    def finish(self) -> Chain:
        """End of the stream: changes not yet held long enough are never accepted (as in
        the batch path); returns the final chain."""
        if not self._finished:
            event = self._events.finish()
            if event is not None:
                self._append(event)
        self._finished = True
        return self.chain


@dataclass(frozen=True, eq=False)
class Extraction:
    """The ESEC of a recording with the role assignment (and how each role was decided)."""

    chain: Chain
    roles: RoleAssignment


class _NamedRecording(RecordingLike, Protocol):
    @property
    def objects(self) -> Sequence[ObjectLike]: ...

    @property
    def label(self) -> str | None: ...

    @property
    def source(self) -> str: ...


def extraction_from_recording(
    rec: _NamedRecording, params: Params | None = None, roles: Mapping[str, str] | None = None
) -> Extraction:
    """Relations of every pair (``relations_from_recording``), then roles and the ESEC
    (thesis §4.2-4.5); see :func:`esec_from_relations` for the rules."""
    p = params if params is not None else Params()
    rel = relations_from_recording(rec, p)
    canon = canonical_boxes(np.asarray(rec.boxes, dtype=np.float64), rec.up)
    chain, assignment = esec_from_relations(
        rel.touch, rel.static, rel.dynamic, rec.visible, rec.objects,
        boxes=canon, roles=roles, params=p, name=rec.label or "", source=rec.source,
        fps=rec.fps,
    )
    return Extraction(chain, assignment)


def chain_from_recording(rec: _NamedRecording, params: Params | None = None) -> Chain:
    """The ESEC of a recording (batch); ``sec_from_chain`` gives its SEC."""
    return extraction_from_recording(rec, params).chain


class ChainBuilder:
    """Streaming ESEC: ``push(boxes, visible, cubes=None, points=None)`` one frame at a time
    (the arguments of ``relations.RelationTracker.push``: boxes ``(N, 6)`` in the file's
    coordinates) returns the columns that became final with this frame; with the temporal
    filter on, a column is returned ``min_hold_frames - 1`` frames after it began.
    ``finish()`` ends the stream; ``.chain`` is the chain so far. Gives the same chain as
    :func:`chain_from_recording` (tested with Hypothesis). The Hand must be declared in
    ``objects`` or given in ``roles`` (its inference needs the whole recording); the Ground
    is inferred from the first frame when not given, as in the batch path.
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
        self.params = params if params is not None else Params()
        self.up = up
        self._tracker = RelationTracker(objects, fps, up, self.params)
        self._core = ChainCore(objects, self.params, roles, name, fps=fps)

    def push(
        self,
        boxes: npt.ArrayLike,
        visible: npt.ArrayLike,
        cubes: npt.ArrayLike | None = None,
        points: Mapping[int, npt.NDArray[np.float64] | None] | None = None,
    ) -> list[Column]:
        if self._core.finished:
            raise ChainError(f"{self._core.source}: push after finish()")
        rel = self._tracker.push(boxes, visible, cubes, points)
        # The tracker already holds this frame's canonical boxes (NaN where invisible).
        return self._core.push(
            rel.touch, rel.static, rel.dynamic, visible, self._tracker.canonical
        )

    def finish(self) -> Chain:
        return self._core.finish()

    @property
    def chain(self) -> Chain:
        return self._core.chain

    @property
    def roles(self) -> RoleAssignment:
        return self._core.roles
