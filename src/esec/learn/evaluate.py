"""Evaluation of recognition and prediction: Monte Carlo cross-validation (thesis §5.3,
§5.4.2; chapter 5: 20 repetitions, 2/3 of each class for training) or fixed train/test sets.

A method (:class:`~esec.learn.recogniser.Recogniser`, built by name from
:data:`esec.learn.registry.METHODS`) is fitted on each split's training samples; every
test sample is classified whole and predicted online. The results are typed; their JSON
form is :func:`esec.learn.evaluation_json.json_from_evaluations`.

Under the calibrated rule every early prediction is also replayed at each threshold of
:data:`~esec.learn.calibrate.CURVE_THRESHOLDS` (:attr:`Evaluation.curve`): how many
recordings are answered right, and how early, if the decision threshold were that one.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
from sklearn.metrics import confusion_matrix

from esec.errors import DatasetError
from esec.fileio import Progress, ProgressCallback
from esec.learn.calibrate import (
    CURVE_THRESHOLDS,
    CurvePoint,
    curve_from_outcomes,
    outcomes_over_thresholds,
)
from esec.learn.predict import Prediction, prediction_power
from esec.learn.recogniser import EarlyAnswer, Recogniser
from esec.learn.registry import METHODS, method_factory
from esec.learn.samples import Sample
from esec.learn.splits import Split
from esec.params import Params

__all__ = [
    "ClassSummary",
    "Evaluation",
    "TestResult",
    "evaluate",
    "evaluate_methods",
    "outcomes_of_prediction",
]

#: One early prediction replayed at one threshold: answered right, decided before the
#: end, and its P_F (percent).
Outcome = tuple[bool, bool, float]


@dataclass(frozen=True)
class TestResult:
    """One test recording in one split. ``decision_frame`` is a frame index,
    ``decision_column`` 1-based; ``prediction_power`` is P_F (eq. 7) in **percent**
    (0-100; a fraction in the CLI's ``--json``); ``belief_threshold`` a fraction (0-1)."""

    sample: str  # the sample's name (its file)
    split: int
    true_label: str
    label: str  # whole-recording classification
    predicted: str  # the early (online) decision ("unknown" included)
    decision_frame: int
    prediction_power: float  # P_F of the early decision, eq. 7
    decision_column: int | None = None  # None for methods without event columns (HMM)
    decided_by: str | None = None  # the part of the rule that decided ("end": never before)
    belief_threshold: float | None = None  # the calibrated rule's fitted threshold
    curve: tuple[Outcome, ...] | None = None  # replayed at each of CURVE_THRESHOLDS
    withdrawn: str | None = None  # the early decision withdrawn at the end ("withdrawn")


@dataclass(frozen=True)
class ClassSummary:
    """The figures of one class (or of all): shares in [0, 1], P_F in percent; ``None``
    where there is nothing to count.

    Units: ``accuracy`` (whole-recording classification right) and
    ``predicted_correctly`` (early decision right) are **fractions** (0-1);
    ``prediction_power_mean``/``_median`` are P_F over the right early decisions in
    **percent** (0-100; fractions in the CLI's ``--json``); ``tests`` is a count."""

    tests: int
    accuracy: float | None
    predicted_correctly: float | None
    prediction_power_mean: float | None  # over the correct early decisions
    prediction_power_median: float | None


def _summary(results: Sequence[TestResult]) -> ClassSummary:
    n = len(results)
    power = [
        r.prediction_power for r in results
        if r.predicted == r.true_label and not math.isnan(r.prediction_power)
    ]
    return ClassSummary(
        n,
        sum(r.label == r.true_label for r in results) / n if n else None,
        sum(r.predicted == r.true_label for r in results) / n if n else None,
        float(np.mean(power)) if power else None,
        float(np.median(power)) if power else None,
    )


@dataclass(frozen=True)
class Evaluation:
    """Results of one method over all splits; ``confusion[true, predicted]`` counts the
    whole-recording classifications pooled over the splits (rows and columns in
    ``classes`` order)."""

    method: str
    classes: tuple[str, ...]
    confusion: npt.NDArray[np.int64]
    results: tuple[TestResult, ...]

    @property
    def n_tests(self) -> int:
        return len(self.results)

    @cached_property
    def overall(self) -> ClassSummary:
        return _summary(self.results)

    @cached_property
    def per_class(self) -> Mapping[str, ClassSummary]:
        return {c: _summary([r for r in self.results if r.true_label == c]) for c in self.classes}

    @cached_property
    def curve(self) -> tuple[CurvePoint, ...]:
        """Predicted correctly and mean P_F at each of :data:`CURVE_THRESHOLDS` (empty
        unless every result was predicted by the calibrated rule)."""
        if not self.results or any(r.curve is None for r in self.results):
            return ()
        return tuple(curve_from_outcomes(
            [r.curve for r in self.results if r.curve is not None], CURVE_THRESHOLDS
        ))

    @cached_property
    def thresholds(self) -> tuple[float, ...]:
        """The calibrated rule's fitted threshold of each split (empty under another
        rule): the operating point of :attr:`curve`."""
        by_split = {r.split: r.belief_threshold for r in self.results}
        return tuple(t for _, t in sorted(by_split.items()) if t is not None)


def outcomes_of_prediction(p: Prediction, true_label: str,
                           thresholds: Sequence[float] = CURVE_THRESHOLDS
                           ) -> tuple[Outcome, ...] | None:
    """``p`` (calibrated) replayed at each threshold: right, decided before the end, P_F.
    None when ``p`` was not made by the calibrated rule."""
    cal = p.calibration
    if cal is None:
        return None
    if not p.beliefs:
        return tuple((False, False, 0.0) for _ in thresholds)
    # Every state the rule judged, the provisional (open) columns included: the replay at
    # the fitted threshold is the prediction itself.
    states = p.states()
    classes = list(p.beliefs[0].scores)
    scores = np.array([[b.scores[c] for c in classes] for b in states])
    probs = np.array([[(b.probabilities or {})[c] for c in classes] for b in states])
    end = (None if p.end_scores is None
           else np.array([p.end_scores[c] for c in classes], dtype=np.float64))
    rows, labels = outcomes_over_thresholds(probs, scores, np.asarray(cal.floors), thresholds,
                                            margin=cal.withdraw_margin, end=end,
                                            decision=cal.decision)
    out = []
    n = len(states)
    for row, lab in zip(rows, labels, strict=True):
        early = bool(row < n)
        answer = "unknown" if lab < 0 else classes[int(lab)]
        power = (prediction_power(states[int(row)].frame, p.first_frame, p.last_frame)
                 if early else 0.0)
        out.append((answer == true_label, early, power))
    return tuple(out)


def _result(name: str, split: int, true_label: str, label: str, early: EarlyAnswer
            ) -> TestResult:
    if isinstance(early, Prediction):
        cal = early.calibration
        return TestResult(
            name, split, true_label, label, early.label, int(early.decision_frame),
            float(early.prediction_power), early.decision_column, early.rule,
            None if cal is None else cal.threshold, outcomes_of_prediction(early, true_label),
            None if early.withdrawn is None else early.withdrawn.label,
        )
    return TestResult(name, split, true_label, label, early.label, int(early.decision_frame),
                      float(early.prediction_power))


def evaluate(
    samples: Sequence[Sample],
    method: Callable[[], Recogniser],
    splits: Sequence[Split],
    progress: ProgressCallback | None = None,
    label: str = "evaluating",
) -> Evaluation:
    """Fit a fresh method on each split's training samples; classify and predict its test
    samples. Progress (one step per test sample) goes to ``progress`` (:mod:`esec.fileio`
    protocol, under ``label``)."""
    if not samples:
        raise DatasetError("evaluate: expected at least one recording, got none")
    classes = tuple(sorted({s.label for s in samples}))
    known = set(classes)
    confusion = np.zeros((len(classes), len(classes)), dtype=np.int64)
    results: list[TestResult] = []
    bar = Progress(sum(len(test) for _, test in splits), label, progress)
    name = ""
    for k, (train, test) in enumerate(splits):
        model = method().fit([samples[i] for i in train])
        name = model.name
        tests = [samples[i] for i in test]
        labels = [str(v) for v in model.predict(tests)] if tests else []
        for s, label in zip(tests, labels, strict=True):
            if label not in known:
                raise DatasetError(f"{s.name}: method returned unknown class {label!r}")
            results.append(_result(s.name, k, s.label, label, model.predict_early(s)))
            bar.advance()
        if tests:
            with warnings.catch_warnings():
                # One class: the 1 x 1 matrix has its right shape (labels are given), and
                # the library's advice to pass labels would reach the user's terminal.
                warnings.filterwarnings("ignore", "A single label was found", UserWarning)
                confusion += confusion_matrix(
                    [s.label for s in tests], labels, labels=list(classes)
                ).astype(np.int64)
    return Evaluation(name, classes, confusion, tuple(results))


def evaluate_methods(
    samples: Sequence[Sample],
    splits: Sequence[Split],
    methods: Sequence[str],
    denoisers: Sequence[str] = ("none",),
    params: Params | None = None,
    progress: ProgressCallback | None = None,
    rule: str = "calibrated",
    target_precision: float = 0.95,
    alignment: str = "dtw",
) -> tuple[Evaluation, ...]:
    """Every named method on the same splits, the denoisable ones once per denoiser; one
    progress label per method ("evaluating esec+greedy"). ``rule`` and
    ``target_precision`` choose the chain methods' prediction rule, ``alignment`` their
    column pairing (dtw, or the thesis' position)."""
    factories = [
        (m if d == "none" else f"{m}+{d}",
         method_factory(m, d, params, rule, target_precision, alignment))
        for m in methods
        for d in (denoisers if m in METHODS and METHODS[m].denoisable else ("none",))
    ]  # built first, so that a wrong name fails before any work
    return tuple(
        evaluate(samples, factory, splits, progress, f"evaluating {name}")
        for name, factory in factories
    )
