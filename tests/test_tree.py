"""Prediction tree of thesis §4.10 on hand-made libraries whose answers are known by hand."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.chain import N_ROWS, Chain
from esec.errors import ChainError
from esec.learn.tree import tree_from_chains
from esec.symbols import Symbol


def tokens(name: str, toks: list[int]) -> Chain:
    """A chain whose column j is all U except row 7 holding code toks[j]: distinct tokens
    are distinct columns."""
    m = np.zeros((N_ROWS, len(toks)), dtype=np.int8)
    m[7] = toks
    return Chain(m, name=name)


LIBRARY = [
    tokens("a", [1, 2, 3]),
    tokens("b", [1, 2, 4, 5]),
    tokens("c", [1, 6]),
    tokens("d", [1, 2, 4, 7, 8]),
    tokens("e", [1, 2, 3]),  # the same chain as a
    tokens("f", [1, 6, 9, 10]),  # c is a prefix of f
    tokens("g", [11, 12]),
]
# name: (E, N, P_E, distinguishable), worked out by hand.
EXPECTED = {
    "a": (3, 3, 0.0, False),
    "b": (4, 4, 0.0, True),
    "c": (2, 2, 0.0, False),
    "d": (4, 5, 20.0, True),
    "e": (3, 3, 0.0, False),
    "f": (3, 4, 25.0, True),
    "g": (1, 2, 50.0, True),
}


def test_hand_made_library() -> None:
    tree = tree_from_chains(LIBRARY)
    got = {n: (a.column, a.columns, round(a.prediction_power, 9), a.distinguishable)
           for n, a in tree.actions.items()}
    assert got == EXPECTED
    assert tree.distinguishable == 4
    assert tree.mean_prediction_power == pytest.approx(95 / 7)
    assert tree.unique_per_column() == {1: 1, 3: 1, 4: 2}
    assert tree.columns_needed == 4
    assert tree.actions["a"].twins == ("e",)
    assert tree.actions["c"].twins == ("f",)


def test_tree_structure() -> None:
    root = tree_from_chains(LIBRARY).root
    assert root.depth == 0
    assert sorted(len(ch.members) for ch in root.children) == [1, 6]
    big = next(ch for ch in root.children if len(ch.members) == 6)
    # Column 2 splits {a,b,d,e} (token 2) from {c,f} (token 6).
    assert sorted(sorted(ch.members) for ch in big.children) == [["a", "b", "d", "e"],
                                                                 ["c", "f"]]
    cf = next(ch for ch in big.children if "c" in ch.members)
    assert cf.ended == ("c",)
    leaves = [n for n in root.walk() if len(n.members) == 1]
    assert sorted(n.members[0] for n in leaves) == ["b", "d", "f", "g"]


def test_json_shape_and_text() -> None:
    tree = tree_from_chains(LIBRARY)
    doc = tree.to_dict()
    assert set(doc) == {"actions", "distinguishable", "mean_prediction_power"}
    assert set(doc["actions"]["d"]) == {"column", "columns", "prediction_power",
                                        "distinguishable"}
    assert doc["actions"]["d"]["column"] == 4
    text = tree.to_text()
    assert "[1] g" in text
    assert "distinguishable: 4/7" in text
    assert "no (not told from e)" in text


def test_sec_tree_merges_actions_that_differ_only_in_space() -> None:
    def chain(name: str, static: Symbol) -> Chain:
        m = np.zeros((N_ROWS, 2), dtype=np.int8)
        m[0] = [Symbol.N, Symbol.T]
        m[10] = [Symbol.O, static]
        return Chain(m, name=name)

    lib = [chain("over", Symbol.To), chain("beside", Symbol.ArT)]
    esec = tree_from_chains(lib)
    assert esec.distinguishable == 2
    assert esec.actions["over"].column == 2
    sec = tree_from_chains(lib, sec=True)
    assert sec.sec
    assert sec.distinguishable == 0
    assert sec.actions["over"].twins == ("beside",)


def test_single_action_needs_one_column() -> None:
    tree = tree_from_chains([tokens("only", [1, 2, 3, 4])])
    assert tree.actions["only"].column == 1
    assert tree.actions["only"].prediction_power == pytest.approx(75.0)


def test_bad_input() -> None:
    with pytest.raises(ChainError, match="more than once"):
        tree_from_chains([tokens("x", [1]), tokens("x", [2])])
    with pytest.raises(ChainError):
        tree_from_chains([])
    with pytest.raises(ChainError, match="no columns"):
        tree_from_chains([tokens("x", [])])


libraries = st.lists(st.lists(st.integers(1, 3), min_size=1, max_size=5), min_size=1,
                     max_size=8)


@settings(max_examples=80, deadline=None)
@given(libraries)
def test_prediction_event_is_first_unique_prefix(lib: list[list[int]]) -> None:
    chains = [tokens(f"x{i}", t) for i, t in enumerate(lib)]
    tree = tree_from_chains(chains)
    for i, toks in enumerate(lib):
        a = tree.actions[f"x{i}"]
        others = [t for j, t in enumerate(lib) if j != i]
        shares = [any(o[:k] == toks[:k] and len(o) >= k for o in others)
                  for k in range(len(toks) + 1)]
        if a.distinguishable:
            assert not shares[a.column]
            assert a.column == 1 or shares[a.column - 1]
            assert a.prediction_power == pytest.approx((1 - a.column / len(toks)) * 100)
        else:
            assert shares[len(toks)]
            assert (a.column, a.prediction_power) == (len(toks), 0.0)
