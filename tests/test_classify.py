from __future__ import annotations

import pytest

from esec.compare import similarity
from esec.errors import DatasetError
from esec.learn.classify import ChainClassifier
from learn_helpers import C0, C1, C2, C3, C4, chain_of


def _train() -> tuple[list, list[str]]:
    chains = [
        chain_of([C0, C1, C2], "a1"),
        chain_of([C0, C1, C2, C4], "a2"),
        chain_of([C0, C1, C3], "b1"),
        chain_of([C0, C4], "c1"),
    ]
    return chains, ["a", "a", "b", "c"]


def test_fit_returns_self_and_learns_classes() -> None:
    chains, labels = _train()
    model = ChainClassifier()
    assert model.fit(chains, labels) is model
    assert model.classes_ == ("a", "b", "c")
    assert model.stack_.size == 4


def test_identical_chain_gets_its_class_with_similarity_100() -> None:
    chains, labels = _train()
    model = ChainClassifier().fit(chains, labels)
    result = model.classify(chain_of([C0, C1, C3]))
    assert result.label == "b"
    assert result.similarity == pytest.approx(100.0)
    assert set(result.scores) == {"a", "b", "c"}
    assert result.scores["b"] == pytest.approx(100.0)
    assert result.nearest == 2


def test_scores_are_the_best_similarity_per_class() -> None:
    chains, labels = _train()
    model = ChainClassifier().fit(chains, labels)
    query = chain_of([C0, C1, C2, C3])
    result = model.classify(query)
    expected_a = max(similarity(query, chains[0]), similarity(query, chains[1]))
    assert result.scores["a"] == pytest.approx(expected_a)
    assert result.scores["c"] == pytest.approx(similarity(query, chains[3]))


def test_answer_does_not_depend_on_training_order() -> None:
    chains, labels = _train()
    # A query equally similar to a1 and b1: the tie must not follow the order of fit().
    query = chain_of([C0, C1])
    forward = ChainClassifier().fit(chains, labels).classify(query)
    backward = ChainClassifier().fit(chains[::-1], labels[::-1]).classify(query)
    assert forward.label == backward.label
    assert forward.scores == pytest.approx(backward.scores)


def test_sec_variant_ignores_static_and_dynamic_rows() -> None:
    # b1 and a1 differ only in static/dynamic rows: as SECs they are the same chain.
    chains, labels = _train()
    model = ChainClassifier(sec=True).fit(chains[:3], labels[:3])
    result = model.classify(chain_of([C0, C1, C3]))
    assert result.scores["a"] == pytest.approx(result.scores["b"])


def test_fit_validation_says_what_was_expected() -> None:
    chains, labels = _train()
    with pytest.raises(DatasetError, match="one label per chain"):
        ChainClassifier().fit(chains, labels[:2])
    with pytest.raises(DatasetError, match="at least one"):
        ChainClassifier().fit([], [])
    with pytest.raises(DatasetError, match="not fitted"):
        ChainClassifier().classify(chains[0])
