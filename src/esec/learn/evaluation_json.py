"""The JSON form of evaluations (``esec evaluate --json``): one place, so that the keys
scripts depend on (accuracy, predicted_correctly, prediction_power_mean,
prediction_power_median, per_class, confusion, methods) are written once."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from esec.learn.evaluate import ClassSummary, Evaluation

__all__ = ["json_from_evaluation", "json_from_evaluations"]


def _figures(s: ClassSummary) -> dict[str, Any]:
    return {
        "accuracy": s.accuracy,
        "predicted_correctly": s.predicted_correctly,
        "prediction_power_mean": s.prediction_power_mean,
        "prediction_power_median": s.prediction_power_median,
    }


def json_from_evaluation(ev: Evaluation) -> dict[str, Any]:
    """One method's figures, per class and overall, and its confusion matrix."""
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
    }


def json_from_evaluations(evaluations: Sequence[Evaluation]) -> dict[str, Any]:
    """The first method's figures at the top level and every method under ``methods``."""
    results = {ev.method: json_from_evaluation(ev) for ev in evaluations}
    first = next(iter(results.values()))
    return {**first, "methods": results}
