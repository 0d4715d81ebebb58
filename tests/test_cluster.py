"""Hierarchical (thesis §4.8) and online (ch. 2 Fig. 7) clustering on hand-made libraries."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from esec.chain import N_PAIRS, N_ROWS, Chain
from esec.compare import similarity
from esec.errors import ChainError, ParameterError
from esec.learn.cluster import (
    clustering_from_chains,
    clustering_from_similarity,
    majority_labels,
    online_clustering_from_chains,
    plot_dendrograms,
)
from esec.params import Params
from esec.symbols import Symbol


def column(full_pairs: range | list[int], touch_only: tuple[int, ...] = ()) -> np.ndarray:
    """All U, except pairs in ``full_pairs`` (N, O, Q) and touch-only pairs (N)."""
    col = np.zeros(N_ROWS, dtype=np.int8)
    for p in full_pairs:
        col[p], col[p + N_PAIRS], col[p + 2 * N_PAIRS] = Symbol.N, Symbol.O, Symbol.Q
    for p in touch_only:
        col[p] = Symbol.N
    return col


def chain(name: str, *cols: np.ndarray) -> Chain:
    return Chain(np.stack(cols, axis=1), name=name)


BASE = column(range(10))
A1 = chain("a1", BASE, np.where(np.arange(N_ROWS) % N_PAIRS == 0, 0, BASE).astype(np.int8))
A2 = chain("a2", BASE, np.where(np.arange(N_ROWS) % N_PAIRS == 1, 0, BASE).astype(np.int8))
B1 = chain("b1", column([]), column([], touch_only=(0,)))
B2 = chain("b2", column([]))
LIB = [A1, B1, A2, B2]


def test_hand_computed_similarities() -> None:
    # The thesis' clustering compares by position (eq. 3-5).
    by_position = {"alignment": "position"}
    assert similarity(A1, A2, **by_position) == pytest.approx(90.0)  # 2 of 20 cells differ fully
    assert similarity(B1, B2, **by_position) == pytest.approx(100 * (1 - (1 / 3) ** 0.5 / 20))
    assert similarity(A1, B2, **by_position) == pytest.approx(5.0)  # 19 of 20 cells differ


def test_two_clusters_at_the_thesis_cut() -> None:
    cl = clustering_from_chains(LIB)
    assert cl.clusters() == [("a1", "a2"), ("b1", "b2")]
    assert cl.labels == (1, 2, 1, 2)
    assert cl.linkage.shape == (3, 4)
    # Complete linkage: the last merge is at the largest cross-group distance, a1-b1:
    # 19 cells differ fully, and pair 0 of column 2 in touch only.
    assert cl.linkage[-1, 2] == pytest.approx((19 + (1 / 3) ** 0.5) / 20)
    assert cl.zero_distance_pairs() == []
    doc = cl.to_dict()
    assert doc["clusters"] == [["a1", "a2"], ["b1", "b2"]]
    assert doc["framework"] == "ESEC"


def test_lower_cut_splits_the_looser_group() -> None:
    cl = clustering_from_chains(LIB, params=Params().with_(cluster_cut_distance=0.05))
    assert cl.clusters() == [("a1",), ("b1", "b2"), ("a2",)]


def test_distance_exactly_at_the_cut_stays_apart() -> None:
    # Five of ten pairs differ fully: D = 0.5 exactly; "below 0.5" joins, 0.5 does not.
    x = chain("x", column(range(5)))
    y = chain("y", column([]))
    assert similarity(x, y, alignment="position") == 50.0
    assert len(clustering_from_chains([x, y]).clusters()) == 2


def test_sec_clustering_and_zero_distance() -> None:
    # Same touch rows, different static rows: one SEC, two ESECs.
    p = chain("p", column([0]))
    q_col = column([0])
    q_col[N_PAIRS] = Symbol.Ab
    q = chain("q", q_col)
    sec = clustering_from_chains([p, q], sec=True)
    assert sec.zero_distance_pairs() == [("p", "q")]
    assert "p = q" in sec.to_text()
    assert clustering_from_chains([p, q]).zero_distance_pairs() == []


def test_single_and_bad_inputs() -> None:
    one = clustering_from_chains([A1])
    assert one.clusters() == [("a1",)]
    with pytest.raises(ChainError):
        clustering_from_chains([])
    with pytest.raises(ChainError, match="shape"):
        clustering_from_similarity(np.zeros((2, 3)), ["a", "b"])
    with pytest.raises(ParameterError):
        Params().with_(cluster_cut_distance=0.0)


def test_online_clustering_follows_fig7() -> None:
    online = online_clustering_from_chains(LIB, order=[0, 1, 2, 3])
    assert online.labels == (1, 2, 1, 2)
    assert online.n_clusters == 2
    assert np.isnan(online.best[0])
    assert online.best[2] == pytest.approx(90.0)
    # "If S_i > epsilon": a similarity equal to the threshold opens a new cluster.
    strict = online_clustering_from_chains(
        LIB, params=Params().with_(online_cluster_threshold=90.0), order=[0, 1, 2, 3])
    assert strict.labels == (1, 2, 3, 2)
    # Another order, same partition here, different numbering.
    assert online_clustering_from_chains(LIB, order=[3, 2, 1, 0]).labels == (2, 1, 2, 1)
    with pytest.raises(ChainError, match="permutation"):
        online_clustering_from_chains(LIB, order=[0, 0, 1, 2])


def test_majority_labels() -> None:
    names, error = majority_labels([1, 1, 1, 2, 2], ["cut", "cut", "chop", "chop", "chop"])
    assert names == {1: "cut", 2: "chop"}
    assert error == pytest.approx(1 / 5)
    with pytest.raises(ChainError):
        majority_labels([1], ["a", "b"])


def test_dendrogram_png(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "tree.png"
    plot_dendrograms([clustering_from_chains(LIB), clustering_from_chains(LIB, sec=True)], out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in out.parent.iterdir() if p.name.endswith(".tmp")]
