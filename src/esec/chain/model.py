"""The ESEC and SEC matrices: data model, JSON form and text layout.

An ESEC has 30 rows — ten fundamental-object pairs times three aspects (touch, static,
dynamic) — in the thesis order (thesis §4.3, Fig. 5.19-5.28) and a column for every event:
a frame at which any of the 30 values changes. A SEC is the ten touch rows alone with their
own event columns (thesis §4.2).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Final, NamedTuple

import numpy as np
import numpy.typing as npt

from esec.errors import ChainError
from esec.frozen import FrozenMap
from esec.symbols import Aspect, Symbol, allowed, spell

#: The five fundamental roles as the row labels spell them (thesis §4.3, Table 1).
ROLE_SYMBOLS: Final = ("H", "1", "2", "3", "G")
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


class Opening(NamedTuple):
    """An event as a live stream knows it before its column is handed out
    (``docs/spec-notes.md``, "The open column"): ``frame`` (the frame its event window
    closed while it goes on settling, on the scale of ``accepted_frames``: from then on its
    touch and static rows are final), ``after`` (how many columns were known then) and
    ``symbols`` (that frame's symbols: the provisional column, whose dynamic rows may still
    settle). An event that settles back to the last column is recorded too, though it
    never became a column."""

    frame: int
    after: int
    symbols: Matrix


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
    ``openings`` are the events as a stream knew them when they opened (:class:`Opening`;
    empty when not recorded: a chain without an event window, an old ``.esec`` file).
    """

    matrix: Matrix
    frames: tuple[int, ...] = ()
    accepted_frames: tuple[int, ...] = ()
    roles: Mapping[str, str | None] = field(default_factory=dict)
    name: str = ""
    sec: bool = False
    static_rows: bool = True
    openings: tuple[Opening, ...] = ()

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
        object.__setattr__(self, "roles", FrozenMap(self.roles))
        openings = []
        for o in self.openings:
            sym = np.asarray(o[2]).astype(np.int8, copy=True)
            if sym.shape != (n_rows,) or not 0 <= int(o[1]) <= n:
                raise ChainError(
                    f"chain {self.name!r}: an opening needs {n_rows} symbols and at most "
                    f"{n} columns before it, got {sym.shape} and {o[1]}"
                )
            sym.setflags(write=False)
            openings.append(Opening(int(o[0]), int(o[1]), sym))
        object.__setattr__(self, "openings", tuple(openings))

    def __repr__(self) -> str:
        # A summary; to_table() prints the matrix as the thesis lays it out.
        roles = {k: v for k, v in self.roles.items() if v is not None}
        span = f", frames {self.frames[0]}-{self.frames[-1]}" if self.frames else ""
        return (f"Chain({self.name!r}: {self.kind}, {self.n_columns} columns{span}, "
                f"roles {roles})")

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
        """The 30 symbols of column ``c`` (counted from 0; the text output and the thesis'
        figures number columns from 1), spelled as in the thesis."""
        return tuple(spell(v) for v in self.matrix[:, c])

    def prefix(self, n_columns: int) -> Chain:
        """The first ``n_columns`` columns (what an observer has seen so far)."""
        n = max(0, min(n_columns, self.n_columns))
        return Chain(
            self.matrix[:, :n], self.frames[:n], self.accepted_frames[:n],
            self.roles, self.name, self.sec, self.static_rows,
            tuple(o for o in self.openings if o.after < n),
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

    def to_dict(self) -> dict[str, Any]:
        """The ``esec.chain/1`` JSON form (``docs/architecture.md``); ``static_rows`` only
        when false."""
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
        if self.openings:
            doc["openings"] = [
                {"frame": o.frame, "after": o.after, "column": [spell(v) for v in o.symbols]}
                for o in self.openings
            ]
        return doc

    def to_json(self, indent: int | None = None) -> str:
        """The ``esec.chain/1`` JSON text (:meth:`to_dict`, serialised), as ``.esec`` files
        hold it."""
        return json.dumps(self.to_dict(), indent=indent)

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


def chain_from_json(doc: Mapping[str, Any] | str | bytes, source: str = "<json>") -> Chain:
    """Parse the ``esec.chain/1`` JSON form (the parsed object, or its JSON text); errors
    name ``source`` and the JSON path."""
    import json

    from esec.symbols import parse_symbol

    if isinstance(doc, str | bytes):
        try:
            doc = json.loads(doc)
        except json.JSONDecodeError as exc:
            raise ChainError(f"{source}: line {exc.lineno}, column {exc.colno}: invalid "
                             f"JSON: {exc.msg}") from None
        except UnicodeDecodeError:
            raise ChainError(f"{source}: not UTF-8 text; expected JSON") from None
    if not isinstance(doc, Mapping):
        raise ChainError(f"{source}: expected a JSON object (esec.chain/1), got "
                         f"{type(doc).__name__}")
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
    openings = []
    raw_openings = doc.get("openings") or []
    if not isinstance(raw_openings, Sequence):
        raise ChainError(f"{source}: openings: expected a list")
    for i, o in enumerate(raw_openings):
        col = o.get("column") if isinstance(o, Mapping) else None
        if not isinstance(col, Sequence) or len(col) != len(expected):
            raise ChainError(f"{source}: openings[{i}]: expected a column of "
                             f"{len(expected)} symbols, a frame and an after")
        try:
            sym = np.array([parse_symbol(str(t)) for t in col], dtype=np.int8)
            openings.append(Opening(int(o["frame"]), int(o["after"]), sym))
        except (KeyError, TypeError, ValueError):
            raise ChainError(f"{source}: openings[{i}]: expected a frame, an after and "
                             "known symbols") from None
    return Chain(
        matrix,
        tuple(doc.get("frames") or ()),
        tuple(doc.get("accepted_frames") or ()),
        {str(k): (None if v is None else str(v)) for k, v in roles.items()},
        str(doc.get("name", "")),
        sec,
        doc.get("static_rows", True) is not False,
        tuple(openings),
    )


def _symbols_matrix(columns: Sequence[Sequence[Symbol | int]]) -> Matrix:
    return np.array(columns, dtype=np.int8).T
