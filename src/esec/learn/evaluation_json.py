"""The JSON form of evaluations (``esec evaluate --json``): one place, so that the keys
scripts depend on (accuracy, predicted_correctly, prediction_power_mean,
prediction_power_median, per_class, confusion, methods) are written once.

Besides them: ``recordings``, one entry per test recording and split (its true, whole-chain
and early labels, the decision frame and column, how it was decided, P_F), and under the
calibrated rule the earliness/accuracy ``curve`` over belief thresholds and the
``operating_point`` (the thresholds fitted per split). Shares are fractions; P_F and
similarities are percent here, as everywhere in the library, and become fractions in the
CLI's JSON (``esec.cli._common.as_fractions``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from esec.learn.calibrate import NOT_YET, UNKNOWN
from esec.learn.evaluate import ClassSummary, Evaluation, TestResult

__all__ = ["json_from_evaluation", "json_from_evaluations"]


def _figures(s: ClassSummary) -> dict[str, Any]:
    return {
        "accuracy": s.accuracy,
        "predicted_correctly": s.predicted_correctly,
        "prediction_power_mean": s.prediction_power_mean,
        "prediction_power_median": s.prediction_power_median,
    }


def _answer_before_end(r: TestResult) -> str:
    if r.withdrawn is not None:  # the early decision, withdrawn only at the end
        return r.withdrawn
    if r.predicted == UNKNOWN:
        return UNKNOWN
    return NOT_YET if r.decided_by == "end" else r.predicted


def _recording(r: TestResult) -> dict[str, Any]:
    return {
        "recording": r.sample,
        "split": r.split,
        "true_label": r.true_label,
        "label": r.label,
        "predicted": r.predicted,
        "answer_before_end": _answer_before_end(r),
        "decided_by": r.decided_by,
        "decision_frame": r.decision_frame,
        "decision_column": r.decision_column,
        "prediction_power": r.prediction_power,
    }


def _curve(ev: Evaluation) -> dict[str, Any]:
    if not ev.curve:
        return {}
    taus = list(ev.thresholds)
    return {
        "curve": [
            {"belief_threshold": p.threshold, "predicted_correctly": p.predicted_correctly,
             "prediction_power_mean": p.prediction_power_mean,
             "decided_early": p.decided_early}
            for p in ev.curve
        ],
        "operating_point": {
            "belief_threshold": float(np.mean(taus)) if taus else None,
            "belief_thresholds": taus,
            "predicted_correctly": ev.overall.predicted_correctly,
            "prediction_power_mean": ev.overall.prediction_power_mean,
        },
    }


def json_from_evaluation(ev: Evaluation) -> dict[str, Any]:
    """One method's figures, per class and overall, its confusion matrix, the
    per-recording results and (calibrated rule) the earliness/accuracy curve."""
    return {
        "method": ev.method,
        "tests": ev.n_tests,
        **_figures(ev.overall),
        "per_class": {
            c: {"tests": s.tests, **_figures(s)} for c, s in ev.per_class.items()
        },
        "confusion": {
            "labels": list(ev.classes),
            "matrix": ev.confusion.astype(int).tolist(),
        },
        **_curve(ev),
        "recordings": [_recording(r) for r in ev.results],
    }


def json_from_evaluations(evaluations: Sequence[Evaluation]) -> dict[str, Any]:
    """The first method's figures at the top level and every method under ``methods``."""
    results = {ev.method: json_from_evaluation(ev) for ev in evaluations}
    first = next(iter(results.values()))
    return {**first, "methods": results}
