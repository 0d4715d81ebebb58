"""What the evaluation needs of a recogniser: a scikit-learn style estimator over
:class:`~esec.learn.samples.Sample` that labels whole recordings (``predict``) and
predicts one recording early (``predict_early``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from esec.learn.samples import Sample

__all__ = ["EarlyAnswer", "EarlyPrediction", "Recogniser", "labels_of"]

Labels = npt.NDArray[np.str_]


class EarlyAnswer(Protocol):
    """The early answer for one recording: its label, the frame it was decided at and
    the frame-based prediction power P_F (thesis eq. 7)."""

    @property
    def label(self) -> str: ...

    @property
    def decision_frame(self) -> int: ...

    @property
    def prediction_power(self) -> float: ...


@dataclass(frozen=True)
class EarlyPrediction:
    """An :class:`EarlyAnswer` of a method without event columns (the HMM baseline)."""

    label: str
    decision_frame: int
    prediction_power: float


class Recogniser(Protocol):
    """An estimator on samples: ``fit(X, y)`` (``y`` defaults to the samples' labels),
    ``predict(X)`` the whole-recording labels, ``predict_early(sample)`` the online one."""

    @property
    def name(self) -> str: ...

    def fit(self, X: Sequence[Sample], y: Sequence[str] | None = None) -> Recogniser: ...

    def predict(self, X: Sequence[Sample]) -> Labels: ...

    def predict_early(self, sample: Sample) -> EarlyAnswer: ...


def labels_of(X: Sequence[Sample], y: Sequence[str] | None) -> list[str]:
    """``y``, or the samples' own labels when ``y`` is None."""
    return [s.label for s in X] if y is None else [str(v) for v in y]
