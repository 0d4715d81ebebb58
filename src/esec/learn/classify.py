"""Action classification by maximal similarity (thesis §4.9).

A new chain gets the label of the training chain it is most similar to (eq. 5). Per-class
scores are the best similarity within each class. Ties of the best score between classes are
broken by the class's mean similarity, then by class name (``docs/spec-notes.md``,
"Classification ties"), so that the answer never depends on training order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted

from esec.chain import Chain
from esec.compare import (
    DEFAULT_ALIGNMENT,
    ChainStack,
    aligned_similarity_to_many,
    check_alignment,
    similarity_to_many,
    stack_from_chains,
)
from esec.errors import DatasetError

__all__ = [
    "ChainClassifier",
    "Classification",
    "checked_labels",
    "scores_from_similarities",
]

Floats = npt.NDArray[np.float64]
Labels = npt.NDArray[np.str_]


@dataclass(frozen=True)
class Classification:
    """The answer for one chain: ``label``, its best ``similarity`` and the best similarity
    per class (``scores``), both in percent (0-100); ``nearest`` indexes the training
    chain that gave ``similarity``."""

    label: str
    similarity: float
    scores: dict[str, float]
    nearest: int  # index of the most similar training chain


def scores_from_similarities(
    sims: Floats, label_codes: npt.NDArray[np.intp], classes: Sequence[str]
) -> tuple[int, Floats, Floats]:
    """Best class, per-class maximum and per-class mean of ``sims`` (one per training chain).

    Ties of the maximum are broken by the mean, then by the class order."""
    n = len(classes)
    best = np.full(n, -np.inf)
    np.maximum.at(best, label_codes, sims)
    total = np.bincount(label_codes, weights=sims, minlength=n)
    count = np.bincount(label_codes, minlength=n)
    mean = total / np.maximum(count, 1)
    # lexsort: last key is primary. Negate for descending; index keeps class order.
    order = np.lexsort((np.arange(n), -mean, -best))
    return int(order[0]), best, mean


def checked_labels(n: int, labels: Sequence[str], what: str = "chain") -> list[str]:
    """``labels`` as a list after checking there is one non-empty string per item."""
    labs = [labels] if isinstance(labels, str) else list(labels)
    if len(labs) != n:
        raise DatasetError(
            f"fit: expected one label per {what}, got {n} {what}s and {len(labs)} labels"
        )
    if n == 0:
        raise DatasetError(f"fit: expected at least one training {what}, got none")
    bad = [lab for lab in labs if not isinstance(lab, str | np.str_) or not lab]
    if bad:
        raise DatasetError(f"fit: expected non-empty string labels, got {bad[0]!r}")
    return [str(lab) for lab in labs]


class ChainClassifier(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """Nearest-chain classifier, a scikit-learn estimator (thesis §4.9).

    ``X`` is a sequence of :class:`~esec.chain.Chain`, ``y`` their labels. ``sec=True``
    compares SECs (the touch rows with their own event columns, §4.7). ``alignment``
    pairs the columns by ``dtw`` (the default, as on the command line: dynamic time
    warping, :func:`esec.compare.aligned_similarity_to_many`) or by ``position`` (the
    thesis' eq. 3-5). Similarities and scores are in percent (0-100).

    Learned: ``classes_`` (sorted labels), ``label_codes_`` (class index of every training
    chain), ``stack_`` (the training chains as one padded array).
    """

    def __init__(self, sec: bool = False, alignment: str = DEFAULT_ALIGNMENT) -> None:
        self.sec = sec
        self.alignment = alignment

    def fit(self, X: Sequence[Chain], y: Sequence[str]) -> ChainClassifier:
        check_alignment(self.alignment)
        chains = list(X)
        labels = checked_labels(len(chains), y)
        bad = [i for i, c in enumerate(chains) if not isinstance(c, Chain)]
        if bad:
            raise DatasetError(
                f"fit: X[{bad[0]}]: expected an esec Chain, got {type(chains[bad[0]]).__name__}"
            )
        classes = sorted(set(labels))
        self.classes_: Labels = np.array(classes, dtype=np.str_)
        index = {c: i for i, c in enumerate(classes)}
        self.label_codes_ = np.array([index[lab] for lab in labels], dtype=np.intp)
        self.stack_: ChainStack = stack_from_chains(chains, sec=bool(self.sec))
        return self

    def similarities(self, chain: Chain) -> Floats:
        """Similarity in percent of ``chain`` to every training chain, in training order."""
        check_is_fitted(self)
        if self.alignment == "dtw":
            return aligned_similarity_to_many(chain, self.stack_)
        return similarity_to_many(chain, self.stack_)

    def classify(self, chain: Chain) -> Classification:
        """Label, best similarity and per-class scores of one chain."""
        sims = self.similarities(chain)
        classes = [str(c) for c in self.classes_]
        best, per_class, _ = scores_from_similarities(sims, self.label_codes_, classes)
        in_class = np.flatnonzero(self.label_codes_ == best)
        nearest = int(in_class[np.argmax(sims[in_class])])
        return Classification(
            classes[best],
            float(per_class[best]),
            {c: float(s) for c, s in zip(classes, per_class, strict=True)},
            nearest,
        )

    def predict(self, X: Sequence[Chain]) -> Labels:
        """The label of every chain of ``X``."""
        check_is_fitted(self)
        return np.array([self.classify(c).label for c in X], dtype=np.str_)
