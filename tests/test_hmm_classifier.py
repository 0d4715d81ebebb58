"""The HMM baseline classifier (thesis App. B): training, fusion, online prediction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from esec.baselines import (
    UNDECIDED,
    HandTrajectory,
    HMMClassifier,
    prediction_frame_from_membership,
    trajectory_from_points,
    window_frames_from_fps,
)
from esec.baselines.hmm import HMMMethod, _fuse
from esec.chain import Chain
from esec.errors import DatasetError, ParameterError
from esec.learn.evaluate import evaluate
from esec.learn.evaluation_json import json_from_evaluation
from esec.learn.registry import METHODS, method_factory
from esec.learn.samples import Sample
from esec.learn.splits import monte_carlo_splits
from esec.params import Params

FPS = 30.0


def _waypoints(kind: str) -> np.ndarray:
    """Local (forward, left, up) way-points: enter from 1 m away, act, leave."""
    enter = [(-1.0, 0.0, 0.3), (0.0, 0.0, 0.05)]
    if kind == "push":
        act = [(0.3, 0.0, 0.05)]
    elif kind == "circle":
        a = np.linspace(0.0, 4 * np.pi, 40)
        act = [(0.08 * np.sin(x), 0.08 * (1 - np.cos(x)), 0.05) for x in a]
    elif kind == "lift":
        act = [(0.0, 0.0, 0.3), (0.3, 0.2, 0.3), (0.3, 0.2, 0.1)]
    else:
        raise AssertionError(kind)
    last = act[-1]
    return np.array([*enter, *act, (last[0] - 1.0, last[1], 0.4)], dtype=np.float64)


def sample(kind: str, rng: np.random.Generator, noise: float = 0.003) -> HandTrajectory:
    """A noisy execution at a random place, heading, size and speed profile."""
    wp = _waypoints(kind) * rng.uniform(0.85, 1.15)
    th = rng.uniform(0, 2 * np.pi)
    rot = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    wp = wp @ rot.T + np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), 0.8])
    seg = np.linalg.norm(np.diff(wp, axis=0), axis=1)
    duration = rng.uniform(4, 10)
    knots = np.concatenate(([0.0], np.cumsum(seg * rng.uniform(0.7, 1.3, len(seg)))))
    knots *= duration / knots[-1]
    t = np.arange(0.0, duration, 1 / FPS)
    pts = np.stack([np.interp(t, knots, wp[:, d]) for d in range(3)], axis=1)
    pts += rng.normal(0.0, noise, pts.shape)
    pts[1:-1][rng.random(len(pts) - 2) < 0.03] = np.nan  # the tracker loses the hand
    return trajectory_from_points(pts, FPS, f"{kind}-{rng.integers(1_000_000)}.json")


def dataset(
    kinds: tuple[str, ...], per_class: int, seed: int
) -> tuple[list[HandTrajectory], list[str]]:
    rng = np.random.default_rng(seed)
    xs = [sample(k, rng) for k in kinds for _ in range(per_class)]
    return xs, [k for k in kinds for _ in range(per_class)]


@pytest.fixture(scope="module")
def fitted() -> tuple[HMMClassifier, list[HandTrajectory], list[str]]:
    x, y = dataset(("circle", "push"), 12, seed=1)
    xt, yt = dataset(("circle", "push"), 8, seed=2)
    return HMMClassifier(n_states=5, random_state=0).fit(x, y), xt, yt


def test_separates_circles_from_straight_pushes(
    fitted: tuple[HMMClassifier, list[HandTrajectory], list[str]],
) -> None:
    clf, xt, yt = fitted
    assert clf.classes_.tolist() == ["circle", "push"]
    assert len(clf.models_) == 2 and all(len(m) == 3 for m in clf.models_)
    accuracy = np.mean(clf.predict(xt) == np.array(yt))
    assert accuracy >= 0.9


def test_log_likelihoods_have_one_row_per_feature_and_class(
    fitted: tuple[HMMClassifier, list[HandTrajectory], list[str]],
) -> None:
    clf, xt, _ = fitted
    ll = clf.log_likelihoods(xt[:3])
    assert ll.shape == (3, 3, 2)
    assert np.all(np.isfinite(ll)) and np.all(ll < 0)
    scores = clf.score_samples(xt[:3])
    assert scores.shape == (3, 2) and np.all(scores <= 0)
    # The forward pass here agrees with hmmlearn's own scoring of the same model.
    from esec.baselines.trajectory import path_from_trajectory

    obs = clf.quantiser_.observations(path_from_trajectory(xt[0], clf.params_))
    for c in range(2):
        for f in range(3):
            expected = clf.models_[c][f].score(obs[f][:, None])
            assert ll[0, f, c] == pytest.approx(expected, rel=1e-9)


def test_training_is_deterministic_for_a_seed() -> None:
    x, y = dataset(("circle", "push"), 5, seed=7)
    a = HMMClassifier(n_states=4, random_state=3).fit(x, y)
    b = HMMClassifier(n_states=4, random_state=3).fit(x, y)
    np.testing.assert_array_equal(a.log_likelihoods(x), b.log_likelihoods(x))


def test_membership_array_is_causal_and_ends_with_the_whole_recognition(
    fitted: tuple[HMMClassifier, list[HandTrajectory], list[str]],
) -> None:
    clf, xt, _ = fitted
    traj = xt[0]
    delta = window_frames_from_fps(traj.fps, clf.params_)
    m = clf.membership(traj)
    assert len(m) == traj.n_frames // delta + 1
    assert m[-1] == clf.predict([traj])[0]
    # Changing the future (frames from k on) does not change memberships of windows that
    # end at or before k.
    k = 4 * delta
    changed = traj.points.copy()
    changed[k:] = (
        changed[k:]
        + np.array([0.3, -0.2, 0.1])
        + np.sin(np.arange(len(changed) - k))[:, None] * 0.05
    )
    m2 = clf.membership(trajectory_from_points(changed, traj.fps, traj.source))
    np.testing.assert_array_equal(m[: k // delta], m2[: k // delta])
    assert not np.array_equal(m2, np.full(len(m2), UNDECIDED))


def test_each_membership_entry_is_the_recognition_of_its_prefix(
    fitted: tuple[HMMClassifier, list[HandTrajectory], list[str]],
) -> None:
    clf, xt, _ = fitted
    traj = xt[9]
    delta = window_frames_from_fps(traj.fps, clf.params_)
    m = clf.membership(traj)
    for w, entry in enumerate(m, start=1):
        end = min(w * delta, traj.n_frames)
        prefix = trajectory_from_points(traj.points[: traj.first + end], traj.fps)
        if entry == UNDECIDED:
            continue
        assert entry == clf.predict([prefix])[0]


def test_prediction_happens_before_the_end_on_easy_classes(
    fitted: tuple[HMMClassifier, list[HandTrajectory], list[str]],
) -> None:
    clf, xt, yt = fitted
    frames = [
        prediction_frame_from_membership(
            clf.membership(t), lab, window_frames_from_fps(FPS, clf.params_)
        )
        for t, lab in zip(xt, yt, strict=True)
    ]
    predicted = [(f, t.n_frames) for f, t in zip(frames, xt, strict=True) if f is not None]
    assert len(predicted) >= 0.8 * len(xt)
    assert all(0 <= f <= n for f, n in predicted)


def test_majority_vote_and_tie_break() -> None:
    # Two features vote class 1, one votes class 0 strongly: majority wins.
    ll = np.array([[-1.0, -50.0, -60.0], [-20.0, -10.0, -30.0], [-20.0, -10.0, -30.0]])
    assert _fuse(ll) == 1
    # All three differ: sum of per-feature log-posteriors decides (feature 0 is the most
    # confident, so its class 0 wins).
    ll = np.array([[-1.0, -40.0, -40.0], [-10.0, -9.0, -10.5], [-10.0, -10.5, -9.0]])
    assert _fuse(ll) == 0


def test_a_hand_that_never_moves_gets_the_most_frequent_class_and_no_membership() -> None:
    x, y = dataset(("circle", "push"), 4, seed=5)
    x, y = [*x, x[0]], [*y, "circle"]
    clf = HMMClassifier(n_states=3).fit(x, y)
    still = trajectory_from_points(np.full((40, 3), 0.5), FPS, "still.json")
    assert clf.predict([still])[0] == "circle"
    assert set(clf.membership(still).tolist()) == {UNDECIDED}


def test_bad_training_input_says_what_was_expected() -> None:
    x, y = dataset(("circle", "push"), 3, seed=4)
    with pytest.raises(DatasetError, match="one label per trajectory"):
        HMMClassifier().fit(x, y[:-1])
    with pytest.raises(DatasetError, match="at least 2 classes"):
        HMMClassifier().fit(x, ["circle"] * len(x))
    with pytest.raises(DatasetError, match=r"trajectories\[1\]"):
        HMMClassifier().fit([x[0], np.zeros((5, 3))], ["a", "b"])  # type: ignore[list-item]
    with pytest.raises(DatasetError, match="non-empty string"):
        HMMClassifier().fit(x, [*y[:-1], ""])
    still = trajectory_from_points(np.zeros((20, 3)), FPS, "still.json")
    with pytest.raises(DatasetError, match="'idle'"):
        HMMClassifier().fit([*x, still], [*y, "idle"])
    with pytest.raises(NotFittedError):
        HMMClassifier().predict(x)
    clf = HMMClassifier(n_states=3).fit(x, y)
    hidden = trajectory_from_points(np.full((5, 3), np.nan), FPS, "gone.json")
    with pytest.raises(DatasetError, match=r"gone\.json"):
        clf.membership(hidden)


@pytest.mark.parametrize(
    "kwargs",
    [{"n_states": 0}, {"n_states": 2.5}, {"n_iter": 0}, {"random_state": "x"}, {"params": {}}],
)
def test_bad_options_are_parameter_errors_at_fit(kwargs: dict[str, object]) -> None:
    clf = HMMClassifier(**kwargs)  # type: ignore[arg-type]
    # sklearn's contract: __init__ only stores, so clone and set_params keep working.
    assert clone(clf).get_params() == clf.get_params()
    x, y = dataset(("circle", "push"), 2, seed=4)
    with pytest.raises(ParameterError):
        clf.fit(x, y)


def test_three_classes_are_told_apart_on_held_out_trajectories() -> None:
    # Speed is measured in benchmarks/, not here (the machine is shared).
    x, y = dataset(("circle", "push", "lift"), 20, seed=11)
    xt, yt = dataset(("circle", "push", "lift"), 10, seed=12)
    clf = HMMClassifier(random_state=0).fit(x, y)
    assert clf.score(xt, yt) >= 0.9
    assert Params().hmm_prediction_window == pytest.approx(1 / 3)


def _samples(kinds: tuple[str, ...], per_class: int, seed: int) -> list[Sample]:
    """Evaluation samples whose hand track has 15 unseen frames either side and whose
    action span (first, last) is the hand's visible span."""
    xs, ys = dataset(kinds, per_class, seed)
    out = []
    for i, (t, y) in enumerate(zip(xs, ys, strict=True)):
        pad = np.full((15, 3), np.nan)
        track = np.vstack([pad, t.points, pad])
        out.append(
            Sample(
                f"s{i}.json",
                y,
                Chain(np.zeros((30, 1), dtype=np.int8)),
                15,
                15 + len(t.points) - 1,
                len(track),
                FPS,
                hand_track=track,
            )
        )
    return out


def test_hmm_is_an_evaluation_method_registered_as_hmm() -> None:
    assert isinstance(METHODS["hmm"].build("none", None, "thesis", 0.95), HMMMethod)
    samples = _samples(("circle", "push"), 6, seed=21)
    splits = monte_carlo_splits([s.label for s in samples], repetitions=2, seed=0)
    result = json_from_evaluation(evaluate(samples, method_factory("hmm"), splits))
    assert result["method"] == "hmm"
    assert result["accuracy"] >= 0.8
    assert 0.0 <= result["prediction_power_mean"] <= 100.0


def test_hmm_method_decision_frame_is_the_start_of_the_stable_window() -> None:
    samples = _samples(("circle", "push"), 5, seed=22)
    method = HMMMethod(HMMClassifier(n_states=4)).fit(samples)
    s = samples[0]
    p = method.predict_early(s)
    traj = trajectory_from_points(s.hand_track, FPS)  # type: ignore[arg-type]
    membership = method.classifier_.membership(traj)
    delta = window_frames_from_fps(FPS, Params())
    theta = prediction_frame_from_membership(membership, p.label, delta)
    assert theta is not None and p.label == membership[-1] == method.predict([s])[0]
    assert p.decision_frame == 15 + theta
    span = s.last - s.first
    assert p.prediction_power == pytest.approx((1 - theta / span) * 100)
    with pytest.raises(DatasetError, match=r"s0\.json: no hand track"):
        method.predict_early(replace(s, hand_track=None))


def test_dtw_alignment_gives_executions_of_different_speed_the_same_states() -> None:
    from esec.baselines.hmm import _states_from_alignment

    rng = np.random.default_rng(0)
    base = np.cumsum(rng.normal(0.0, 0.02, size=(40, 3)), axis=0)
    slow = np.repeat(base, 2, axis=0)  # the same motion, every point held twice
    other = base + rng.normal(0.0, 0.001, base.shape)
    states = _states_from_alignment([base, slow, other], 5, seed=0)
    for s in states:
        assert s[0] == 0 and s[-1] == 4 and np.all(np.diff(s) >= 0)
    np.testing.assert_array_equal(states[1], np.repeat(states[0], 2))
    np.testing.assert_array_equal(states[2], states[0])
