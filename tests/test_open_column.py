"""The open column (docs/spec-notes.md, "The open column"): an event still settling past
its window, as a stream knows it when the window closes, judged before its column is
handed out; causal, stream equal to batch, fitted on training data alone."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from esec.chain import Chain, EventGrouper, Opening, chain_from_json
from esec.errors import ChainError
from esec.learn.calibrate import (
    belief_from_scores,
    cv_trajectories,
    outcomes_over_thresholds,
    prefix_states,
)
from esec.learn.classify import ChainClassifier
from esec.learn.evaluate import evaluate
from esec.learn.predict import OnlinePredictor, prediction_from_chain
from esec.learn.registry import chain_method, method_factory
from esec.learn.samples import Sample, sample_from_recording
from esec.learn.stream import FramePredictor
from esec.params import PROFILES
from esec.sim import simulate_action
from esec.symbols import Symbol
from learn_helpers import C0, C1, C2, C3, C4, C5, chain_of


@settings(max_examples=300, deadline=None)
@given(
    hnp.arrays(np.int8, st.tuples(st.integers(1, 30), st.integers(2, 4)),
               elements=st.integers(0, 2)),
    st.integers(1, 4),
    st.integers(1, 6),
    st.lists(st.integers(1, 7), min_size=1, max_size=8),
)
def test_an_opening_is_what_the_stream_knew_at_its_frame(
    m: np.ndarray, window: int, extra: int, cuts: list[int]
) -> None:
    rows = np.arange(m.shape[1]) >= m.shape[1] // 2  # the last rows settle
    # Frame by frame, with the checks at every frame.
    grouper = EventGrouper(window, window + extra, rows)
    events: list[Any] = []
    for g in range(m.shape[0]):
        seen = len(grouper.openings)
        event = grouper.push(m[g])
        if event is not None:
            events.append(event)
        for frame, after, symbols in grouper.openings[seen:]:
            # Known at this frame, after the columns handed out so far, with this frame's
            # symbols, which differ from the last column's.
            assert frame == g
            assert after == len(events)
            assert np.array_equal(symbols, m[g])
            assert not np.array_equal(symbols, events[-1][2])
    last = grouper.finish()
    if last is not None:
        events.append(last)
    stream_openings = [(f, a, s.tolist()) for f, a, s in grouper.openings]
    for frame, after, symbols in grouper.openings:
        if after < len(events) and events[after][0] == frame - window + 1:
            # The event became a column: it was known before it, and its rows that do
            # not settle were final.
            assert events[after][1] >= frame  # (equal: closed by finish at that frame)
            assert np.array_equal(events[after][2][~rows], symbols[~rows])
    # The batch path (any block split) records the same openings.
    grouper = EventGrouper(window, window + extra, rows)
    f, k = 0, 0
    while f < m.shape[0]:
        grouper.push_block(m[f:f + cuts[k % len(cuts)]])
        f, k = f + cuts[k % len(cuts)], k + 1
    grouper.finish()
    assert [(f, a, s.tolist()) for f, a, s in grouper.openings] == stream_openings


def test_a_change_of_a_row_that_does_not_settle_is_never_in_an_opening_early() -> None:
    # Row 0 (touch) changes at 2 and again at 3 (within the window of 3 frames); the
    # dynamic row 1 follows at 6. The window closes at 4 with row 0 at its final value 2.
    m = np.zeros((14, 2), dtype=np.int8)
    m[2:, 0] = 1
    m[3:, 0] = 2
    m[6:, 1] = 1
    grouper = EventGrouper(3, 8, np.array([False, True]))
    events = grouper.push_block(m)
    assert [(f, a, s.tolist()) for f, a, s in grouper.openings] == [(4, 1, [2, 0])]
    assert events[1][:2] == (2, 9)  # the column itself is handed out only at frame 9
    assert events[1][2].tolist() == [2, 1]


def _with_openings(chain: Chain, openings: list[tuple[int, int, dict[int, Symbol]]]) -> Chain:
    cols = []
    for frame, after, cells in openings:
        col = np.full(chain.matrix.shape[0], int(Symbol.U), dtype=np.int8)
        for r, s in cells.items():
            col[r] = int(s)
        cols.append(Opening(frame, after, col))
    return dataclasses.replace(chain, openings=tuple(cols))


def test_openings_round_trip_through_json_and_old_files_load() -> None:
    chain = _with_openings(chain_of([C0, C1, C2], "x", frames=[0, 10, 20]),
                           [(4, 1, C1), (15, 2, C3)])
    back = chain_from_json(chain.to_dict())
    assert [(o.frame, o.after, o.symbols.tolist()) for o in back.openings] == [
        (o.frame, o.after, o.symbols.tolist()) for o in chain.openings]
    old = chain.to_dict()
    del old["openings"]
    assert chain_from_json(old).openings == ()
    assert "openings" not in chain_of([C0, C1]).to_dict()
    # A prefix keeps the openings it had seen: those after fewer of its columns.
    assert [o.frame for o in chain.prefix(2).openings] == [4]
    bad = chain.to_dict()
    bad["openings"][1]["column"] = ["N"] * 3
    with pytest.raises(ChainError, match=r"x\.esec: openings\[1\]"):
        chain_from_json(bad, "x.esec")


TRAIN = [
    chain_of([C0, C1, C2], "a1"), chain_of([C0, C1, C2, C4], "a2"),
    chain_of([C0, C5, C2], "a3"), chain_of([C0, C1, C3], "b1"),
    chain_of([C0, C1, C3, C4], "b2"), chain_of([C0, C5, C3], "b3"),
    chain_of([C0, C4], "c1"), chain_of([C0, C4, C1], "c2"), chain_of([C0, C4, C5], "c3"),
]
LABELS = ["a"] * 3 + ["b"] * 3 + ["c"] * 3
#: C2 and C3 differ in their static row (10) alone; their dynamic row (20) is the same.
QUERY = _with_openings(chain_of([C0, C1, C2, C4], "q", frames=[0, 10, 20, 30]),
                       [(5, 1, {3: Symbol.N, 0: Symbol.T, 10: Symbol.ArT, 20: Symbol.FMT}),
                        (14, 2, {3: Symbol.N, 0: Symbol.T, 10: Symbol.To, 20: Symbol.FMT}),
                        (26, 3, {3: Symbol.T})])


@pytest.mark.parametrize("alignment", ["position", "dtw"])
def test_the_states_of_a_chain_are_what_the_stream_judges(alignment: str) -> None:
    model = OnlinePredictor(n_splits=3, alignment=alignment).fit(TRAIN, LABELS)
    cal = model.calibration_
    assert cal is not None and cal.open_column
    states = prefix_states(model.classifier_, QUERY, 1, True)
    # Column, opening, column, ...: each opening after the columns known when it opened.
    assert states.counts.tolist() == [1, 2, 2, 3, 3, 4, 4]
    assert states.frames == (0, 5, 10, 14, 20, 26, 30)
    assert states.provisional.tolist() == [False, True, False, True, False, True, False]
    # The provisional column is compared on its touch and static rows only: its
    # dynamic row FMT (still settling) costs nothing against C2's MT.
    plain = prefix_states(model.classifier_, QUERY, 1, False)
    assert np.allclose(states.scores[~states.provisional], plain.scores)
    assert states.scores[3][0] == states.scores[4][0] == 100.0  # a: a1 = C0 C1 C2 ...
    assert states.scores[3][1] < 100.0  # b: its static row To is not C3's ArT
    # The vectorised rule over the states decides where the column-by-column stream does.
    taus = np.array([0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99])
    for tau in taus:
        c = dataclasses.replace(cal, threshold=float(tau))
        p = prediction_from_chain(model.classifier_, QUERY, 0, 30, None, c)
        b = belief_from_scores(states.pooled, c.temperature, counts=states.counts)
        row, label = outcomes_over_thresholds(b, states.scores, np.asarray(c.floors),
                                              [tau], margin=c.withdraw_margin,
                                              end=None if p.end_scores is None else
                                              np.array(list(p.end_scores.values())))
        if p.rule == "belief":
            assert row[0] < len(states.frames)
            assert (states.frames[row[0]], int(states.counts[row[0]])) == (
                p.decision_frame, p.decision_column)
            assert label[0] == ["a", "b", "c"].index(p.label)
        elif p.rule == "withdrawn":
            # Withdrawn at the end: the replay answers as the end does, at the end; the
            # decision as taken is the one the replay without withdrawal takes.
            assert row[0] == len(states.frames)
            assert label[0] == (-1 if p.label == "unknown" else ["a", "b", "c"].index(p.label))
            taken = p.withdrawn
            assert taken is not None
            row0, _ = outcomes_over_thresholds(b, states.scores, np.asarray(c.floors), [tau],
                                               withdraw=False, margin=c.withdraw_margin)
            assert (states.frames[row0[0]], int(states.counts[row0[0]])) == (
                taken.frame, taken.column)
        else:
            assert row[0] == len(states.frames)


def test_a_decision_on_the_open_column_comes_before_the_column() -> None:
    model = OnlinePredictor(n_splits=3).fit(TRAIN, LABELS)
    cal = model.calibration_
    assert cal is not None
    low = dataclasses.replace(cal, threshold=0.5, floors=(0.0, 0.0, 0.0))
    p = prediction_from_chain(model.classifier_, QUERY, 0, 30, None, low)
    off = prediction_from_chain(model.classifier_, QUERY, 0, 30, None,
                                dataclasses.replace(low, open_column=False))
    # Both name a once C2 parts a from b (C0 C1 is the start of both); the open column
    # knows C2's touch and static rows at frame 14, the column is handed out at 20.
    assert (p.label, p.decision_frame, p.decision_column) == ("a", 14, 3)
    assert (off.label, off.decision_frame, off.decision_column) == ("a", 20, 3)
    assert p.prediction_power > off.prediction_power
    # The guess that decided on the open column is stable from its frame, not from the
    # column's (newuser9: "decided at frame 116; stable from frame 130").
    assert p.states()[-1].label == "a"
    assert p.stable_from_frame <= p.decision_frame == 14 < off.stable_from_frame == 20


def test_the_fit_streams_the_open_columns_of_training_chains_only(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import esec.learn.calibrate as cal

    train = [_with_openings(c, [(1, 1, C1)]) if c.n_columns > 1 else c for c in TRAIN]
    trajs = cv_trajectories(train, LABELS, ["a", "b", "c"], False, 3, 0, "dtw",
                            open_column=True)
    # Every held-out chain with an opening is streamed with its provisional state.
    opened = [t for t in trajs if t.counts is not None]
    assert len(opened) == sum(1 for c in train if c.openings)
    assert all(t.scores.shape[0] == t.counts.size == len(t.frames) and 1 in t.frames
               for t in opened if t.counts is not None)
    seen: set[int] = set()
    fitted = ChainClassifier.fit
    states = cal.prefix_states

    def fit(self: ChainClassifier, X: Any, y: Any) -> ChainClassifier:
        seen.update(id(c) for c in X)
        return fitted(self, X, y)

    def state(model: ChainClassifier, chain: Chain, *args: Any) -> Any:
        seen.add(id(chain))
        return states(model, chain, *args)

    samples = [Sample(f"{c.name}.json", lab, c, 0, 40, 41, 10.0)
               for c, lab in zip(train, LABELS, strict=True)]
    samples += [Sample("t.json", "a", QUERY, 0, 30, 31, 10.0)]
    monkeypatch.setattr(ChainClassifier, "fit", fit)
    monkeypatch.setattr(cal, "prefix_states", state)
    evaluate(samples, method_factory("esec"), [(np.arange(9), np.arange(9, 10))])
    assert {id(c) for c in train} <= seen
    assert id(QUERY) not in seen


@pytest.fixture(scope="module")
def robust() -> tuple[Any, list[Any]]:
    params = PROFILES["robust"]
    actions = ("push", "put_on_top", "take_down", "shake")
    train = [sample_from_recording(simulate_action(a, seed=5, index=i, noise="low"), params)
             for a in actions for i in range(3)]
    method = chain_method("esec", "none", params, "calibrated").fit(train)
    test = [simulate_action(a, seed=s, index=0, noise="low") for a in actions for s in (6, 7)]
    return method, test


def test_live_decisions_on_open_columns_equal_the_batch(robust: tuple[Any, list[Any]]) -> None:
    method, test = robust
    params = PROFILES["robust"]
    on_open = 0
    for rec in test:
        sample = sample_from_recording(rec, params)
        assert sample.chain.openings  # the robust profile settles: events to judge early
        offline = method.predict_early(sample)
        live = FramePredictor(method, rec.objects, rec.fps, rec.up)
        first = None
        for f in range(rec.n_frames):
            out = live.push(rec.frame(f))
            if out.decision is not None and first is None:
                first = (f, out.decision)
        final = live.finish()
        assert (final.label, final.decision_frame, final.decision_column, final.rule) == (
            offline.label, offline.decision_frame, offline.decision_column, offline.rule)
        if live.predictor.open_decision:
            on_open += 1
            assert first is not None
            frame, decision = first
            assert decision.frame == frame  # decided while that frame was pushed
            # Decided at an opening, before the column it opened was handed out.
            assert sample.chain.accepted_frames[decision.column - 1] > frame
    assert on_open  # the open column decided some of them


def test_the_open_column_is_a_parameter_of_the_predictor() -> None:
    from esec.errors import ParameterError

    with pytest.raises(ParameterError, match="open column"):
        OnlinePredictor(open_column="yes").fit(TRAIN, LABELS)  # type: ignore[arg-type]
    model = OnlinePredictor(n_splits=3, open_column=False).fit(TRAIN, LABELS)
    assert model.calibration_ is not None and not model.calibration_.open_column


def test_the_curve_replays_the_rule_that_decides(robust: tuple[Any, list[Any]]) -> None:
    # evaluate's earliness/accuracy curve replays each prediction at other thresholds; at
    # the fitted threshold it must be the prediction itself, decisions on open columns
    # included (newuser6: the curve left them out, and read half the P_F of its own
    # operating point).
    from esec.learn.evaluate import outcomes_of_prediction

    method, test = robust
    params = PROFILES["robust"]
    on_open = 0
    for rec in test:
        p = method.predict_early(sample_from_recording(rec, params))
        cal = p.calibration
        assert cal is not None and cal.open_column
        assert all(b.provisional for b in p.openings) and p.openings
        states = p.states()
        assert len(states) == len(p.beliefs) + len(p.openings)
        assert [b.columns for b in states] == sorted(b.columns for b in states)
        outcomes = outcomes_of_prediction(p, rec.label, [cal.threshold])
        assert outcomes is not None
        right, early, power = outcomes[0]
        assert right == (p.label == rec.label)
        if p.rule == "belief":
            assert early and power == pytest.approx(p.prediction_power)
            on_open += p.decision_frame in {b.frame for b in p.openings}
        elif p.rule in ("end", "floor"):
            assert not early
    assert on_open  # some were decided on an open column, which the old replay missed
