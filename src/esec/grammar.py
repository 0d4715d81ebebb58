"""The ESEC grammar of thesis Appendix A, learned from a library of noise-free chains.

For every cell ``α(R, C)`` of every chain, ``α(R, C+1)`` is a possible next symbol of
``α(R, C)`` (Appendix A, text before eq. 9): the CFG production rules (eq. 12) are the
observed row-wise column-to-column transitions, pooled over all 30 rows; the start rules
(rule type 1) are the symbols of the first column per aspect; a row's last symbol may be
followed by the terminal ``tr``. The PCFG (eq. 14-16, Table 3) gives each rule the number
of its transitions over all transitions from its left side; ``tr`` is not counted
(Appendix A, footnote 4). Column consistency (rule type 3, eq. 13) is the validator's
(:mod:`esec.consistency`), reached through :meth:`Grammar.column_problems`.

:class:`Grammar` follows the estimator convention: ``Grammar().fit(chains)`` returns the
grammar with learned attributes ending in ``_``. ``illegal_transitions`` detects
transitions the grammar does not allow (thesis §4.6).

Learned from data (``fit(chains, prior=library_grammar, prior_weight=w)``): the rules and
probabilities are those of the given chains — the training fold's extracted chains, so that
the transitions real and simulated chains make are not flagged — with the prior grammar's
probabilities added as ``w`` pseudo-transitions per left side (a Dirichlet prior), so that
the library's rules stay legal and a symbol the data rarely shows keeps the library's
behaviour. :attr:`Grammar.log_probabilities_` are these smoothed per-aspect probabilities,
which the event-level denoiser (:mod:`esec.denoise`) scores columns with. No labels are
used.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from esec.chain import N_PAIRS, N_ROWS, Chain
from esec.consistency import Problem, Rule, chain_problems
from esec.errors import ChainError
from esec.symbols import Aspect, Symbol
from esec.thesis import TABLE_3

__all__ = [
    "END",
    "START",
    "TABLE3_SYMBOLS",
    "THESIS_MERGE",
    "THESIS_RULES",
    "THESIS_TABLE3",
    "Grammar",
    "Table3Row",
    "Transition",
    "learned_grammar",
    "table3_comparison",
    "thesis_alphabet_from_chain",
]

START: Final = "st"
END: Final = "tr"
_N_SYMBOLS: Final = len(Symbol)
Counts = npt.NDArray[np.int64]

#: Row and column order of thesis Table 3 (and eq. 9's non-terminals, less ``st``).
TABLE3_SYMBOLS: Final[tuple[str, ...]] = (
    "U", "T", "N", "A", "X", "O", "Ar", "Ab", "Be", "In", "Sa",
    "Q", "HT", "FMT", "MT", "GC", "MA", "S",
)

#: Thesis Table 3, from :mod:`esec.thesis` (where it is cited).
THESIS_TABLE3: Final[Mapping[str, Mapping[str, float]]] = TABLE_3

#: Thesis eq. 12 (seed lines 1351-1383), the CFG production rules. OCR repairs: "St" is
#: the start symbol st; "IN" is In; "sa" is Sa; "Z" in the HT rule is A (no symbol Z
#: exists; Table 3's HT row has A). MT, FMT, GC and MA are printed without ``tr``.
THESIS_RULES: Final[Mapping[str, tuple[str, ...]]] = {
    "st": ("U", "O", "Q", "N"),
    "T": ("T", "N", "A", "tr"),
    "N": ("T", "N", "A", "tr"),
    "A": ("A", "tr"),
    "X": ("X", "tr"),
    "U": ("U", "T", "N", "X", "Ar", "Ab", "Be", "In", "Sa", "HT", "FMT", "GC", "S", "MA",
          "tr"),
    "O": ("Ab", "tr"),
    "Ar": ("Ar", "Ab", "O", "A", "tr"),
    "Ab": ("Ab", "O", "In", "Ar", "X", "A", "tr"),
    "Be": ("Be", "Ar", "tr"),
    "In": ("Ab", "In", "X", "tr"),
    "Sa": ("Sa", "Ab", "tr"),
    "HT": ("HT", "MT", "FMT", "MA", "S", "X", "A", "tr"),
    "MT": ("HT", "MA", "MT"),
    "FMT": ("MA", "HT", "FMT", "S", "X", "A"),
    "GC": ("S", "HT", "FMT", "A", "GC"),
    "MA": ("Q", "MA", "S", "GC", "HT"),
    "S": ("S", "Q", "MA", "GC", "FMT", "HT", "tr"),
    "Q": ("S", "tr"),
}


#: Eq. 9 has no touching variants of the static relations; Table 3 therefore counts To,
#: Bo and ArT (§4.5: Ab, Be, Ar "with physical contact") as Ab, Be and Ar.
THESIS_MERGE: Final[Mapping[Symbol, Symbol]] = {
    Symbol.To: Symbol.Ab, Symbol.Bo: Symbol.Be, Symbol.ArT: Symbol.Ar,
}
_MERGE_LUT: Final = np.arange(len(Symbol), dtype=np.int8)
for _src, _dst in THESIS_MERGE.items():
    _MERGE_LUT[_src] = _dst


def thesis_alphabet_from_chain(chain: Chain) -> Chain:
    """``chain`` with To, Bo, ArT spelled Ab, Be, Ar: the alphabet of eq. 9 and Table 3."""
    m = chain.matrix
    if m.size and (int(m.min()) < 0 or int(m.max()) >= _N_SYMBOLS):
        raise ChainError(f"chain {chain.name!r}: holds codes that are not ESEC symbols")
    return Chain(_MERGE_LUT[m], chain.frames, chain.accepted_frames, chain.roles, chain.name,
                 chain.sec)


@dataclass(frozen=True)
class Transition:
    """A rule the grammar does not allow: in ``row`` (0-based) the cell of ``column``
    (0-based) holds ``target`` after ``source`` (``None`` for the start rule). ``kind``
    is ``"start"`` or ``"transition"``."""

    row: int
    column: int
    source: Symbol | None
    target: Symbol
    kind: str


@dataclass(frozen=True)
class Table3Row:
    """One rule beside the thesis: probabilities (``None`` where a side has no rule)."""

    source: str
    target: str
    thesis: float | None
    ours: float | None
    count: int


def _aspect_of_rows() -> npt.NDArray[np.intp]:
    return np.repeat(np.arange(3), N_PAIRS).astype(np.intp)


class Grammar:
    """CFG and PCFG over ESEC symbols (thesis Appendix A, eq. 9-16).

    Learned attributes (after :meth:`fit`): ``counts_`` ``(21, 21)`` transition counts
    pooled over all rows (``[a, b]``: ``a`` followed by ``b``), ``counts_by_aspect_``
    ``(3, 21, 21)`` the same per block of ten rows, ``start_counts_`` ``(3, 21)`` first
    symbols per aspect, ``end_counts_`` ``(21,)`` last symbols (followed by ``tr``),
    ``probabilities_`` ``(21, 21)`` the PCFG (rows sum to 1 where a symbol occurs
    followed by anything but ``tr``), ``n_chains_``; ``columns_`` ``(30, K)`` the
    distinct columns of the training chains and ``column_counts_`` ``(K,)`` how often each
    occurs (the event vocabulary the event-level denoiser corrects towards,
    :mod:`esec.denoise`; the prior adds none: the library's columns are not the events
    extracted chains make).
    """

    counts_: Counts
    counts_by_aspect_: Counts
    start_counts_: Counts
    end_counts_: Counts
    probabilities_: npt.NDArray[np.float64]
    log_probabilities_: npt.NDArray[np.float64]
    columns_: npt.NDArray[np.int8]
    column_counts_: Counts
    n_chains_: int

    def fit(self, chains: Sequence[Chain], prior: Grammar | None = None,
            prior_weight: float = 5.0) -> Grammar:
        """Learn the rules and probabilities from ESECs (noise-free ones for the library
        grammar; extracted ones with the library grammar as ``prior``, module docstring).
        """
        if not chains:
            raise ChainError("grammar: no chains to learn from")
        if not (prior_weight >= 0 and np.isfinite(prior_weight)):
            raise ChainError(f"grammar: prior weight must be a number >= 0, got {prior_weight}")
        by_aspect = np.zeros((3, _N_SYMBOLS * _N_SYMBOLS), dtype=np.int64)
        start = np.zeros((3, _N_SYMBOLS), dtype=np.int64)
        end = np.zeros(_N_SYMBOLS, dtype=np.int64)
        aspect = _aspect_of_rows()
        for chain in chains:
            m = self._checked(chain)
            if m.shape[1] == 0:
                continue
            # Code every (row, column) transition as a*21 + b and count per aspect block.
            codes = m[:, :-1].astype(np.int64) * _N_SYMBOLS + m[:, 1:]
            for a in range(3):
                block = codes[aspect == a].ravel()
                by_aspect[a] += np.bincount(block, minlength=_N_SYMBOLS * _N_SYMBOLS)
            np.add.at(start, (aspect, m[:, 0].astype(np.intp)), 1)
            end += np.bincount(m[:, -1].astype(np.intp), minlength=_N_SYMBOLS)
        self.counts_by_aspect_ = by_aspect.reshape(3, _N_SYMBOLS, _N_SYMBOLS)
        self.counts_ = self.counts_by_aspect_.sum(axis=0)
        self.start_counts_ = start
        self.end_counts_ = end
        totals = self.counts_.sum(axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.probabilities_ = np.where(totals > 0, self.counts_ / np.maximum(totals, 1), 0.0)
        self.n_chains_ = len(chains)
        self.columns_, self.column_counts_ = _column_vocabulary(chains)
        self.log_probabilities_ = self._smoothed(prior, prior_weight)
        if prior is not None:
            prior._require_fit()
            # The prior's rules stay rules (its start and end rules too).
            self.counts_by_aspect_ = self.counts_by_aspect_ + (prior.counts_by_aspect_ > 0)
            self.counts_ = self.counts_by_aspect_.sum(axis=0)
            self.start_counts_ = self.start_counts_ + (prior.start_counts_ > 0)
            self.end_counts_ = self.end_counts_ + (prior.end_counts_ > 0)
        return self

    def _smoothed(self, prior: Grammar | None, weight: float) -> npt.NDArray[np.float64]:
        """(3, 21, 21) log P(b | a) per aspect: the counts plus ``weight`` times the prior's
        probabilities (uniform where the prior never saw ``a``), plus a small floor so that
        no transition is impossible (an unseen one is improbable, not forbidden)."""
        counts = self.counts_by_aspect_.astype(np.float64)
        if prior is not None:
            pc = prior.counts_by_aspect_.astype(np.float64)
            totals = pc.sum(axis=2, keepdims=True)
            base = np.where(totals > 0, pc / np.maximum(totals, 1.0), 1.0 / _N_SYMBOLS)
        else:
            base = np.full(counts.shape, 1.0 / _N_SYMBOLS)
        floor = 0.01
        num = counts + weight * base + floor
        out: npt.NDArray[np.float64] = np.log(num / num.sum(axis=2, keepdims=True))
        return out

    @staticmethod
    def _checked(chain: Chain) -> npt.NDArray[np.int8]:
        if chain.sec or chain.matrix.shape[0] != N_ROWS:
            raise ChainError(f"chain {chain.name!r}: the grammar needs a 30-row ESEC")
        m = chain.matrix
        if m.size and (int(m.min()) < 0 or int(m.max()) >= _N_SYMBOLS):
            raise ChainError(f"chain {chain.name!r}: holds codes that are not ESEC symbols")
        return m

    def _require_fit(self) -> None:
        if not hasattr(self, "counts_"):
            raise ChainError("grammar: call fit(chains) first")

    # Queries -------------------------------------------------------------------------

    def allowed_next(self, symbol: Symbol) -> frozenset[Symbol]:
        """Right sides of the rules of ``symbol`` (eq. 12), without ``tr``."""
        self._require_fit()
        return frozenset(Symbol(int(b)) for b in np.flatnonzero(self.counts_[symbol] > 0))

    def can_end(self, symbol: Symbol) -> bool:
        """Whether ``symbol → tr`` is a rule (a chain's row may end on it)."""
        self._require_fit()
        return bool(self.end_counts_[symbol] > 0)

    def start_symbols(self, aspect: Aspect) -> frozenset[Symbol]:
        """Symbols a row of ``aspect`` may start with (Appendix A, rule type 1)."""
        self._require_fit()
        return frozenset(Symbol(int(s)) for s in np.flatnonzero(self.start_counts_[aspect]))

    def probability(self, source: Symbol, target: Symbol) -> float:
        """PCFG probability of ``source → target`` (Table 3)."""
        self._require_fit()
        return float(self.probabilities_[source, target])

    def most_probable_next(self, source: Symbol) -> Symbol | None:
        """The greedy correction target of thesis §4.6: the most probable right side of
        ``source`` (ties: lower code first), ``None`` if ``source`` never occurs."""
        self._require_fit()
        row = self.counts_[source]
        return Symbol(int(np.argmax(row))) if row.any() else None

    def illegal_transitions(self, chain: Chain) -> list[Transition]:
        """Cells that break a start rule or a transition rule (thesis §4.6, rule types 1
        and 2), in row-major order. Transition rules are the pooled ones of eq. 12 (any
        row); start rules are per aspect."""
        self._require_fit()
        m = self._checked(chain)
        if m.shape[1] == 0:
            return []
        aspect = _aspect_of_rows()
        out: list[Transition] = []
        bad_start = self.start_counts_[aspect, m[:, 0].astype(np.intp)] == 0
        bad_step = self.counts_[m[:, :-1].astype(np.intp), m[:, 1:].astype(np.intp)] == 0
        for r in range(m.shape[0]):
            if bad_start[r]:
                out.append(Transition(r, 0, None, Symbol(int(m[r, 0])), "start"))
            for c in np.flatnonzero(bad_step[r]):
                out.append(Transition(r, int(c) + 1, Symbol(int(m[r, c])),
                                      Symbol(int(m[r, c + 1])), "transition"))
        return out

    @staticmethod
    def column_problems(chain: Chain) -> list[Problem]:
        """Cells that break the column consistency rules (Appendix A rule type 3, eq. 13),
        as checked by :func:`esec.consistency.chain_problems`."""
        column_rules = {Rule.SHARED, Rule.TOUCH_DYNAMIC, Rule.NO_TOUCH_DYNAMIC,
                        Rule.TOUCH_STATIC}
        return [p for p in chain_problems(chain, start=False) if p.rule in column_rules]

    def column_count(self, column: npt.ArrayLike) -> int:
        """How many columns of the training chains hold exactly these 30 symbols."""
        self._require_fit()
        col = np.asarray(column, dtype=np.int8)
        if col.shape != (N_ROWS,):
            raise ChainError(f"grammar: expected a column of {N_ROWS} codes, got {col.shape}")
        hit = np.flatnonzero(np.all(self.columns_ == col[:, None], axis=0))
        return int(self.column_counts_[hit[0]]) if hit.size else 0

    # Output --------------------------------------------------------------------------

    def symbols(self) -> list[Symbol]:
        """Symbols that occur as a left side, Table 3 order first, then the others."""
        self._require_fit()
        used = {Symbol(int(s)) for s in np.flatnonzero(self.counts_.sum(axis=1) + self.end_counts_)}
        order = [Symbol[s] for s in TABLE3_SYMBOLS if Symbol[s] in used]
        return order + sorted(used - set(order))

    def to_dict(self) -> dict[str, Any]:
        self._require_fit()
        syms = self.symbols()
        rules: dict[str, list[str]] = {}
        counts: dict[str, dict[str, int]] = {}
        probs: dict[str, dict[str, float]] = {}
        for a in syms:
            targets = [Symbol(int(b)) for b in np.flatnonzero(self.counts_[a])]
            rules[a.name] = [b.name for b in targets] + ([END] if self.can_end(a) else [])
            counts[a.name] = {b.name: int(self.counts_[a, b]) for b in targets}
            probs[a.name] = {b.name: float(self.probabilities_[a, b]) for b in targets}
        return {
            "chains": self.n_chains_,
            "start": {asp.name.lower(): sorted(s.name for s in self.start_symbols(asp))
                      for asp in Aspect},
            "rules": rules,
            "counts": counts,
            "probabilities": probs,
            "thesis_table3": {k: dict(v) for k, v in THESIS_TABLE3.items()},
            "thesis_rules": {k: list(v) for k, v in THESIS_RULES.items()},
        }


def _column_vocabulary(chains: Sequence[Chain]) -> tuple[npt.NDArray[np.int8], Counts]:
    """The distinct columns of ``chains`` ``(30, K)`` and how often each occurs ``(K,)``:
    the events the training chains make, counted as whole columns."""
    mats = [c.matrix for c in chains if c.matrix.shape[1]]
    if not mats:
        return np.zeros((N_ROWS, 0), dtype=np.int8), np.zeros(0, dtype=np.int64)
    cols, counts = np.unique(np.concatenate(mats, axis=1), axis=1, return_counts=True)
    return cols.astype(np.int8), counts.astype(np.int64)


def learned_grammar(chains: Sequence[Chain], prior: Grammar, prior_weight: float = 5.0
                    ) -> Grammar:
    """The grammar of ``chains`` (a training fold) with ``prior`` (the library's) as prior."""
    return Grammar().fit(chains, prior=prior, prior_weight=prior_weight)


def table3_comparison(grammar: Grammar) -> list[Table3Row]:
    """Every rule of Table 3 or of ``grammar``, with both probabilities (Table 3 order)."""
    syms = [s.name for s in grammar.symbols()]
    sources = [*TABLE3_SYMBOLS, *(s for s in syms if s not in TABLE3_SYMBOLS)]
    rows: list[Table3Row] = []
    for a in sources:
        thesis = THESIS_TABLE3.get(a, {})
        ours_row = grammar.counts_[Symbol[a]] if a in Symbol.__members__ else None
        targets = [*TABLE3_SYMBOLS, *(s.name for s in Symbol if s.name not in TABLE3_SYMBOLS)]
        for b in targets:
            count = int(ours_row[Symbol[b]]) if ours_row is not None else 0
            if b not in thesis and count == 0:
                continue
            ours = grammar.probability(Symbol[a], Symbol[b]) if count else None
            rows.append(Table3Row(a, b, thesis.get(b), ours, count))
    return rows
