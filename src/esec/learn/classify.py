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

from esec.chain import Chain
from esec.compare import ChainStack, similarity_to_many, stack_from_chains
from esec.errors import DatasetError

__all__ = ["ChainClassifier", "Classification", "scores_from_similarities"]

Floats = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Classification:
    """The answer for one chain: ``label``, its best ``similarity`` and the best similarity
    per class (``scores``)."""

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


class ChainClassifier:
    """Nearest-chain classifier in the scikit-learn style (thesis §4.9).

    ``sec=True`` compares SECs (the touch rows with their own event columns, §4.7).
    """

    def __init__(self, sec: bool = False) -> None:
        self.sec = sec

    def fit(self, chains: Sequence[Chain], labels: Sequence[str]) -> ChainClassifier:
        if len(chains) != len(labels):
            raise DatasetError(
                f"fit: expected one label per chain, got {len(chains)} chains and "
                f"{len(labels)} labels"
            )
        if not chains:
            raise DatasetError("fit: expected at least one training chain, got none")
        bad = [lab for lab in labels if not isinstance(lab, str) or not lab]
        if bad:
            raise DatasetError(f"fit: expected non-empty string labels, got {bad[0]!r}")
        self.classes_: tuple[str, ...] = tuple(sorted(set(labels)))
        index = {c: i for i, c in enumerate(self.classes_)}
        self.label_codes_ = np.array([index[lab] for lab in labels], dtype=np.intp)
        self.labels_: tuple[str, ...] = tuple(labels)
        self.stack_: ChainStack = stack_from_chains(list(chains), sec=self.sec)
        return self

    def _check_fitted(self) -> None:
        if not hasattr(self, "stack_"):
            raise DatasetError("the classifier is not fitted: call fit(chains, labels) first")

    def similarities(self, chain: Chain) -> Floats:
        """Similarity of ``chain`` to every training chain, in training order."""
        self._check_fitted()
        return similarity_to_many(chain, self.stack_)

    def classify(self, chain: Chain) -> Classification:
        sims = self.similarities(chain)
        best, per_class, _ = scores_from_similarities(sims, self.label_codes_, self.classes_)
        in_class = np.flatnonzero(self.label_codes_ == best)
        nearest = int(in_class[np.argmax(sims[in_class])])
        return Classification(
            self.classes_[best],
            float(per_class[best]),
            {c: float(s) for c, s in zip(self.classes_, per_class, strict=True)},
            nearest,
        )

    def predict(self, chains: Sequence[Chain]) -> list[str]:
        return [self.classify(c).label for c in chains]

    def score(self, chains: Sequence[Chain], labels: Sequence[str]) -> float:
        """Accuracy in [0, 1] on ``chains``."""
        predicted = self.predict(chains)
        if not labels:
            raise DatasetError("score: expected at least one chain, got none")
        return float(np.mean([p == t for p, t in zip(predicted, labels, strict=True)]))
