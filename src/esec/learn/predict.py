"""Online, frame-based action prediction (thesis §4.10).

As the observed chain grows column by column, it is compared with the training chains:
those whose first k columns equal the observed first k columns stay candidates. The action is
decided once every candidate belongs to one class. When no training chain shares the
observed prefix any more, the similarity of the incomplete chains (observed prefix against
the training chains' first k columns, eq. 5) decides; when the best score is shared by
several classes, prediction goes on with the next column (thesis §4.10, "New Action
Prediction"). The predictor only ever sees columns that have happened: it never looks ahead.

The decision frame F gives the frame-based prediction power P_F = (1 − (F − first)/L)·100
(eq. 7), with L from the frame the hand appears to the frame it leaves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from esec.chain import N_PAIRS, Chain
from esec.compare import ChainStack, column_d_from_cells
from esec.errors import ChainError
from esec.learn.classify import ChainClassifier, scores_from_similarities
from esec.params import Params

__all__ = [
    "Belief",
    "Decision",
    "OnlinePredictor",
    "Prediction",
    "prediction_from_chain",
    "prediction_from_predictor",
    "prediction_power",
]

Method = Literal["prefix", "similarity", "end"]


@dataclass(frozen=True)
class Belief:
    """What the predictor thinks after ``columns`` observed columns."""

    columns: int
    frame: int
    label: str  # the class most similar to the prefix so far (the running best guess)
    scores: dict[str, float]
    candidates: int  # training chains still sharing the whole observed prefix
    decided: bool


@dataclass(frozen=True)
class Decision:
    """The prediction: ``label`` decided at event column ``column`` (1-based), which
    started at ``frame``; ``method`` says which rule decided it."""

    label: str
    column: int
    frame: int
    method: Method


@dataclass(frozen=True)
class Prediction:
    """Offline summary of one recording's prediction (the ``predict --json`` keys)."""

    label: str
    decision_frame: int
    decision_column: int
    method: Method
    columns: int
    prediction_power: float  # P_F, eq. 7
    event_prediction_power: float  # P_E, eq. 6
    stable_from_frame: int  # from here the running best guess stays on the decided label
    beliefs: tuple[Belief, ...]


def prediction_power(frame: int, first: int, last: int) -> float:
    """P_F of eq. 7 in percent, clipped to [0, 100]; ``first``/``last`` are the frames at
    which the hand appears and leaves."""
    length = last - first
    if length <= 0:
        return 0.0
    return float(min(100.0, max(0.0, (1.0 - (frame - first) / length) * 100.0)))


class OnlinePredictor:
    """Streaming predictor: feed columns with :meth:`push`, read :attr:`decision`.

    ``model`` is a fitted :class:`ChainClassifier`; its ``sec`` flag decides whether ESEC
    columns (30 values) or SEC columns (10 touch values) are expected.
    """

    def __init__(self, model: ChainClassifier, params: Params | None = None) -> None:
        model._check_fitted()
        p = params if params is not None else Params()
        self.model = model
        self.margin = float(p.prediction_margin)
        self.min_candidates = int(p.prediction_min_candidates)
        self.stack: ChainStack = model.stack_
        self.rows = int(self.stack.cells.shape[0])
        self.reset()

    def reset(self) -> None:
        self._columns: list[npt.NDArray[np.int8]] = []
        self._frames: list[int] = []
        self._candidates = np.arange(self.stack.size, dtype=np.intp)
        # Running sum over the observed columns of the per-column d sums (eq. 4) against
        # every training chain: the prefix similarity of k columns needs only the newest
        # column's term, so a push costs one column, not the whole prefix.
        self._d_total = np.zeros(self.stack.size, dtype=np.float64)
        self.decision: Decision | None = None
        self.beliefs: list[Belief] = []

    @property
    def n_columns(self) -> int:
        return len(self._columns)

    def _prefix_similarities(self, col: npt.NDArray[np.int8]) -> npt.NDArray[np.float64]:
        """Eq. 5 of the k observed columns against every training chain cut to its first k
        columns (thesis §4.10, "similarity of incomplete chains"), incrementally.

        Both sides then have k columns (a chain shorter than k is padded by repeating its
        last column, which the stack already holds up to its width), so eq. 4 is the sum
        over columns c < k of the d sum of column c, divided by 10 k: the same terms, added
        in the same order, as :func:`esec.compare.similarity_to_many` on the prefixes.
        """
        k = len(self._columns)
        c = min(k - 1, self.stack.width - 1)
        self._d_total += column_d_from_cells(col, self.stack.cells[:, c, :])
        mean_d = self._d_total / (N_PAIRS * k)
        return np.asarray((1.0 - mean_d) * 100.0, dtype=np.float64)

    def push(self, column: Sequence[int] | npt.NDArray[np.integer], frame: int) -> Belief:
        """Observe one new event column (its symbol codes) that started at ``frame``."""
        col = np.asarray(column, dtype=np.int8)
        if col.shape != (self.rows,):
            raise ChainError(f"predictor: expected a column of {self.rows} codes, got {col.shape}")
        if self._columns and np.array_equal(col, self._columns[-1]):
            raise ChainError("predictor: a column must differ from the one before it")
        self._columns.append(col)
        self._frames.append(int(frame))
        k = len(self._columns)
        stack = self.stack
        cand = self._candidates
        if cand.size:
            ok = stack.lengths[cand] >= k
            if k <= stack.width:
                ok &= np.all(stack.cells[:, k - 1, cand] == col[:, None], axis=0)
            else:
                ok[:] = False
            cand = cand[ok]
            self._candidates = cand
        sims = self._prefix_similarities(col)
        codes = self.model.label_codes_
        best, per_class, _ = scores_from_similarities(sims, codes, self.model.classes_)
        label = self.model.classes_[best]
        if self.decision is None:
            if cand.size:
                classes = np.unique(codes[cand])
                if classes.size == 1 and cand.size >= self.min_candidates:
                    self.decision = Decision(
                        self.model.classes_[int(classes[0])], k, int(frame), "prefix"
                    )
            else:
                # The best class must lead every other by more than the margin (thesis: any
                # lead; a tie waits for the next column).
                top = per_class.max()
                winners = np.flatnonzero(per_class >= top - max(self.margin, 1e-9))
                if winners.size == 1:
                    self.decision = Decision(label, k, int(frame), "similarity")
        belief = Belief(
            k,
            int(frame),
            label,
            {c: float(s) for c, s in zip(self.model.classes_, per_class, strict=True)},
            int(cand.size),
            self.decision is not None,
        )
        self.beliefs.append(belief)
        return belief

    def finish(self, frame: int) -> Decision:
        """End of the observation: if still undecided, the best class of the whole chain
        decides at ``frame`` (method "end")."""
        if self.decision is None:
            if not self.beliefs:
                raise ChainError("predictor: no column was observed")
            self.decision = Decision(self.beliefs[-1].label, self.n_columns, int(frame), "end")
        return self.decision


def prediction_from_chain(
    model: ChainClassifier, chain: Chain, first: int, last: int, params: Params | None = None
) -> Prediction:
    """Run the online predictor over a finished chain's columns, one by one, exactly as a
    stream would deliver them (``accepted_frames`` are when each column became known)."""
    if model.sec and not chain.sec:
        from esec.chain import sec_from_chain

        chain = sec_from_chain(chain)
    predictor = OnlinePredictor(model, params)
    for c in range(chain.n_columns):
        predictor.push(chain.matrix[:, c], chain.accepted_frames[c])
    return prediction_from_predictor(predictor, first, last)


def prediction_from_predictor(predictor: OnlinePredictor, first: int, last: int) -> Prediction:
    """The summary of a predictor that has seen all its columns; ``first``/``last`` are the
    frames at which the hand enters and leaves (eq. 7). Finishes the predictor."""
    decision = predictor.finish(last)
    beliefs = tuple(predictor.beliefs)
    # The guess is "stable" from the first column after which it never leaves the decided
    # label; a guess that ends elsewhere is stable only at the end.
    stable = last
    for b in reversed(beliefs):
        if b.label != decision.label:
            break
        stable = b.frame
    n = predictor.n_columns
    return Prediction(
        label=decision.label,
        decision_frame=decision.frame,
        decision_column=decision.column,
        method=decision.method,
        columns=n,
        prediction_power=prediction_power(decision.frame, first, last),
        event_prediction_power=(1.0 - decision.column / n) * 100.0 if n else 0.0,
        stable_from_frame=stable,
        beliefs=beliefs,
    )
