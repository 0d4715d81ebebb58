"""Aligned similarity (esec.compare.PrefixAligner): chains compared with their columns
paired by dynamic time warping, beside the thesis' positional eq. 3-5."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.chain import N_PAIRS, N_ROWS, Chain
from esec.compare import (
    PrefixAligner,
    aligned_similarity_to_many,
    check_alignment,
    similarity,
    stack_from_chains,
)
from esec.errors import ParameterError
from esec.learn.calibrate import prefix_scores
from esec.learn.classify import ChainClassifier
from esec.learn.predict import OnlinePredictor
from esec.symbols import Symbol as S  # noqa: N817 (short cell names)

matrices = st.integers(1, 6).flatmap(
    lambda n: st.lists(
        st.lists(st.integers(0, 20), min_size=N_ROWS, max_size=N_ROWS),
        min_size=n, max_size=n,
    )
)


def chain_of(cols: list[list[int]], name: str = "") -> Chain:
    return Chain(np.array(cols, dtype=np.int8).T, name=name)


def column(**cells: S) -> list[int]:
    """One 30-row column of U with touch rows ``t0``.. and static rows ``s0``.. set."""
    col = [int(S.U)] * N_ROWS
    for key, sym in cells.items():
        row = int(key[1:]) + (N_PAIRS if key[0] == "s" else 0)
        col[row] = int(sym)
    return col


def reference_dtw(a: Chain, b: Chain) -> float:
    """Symmetric DTW written out literally: cost of a column pair = mean over the ten
    pairs of sqrt(aspects that differ / 3); diagonal steps weigh 2, others 1; the best
    path's weighted cost over n + m."""
    ma, mb = a.matrix, b.matrix
    n, m = ma.shape[1], mb.shape[1]

    def cost(i: int, j: int) -> float:
        total = 0.0
        for p in range(N_PAIRS):
            k = sum(int(ma[p + 10 * s, i] != mb[p + 10 * s, j]) for s in range(3))
            total += math.sqrt(k / 3)
        return total / N_PAIRS

    inf = float("inf")
    g = [[inf] * m for _ in range(n)]
    for i in range(n):
        for j in range(m):
            c = cost(i, j)
            if i == 0 and j == 0:
                g[i][j] = 2 * c
                continue
            best = inf
            if i and j:
                best = g[i - 1][j - 1] + 2 * c
            if i:
                best = min(best, g[i - 1][j] + c)
            if j:
                best = min(best, g[i][j - 1] + c)
            g[i][j] = best
    return (1 - g[n - 1][m - 1] / (n + m)) * 100


@settings(max_examples=40, deadline=None)
@given(matrices, matrices)
def test_matches_the_literal_recursion_and_is_symmetric(
    x: list[list[int]], y: list[list[int]]
) -> None:
    a, b = chain_of(x), chain_of(y)
    ab = float(aligned_similarity_to_many(a, [b])[0])
    ba = float(aligned_similarity_to_many(b, [a])[0])
    assert ab == pytest.approx(reference_dtw(a, b), abs=1e-9)
    assert ab == pytest.approx(ba, abs=1e-9)
    assert 0.0 <= ab <= 100.0


@settings(max_examples=30, deadline=None)
@given(matrices)
def test_identity_and_a_repeated_column_cost_nothing(x: list[list[int]]) -> None:
    a = chain_of(x)
    assert float(aligned_similarity_to_many(a, [a])[0]) == pytest.approx(100.0)
    # A column held twice (a settling column of the same state) aligns with itself.
    doubled = chain_of([x[0], *x])
    assert float(aligned_similarity_to_many(doubled, [a])[0]) == pytest.approx(100.0)


def test_one_extra_early_column_shifts_nothing_after_it() -> None:
    """The defect of positional comparison that dtw removes: an extra column near the
    start makes every later column differ by position, not by alignment."""
    base = [column(t0=S.N), column(t0=S.T), column(t0=S.T, t1=S.T), column(t1=S.T),
            column(t1=S.T, t2=S.T), column(t2=S.T), column()]
    extra = [base[0], column(t0=S.N, s0=S.To), *base[1:]]
    a, b = chain_of(base), chain_of(extra)
    positional = similarity(a, b, alignment="position")
    aligned = float(aligned_similarity_to_many(a, [b])[0])
    # One column pair differs in one static cell of one pair: d = 1/sqrt(3) once over
    # (7 + 8) weight, the two neighbours matching around it.
    assert aligned == pytest.approx((1 - (1 / math.sqrt(3)) / N_PAIRS / 15) * 100)
    assert positional < aligned - 3  # every later column differs by position


def test_prefix_similarity_has_a_free_end_on_the_stored_chain() -> None:
    cols = [column(t0=S.N), column(t0=S.T), column(t0=S.T, t1=S.T), column(t1=S.T)]
    other = [column(t0=S.N), column(t2=S.T), column(t2=S.T, t3=S.T)]
    stack = stack_from_chains([chain_of(cols), chain_of(other)])
    aligner = PrefixAligner(stack)
    for k, col in enumerate(cols):
        aligner.push(np.array(col, dtype=np.int8))
        # The observed prefix equals the first stored chain's first k+1 columns.
        assert aligner.prefix[0] == pytest.approx(100.0)
        assert aligner.prefix[1] < 100.0 or k == 0
        if k < len(cols) - 1:  # not yet the whole chain: the fixed-end score is lower
            assert aligner.whole[0] < 100.0
    assert aligner.whole[0] == pytest.approx(100.0)


def _toy_training() -> tuple[list[Chain], list[str]]:
    rng = np.random.default_rng(3)
    chains, labels = [], []
    for label, pair in (("a", 1), ("b", 2), ("c", 3)):
        for r in range(4):
            cols = [column(t0=S.N), column(t0=S.T)]
            cols += [column(t0=S.T, **{f"t{pair}": S.T})] * (1 + r % 2)
            cols += [column(**{f"t{pair}": S.T}), column()]
            m = np.array(cols, dtype=np.int8).T
            # Noise in dynamic rows (a different cell per recording) keeps them apart.
            m[20 + int(rng.integers(0, 10)), int(rng.integers(0, m.shape[1]))] = int(S.MA)
            keep = [0] + [c for c in range(1, m.shape[1])
                          if not np.array_equal(m[:, c], m[:, c - 1])]
            chains.append(Chain(m[:, keep], name=f"{label}{r}"))
            labels.append(label)
    return chains, labels


def test_the_stream_and_the_batch_prefix_scores_agree_under_dtw() -> None:
    chains, labels = _toy_training()
    model = OnlinePredictor(rule="calibrated", alignment="dtw", n_splits=2).fit(
        chains, labels)
    query = chains[5]
    batch = prefix_scores(model.classifier_, query)
    p = model.predict_early(query)
    stream = np.array([[b.scores[c] for c in model.classes_] for b in p.beliefs])
    np.testing.assert_allclose(stream, batch, atol=1e-9)
    whole = ChainClassifier(alignment="dtw").fit(chains, labels).classify(query)
    assert whole.scores["b"] == pytest.approx(100.0)


def test_alignment_is_checked() -> None:
    assert check_alignment("dtw") == "dtw"
    with pytest.raises(ParameterError, match="alignment: expected one of position, dtw"):
        check_alignment("warp")
    chains, labels = _toy_training()
    with pytest.raises(ParameterError, match="alignment"):
        ChainClassifier(alignment="warp").fit(chains, labels)
    with pytest.raises(ParameterError, match="alignment"):
        OnlinePredictor(alignment="Position").fit(chains, labels)
