"""Words for chains: what each symbol means, and one sentence per chain column.

The thesis tells its events in words ("the hand touches the cube", "the cube leaves the
table"; thesis §4.5 and the event lists of Appendix B). This module is the one place where
esec's words live: the legend of the symbols (thesis §4.5, Appendix A eq. 9) and the
sentences that say what changed from one column to the next. The command line's
``extract --explain`` / ``explain`` and the report's chain plots read from here.

A sentence is made from the rows that changed into a column. Touch rows carry the events
(a touch begins or ends); static and dynamic rows only add detail ("on top of"), and are
told in words when no touch row changed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np

from esec.chain import Chain
from esec.chain.model import N_PAIRS, PAIRS
from esec.symbols import Aspect, Symbol

__all__ = [
    "ASPECT_NAMES",
    "MEANING",
    "ColumnChange",
    "RowChange",
    "column_changes",
    "explanation_lines",
    "legend_lines",
    "role_names",
    "sentence",
]

#: What each symbol stands for, in a few words (thesis §4.5; Appendix A eq. 9).
MEANING: Final[dict[Symbol, str]] = {
    Symbol.U: "undefined: the role has no object yet",
    Symbol.A: "absent: one of the two is out of view",
    Symbol.X: "destroyed: one of the two split into pieces",
    Symbol.N: "not touching",
    Symbol.T: "touching",
    Symbol.O: "no static relation (not neighbours)",
    Symbol.Ab: "above, not touching",
    Symbol.Be: "below, not touching",
    Symbol.Ar: "around (beside), not touching",
    Symbol.ArT: "around (beside), touching",
    Symbol.To: "on top, touching",
    Symbol.Bo: "at the bottom, touching",
    Symbol.In: "inside",
    Symbol.Sa: "surrounding (the other is inside)",
    Symbol.Q: "no dynamic relation (not neighbours)",
    Symbol.MT: "moving together (touching, both move)",
    Symbol.HT: "halting together (touching, neither moves)",
    Symbol.FMT: "fixed-moving together (touching, one of them moves)",
    Symbol.GC: "getting close (distance shrinks)",
    Symbol.MA: "moving apart (distance grows)",
    Symbol.S: "stable (distance constant, not touching)",
}

#: Short names of the three aspects, as the row labels spell them.
ASPECT_NAMES: Final[dict[Aspect, str]] = {
    Aspect.TOUCH: "tn", Aspect.STATIC: "ssr", Aspect.DYNAMIC: "dsr",
}

#: Row labels' role letters to role keys of ``Chain.roles``.
_ROLE_KEY: Final = {"H": "hand", "G": "ground", "1": "1", "2": "2", "3": "3"}

#: "a <phrase> b" for static and dynamic relations that changed.
_PHRASE: Final[dict[Symbol, str]] = {
    Symbol.O: "is no longer near",
    Symbol.Ab: "is above",
    Symbol.Be: "is below",
    Symbol.Ar: "is beside",
    Symbol.ArT: "is beside and touches",
    Symbol.To: "is on top of",
    Symbol.Bo: "is under and touches",
    Symbol.In: "is inside",
    Symbol.Sa: "surrounds",
    Symbol.Q: "is no longer near",
    Symbol.MT: "moves together with",
    Symbol.HT: "rests together with",
    Symbol.FMT: "moves against",
    Symbol.GC: "gets close to",
    Symbol.MA: "moves away from",
    Symbol.S: "keeps its distance to",
}


#: The pairs whose first touch gives the second object its role (thesis §4.3, Table 1):
#: their U→T is an event; any other pair's U→T is a state found when a role is assigned.
_ASSIGNING: Final = frozenset({("H", "1"), ("1", "2"), ("2", "3")})


@dataclass(frozen=True)
class RowChange:
    """One row whose symbol differs from the column before."""

    aspect: Aspect
    pair: tuple[str, str]
    before: Symbol
    after: Symbol

    @property
    def label(self) -> str:
        """``"tn H,1 N→T"``."""
        return (f"{ASPECT_NAMES[self.aspect]} {self.pair[0]},{self.pair[1]} "
                f"{self.before.name}→{self.after.name}")

    def to_dict(self) -> dict[str, str]:
        return {"row": f"{ASPECT_NAMES[self.aspect]}:{self.pair[0]},{self.pair[1]}",
                "from": self.before.name, "to": self.after.name}


@dataclass(frozen=True)
class ColumnChange:
    """The rows that changed into column ``column`` (0-based) and the sentence for it."""

    column: int
    frame: int
    rows: tuple[RowChange, ...]
    sentence: str

    def to_dict(self) -> dict[str, Any]:
        return {"column": self.column + 1, "frame": self.frame,
                "rows": [r.to_dict() for r in self.rows], "sentence": self.sentence}


def role_names(roles: Mapping[str, str | None]) -> dict[str, str]:
    """How a sentence names each role letter: "the hand", else the object's id
    ("object 2" where the role never got an object)."""
    out = {"H": "the hand"}
    for letter, key in _ROLE_KEY.items():
        if letter == "H":
            continue
        oid = roles.get(key)
        out[letter] = oid if oid else ("the ground" if letter == "G" else f"object {letter}")
    return out


def legend_lines(symbols: Sequence[Symbol] | None = None) -> list[str]:
    """``"T    touching"`` for each symbol (default all, in code order)."""
    chosen = list(Symbol) if symbols is None else sorted(set(symbols))
    return [f"{s.name:<4} {MEANING[s]}" for s in chosen]


def _touching(s: Symbol) -> bool:
    return s is Symbol.T


def _changes(chain: Chain, c: int) -> list[RowChange]:
    m = chain.matrix
    aspects = (Aspect.TOUCH,) if chain.sec else tuple(Aspect)
    out = []
    for a in aspects:
        for p, pair in enumerate(PAIRS):
            r = int(a) * N_PAIRS + p
            if m[r, c] != m[r, c - 1]:
                out.append(RowChange(a, pair, Symbol(int(m[r, c - 1])), Symbol(int(m[r, c]))))
    return out


def _cell(chain: Chain, aspect: Aspect, pair: tuple[str, str], c: int) -> Symbol | None:
    if chain.sec and aspect is not Aspect.TOUCH:
        return None
    return Symbol(int(chain.matrix[int(aspect) * N_PAIRS + PAIRS.index(pair), c]))


def _presence(chain: Chain, letter: str, c: int) -> Symbol | None:
    """A (absent) or X (destroyed) when every touch row of ``letter`` in column ``c`` says
    so for the rows whose other object is known; N (present) otherwise; None when no row
    tells (the role has no object)."""
    vals = [Symbol(int(chain.matrix[p, c])) for p, pair in enumerate(PAIRS) if letter in pair]
    known = [v for v in vals if v is not Symbol.U]
    if not known:
        return None
    for mark in (Symbol.A, Symbol.X):
        if all(v is mark for v in known):
            return mark
    return Symbol.N


def sentence(chain: Chain, c: int, rows: Sequence[RowChange],
             names: Mapping[str, str] | None = None) -> str:
    """One sentence for the changes into column ``c`` (0-based), e.g. "the hand lifts c1
    off table"."""
    if c == 0:
        return "the scene at the start"
    n = role_names(chain.roles) if names is None else dict(names)
    holds = {x for x in ("1", "2", "3") if _cell(chain, Aspect.TOUCH, ("H", x), c) is Symbol.T}
    clauses: list[str] = []
    touch = [r for r in rows if r.aspect is Aspect.TOUCH]
    gone = {Symbol.A, Symbol.X, Symbol.U}
    for r in touch:  # touches begin
        a, b = r.pair
        if not _touching(r.after) or _touching(r.before):
            continue
        if r.before is Symbol.U and r.pair not in _ASSIGNING:
            continue  # a role just got its object: a state found, not an event
        if (r.before is Symbol.U and a != "H"
                and _cell(chain, Aspect.TOUCH, ("H", a), c - 1) is Symbol.U):
            # Both roles assigned in this column (a take_down's stack, there from the
            # start, found as the hand first touches its top): a state found, not an event.
            continue
        if a == "H":
            clauses.append(f"the hand touches {n[b]}")
        elif a in holds:
            on_top = _cell(chain, Aspect.STATIC, r.pair, c) is Symbol.To
            verb = "puts" if on_top else "brings"
            clauses.append(f"the hand {verb} {n[a]} {'on' if on_top else 'against'} {n[b]}")
        else:
            clauses.append(f"{n[a]} touches {n[b]}")
    for r in touch:  # touches end between objects
        a, b = r.pair
        if not _touching(r.before) or _touching(r.after) or a == "H" or r.after in gone:
            continue
        if a in holds:
            clauses.append(f"the hand lifts {n[a]} off {n[b]}" if b == "G"
                           else f"the hand takes {n[a]} away from {n[b]}")
        else:
            clauses.append(f"{n[a]} leaves {n[b]}")
    for r in touch:  # the hand lets go
        a, b = r.pair
        if a == "H" and _touching(r.before) and r.after is Symbol.N:
            clauses.append(f"the hand releases {n[b]}")
    for letter in ("H", "1", "2", "3", "G"):  # objects leave or enter the view, or break
        now, before = _presence(chain, letter, c), _presence(chain, letter, c - 1)
        if now == before or now is None or before is None:
            continue
        if now is Symbol.A:
            clauses.append(f"{n[letter]} goes out of view")
        elif now is Symbol.X:
            clauses.append(f"{n[letter]} breaks apart")
        elif before is Symbol.A:
            clauses.append(f"{n[letter]} comes into view")
    if not clauses:
        for r in rows:
            if r.aspect is Aspect.TOUCH or r.after in gone or r.after not in _PHRASE:
                continue
            a, b = r.pair
            clauses.append(f"{n[a]} {_PHRASE[r.after]} {n[b]}")
            if len(clauses) == 3:
                break
    if not clauses:
        clauses.append("roles are assigned" if any(r.before is Symbol.U for r in rows)
                       else "nothing is told in words")
    return "; ".join(dict.fromkeys(clauses))


def column_changes(chain: Chain) -> list[ColumnChange]:
    """Every column with the rows that changed into it and its sentence (the first
    column: no rows, "the scene at the start")."""
    names = role_names(chain.roles)
    out = []
    for c in range(chain.n_columns):
        rows = [] if c == 0 else _changes(chain, c)
        frame = chain.frames[c] if c < len(chain.frames) else c
        out.append(ColumnChange(c, int(frame), tuple(rows), sentence(chain, c, rows, names)))
    return out


def explanation_lines(chain: Chain) -> list[str]:
    """The legend of the symbols in ``chain``, who the roles are, then per column: its
    frame, its sentence and the rows that changed."""
    used = sorted({Symbol(int(v)) for v in np.unique(chain.matrix)})
    names = role_names(chain.roles)
    lines = ["legend:", *("  " + line for line in legend_lines(used)), "",
             "roles: " + ", ".join(f"{k} = {v}" for k, v in names.items()), ""]
    for ch in column_changes(chain):
        lines.append(f"column {ch.column + 1}, frame {ch.frame}: {ch.sentence}")
        if ch.rows:
            lines.append("    " + ", ".join(r.label for r in ch.rows))
    return lines


def counted(n: int, word: str) -> str:
    """``n`` and ``word``, plural unless n is 1 ("1 column", "8 columns")."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"
