"""Similarity of thesis §4.7 (eq. 3-5, normalised d/√3): properties and hand-worked cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec import compare
from esec.chain import N_PAIRS, N_ROWS, Chain, sec_from_chain
from esec.compare import aligned_similarity_to_many, similarity_to_many, stack_from_chains
from esec.errors import ChainError, ParameterError
from esec.symbols import Symbol as S  # noqa: N817 (short cell names)


# Every case of this module is the thesis' eq. 3-5: the column pairing by position, which
# similarity() gives when asked by name (its default is the command line's, dtw).
def similarity(a: Chain, b: Chain, sec: bool = False) -> float:
    return compare.similarity(a, b, sec=sec, alignment="position")


def similarity_matrix(chains: list[Chain], sec: bool = False) -> np.ndarray:
    return compare.similarity_matrix(chains, sec=sec, alignment="position")


def esec(columns: list[dict[int, S]], name: str = "") -> Chain:
    """A 30-row chain of U with the given {row: symbol} cells per column."""
    m = np.full((N_ROWS, len(columns)), int(S.U), dtype=np.int8)
    for c, cells in enumerate(columns):
        for r, sym in cells.items():
            m[r, c] = int(sym)
    return Chain(m, name=name)


def reference(a: Chain, b: Chain) -> float:
    """Eq. 3-5 written out literally, loop by loop, with d divided by √3."""
    ma, mb = a.matrix, b.matrix
    k = max(ma.shape[1], mb.shape[1])

    def col(m: np.ndarray, j: int) -> np.ndarray:
        return m[:, min(j, m.shape[1] - 1)]

    total = 0.0
    for j in range(k):
        ca, cb = col(ma, j), col(mb, j)
        for i in range(N_PAIRS):
            l1 = int(ca[i] != cb[i])
            l2 = int(ca[i + 10] != cb[i + 10])
            l3 = int(ca[i + 20] != cb[i + 20])
            total += math.sqrt(l1 + l2 + l3) / math.sqrt(3)
    return float((1 - total / (k * 10)) * 100)


matrices = st.integers(1, 6).flatmap(
    lambda n: st.lists(
        st.lists(st.integers(0, 20), min_size=N_ROWS, max_size=N_ROWS),
        min_size=n, max_size=n,
    )
)


def chain_of(cols: list[list[int]]) -> Chain:
    return Chain(np.array(cols, dtype=np.int8).T)


def test_worked_example_padding_and_all_three_aspects() -> None:
    # a: (N, O, Q) then (T, To, HT) for pair H,1; b: only the first column.
    a = esec([{0: S.N, 10: S.O, 20: S.Q}, {0: S.T, 10: S.To, 20: S.HT}])
    b = esec([{0: S.N, 10: S.O, 20: S.Q}])
    # b is padded to (N,O,Q),(N,O,Q): one cell of 20 differs in 3 aspects, d = 1.
    assert similarity(a, b) == pytest.approx(95.0)


def test_worked_example_one_aspect() -> None:
    a = esec([{0: S.N}])
    b = esec([{0: S.T}])
    # d = sqrt(1/3) in one of 10 cells.
    assert similarity(a, b) == pytest.approx(100 * (1 - math.sqrt(1 / 3) / 10))


def test_worked_example_two_aspects_two_pairs() -> None:
    a = esec([{0: S.N, 20: S.Q, 4: S.T, 14: S.To}, {}])
    b = esec([{0: S.T, 20: S.HT, 4: S.T, 14: S.Ab}, {}])
    # column 1: pair 0 differs in 2 aspects, pair 4 in 1; column 2 identical.
    d = math.sqrt(2 / 3) + math.sqrt(1 / 3)
    assert similarity(a, b) == pytest.approx(100 * (1 - d / 20))


def test_completely_different_is_zero() -> None:
    a = esec([{r: S.N for r in range(10)} | {r: S.O for r in range(10, 20)}
              | {r: S.Q for r in range(20, 30)}])
    b = esec([{}])  # all U
    assert similarity(a, b) == pytest.approx(0.0)


def test_sec_variant_uses_sec_columns() -> None:
    # Three ESEC columns; the touch rows change only once, so the SEC has two columns.
    a = esec([{0: S.N}, {0: S.N, 10: S.Ab}, {0: S.T}])
    assert sec_from_chain(a).n_columns == 2
    b = esec([{0: S.N}])
    # SECs: (N),(T) vs (N) padded: one of 20 touch cells differs, d = 1.
    assert similarity(a, b, sec=True) == pytest.approx(95.0)
    # The ESEC comparison sees three columns instead.
    assert similarity(a, b) == pytest.approx(100 * (1 - (math.sqrt(1 / 3) + 1 / 3**0.5) / 30))


def test_sec_chain_refused_for_esec_comparison() -> None:
    sec = sec_from_chain(esec([{0: S.N}]))
    with pytest.raises(ChainError, match="SEC"):
        similarity(sec, esec([{}]))
    assert similarity(sec, esec([{0: S.N}]), sec=True) == 100.0


def test_empty_chain_is_an_error() -> None:
    empty = Chain(np.zeros((N_ROWS, 0), dtype=np.int8), name="void")
    with pytest.raises(ChainError, match="void"):
        similarity(empty, esec([{}]))
    with pytest.raises(ChainError):
        stack_from_chains([])


@settings(max_examples=60, deadline=None)
@given(matrices, matrices)
def test_matches_literal_formula_and_is_symmetric(x: list[list[int]], y: list[list[int]]) -> None:
    a, b = chain_of(x), chain_of(y)
    s = similarity(a, b)
    assert s == pytest.approx(reference(a, b), abs=1e-4)
    assert s == similarity(b, a)
    assert 0.0 <= s <= 100.0


@settings(max_examples=40, deadline=None)
@given(matrices, st.integers(1, 4))
def test_identity_and_padding_rule(x: list[list[int]], extra: int) -> None:
    a = chain_of(x)
    assert similarity(a, a) == 100.0
    padded = Chain(np.concatenate([a.matrix] + [a.matrix[:, -1:]] * extra, axis=1))
    assert similarity(a, padded) == 100.0


@settings(max_examples=30, deadline=None)
@given(st.lists(matrices, min_size=1, max_size=6), matrices)
def test_to_many_equals_pairwise(xs: list[list[list[int]]], q: list[list[int]]) -> None:
    chains = [chain_of(x) for x in xs]
    query = chain_of(q)  # may be longer than every stacked chain
    many = similarity_to_many(query, stack_from_chains(chains))
    expected = [similarity(query, c) for c in chains]
    np.testing.assert_allclose(many, expected, atol=1e-9)
    np.testing.assert_allclose(similarity_to_many(query, chains), expected, atol=1e-9)


def test_matrix_is_symmetric_with_full_diagonal() -> None:
    rng = np.random.default_rng(7)
    chains = [Chain(rng.integers(0, 21, size=(N_ROWS, int(rng.integers(1, 8)))).astype(np.int8))
              for _ in range(9)]
    m = similarity_matrix(chains)
    assert m.shape == (9, 9)
    np.testing.assert_array_equal(m, m.T)
    np.testing.assert_array_equal(np.diag(m), 100.0)
    assert m[0, 1] == pytest.approx(similarity(chains[0], chains[1]))
    sec = similarity_matrix(chains, sec=True)
    assert sec[2, 5] == pytest.approx(similarity(chains[2], chains[5], sec=True))


def test_stack_layout() -> None:
    a = esec([{0: S.N}, {0: S.T}], "a")
    b = esec([{0: S.N}], "b")
    stack = stack_from_chains([a, b])
    assert stack.cells.shape == (N_ROWS, 2, 2)
    assert stack.names == ("a", "b")
    assert list(stack.lengths) == [2, 1]
    np.testing.assert_array_equal(stack.matrix(1), b.matrix)
    # b's padding repeats its last column.
    assert stack.cells[0, 1, 1] == int(S.N)


# ------------------------------------------------------------ the alignment of similarity()


def _shifted_pair() -> tuple[Chain, Chain]:
    """b is a with one extra early column: by position every later column is shifted."""
    cols = [{0: S.N}, {0: S.T}, {0: S.T, 1: S.T}, {1: S.T}, {1: S.T, 2: S.T}, {2: S.T}, {}]
    extra = [cols[0], {0: S.N, 10: S.To}, *cols[1:]]
    return esec(cols, "a"), esec(extra, "b")


def test_the_default_alignment_is_the_command_lines_dtw() -> None:
    a, b = _shifted_pair()
    assert compare.DEFAULT_ALIGNMENT == "dtw"
    aligned = float(aligned_similarity_to_many(a, [b])[0])
    assert compare.similarity(a, b) == aligned == compare.similarity(a, b, alignment="dtw")
    # The thesis' measure, by name, is a different (lower) figure on this pair.
    assert compare.similarity(a, b, alignment="position") < aligned - 3
    m = compare.similarity_matrix([a, b])
    assert m[0, 1] == m[1, 0] == pytest.approx(aligned)
    assert m[0, 0] == m[1, 1] == 100.0
    assert compare.similarity_matrix([a, b], alignment="position")[0, 1] == similarity(a, b)


def test_dtw_similarity_of_secs_compares_the_sec_columns() -> None:
    a = esec([{0: S.N}, {0: S.T}, {0: S.T, 10: S.To}])  # a static change only
    b = esec([{0: S.N}, {0: S.T}, {0: S.T, 1: S.T}])
    # The touch rows of a repeat (its SEC has two columns), b's do not.
    sec_a, sec_b = sec_from_chain(a), sec_from_chain(b)
    assert sec_a.n_columns == 2 and sec_b.n_columns == 3
    assert compare.similarity(a, b, sec=True) == compare.similarity(sec_a, sec_b, sec=True)
    assert compare.similarity(a, b, sec=True) == float(
        aligned_similarity_to_many(sec_a, [sec_b], sec=True)[0])
    # A repeated column costs nothing under dtw: the SECs are as similar as their ESECs'
    # touch rows allow, and less than identical.
    assert 0.0 < compare.similarity(a, b, sec=True) < 100.0


@pytest.mark.parametrize("bad", ["DTW", "time", None, 1])
def test_an_unknown_alignment_is_a_parameter_error(bad: object) -> None:
    a, b = _shifted_pair()
    with pytest.raises(ParameterError, match="alignment: expected one of position, dtw"):
        compare.similarity(a, b, alignment=bad)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="alignment"):
        compare.similarity_matrix([a, b], alignment=bad)  # type: ignore[arg-type]
