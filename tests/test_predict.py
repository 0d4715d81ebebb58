from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.errors import ChainError
from esec.learn.predict import OnlinePredictor, prediction_power
from esec.params import Params
from learn_helpers import C0, C1, C2, C3, C4, C5, chain_of

COLUMNS = [C0, C1, C2, C3, C4, C5]


def _model(params: Params | None = None) -> OnlinePredictor:
    chains = [
        chain_of([C0, C1, C2], "a1"),
        chain_of([C0, C1, C2, C4], "a2"),
        chain_of([C0, C1, C3], "b1"),
        chain_of([C0, C4], "c1"),
    ]
    return OnlinePredictor(params=params, rule="thesis").fit(chains, ["a", "a", "b", "c"])


def test_decides_when_the_candidates_share_one_class() -> None:
    query = chain_of([C0, C1, C3, C4], frames=[0, 10, 20, 30])
    result = _model().predict_early(query, first=0, last=40)
    # Column 1 and 2 are shared by a, b (and c at column 1): the third column decides b.
    assert result.label == "b"
    assert result.decision_column == 3
    assert result.decision_frame == 20
    assert result.rule == "prefix"
    assert result.prediction_power == pytest.approx(50.0)
    assert result.event_prediction_power == pytest.approx(25.0)


def test_unique_second_column_decides_early() -> None:
    result = _model().predict_early(chain_of([C0, C4], frames=[0, 5]), 0, 20)
    assert (result.label, result.decision_column, result.decision_frame) == ("c", 2, 5)


def test_falls_back_to_similarity_when_no_training_prefix_matches() -> None:
    # C5 differs from C1/C3 only in one dynamic cell, and from C4 much more: once no training
    # chain shares the prefix, the incomplete-chain similarity decides... unless tied.
    model = _model()
    predictor = model.stream()
    predictor.push(list(chain_of([C0]).matrix[:, 0]), 0)
    belief = predictor.push(list(chain_of([C0, C5]).matrix[:, 1]), 10)
    assert belief.candidates == 0
    # a and b share the prefix [C0, C1] which is equally close to [C0, C5]: a tie, go on.
    assert predictor.decision is None
    predictor.push(list(chain_of([C0, C5, C2]).matrix[:, 2]), 20)
    assert predictor.decision is not None
    assert predictor.decision.label == "a"
    assert predictor.decision.rule == "similarity"
    assert predictor.decision.column == 3


def test_undecided_until_the_end_decides_at_the_end() -> None:
    # [C0, C1] is a prefix of a1, a2 and b1: never decided by the prefix rule.
    result = _model().predict_early(chain_of([C0, C1], frames=[0, 4]), 0, 9)
    assert result.rule == "end"
    assert result.decision_frame == 9
    assert result.prediction_power == pytest.approx(0.0)


def test_prediction_power_is_eq7_clipped() -> None:
    assert prediction_power(25, 0, 100) == pytest.approx(75.0)
    assert prediction_power(60, 10, 110) == pytest.approx(50.0)
    assert prediction_power(200, 0, 100) == 0.0
    assert prediction_power(5, 10, 110) == 100.0
    assert prediction_power(3, 5, 5) == 0.0


def test_push_rejects_repeated_or_malformed_columns() -> None:
    predictor = _model().stream()
    col = list(chain_of([C0]).matrix[:, 0])
    predictor.push(col, 0)
    with pytest.raises(ChainError, match="differ"):
        predictor.push(col, 1)
    with pytest.raises(ChainError, match="30 codes"):
        predictor.push(col[:10], 2)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, len(COLUMNS) - 1), min_size=1, max_size=6))
def test_never_looks_ahead(indices: list[int]) -> None:
    # Drop repeats so that every column differs from the one before.
    cols = [COLUMNS[i] for k, i in enumerate(indices) if k == 0 or indices[k - 1] != i]
    chain = chain_of(cols, frames=[10 * k for k in range(len(cols))])
    model = _model()
    full = model.predict_early(chain, 0, 100)
    if full.rule == "end":
        return
    # The same decision is reached from the columns up to the decision column alone.
    cut = chain.prefix(full.decision_column)
    early = model.predict_early(cut, 0, 100)
    assert (early.label, early.decision_column, early.decision_frame) == (
        full.label, full.decision_column, full.decision_frame,
    )
    # And the beliefs up to there are identical.
    assert early.beliefs == full.beliefs[: full.decision_column]


def test_min_candidates_waits_for_enough_agreeing_chains() -> None:
    # b1 alone shares [C0, C1, C3]: the thesis' rule decides at column 3; asking for two
    # agreeing candidates waits (and here ends undecided, since no second b chain exists).
    query = chain_of([C0, C1, C3, C4], frames=[0, 10, 20, 30])
    strict = _model(Params(prediction_min_candidates=2)).predict_early(query, 0, 40)
    assert strict.decision_column != 3
    # a1 and a2 both share [C0, C1, C2]: two candidates of one class decide at column 3.
    a_query = chain_of([C0, C1, C2], frames=[0, 10, 20])
    both = _model(Params(prediction_min_candidates=2)).predict_early(a_query, 0, 40)
    assert (both.label, both.decision_column, both.rule) == ("a", 3, "prefix")


def test_margin_delays_a_narrow_similarity_decision() -> None:
    model = _model()
    query = chain_of([C0, C5, C2], frames=[0, 10, 20])
    loose = model.predict_early(query, 0, 30)
    assert loose.rule == "similarity" and loose.decision_column == 3
    lead = loose.beliefs[2].scores["a"] - max(
        v for k, v in loose.beliefs[2].scores.items() if k != "a"
    )
    assert lead > 0
    strict = _model(Params(prediction_margin=lead + 0.01)).predict_early(query, 0, 30)
    assert strict.rule == "end"
