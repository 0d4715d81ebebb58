"""Grammar of thesis Appendix A: counts on a tiny library, Table 3 transcription, detection."""

from __future__ import annotations

import numpy as np
import pytest

from esec.chain import N_ROWS, Chain, sec_from_chain
from esec.consistency import Rule
from esec.errors import ChainError
from esec.grammar import (
    THESIS_RULES,
    THESIS_TABLE3,
    Grammar,
    Transition,
    table3_comparison,
)
from esec.symbols import Aspect, Symbol

U, N, T, O, To, Q, GC, HT, A, Ab = (Symbol.U, Symbol.N, Symbol.T, Symbol.O, Symbol.To,
                                    Symbol.Q, Symbol.GC, Symbol.HT, Symbol.A, Symbol.Ab)


def chain(rows: dict[int, list[Symbol]], n: int, name: str = "") -> Chain:
    m = np.full((N_ROWS, n), int(U), dtype=np.int8)
    for r, syms in rows.items():
        m[r] = [int(s) for s in syms]
    return Chain(m, name=name)


C1 = chain({0: [N, N, T], 10: [O, O, To], 20: [Q, GC, HT]}, 3, "c1")
C2 = chain({0: [N, T], 10: [O, To], 20: [Q, HT]}, 2, "c2")


@pytest.fixture(scope="module")
def grammar() -> Grammar:
    return Grammar().fit([C1, C2])


def test_counts_by_hand(grammar: Grammar) -> None:
    c = grammar.counts_
    assert c[U, U] == 27 * 2 + 27 * 1  # 27 all-U rows, 2 and 1 transitions
    assert (c[N, N], c[N, T]) == (1, 2)
    assert (c[O, O], c[O, To]) == (1, 2)
    assert (c[Q, GC], c[Q, HT], c[GC, HT]) == (1, 1, 1)
    assert c.sum() == 81 + 3 + 3 + 3
    assert grammar.counts_by_aspect_[Aspect.TOUCH, N, T] == 2
    assert grammar.counts_by_aspect_[Aspect.STATIC, N, T] == 0
    assert grammar.n_chains_ == 2


def test_probabilities_start_and_end(grammar: Grammar) -> None:
    assert grammar.probability(N, T) == pytest.approx(2 / 3)
    assert grammar.probability(Q, GC) == pytest.approx(0.5)
    assert grammar.probability(U, U) == 1.0
    # T is only ever a last symbol: no rule but T -> tr, and tr is not in the PCFG.
    assert grammar.allowed_next(T) == frozenset()
    assert grammar.can_end(T) and not grammar.can_end(N)
    assert grammar.probabilities_[T].sum() == 0.0
    assert grammar.start_symbols(Aspect.TOUCH) == {N, U}
    assert grammar.start_symbols(Aspect.DYNAMIC) == {Q, U}
    assert grammar.end_counts_[U] == 54
    assert grammar.most_probable_next(N) == T
    assert grammar.most_probable_next(T) is None


def test_illegal_transitions(grammar: Grammar) -> None:
    noisy = chain({0: [N, A], 10: [Ab, To], 20: [Q, HT]}, 2)
    found = grammar.illegal_transitions(noisy)
    assert Transition(0, 1, N, A, "transition") in found
    assert Transition(10, 0, None, Ab, "start") in found
    assert Transition(10, 1, Ab, To, "transition") in found
    assert len(found) == 3
    assert grammar.illegal_transitions(C1) == []


def test_column_problems_use_the_validator() -> None:
    bad = chain({0: [T], 20: [Q]}, 1)  # touching but dynamic Q: breaks eq. 13
    rules = {p.rule for p in Grammar.column_problems(bad)}
    assert Rule.TOUCH_DYNAMIC in rules
    assert Grammar.column_problems(C1) == []


def test_json_and_comparison(grammar: Grammar) -> None:
    doc = grammar.to_dict()
    assert doc["rules"]["N"] == ["N", "T"]
    assert doc["rules"]["T"] == ["tr"]
    assert doc["counts"]["O"] == {"O": 1, "To": 2}
    assert doc["start"]["touch"] == ["N", "U"]
    rows = {(r.source, r.target): r for r in table3_comparison(grammar)}
    assert rows[("N", "T")].thesis == 0.0405
    assert rows[("N", "T")].ours == pytest.approx(2 / 3)
    assert rows[("O", "Ab")].ours is None and rows[("O", "Ab")].thesis == 1.0
    assert rows[("O", "To")].thesis is None and rows[("O", "To")].count == 2


def test_table3_transcription_matches_the_text() -> None:
    # Appendix A: 213 transitions from Ar: 169 to Ar, 8 to Ab, 35 to O, 1 to A (eq. 16).
    ar = THESIS_TABLE3["Ar"]
    for target, n in (("Ar", 169), ("Ab", 8), ("O", 35), ("A", 1)):
        assert ar[target] == pytest.approx(n / 213, abs=5e-5)
    sums = {k: sum(v.values()) for k, v in THESIS_TABLE3.items()}
    off = {k for k, v in sums.items() if abs(v - 1) > 2e-4}
    assert off == {"U", "MA"}  # the two printed rows that do not sum to 1 (spec-notes)
    # Every Table 3 target of a row is in eq. 12 except the documented disagreements.
    extra = {(k, t) for k, row in THESIS_TABLE3.items() for t in row
             if t not in THESIS_RULES[k]}
    assert extra == {("In", "Be"), ("Sa", "O"), ("MA", "FMT")}


def test_bad_input(grammar: Grammar) -> None:
    with pytest.raises(ChainError):
        Grammar().fit([])
    with pytest.raises(ChainError, match="fit"):
        Grammar().allowed_next(U)
    with pytest.raises(ChainError, match="30-row"):
        Grammar().fit([sec_from_chain(C1)])
    weird = Chain(np.full((N_ROWS, 1), 99, dtype=np.int8), name="weird")
    with pytest.raises(ChainError, match="weird"):
        grammar.illegal_transitions(weird)


def test_thesis_alphabet_merges_touching_statics() -> None:
    from esec.grammar import thesis_alphabet_from_chain

    merged = thesis_alphabet_from_chain(C1)
    assert list(merged.matrix[10]) == [O, O, Ab]
    g = Grammar().fit([merged])
    assert g.counts_[O, Ab] == 1 and g.counts_[O, To] == 0
    assert merged.name == "c1"
