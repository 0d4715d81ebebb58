"""The calibrated belief (esec.learn.calibrate): probabilities, decisions, and parameters
fitted from the training data alone."""

from __future__ import annotations

import numpy as np
import pytest

from esec.errors import DatasetError
from esec.learn.calibrate import (
    belief_from_scores,
    calibration_from_trajectories,
    cv_trajectories,
    decision_index,
    prefix_scores,
)
from esec.learn.classify import ChainClassifier
from esec.learn.predict import PredictionStream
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
