"""The theoretical action library: 35 ideal, noise-free ESECs shipped as package data.

The thesis analyses 35 manipulation actions (caption of Fig. 9, §4.1; groups of Fig. 2) by
hand-made ideal event chains. Ten are printed in chapter 5 (Figures 5.19-5.28) and are
transcribed here with the OCR damage repaired; the other 25 are authored by the same
conventions. ``docs/library-notes.md`` records every repaired cell and how each authored
chain was derived.

Each action is one text file ``NN_name.esec`` (format ``esec.library/1``)::

    # comments and blank lines are ignored
    format: esec.library/1
    name: chop
    number: 19
    title: Chop
    group: hand-only
    subgroup: destroy
    source: thesis Fig. 5.19
    columns: 14
    touch
    H,1  U U T T ...      (10 rows, labelled and ordered as in the thesis figures)
    static
    H,1  U U ArT ...      (10 rows)
    dynamic
    H,1  U U HT ...       (10 rows)
    events
    1  The hand is far away.
    2  ...                (one sentence per column)

Files are parsed strictly: every error names the file and the line. ``format``, ``name``
and ``columns`` are required; an action of one's own may leave out ``number`` (numbered
after the others), ``title`` (the name), ``group`` with ``subgroup`` (ungrouped) and
``source``. ``esec extract RECORDING --esec`` writes such a file from a recording's chain
(:func:`action_from_chain`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from enum import StrEnum
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Final

import numpy as np

from esec.chain import ASPECT_PREFIX, N_PAIRS, N_ROWS, PAIRS, Chain
from esec.consistency import validate_chain
from esec.errors import ChainError, shorten
from esec.symbols import Aspect, allowed, parse_symbol

__all__ = [
    "FORMAT",
    "SUBGROUPS",
    "Group",
    "LibraryAction",
    "Subgroup",
    "action",
    "action_from_chain",
    "action_from_text",
    "action_to_text",
    "library_chains",
    "load_library",
    "read_action",
    "read_library",
]

FORMAT: Final = "esec.library/1"
_HEADER_KEYS: Final = (
    "format",
    "name",
    "number",
    "title",
    "group",
    "subgroup",
    "source",
    "columns",
)
#: The headers every file must have; the others are optional (an action of your own
#: needs no thesis number or group: ``number`` is then given by :func:`read_library`,
#: ``title`` is the name, ``group``/``subgroup`` are "" and ``source`` is "").
_REQUIRED_KEYS: Final = ("format", "name", "columns")
_SECTIONS: Final = ("touch", "static", "dynamic", "events")
_NAME_RE: Final = re.compile(r"[a-z][a-z0-9_]*\Z")
_PAIR_LABELS: Final = tuple(f"{a},{b}" for a, b in PAIRS)


class Group(StrEnum):
    """The three main groups of manipulations (thesis §4.1, Fig. 2)."""

    HAND_ONLY = "hand-only"
    SEPARATION = "separation"
    RELEASE_DETERMINED = "release-determined"


class Subgroup(StrEnum):
    """The six subgroups of Fig. 2 (thesis §4.1)."""

    REARRANGE = "rearrange"
    DESTROY = "destroy"
    BREAK = "break"
    TAKE_DOWN = "take-down"
    HIDE = "hide"
    CONSTRUCT = "construct"


#: Which subgroups belong to which group (thesis §4.1).
SUBGROUPS: Final[Mapping[Group, frozenset[Subgroup]]] = {
    Group.HAND_ONLY: frozenset({Subgroup.REARRANGE, Subgroup.DESTROY}),
    Group.SEPARATION: frozenset({Subgroup.BREAK, Subgroup.TAKE_DOWN}),
    Group.RELEASE_DETERMINED: frozenset({Subgroup.HIDE, Subgroup.CONSTRUCT}),
}


@dataclass(frozen=True)
class LibraryAction:
    """One ideal action of the library."""

    name: str  #: lower-case identifier, e.g. ``put_on_top``
    number: int  #: number in the thesis' list of 35 (Fig. 9 caption); 0: not numbered
    title: str  #: the thesis' name, e.g. "Put over (hide)"
    group: str  #: a :class:`Group` value, "" for an ungrouped action of one's own
    subgroup: str  #: a :class:`Subgroup` value, "" with group ""
    chain: Chain  #: the 30-row ideal ESEC, ``chain.name == name``
    events: tuple[str, ...]  #: one short sentence per column
    source: str  #: "thesis Fig. 5.23" or "authored: <how derived>"


def _fail(source: str, line: int | None, message: str) -> ChainError:
    where = f"{source}:{line}: " if line is not None else f"{source}: "
    return ChainError(where + message)


def action_from_text(text: str, source: str = "<text>") -> LibraryAction:
    """Parse one ``esec.library/1`` file's text; errors name ``source`` and the line."""
    header: dict[str, tuple[str, int]] = {}
    rows: dict[str, list[tuple[str, list[str], int]]] = {s: [] for s in _SECTIONS[:3]}
    events: list[tuple[int, str, int]] = []
    section: str | None = None
    seen: list[str] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line in _SECTIONS:
            expected = _SECTIONS[len(seen)] if len(seen) < len(_SECTIONS) else None
            if line != expected:
                raise _fail(
                    source,
                    lineno,
                    f"section {line!r} out of place; expected {expected!r}"
                    if expected
                    else f"section {line!r} repeated",
                )
            seen.append(line)
            section = line
            continue
        if section is None:
            key, sep, value = line.partition(":")
            key = key.strip()
            if line.startswith(("{", "[")):
                raise _fail(source, lineno, "this is JSON (the chain of 'esec extract "
                            "--json'?), not a library file: write one with 'esec extract "
                            "RECORDING --esec'")
            if not sep or key not in _HEADER_KEYS:
                raise _fail(
                    source,
                    lineno,
                    f"expected a header 'key: value' with key one of "
                    f"{', '.join(_HEADER_KEYS)}, or the section 'touch'; got "
                    f"{shorten(line, 60)!r}",
                )
            if key in header:
                raise _fail(source, lineno, f"header {key!r} given twice")
            header[key] = (value.strip(), lineno)
        elif section == "events":
            head = line.split(None, 1)
            if len(head) != 2 or not head[0].isdigit():
                raise _fail(source, lineno, f"expected '<column number> <sentence>', got {line!r}")
            events.append((int(head[0]), head[1].strip(), lineno))
        else:
            parts = line.split()
            label = parts[0]
            # Labels may be written "H,1" or "H, 1" as in the thesis figures.
            if len(parts) > 1 and label.endswith(","):
                label, parts = label + parts[1], [label + parts[1], *parts[2:]]
            rows[section].append((label, parts[1:], lineno))

    missing = [k for k in _REQUIRED_KEYS if k not in header]
    if missing:
        raise _fail(source, None, f"missing header {missing[0]!r}")
    if ("group" in header) != ("subgroup" in header):
        given, absent = ("group", "subgroup") if "group" in header else ("subgroup", "group")
        raise _fail(source, header[given][1], f"{given} given without {absent}; give both "
                    "or neither (an ungrouped action)")
    if len(seen) < len(_SECTIONS):
        raise _fail(source, None, f"missing section {_SECTIONS[len(seen)]!r}")
    fmt, line_no = header["format"]
    if fmt != FORMAT:
        raise _fail(source, line_no, f"format: expected {FORMAT!r}, got {fmt!r}")
    name, line_no = header["name"]
    if not _NAME_RE.match(name):
        raise _fail(source, line_no, f"name: expected a lower-case identifier, got {name!r}")
    number_text, line_no = header.get("number", ("0", 0))
    if "number" in header and (not number_text.isdigit() or int(number_text) < 1):
        raise _fail(source, line_no, f"number: expected a positive integer, got {number_text!r}")
    cols_text, cols_line = header["columns"]
    if not cols_text.isdigit() or int(cols_text) < 1:
        raise _fail(source, cols_line, f"columns: expected a positive integer, got {cols_text!r}")
    n_cols = int(cols_text)
    if "group" not in header:
        group_value = sub_value = ""
    else:
        group_value, sub_value = _grouping(header, source)

    matrix = np.zeros((N_ROWS, n_cols), dtype=np.int8)
    for aspect, section_name in zip(Aspect, _SECTIONS[:3], strict=True):
        block = rows[section_name]
        if len(block) != N_PAIRS:
            raise _fail(
                source,
                block[-1][2] if block else None,
                f"section {section_name!r}: expected {N_PAIRS} rows, got {len(block)}",
            )
        alphabet = allowed(aspect)
        for i, (label, cells, lineno) in enumerate(block):
            if label != _PAIR_LABELS[i]:
                raise _fail(
                    source,
                    lineno,
                    f"section {section_name!r}: row {i + 1} must be "
                    f"labelled {_PAIR_LABELS[i]!r} (thesis row order), got {label!r}",
                )
            if len(cells) != n_cols:
                raise _fail(
                    source,
                    lineno,
                    f"row {ASPECT_PREFIX[aspect]}:{label}: expected "
                    f"{n_cols} cells (header 'columns'), got {len(cells)}",
                )
            for c, cell in enumerate(cells):
                try:
                    symbol = parse_symbol(cell)
                except KeyError:
                    symbol = None
                if symbol is None or symbol not in alphabet:
                    raise _fail(
                        source,
                        lineno,
                        f"row {ASPECT_PREFIX[aspect]}:{label}, column "
                        f"{c + 1}: {cell!r} is not a {section_name} symbol (expected "
                        f"one of {' '.join(s.name for s in sorted(alphabet))})",
                    )
                matrix[int(aspect) * N_PAIRS + i, c] = int(symbol)

    for k, (col_no, _, lineno) in enumerate(events):
        if col_no != k + 1:
            raise _fail(
                source,
                lineno,
                f"events: expected the sentence of column {k + 1}, got column {col_no}",
            )
    if len(events) != n_cols:
        raise _fail(
            source,
            events[-1][2] if events else None,
            f"events: expected {n_cols} sentences (one per column), got {len(events)}",
        )

    chain = Chain(matrix, name=name)
    # Not the start rule: a chain made from a recording starts where the recording does,
    # often with the hand in view (spec-notes "Start rule"); the packaged 35 keep it (tests).
    validate_chain(chain, start=False, source=source)
    return LibraryAction(
        name=name,
        number=int(number_text),
        title=header.get("title", (name, 0))[0],
        group=group_value,
        subgroup=sub_value,
        chain=chain,
        events=tuple(e[1] for e in events),
        source=header.get("source", ("", 0))[0],
    )


def _choice(header: Mapping[str, tuple[str, int]], key: str, kind: type[StrEnum],
            source: str) -> str:
    """The header ``key``'s value, checked against the values of ``kind``."""
    text, line_no = header[key]
    if text not in {v.value for v in kind}:
        raise _fail(source, line_no, f"{key}: expected one of "
                    f"{', '.join(v.value for v in kind)}, got {text!r}")
    return text


def _grouping(header: Mapping[str, tuple[str, int]], source: str) -> tuple[str, str]:
    """The checked ``group`` and ``subgroup`` headers (thesis §4.1, Fig. 2)."""
    group = Group(_choice(header, "group", Group, source))
    subgroup = Subgroup(_choice(header, "subgroup", Subgroup, source))
    sub_text, line_no = header["subgroup"]
    if subgroup not in SUBGROUPS[group]:
        raise _fail(
            source,
            line_no,
            f"subgroup {sub_text!r} is not part of group "
            f"{group.value!r} (expected "
            f"{' or '.join(sorted(s.value for s in SUBGROUPS[group]))})",
        )
    return group.value, subgroup.value


def action_from_chain(chain: Chain, name: str, events: Iterable[str] | None = None,
                      source: str = "") -> LibraryAction:
    """An ungrouped, unnumbered library action holding ``chain`` (an ESEC; a SEC has no
    static and dynamic rows to write), named ``name`` (a lower-case identifier), with one
    sentence per column (``events``; default "column k") and ``source`` saying where the
    chain came from."""
    if chain.sec:
        raise ChainError(f"{name}: a library action is an ESEC (30 rows); got a SEC")
    if not _NAME_RE.match(name):
        raise ChainError(f"name: expected a lower-case identifier such as 'pour', got {name!r}")
    said = ([f"column {k + 1}" for k in range(chain.n_columns)] if events is None
            else [" ".join(e.split()) for e in events])
    if len(said) != chain.n_columns:
        raise ChainError(f"{name}: {len(said)} sentences for {chain.n_columns} columns")
    validate_chain(chain, start=False, source=name)  # as read_library: not the start rule
    return LibraryAction(name=name, number=0, title=name, group="", subgroup="",
                         chain=Chain(chain.matrix, name=name), events=tuple(said),
                         source=" ".join(source.split()))


def action_to_text(act: LibraryAction) -> str:
    """The ``esec.library/1`` text of ``act`` (columns aligned); parses back to ``act``."""
    lines = [f"format: {FORMAT}", f"name: {act.name}"]
    if act.number:
        lines.append(f"number: {act.number}")
    lines.append(f"title: {act.title}")
    if act.group:
        lines += [f"group: {act.group}", f"subgroup: {act.subgroup}"]
    if act.source:
        lines.append(f"source: {act.source}")
    lines.append(f"columns: {act.chain.n_columns}")
    columns = [act.chain.column(c) for c in range(act.chain.n_columns)]
    width = max(3, *(len(s) for col in columns for s in col))
    for aspect, section_name in zip(Aspect, _SECTIONS[:3], strict=True):
        lines.append("")
        lines.append(section_name)
        for i, label in enumerate(_PAIR_LABELS):
            cells = [col[int(aspect) * N_PAIRS + i] for col in columns]
            lines.append(f"{label:<4} " + " ".join(f"{s:<{width}}" for s in cells).rstrip())
    lines.append("")
    lines.append("events")
    lines.extend(f"{k + 1:<3}{sentence}" for k, sentence in enumerate(act.events))
    return "\n".join(lines) + "\n"


def read_action(path: str | Path) -> LibraryAction:
    """Read one action file; errors name the file and line."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ChainError(f"{p}: cannot read library file: {exc}") from None
    return action_from_text(text, str(p))


def _check_unique(actions: Iterable[LibraryAction], where: str) -> dict[str, LibraryAction]:
    by_name: dict[str, LibraryAction] = {}
    numbers: dict[int, str] = {}
    for act in sorted(actions, key=lambda a: a.number):
        if act.name in by_name:
            raise ChainError(f"{where}: action name {act.name!r} defined twice")
        if act.number in numbers:
            raise ChainError(
                f"{where}: number {act.number} used by both "
                f"{numbers[act.number]!r} and {act.name!r}"
            )
        by_name[act.name] = act
        numbers[act.number] = act.name
    return by_name


def read_library(folder: str | Path) -> dict[str, LibraryAction]:
    """Every ``*.esec`` file of ``folder``, validated, ordered by number."""
    p = Path(folder)
    if not p.is_dir():
        raise ChainError(f"{p}: not a folder of library files")
    files = sorted(p.glob("*.esec"))
    if not files:
        raise ChainError(f"{p}: no *.esec library files")
    actions = [read_action(f) for f in files]
    # Actions of one's own need no thesis number: they follow the numbered ones, in
    # file-name order.
    after = max((a.number for a in actions), default=0)
    numbered = []
    for a in actions:
        if not a.number:
            after += 1
            a = replace(a, number=after)
        numbered.append(a)
    return _check_unique(numbered, str(p))


@lru_cache(maxsize=1)
def _packaged() -> tuple[LibraryAction, ...]:
    root = resources.files("esec") / "data" / "library"
    actions = []
    for entry in sorted(root.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".esec"):
            actions.append(
                action_from_text(
                    entry.read_text(encoding="utf-8"), f"esec/data/library/{entry.name}"
                )
            )
    return tuple(_check_unique(actions, "esec/data/library").values())


def load_library() -> dict[str, LibraryAction]:
    """The packaged library (35 actions), ordered by number; parsed and validated once."""
    return {a.name: a for a in _packaged()}


def action(name: str) -> LibraryAction:
    """The packaged action ``name``; an unknown name is an error listing the names."""
    lib = load_library()
    try:
        return lib[name]
    except KeyError:
        raise ChainError(
            f"unknown library action {name!r}; expected one of {', '.join(lib)}"
        ) from None


def library_chains(names: Iterable[str] | None = None) -> list[Chain]:
    """The chains of ``names`` (all 35 in number order when ``None``)."""
    if names is None:
        return [a.chain for a in _packaged()]
    return [action(n).chain for n in names]
