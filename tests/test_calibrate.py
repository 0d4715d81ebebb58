"""The calibrated belief (esec.learn.calibrate): probabilities, decisions, and parameters
fitted from the training data alone."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from esec.errors import DatasetError, ParameterError
from esec.learn.calibrate import (
    CURVE_THRESHOLDS,
    Calibration,
    Trajectory,
    answer_at_end,
    answer_of_row,
    belief_from_scores,
    calibration_from_trajectories,
    cv_trajectories,
    decision_index,
    end_scores,
    outcomes_over_thresholds,
    pooled_per_class,
    prefix_scores,
    prefix_states,
    ranked_per_class,
    rival_belief,
    withdrawn_at_end,
)
from esec.learn.classify import ChainClassifier
from esec.learn.evaluate import evaluate
from esec.learn.predict import (
    Decision,
    OnlinePredictor,
    PredictionStream,
    prediction_from_stream,
)
from esec.learn.registry import method_factory
from esec.learn.samples import Sample
from esec.symbols import Symbol
from learn_helpers import C0, C1, C2, C3, C4, C5, chain_of

TRAIN = [
    chain_of([C0, C1, C2], "a1"), chain_of([C0, C1, C2, C4], "a2"),
    chain_of([C0, C5, C2], "a3"), chain_of([C0, C1, C3], "b1"),
    chain_of([C0, C1, C3, C4], "b2"), chain_of([C0, C5, C3], "b3"),
    chain_of([C0, C4], "c1"), chain_of([C0, C4, C1], "c2"), chain_of([C0, C4, C5], "c3"),
]
LABELS = ["a"] * 3 + ["b"] * 3 + ["c"] * 3
CLASSES = ["a", "b", "c"]


def test_belief_is_a_distribution_that_sharpens_with_evidence() -> None:
    scores = np.array([[90.0, 80.0, 50.0]] * 3)
    b = belief_from_scores(scores, 1.0)
    assert np.allclose(b.sum(axis=1), 1.0)
    assert np.all(np.diff(b[:, 0]) > 0)  # the same lead over more columns: surer
    assert decision_index(b, b[1, 0]) == 1
    assert decision_index(b, 1.01) is None


def test_prefix_scores_equal_the_stream_scores() -> None:
    model = ChainClassifier().fit(TRAIN, LABELS)
    query = chain_of([C0, C5, C3, C4], frames=[0, 5, 10, 15])
    stream = PredictionStream(model)
    ref = [stream.push(query.matrix[:, k], k).scores for k in range(query.n_columns)]
    got = prefix_scores(model, query)
    assert np.allclose(got, [[r[c] for c in CLASSES] for r in ref])


def test_parameters_come_from_the_training_data_only() -> None:
    # Fit on the training chains; whatever happens to data outside them (a test fold with
    # its labels shuffled) cannot change the fitted temperature, threshold or floors.
    trajs = cv_trajectories(TRAIN, LABELS, CLASSES, False, 3, 0)
    assert len(trajs) == len(TRAIN)  # each training chain held out exactly once
    one = calibration_from_trajectories(trajs, 3, 0.95, 0.05)
    again = calibration_from_trajectories(
        cv_trajectories(TRAIN, LABELS, CLASSES, False, 3, 0), 3, 0.95, 0.05
    )
    assert one == again
    # ...while the training labels do matter: the check above could fail.
    swapped = ["b", "a", "a", "a", "b", "b", "c", "c", "c"]
    other = calibration_from_trajectories(
        cv_trajectories(TRAIN, swapped, CLASSES, False, 3, 0), 3, 0.95, 0.05
    )
    assert other != one
    assert one.cv_precision is None or one.cv_precision >= 0.95


def test_a_class_with_one_recording_cannot_be_calibrated() -> None:
    with pytest.raises(DatasetError, match=r"class 'c' has 1 training recording"):
        cv_trajectories(TRAIN[:7], LABELS[:7], CLASSES, False, 3, 0)


def test_the_vectorised_replay_is_the_column_rule() -> None:
    rng = np.random.default_rng(0)
    for _ in range(300):
        k, c = int(rng.integers(1, 8)), int(rng.integers(2, 5))
        scores = rng.uniform(60, 100, (k, c))
        end = rng.uniform(60, 100, c)  # the whole chain's similarity: not the last row
        probs = belief_from_scores(scores, float(rng.uniform(0.05, 2)))
        floors = rng.uniform(60, 100, c)
        taus = [0.3, 0.5, 0.6, 0.9, 0.99]
        margin = float(rng.choice([np.inf, 0.0, 5.0, 20.0]))
        decision = str(rng.choice(["rival", "top"]))
        rows, labels = outcomes_over_thresholds(probs, scores, floors, taus, margin=margin,
                                                end=end, decision=decision)
        for tau, row, label in zip(taus, rows, labels, strict=True):
            want: tuple[int, int] | None = next(
                ((r, a) for r in range(k)
                 if (a := answer_of_row(probs[r], scores[r], floors, tau, decision))
                 is not None),
                None)
            if want is None:  # undecided: the whole chain's answer
                want = (k, answer_at_end(end, floors))
            as_taken = want
            if want[0] < k and withdrawn_at_end(want[1], end, floors, margin):
                want = (k, answer_at_end(end, floors))  # the end's answer, at the end
            assert (int(row), int(label)) == want
            rows0, labels0 = outcomes_over_thresholds(probs, scores, floors, [tau],
                                                      withdraw=False, end=end,
                                                      decision=decision)
            assert (int(rows0[0]), int(labels0[0])) == as_taken


def test_the_rival_belief_ignores_how_many_classes_trail_equally() -> None:
    # One column has just left a prefix that eight classes share: the top class leads
    # each of them by the same margin. Its probability shrinks with their number, its
    # belief against the closest rival does not.
    few = belief_from_scores(np.array([[100.0, 98.0]]), 0.1, start=4)
    many = belief_from_scores(np.array([[100.0] + [98.0] * 8]), 0.1, start=4)
    assert many.max() < few.max()
    assert np.allclose(rival_belief(many), rival_belief(few))
    assert rival_belief(np.array([0.4, 0.4, 0.2])) == 0.5  # a tie: no lead at all
    assert np.allclose(rival_belief(np.array([[0.6, 0.3, 0.1]])), [2 / 3])


def test_a_decision_is_withdrawn_only_for_another_class_below_its_floor() -> None:
    floors = np.array([95.0, 95.0, 95.0])
    # The whole chain's best class is another one and below its floor: withdrawn.
    assert withdrawn_at_end(2, np.array([94.0, 90.0, 93.0]), floors)
    # Still the best class, even below its floor (another style of a trained action).
    assert not withdrawn_at_end(0, np.array([94.0, 90.0, 93.0]), floors)
    # Another class is best but similar enough: a trained action; the decision stands.
    assert not withdrawn_at_end(2, np.array([96.0, 90.0, 93.0]), floors)
    # ...unless the decided class ends more than the margin below its own floor.
    assert withdrawn_at_end(2, np.array([96.0, 90.0, 89.0]), floors, margin=5.0)
    assert not withdrawn_at_end(2, np.array([96.0, 90.0, 91.0]), floors, margin=5.0)
    assert withdrawn_at_end(0, np.array([94.0, 90.0, 93.0]), floors, margin=0.5)


# After two columns of [C0, C4, C1, C2] class c leads (c1 starts C0, C4); the whole chain
# is most like a (a1 is C0, C1, C2): under the dtw alignment, c 98.8 %, a 99.2 %.
DIVERGING = chain_of([C0, C4, C1, C2], frames=[0, 5, 10, 15])


def _diverging_stream(floor_a: float) -> tuple[PredictionStream, list[Decision]]:
    model = ChainClassifier(alignment="dtw").fit(TRAIN, LABELS)
    cal = Calibration(temperature=0.05, threshold=0.5, floors=(floor_a, 0.0, 0.0),
                      cv_precision=None)
    seen: list[Decision] = []
    stream = PredictionStream(model, calibration=cal, on_decision=seen.append)
    for k in range(DIVERGING.n_columns):
        stream.push(DIVERGING.matrix[:, k], DIVERGING.accepted_frames[k])
    return stream, seen


def test_an_early_decision_is_withdrawn_when_the_whole_chain_is_unknown() -> None:
    stream, seen = _diverging_stream(floor_a=99.5)
    assert stream.decision is not None and stream.decision.label == "c"
    assert stream.decision.column == 2
    p = prediction_from_stream(stream, 0, 20)
    assert (p.label, p.rule, p.decision_frame) == ("unknown", "withdrawn", 20)
    assert p.withdrawn is not None and (p.withdrawn.label, p.withdrawn.column) == ("c", 2)
    assert p.prediction_power == 0.0
    # The robot heard the decision when it was taken, then its withdrawal.
    assert [(d.label, d.rule) for d in seen] == [("c", "belief"), ("unknown", "withdrawn")]
    assert stream.finish(20) is stream.decision and len(seen) == 2  # finish twice: once


def test_a_decision_withdrawn_by_the_margin_answers_with_the_whole_chains_class() -> None:
    # c leads on the exact prefix C0, C4 (100 %) and ends 98.8 % like c, more than the
    # margin below its floor of 100; the whole chain is 99.2 % like a, above a's floor:
    # a confusion between trained actions, answered a at the end (newuser8: it was
    # "unknown", while a explained the whole chain).
    model = ChainClassifier(alignment="dtw").fit(TRAIN, LABELS)
    cal = Calibration(temperature=0.05, threshold=0.5, floors=(99.0, 0.0, 100.0),
                      cv_precision=None, withdraw_margin=1.0)
    seen: list[Decision] = []
    stream = PredictionStream(model, calibration=cal, on_decision=seen.append)
    for k in range(DIVERGING.n_columns):
        stream.push(DIVERGING.matrix[:, k], DIVERGING.accepted_frames[k])
    p = prediction_from_stream(stream, 0, 20)
    assert (p.label, p.rule, p.decision_frame, p.prediction_power) == ("a", "withdrawn", 20, 0.0)
    assert p.withdrawn is not None and p.withdrawn.label == "c"
    assert [(d.label, d.rule) for d in seen] == [("c", "belief"), ("a", "withdrawn")]
    # The vectorised rule answers the same, at the end.
    states = prefix_states(model, DIVERGING, open_column=False)
    b = belief_from_scores(states.pooled, cal.temperature, counts=states.counts)
    end = end_scores(model, DIVERGING)
    row, label = outcomes_over_thresholds(b, states.scores, np.asarray(cal.floors), [0.5],
                                          margin=1.0, end=end)
    assert (int(row[0]), int(label[0])) == (DIVERGING.n_columns, 0)


def test_an_early_decision_stands_when_the_other_class_is_similar_enough() -> None:
    stream, seen = _diverging_stream(floor_a=99.0)  # a's 99.2 % is above its floor
    p = prediction_from_stream(stream, 0, 20)
    assert (p.label, p.rule, p.withdrawn) == ("c", "belief", None)
    assert [(d.label, d.rule) for d in seen] == [("c", "belief")]


def test_evaluate_never_shows_a_test_recording_to_the_calibration(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Every chain the fit streams or fits on is recorded; none may be a test chain.
    import esec.learn.calibrate as cal

    seen: set[int] = set()
    fitted = ChainClassifier.fit
    scored = cal.prefix_scores
    ended = cal.end_scores

    def fit(self: ChainClassifier, X: Any, y: Any) -> ChainClassifier:
        seen.update(id(c) for c in X)
        return fitted(self, X, y)

    def score(model: ChainClassifier, chain: Any, *args: Any) -> Any:
        seen.add(id(chain))
        return scored(model, chain, *args)

    def end(model: ChainClassifier, chain: Any, *args: Any) -> Any:
        seen.add(id(chain))
        return ended(model, chain, *args)

    samples = [Sample(f"{c.name}.json", lab, c, 0, 40, 41, 10.0)
               for c, lab in zip(TRAIN, LABELS, strict=True)]
    samples += [Sample(f"t{k}.json", lab, chain_of(cols, f"t{k}", frames=range(len(cols))),
                       0, 40, 41, 10.0)
                for k, (cols, lab) in enumerate([([C0, C1, C2, C5], "a"),
                                                  ([C0, C5, C3, C4], "b"),
                                                  ([C0, C4, C5, C1], "c")])]
    splits = [(np.arange(9), np.arange(9, 12))]
    monkeypatch.setattr(ChainClassifier, "fit", fit)
    monkeypatch.setattr(cal, "prefix_scores", score)
    monkeypatch.setattr(cal, "end_scores", end)
    ev = evaluate(samples, method_factory("esec"), splits)
    train_ids = {id(s.chain) for s in samples[:9]}
    test_ids = {id(s.chain) for s in samples[9:]}
    assert train_ids <= seen  # the recorder works: every training chain was used...
    assert not seen & test_ids  # ...and no test chain ever was
    assert ev.thresholds and all(r.belief_threshold == ev.thresholds[0] for r in ev.results)
    assert len(ev.curve) == len(CURVE_THRESHOLDS)


def test_an_action_never_trained_on_is_unknown() -> None:
    model = OnlinePredictor(n_splits=3).fit(TRAIN, LABELS)
    # Far from every training chain: the hand touches another object in every column.
    novel = chain_of([{3: Symbol.T, 1: Symbol.T, 11: Symbol.To},
                      {3: Symbol.N, 1: Symbol.T, 11: Symbol.Ab, 21: Symbol.MA},
                      {3: Symbol.N, 1: Symbol.N, 2: Symbol.T, 12: Symbol.In}], frames=[0, 5, 9])
    p = model.predict_early(novel)
    assert (p.label, p.rule) == ("unknown", "floor")
    assert all(b.answer == "not yet" for b in p.beliefs)  # decided only at the end
    known = model.predict_early(chain_of([C0, C1, C2], frames=[0, 5, 9]))
    assert known.label == "a"


def test_held_out_decisions_at_a_belief_of_095_are_right() -> None:
    # Simulated demonstrations: the predictor is fitted on one seed's recordings and
    # tested on another seed's; of the recordings whose belief reaches 0.95, 90% or more
    # must name the true action.
    from esec.learn.chain_method import ChainMethod
    from esec.learn.samples import sample_from_recording
    from esec.sim import simulate_action

    actions = ("push", "put_on_top", "take_down", "shake", "hide", "uncover")
    train = [sample_from_recording(simulate_action(a, seed=11, index=i, noise="low"))
             for a in actions for i in range(4)]
    test = [sample_from_recording(simulate_action(a, seed=12, index=i, noise="low"))
            for a in actions for i in range(2)]
    model = ChainMethod().fit(train)
    decided = right = 0
    rival_decided = rival_right = 0  # the same at a rival belief of 0.95 (what decides)
    for s in test:
        beliefs = model.predict_early(s).beliefs
        for b in beliefs:
            probs = b.probabilities
            assert probs is not None
            top = max(probs, key=lambda c: probs[c])
            if probs[top] >= 0.95:
                decided += 1
                right += top == s.label
                break
        for b in beliefs:
            probs = b.probabilities
            assert probs is not None
            if rival_belief(np.array(list(probs.values()))) >= 0.95:
                rival_decided += 1
                rival_right += max(probs, key=lambda c: probs[c]) == s.label
                break
    assert decided >= 3 and rival_decided >= 3
    assert right / decided >= 0.9
    assert rival_right / rival_decided >= 0.9


def test_rule_and_target_are_checked_at_fit() -> None:
    with pytest.raises(ParameterError, match="rule: expected one of calibrated, thesis"):
        OnlinePredictor(rule="bayes").fit(TRAIN, LABELS)
    with pytest.raises(ParameterError, match="target precision"):
        OnlinePredictor(target_precision=95).fit(TRAIN, LABELS)
    with pytest.raises(ParameterError, match="withdraw margin: expected a number >= 0"):
        OnlinePredictor(withdraw_margin=-1.0).fit(TRAIN, LABELS)
    assert OnlinePredictor(n_splits=3).fit(TRAIN, LABELS).calibration_.withdraw_margin == 5.0
    fitted = OnlinePredictor(n_splits=3, target_precision=0.9).fit(TRAIN, LABELS)
    assert 1 / 3 <= fitted.threshold_ <= 1 and set(fitted.floors_) == set(CLASSES)
    assert fitted.cv_precision_ is None or fitted.cv_precision_ >= 0.9
    assert OnlinePredictor(rule="thesis").fit(TRAIN, LABELS).calibration_ is None


def test_left_out_floors_separate_own_recordings_from_simulated_unknown_actions() -> None:
    def traj(true: int, last: list[float]) -> Trajectory:
        return Trajectory(true, np.array([[100.0, 100.0], last]), (0, 5), 0, 5)

    trajs = [traj(0, [98.0, 90.0]), traj(0, [99.0, 91.0]), traj(0, [97.0, 92.0]),
             traj(1, [80.0, 95.0]), traj(1, [81.0, 96.0])]
    # Left-out recordings of other classes that class 0 would take, at 95 and 96: the
    # lowest floor keeping all of class 0 and rejecting both is 97. Class 1 takes none:
    # it keeps the quantile floor of its own recordings.
    novel = [(1, np.array([96.0, -np.inf])), (1, np.array([95.0, -np.inf]))]
    own = calibration_from_trajectories(trajs, 2, 0.95, 0.0)
    left = calibration_from_trajectories(trajs, 2, 0.95, 0.0, "left-out", novel)
    none = calibration_from_trajectories(trajs, 2, 0.95, 0.0, "none")
    assert own.floors == (97.0, 95.0)
    assert left.floors == (97.0, 95.0)
    novel_above = [(1, np.array([97.5, -np.inf])), (1, np.array([98.5, -np.inf]))]
    # Intruders above some own recordings: the floor that best separates both sides, each
    # weighing the same (1/3 kept + 2/2 rejected beats 3/3 kept + 0/2 rejected).
    assert calibration_from_trajectories(
        trajs, 2, 0.95, 0.0, "left-out", novel_above).floors[0] == 99.0
    assert none.floors == (0.0, 0.0)


def test_left_out_scores_never_see_the_recordings_own_class() -> None:
    from esec.learn.calibrate import left_out_scores

    rows = left_out_scores(TRAIN, LABELS, CLASSES, False, "dtw")
    assert len(rows) == len(TRAIN)
    for (true, row), label in zip(rows, LABELS, strict=True):
        assert CLASSES[true] == label
        assert row[true] == -np.inf and np.all(np.isfinite(np.delete(row, true)))


def test_floor_none_names_a_class_and_the_floor_is_checked() -> None:
    novel = chain_of([{3: Symbol.T, 1: Symbol.T, 11: Symbol.To},
                      {3: Symbol.N, 1: Symbol.T, 11: Symbol.Ab, 21: Symbol.MA},
                      {3: Symbol.N, 1: Symbol.N, 2: Symbol.T, 12: Symbol.In}], frames=[0, 5, 9])
    model = OnlinePredictor(n_splits=3, floor="none").fit(TRAIN, LABELS)
    assert model.predict_early(novel).label in CLASSES
    assert OnlinePredictor(n_splits=3, floor="left-out").fit(TRAIN, LABELS).predict_early(
        novel).label == "unknown"
    with pytest.raises(ParameterError, match="floor: expected one of own, left-out, none"):
        OnlinePredictor(floor="lowest").fit(TRAIN, LABELS)


def test_the_threshold_counts_decisions_withdrawn_later_as_taken() -> None:
    # t3 (class 1) looks like class 0 after two columns, then like nothing trained: its
    # early decision for 0 is wrong and withdrawn at the end. The robot acted on it, so
    # the precision the threshold is fitted to must count it: the fitted threshold lies
    # above the belief that took it.
    def traj(true: int, rows: list[list[float]]) -> Trajectory:
        return Trajectory(true, np.array(rows), tuple(range(len(rows))), 0, len(rows))

    t3 = traj(1, [[100, 100], [100, 90], [50, 60]])
    trajs = [traj(0, [[100, 100], [100, 90], [100, 80]]),
             traj(1, [[100, 100], [90, 100], [80, 100]]), t3]
    cal = calibration_from_trajectories(trajs, 2, 0.95, 0.05)
    probs = belief_from_scores(t3.scores, cal.temperature)
    assert withdrawn_at_end(0, t3.scores[-1], np.asarray(cal.floors))
    assert probs[1, 0] < cal.threshold  # the wrong early decision is not taken


@pytest.mark.parametrize("alignment", ["dtw", "position"])
def test_the_end_is_judged_on_the_whole_chain(alignment: str) -> None:
    # The stream's end scores are the classifier's whole-chain scores...
    model = ChainClassifier(alignment=alignment).fit(TRAIN, LABELS)
    cal = Calibration(temperature=0.05, threshold=1.0, floors=(0.0, 0.0, 0.0),
                      cv_precision=None)
    for cols in ([C0, C5, C3, C4], [C0, C1], [C0, C4, C1, C2, C5]):
        query = chain_of(cols, frames=range(len(cols)))
        stream = PredictionStream(model, calibration=cal)
        for k in range(query.n_columns):
            stream.push(query.matrix[:, k], k)
        whole = model.classify(query).scores
        assert np.allclose(stream.end_scores(), [whole[c] for c in CLASSES])
        assert np.allclose(end_scores(model, query), [whole[c] for c in CLASSES])
    # ...so a finished observation that is only the start of a trained action is not that
    # action: [C0, C1] is the first two columns of a1 (a prefix similarity of 100 %) but
    # as a whole chain it is less like a than a's floor of 99 %: "unknown".
    short = chain_of([C0, C1], frames=[0, 5])
    model = ChainClassifier(alignment="dtw").fit(TRAIN, LABELS)
    floors = (99.0, 99.0, 99.0)
    stream = PredictionStream(model, calibration=Calibration(0.05, 1.0, floors, None))
    for k in range(short.n_columns):
        last = stream.push(short.matrix[:, k], short.accepted_frames[k])
    assert last.scores["a"] == 100.0 and stream.end_scores()[0] < 99.0
    p = prediction_from_stream(stream, 0, 5)
    assert (p.label, p.rule) == ("unknown", "floor")
    assert p.end_scores is not None and p.end_scores["a"] < 99.0


def test_the_decision_rule_is_a_parameter() -> None:
    rival = OnlinePredictor(n_splits=3).fit(TRAIN, LABELS)
    top = OnlinePredictor(n_splits=3, decision="top").fit(TRAIN, LABELS)
    assert rival.calibration_.decision == "rival" and top.calibration_.decision == "top"
    # Both are fitted to the same held-out precision, on different beliefs.
    assert rival.threshold_ > 0.5 and 1 / 3 <= top.threshold_ <= 1
    with pytest.raises(ParameterError, match="decision: expected one of rival, top"):
        OnlinePredictor(decision="margin").fit(TRAIN, LABELS)


def test_pooled_and_ranked_scores_per_class() -> None:
    # Two classes: class 0 has three chains, class 1 one.
    sims = np.array([[90.0, 70.0, 80.0, 60.0], [50.0, 100.0, 40.0, 99.0]])
    codes = np.array([0, 0, 0, 1])
    assert np.allclose(pooled_per_class(sims, codes, 2, 1), [[90.0, 60.0], [100.0, 99.0]])
    # The mean of the two best of class 0; class 1 has one chain only: that one.
    assert np.allclose(pooled_per_class(sims, codes, 2, 2), [[85.0, 60.0], [75.0, 99.0]])
    assert np.allclose(ranked_per_class(sims, codes, 2, 2), [[80.0, 60.0], [50.0, 99.0]])
    assert np.allclose(ranked_per_class(sims, codes, 2, 9), [[70.0, 60.0], [40.0, 99.0]])
    # A class absent from the chains scores -inf (probability 0 in the belief).
    assert np.all(np.isneginf(pooled_per_class(sims, codes, 3, 2)[:, 2]))


def test_the_stream_belief_pools_the_most_similar_chains_like_the_batch() -> None:
    one = OnlinePredictor(n_splits=3, belief_chains=1).fit(TRAIN, LABELS)
    two = OnlinePredictor(n_splits=3, belief_chains=2).fit(TRAIN, LABELS)
    assert two.calibration_.belief_chains == 2 and one.calibration_.belief_chains == 1
    query = chain_of([C0, C5, C3, C4], frames=[0, 5, 10, 15])
    for model in (one, two):
        p = model.predict_early(query)
        chains = model.calibration_.belief_chains
        want = belief_from_scores(prefix_scores(model.classifier_, query, chains),
                                  model.temperature_)
        got = np.array([[b.probabilities[c] for c in CLASSES] for b in p.beliefs])
        assert np.allclose(got, want)
        # The reported scores stay the best chain per class either way.
        assert np.allclose([[b.scores[c] for c in CLASSES] for b in p.beliefs],
                           prefix_scores(model.classifier_, query))
    # C0 C5 is the prefix of a3 and b3 only: one chain each. Pooled with the second best
    # of each class, the belief differs from the best-chain belief.
    p1 = one.predict_early(query).beliefs[1].probabilities
    p2 = two.predict_early(query).beliefs[1].probabilities
    assert p1 is not None and p2 is not None
    assert not np.allclose([p1[c] for c in CLASSES], [p2[c] for c in CLASSES])


def test_ranked_floors_are_fitted_lower_and_checked() -> None:
    best = OnlinePredictor(n_splits=3, floor_rank=1).fit(TRAIN, LABELS)
    third = OnlinePredictor(n_splits=3, floor_rank=3).fit(TRAIN, LABELS)
    # A held-out recording is at most as similar to its class' 3rd chain as to its best.
    assert all(third.floors_[c] <= best.floors_[c] for c in CLASSES)
    assert any(third.floors_[c] < best.floors_[c] for c in CLASSES)
    for name in ("belief_chains", "floor_rank"):
        with pytest.raises(ParameterError, match=name.replace("_", " ")):
            OnlinePredictor(**{name: 0}).fit(TRAIN, LABELS)


def test_a_tie_for_the_top_is_no_stable_guess() -> None:
    # Every training chain starts with C0: after the first column all classes tie, and the
    # running guess is only the first class in order, "a" (newuser8: "stable from frame 0").
    # After C0, C1 a and b still tie (a1 and b1 both start so); C2 makes it a alone.
    model = ChainClassifier().fit(TRAIN, LABELS)
    query = chain_of([C0, C1, C2], frames=[0, 5, 10])
    stream = PredictionStream(model)
    for k in range(query.n_columns):
        stream.push(query.matrix[:, k], query.accepted_frames[k])
    p = prediction_from_stream(stream, 0, 15)
    first = p.beliefs[0]
    assert first.label == "a" and len(set(first.scores.values())) == 1  # the tie
    assert p.label == "a" and all(b.label == "a" for b in p.beliefs)
    second = p.beliefs[1].scores
    assert second["a"] == second["b"] > second["c"]
    assert p.stable_from_frame == query.accepted_frames[2]
