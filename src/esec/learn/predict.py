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

:class:`OnlinePredictor` is the estimator (fit on chains and labels); each observed action
is followed by a :class:`PredictionStream` from :meth:`OnlinePredictor.stream`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted

from esec.chain import N_PAIRS, Chain, sec_from_chain
from esec.compare import column_d_from_cells, compared_matrix
from esec.errors import ChainError
from esec.learn.classify import ChainClassifier, Labels, scores_from_similarities
from esec.params import Params

__all__ = [
    "Belief",
    "DecidedBy",
    "Decision",
    "OnlinePredictor",
    "Prediction",
    "PredictionStream",
    "prediction_from_chain",
    "prediction_from_stream",
    "prediction_power",
]

#: Which part of the thesis rule decided: a prefix shared by one class only, the
#: similarity of the incomplete chains, or the end of the observation.
DecidedBy = Literal["prefix", "similarity", "end"]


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
    started at ``frame``; ``rule`` says which part of the rule decided it."""

    label: str
    column: int
    frame: int
    rule: DecidedBy


@dataclass(frozen=True)
class Prediction:
    """Offline summary of one recording's early prediction."""

    label: str
    decision_frame: int
    decision_column: int
    rule: DecidedBy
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


class OnlinePredictor(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """Early action prediction by the thesis' rule (§4.10), a scikit-learn estimator.

    ``fit(X, y)`` takes chains and labels; ``predict(X)`` gives the label each chain's
    online decision settles on; :meth:`predict_early` the whole :class:`Prediction` of one
    chain; :meth:`stream` a fresh :class:`PredictionStream` to feed columns live.
    ``sec`` compares SEC columns (10 touch values) instead of ESEC columns (30);
    ``params`` carries the rule's thresholds (``prediction_margin``,
    ``prediction_min_candidates``).

    Learned: ``classifier_`` (the fitted :class:`ChainClassifier`), ``classes_``.
    """

    def __init__(self, sec: bool = False, params: Params | None = None) -> None:
        self.sec = sec
        self.params = params

    def fit(self, X: Sequence[Chain], y: Sequence[str]) -> OnlinePredictor:
        self.classifier_ = ChainClassifier(sec=self.sec).fit(X, y)
        self.classes_: Labels = self.classifier_.classes_
        return self

    def stream(self) -> PredictionStream:
        """A new, empty stream of columns for one observed action."""
        check_is_fitted(self)
        return PredictionStream(self.classifier_, self.params)

    def predict_early(
        self, chain: Chain, first: int | None = None, last: int | None = None
    ) -> Prediction:
        """Run the rule over a finished chain's columns, one by one, exactly as a stream
        would deliver them (``accepted_frames`` are when each column became known).
        ``first``/``last`` are the frames the hand enters and leaves (eq. 7; default:
        the chain's first and last column)."""
        check_is_fitted(self)
        if first is None:
            first = chain.frames[0] if chain.n_columns else 0
        if last is None:
            last = chain.accepted_frames[-1] if chain.n_columns else 0
        return prediction_from_chain(self.classifier_, chain, first, last, self.params)

    def predict(self, X: Sequence[Chain]) -> Labels:
        """The label the online decision settles on, for every chain of ``X``."""
        return np.array([self.predict_early(c).label for c in X], dtype=np.str_)


class PredictionStream:
    """One observed action: feed its columns with :meth:`push`, read :attr:`decision`.

    ``model`` is a fitted :class:`ChainClassifier`; its ``sec`` flag decides whether ESEC
    columns (30 values) or SEC columns (10 touch values) are expected.
    """

    def __init__(self, model: ChainClassifier, params: Params | None = None) -> None:
        check_is_fitted(model)
        p = params if params is not None else Params()
        self.model = model
        self.classes = [str(c) for c in model.classes_]
        self.margin = float(p.prediction_margin)
        self.min_candidates = int(p.prediction_min_candidates)
        self.stack = model.stack_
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
        best, per_class, _ = scores_from_similarities(sims, codes, self.classes)
        label = self.classes[best]
        if self.decision is None:
            if cand.size:
                classes = np.unique(codes[cand])
                if classes.size == 1 and cand.size >= self.min_candidates:
                    self.decision = Decision(self.classes[int(classes[0])], k, int(frame), "prefix")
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
            {c: float(s) for c, s in zip(self.classes, per_class, strict=True)},
            int(cand.size),
            self.decision is not None,
        )
        self.beliefs.append(belief)
        return belief

    def finish(self, frame: int) -> Decision:
        """End of the observation: if still undecided, the best class of the whole chain
        decides at ``frame`` (rule "end")."""
        if self.decision is None:
            if not self.beliefs:
                raise ChainError("predictor: no column was observed")
            self.decision = Decision(self.beliefs[-1].label, self.n_columns, int(frame), "end")
        return self.decision


def prediction_from_chain(
    model: ChainClassifier, chain: Chain, first: int, last: int, params: Params | None = None
) -> Prediction:
    """The thesis' rule run over a finished chain's columns, one by one, as a stream would
    deliver them, against a fitted classifier (SEC columns when ``model.sec``)."""
    if model.sec and not chain.sec:
        chain = sec_from_chain(chain)
    stream = PredictionStream(model, params)
    # A sec+dsr chain (no measured static rows) is compared on its touch and dynamic rows.
    cells = compared_matrix(chain, model.sec) if chain.n_columns else chain.matrix
    for c in range(chain.n_columns):
        stream.push(cells[:, c], chain.accepted_frames[c])
    return prediction_from_stream(stream, first, last)


def prediction_from_stream(stream: PredictionStream, first: int, last: int) -> Prediction:
    """The summary of a stream that has seen all its columns; ``first``/``last`` are the
    frames at which the hand enters and leaves (eq. 7). Finishes the stream."""
    decision = stream.finish(last)
    beliefs = tuple(stream.beliefs)
    # The guess is "stable" from the first column after which it never leaves the decided
    # label; a guess that ends elsewhere is stable only at the end.
    stable = last
    for b in reversed(beliefs):
        if b.label != decision.label:
            break
        stable = b.frame
    n = stream.n_columns
    return Prediction(
        label=decision.label,
        decision_frame=decision.frame,
        decision_column=decision.column,
        rule=decision.rule,
        columns=n,
        prediction_power=prediction_power(decision.frame, first, last),
        event_prediction_power=(1.0 - decision.column / n) * 100.0 if n else 0.0,
        stable_from_frame=stable,
        beliefs=beliefs,
    )
