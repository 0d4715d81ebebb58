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

That is the thesis' rule (``rule="thesis"``). The default, ``rule="calibrated"``
(:mod:`esec.learn.calibrate`), turns the prefix similarities into a class belief after every
column and decides once the top class' belief against its closest rival's reaches a
threshold fitted by cross-validation on the training data to reach ``target_precision``;
until then the answer is "not yet", and when no trained class is similar enough it is
"unknown" (at the end of the observation, judged on the whole chain, an early decision is
withdrawn when the whole chain's most similar class is another one below its similarity
floor, or the decided class ends far below its own; the answer is then the end's: the
class most similar to the whole chain, or "unknown").

:class:`OnlinePredictor` is the estimator (fit on chains and labels); each observed action
is followed by a :class:`PredictionStream` from :meth:`OnlinePredictor.stream`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted

from esec.chain import N_PAIRS, Chain, Opening, sec_from_chain
from esec.compare import (
    PrefixAligner,
    cells_similarity_to_many,
    check_alignment,
    column_d_from_cells,
    compared_matrix,
)
from esec.errors import ChainError, ParameterError
from esec.learn.calibrate import (
    DECISIONS,
    FLOORS,
    NOT_YET,
    UNKNOWN,
    Calibration,
    answer_at_end,
    answer_of_row,
    belief_from_scores,
    calibration_from_trajectories,
    compared_column,
    cv_trajectories,
    known_rows,
    left_out_scores,
    pooled_per_class,
    withdrawn_at_end,
)
from esec.learn.classify import (
    ChainClassifier,
    Labels,
    checked_labels,
    scores_from_similarities,
)
from esec.params import Params, default_params
from esec.units import as_fractions, tidy_floats

__all__ = [
    "NOT_YET",
    "RULES",
    "UNKNOWN",
    "Belief",
    "DecidedBy",
    "Decision",
    "DecisionCallback",
    "OnlinePredictor",
    "Prediction",
    "PredictionStream",
    "check_rule",
    "prediction_from_chain",
    "prediction_from_stream",
    "prediction_power",
]

#: Which part of the rule decided: the thesis' rule's prefix shared by one class only or
#: similarity of the incomplete chains; the calibrated rule's belief reaching the threshold
#: ("belief"); the end of the observation ("end", either rule), or under the calibrated
#: rule the end with the best class below its similarity floor ("floor": "unknown"), or
#: an early decision withdrawn at the end ("withdrawn": "unknown",
#: :func:`esec.learn.calibrate.withdrawn_at_end`).
DecidedBy = Literal["prefix", "similarity", "belief", "floor", "end", "withdrawn"]

#: The prediction rules: the calibrated belief (default) and the thesis' rule (§4.10).
RULES: tuple[str, ...] = ("calibrated", "thesis")


@dataclass(frozen=True)
class Belief:
    """What the predictor thinks after ``columns`` observed columns: the running best
    guess, the prefix similarity per class (percent) and, under the calibrated rule, the
    probability per class; ``answer`` is the decided label ("unknown" included) or
    "not yet".

    Units: ``columns`` counts the event columns seen (1 after the first); ``frame`` is the
    last column's accepted frame (a frame index of the recording); ``scores`` per class
    the best prefix similarity in **percent** (0-100, the thesis' scale, as
    :func:`esec.similarity`); ``probabilities`` per class a **fraction** (0-1, summing to
    1); ``candidates`` a count of training chains. The CLI's ``--json`` gives scores as
    fractions (``docs/json-output.md``).
    """

    columns: int
    frame: int
    label: str  # the class most similar to the prefix so far (the running best guess)
    scores: dict[str, float]
    candidates: int  # training chains still sharing the whole observed prefix
    decided: bool
    probabilities: dict[str, float] | None = None  # None under the thesis' rule
    answer: str = NOT_YET
    #: Judged on a provisional column (an event still settling, ``docs/spec-notes.md``,
    #: "The open column"): ``columns`` counts it, ``frame`` is the frame it opened.
    provisional: bool = False


@dataclass(frozen=True)
class Decision:
    """The prediction: ``label`` decided at event column ``column`` (1-based), accepted
    (known to a stream) at ``frame`` (a frame index); ``rule`` says which part of the rule
    decided it: ``belief`` (the calibrated belief reached its threshold), ``prefix`` or
    ``similarity`` (the thesis' rule, §4.10: one class left among the chains sharing the
    prefix, or one class leading in prefix similarity), ``end`` (not before the end of the
    observation), ``floor`` ("unknown" at the end: no trained class similar enough) or
    ``withdrawn`` (at the end: an early decision withdrawn, because the whole chain's most
    similar class is another one below its similarity floor or the decided class ends
    more than the margin below its own; the label is the end's answer, the class most
    similar to the whole chain or "unknown")."""

    label: str
    column: int
    frame: int
    rule: DecidedBy


#: Called with the decision when a stream decides (a robot acts on it), and once more,
#: with the ``withdrawn`` decision, if the end of the observation withdraws it.
DecisionCallback = Callable[[Decision], object]


@dataclass(frozen=True)
class Prediction:
    """Offline summary of one recording's early prediction (``label`` "unknown" when no
    trained class was similar enough; ``rule`` "end" when the belief never reached the
    threshold: the answer was "not yet" to the end; ``rule`` "withdrawn" when an early
    decision, kept in ``withdrawn``, was withdrawn at the end: the answer is the end's, the
    class most similar to the whole chain or "unknown").

    Fields and units:

    - ``decision_frame``: the frame index at which the decision was known (the deciding
      column's accepted frame; ``last_frame`` for rule ``end`` or ``floor``);
      ``decision_column``: that event column, 1-based; ``columns``: the chain's columns.
    - ``prediction_power``: P_F of thesis eq. 7 in **percent** (0-100):
      ``(1 - (decision_frame - first_frame) / (last_frame - first_frame)) * 100``, clipped;
      ``event_prediction_power``: P_E of eq. 6 in **percent**, ``(1 - decision_column /
      columns) * 100``. The CLI's ``--json`` gives both as fractions.
    - ``stable_from_frame``: the frame from which the running best guess
      (:attr:`Belief.label`) stays on the decided ``label`` until the end: the ``frame``
      of the first belief of that final run (:meth:`states`: the provisional ones
      included), a belief whose top score is tied with another class' not counting as a
      guess. It can come before ``decision_frame`` (the
      guess was right before the rule was sure of it); it is ``last_frame`` when the last
      guess is another class (for example when the answer is "unknown").
    - ``beliefs``: the :class:`Belief` after every column; ``first_frame``/``last_frame``:
      the frames at which the hand enters and leaves (eq. 7); ``calibration``: the
      calibrated rule's fitted parameters (None under the thesis' rule).
    - ``withdrawn``: the early decision that the end of the observation withdrew (the
      one a stream's ``on_decision`` reported first); None when none was.
    - ``end_scores``: under the calibrated rule, per class the similarity of the whole
      chain (percent, both ends aligned) that the end of the observation is judged by;
      None under the thesis' rule.
    - ``openings``: the beliefs on provisional columns (the open column), which the
      calibrated rule judges too; :meth:`states` gives all beliefs in the rule's order.
    """

    label: str
    decision_frame: int
    decision_column: int
    rule: DecidedBy
    columns: int
    prediction_power: float  # P_F, eq. 7
    event_prediction_power: float  # P_E, eq. 6
    stable_from_frame: int  # from here the running best guess stays on the decided label
    # (the frame of the first belief of the final run of that label; last_frame if none)
    beliefs: tuple[Belief, ...]
    first_frame: int = 0  # the frames at which the hand enters and leaves (eq. 7)
    last_frame: int = 0
    calibration: Calibration | None = None  # the calibrated rule's fitted parameters
    withdrawn: Decision | None = None  # the early decision withdrawn at the end, if any
    end_scores: dict[str, float] | None = None  # whole-chain similarity per class
    #: The beliefs on provisional columns (:attr:`Belief.provisional`), in stream order:
    #: an opening with ``columns`` k came after the (k-1)-th column's belief.
    openings: tuple[Belief, ...] = ()

    def states(self) -> tuple[Belief, ...]:
        """Every belief in the order the rule judged them: each column's, with the
        provisional ones (:attr:`openings`) before the column they precede."""
        out: list[Belief] = []
        pending = list(self.openings)
        for b in self.beliefs:
            while pending and pending[0].columns <= b.columns:
                out.append(pending.pop(0))
            out.append(b)
        return (*out, *pending)

    def to_dict(self, fractions: bool = False) -> dict[str, Any]:
        """The keys of ``esec predict --json`` (``docs/json-output.md``) but ``file`` and
        ``target_precision`` (the command's, not the prediction's): the decision, P_F and
        P_E, how it was decided, the fitted threshold and the belief ``trajectory`` after
        every column. Similarities and P_F/P_E in percent as everywhere in the library;
        ``fractions=True`` gives the command's numbers (fractions, :mod:`esec.units`)."""
        cal = self.calibration
        doc: dict[str, Any] = {
            "label": self.label,
            "decision_frame": self.decision_frame,
            "decision_column": self.decision_column,
            "prediction_power": round(self.prediction_power, 4),
            "event_prediction_power": round(self.event_prediction_power, 4),
            "stable_from_frame": self.stable_from_frame,
            "rule": self.rule,
            "withdrawn": None if self.withdrawn is None else self.withdrawn.label,
            "prediction_rule": "thesis" if cal is None else "calibrated",
            "belief_threshold": None if cal is None else cal.threshold,
            "first_frame": self.first_frame,
            "last_frame": self.last_frame,
            "floors": (None if cal is None else {
                c: round(f, 4) for c, f in zip(self.beliefs[0].scores if self.beliefs
                                                else (), cal.floors, strict=False)}),
            "end_scores": (None if self.end_scores is None
                           else {k: round(v, 4) for k, v in self.end_scores.items()}),
            "trajectory": [_belief_dict(b) for b in self.beliefs],
            "openings": [_belief_dict(b) for b in self.openings],
        }
        return tidy_floats(as_fractions(doc)) if fractions else doc

    def __repr__(self) -> str:
        # A summary: the default repr prints every belief (kilobytes per prediction).
        return (f"Prediction(label={self.label!r}, rule={self.rule!r}, decision_frame="
                f"{self.decision_frame}, decision_column={self.decision_column}, "
                f"prediction_power={self.prediction_power:.1f}, columns={self.columns}, "
                f"{len(self.beliefs)} beliefs)")


def _belief_dict(b: Belief) -> dict[str, Any]:
    return {
        "frame": b.frame,
        "column": b.columns,
        "answer": b.answer,
        "label": b.label,
        "probabilities": (None if b.probabilities is None
                          else {k: round(v, 6) for k, v in b.probabilities.items()}),
        "scores": {k: round(v, 4) for k, v in b.scores.items()},
    }


def prediction_power(frame: int, first: int, last: int) -> float:
    """P_F of eq. 7 in percent, clipped to [0, 100]; ``first``/``last`` are the frames at
    which the hand appears and leaves."""
    length = last - first
    if length <= 0:
        return 0.0
    return float(min(100.0, max(0.0, (1.0 - (frame - first) / length) * 100.0)))


class OnlinePredictor(ClassifierMixin, BaseEstimator):  # type: ignore[misc]
    """Early action prediction (thesis §4.10), a scikit-learn estimator.

    ``fit(X, y)`` takes chains and labels; ``predict(X)`` gives the label each chain's
    online decision settles on ("unknown" included); :meth:`predict_early` the whole
    :class:`Prediction` of one chain; :meth:`stream` a fresh :class:`PredictionStream` to
    feed columns live. ``sec`` compares SEC columns (10 touch values) instead of ESEC
    columns (30); ``params`` carries the thesis rule's thresholds (``prediction_margin``,
    ``prediction_min_candidates``). ``alignment`` pairs the columns of the observed prefix
    with those of the training chains: ``dtw`` (default; dynamic time warping, the stored
    chain's end free: :class:`esec.compare.PrefixAligner`) or ``position`` (the thesis'
    eq. 5 on prefixes of equal length); the thesis' identical-prefix candidates are the
    same under both.

    ``rule="calibrated"`` (default) fits, by stratified ``n_splits``-fold cross-validation
    on the training chains only, the belief's temperature, the decision threshold reaching
    ``target_precision`` on the held-out folds, and per class a similarity floor (the
    ``floor_quantile`` of its held-out recordings' whole-chain similarity to it: below
    it, a class is never named, and a recording whose best class over the whole chain is
    below its floor at the end is "unknown"); ``decision`` says what the threshold is
    compared with: ``rival`` (default) the top class' belief against its closest
    rival's, ``p1 / (p1 + p2)``, ``top`` the top belief ``p1``
    (:func:`esec.learn.calibrate.rival_belief`); ``floor="left-out"`` fits each class' floor
    instead to separate its held-out recordings from the other classes' recordings scored
    against a model without their class (unknown actions simulated inside the training
    data, :func:`esec.learn.calibrate.left_out_scores`), ``floor="none"`` never answers
    "unknown". An early decision is withdrawn at the end (rule "withdrawn"; the answer is
    then the end's: the class most similar to the whole chain, "unknown" below its floor)
    when the whole chain's most similar class is another one below its floor, or when the
    decided class ends more than ``withdraw_margin`` points (percent similarity; default
    5, ``float("inf")``: never by this test) below its own floor
    (:func:`esec.learn.calibrate.withdrawn_at_end`). ``belief_chains`` > 1 computes the
    belief per class from the mean prefix similarity of its ``belief_chains`` most similar
    training chains, so that one training chain sharing a prefix by luck does not decide
    on its own (:func:`esec.learn.calibrate.pooled_per_class`; default 1: the best chain,
    thesis §4.9); the floors, the reported scores and the end of the observation use the
    best chain. ``floor_rank`` > 1 fits the floors on the held-out recordings' similarity to
    their class' ``floor_rank``-th most similar training chain instead of the most
    similar one (lower floors: the other style of a trained action is kept more often,
    an action the model was not trained on too; default 1, ``docs/spec-notes.md``,
    "Pooled belief and ranked floors"). ``open_column`` (default True) also judges every
    event that is still settling past its window, on its touch and static rows (final
    once the window has closed), at the frame a stream knows them, before its column is
    handed out; the fit sees the same states (``docs/spec-notes.md``, "The open column";
    :meth:`PredictionStream.push_open`). It needs at least 2 training chains
    per class (else a
    :class:`~esec.errors.DatasetError` that names the thesis' rule). ``rule="thesis"`` is
    the thesis' rule, unfitted.

    Learned: ``classifier_`` (the fitted :class:`ChainClassifier`), ``classes_``,
    ``calibration_`` (None under the thesis' rule), and under the calibrated rule
    ``temperature_``, ``threshold_``, ``floors_`` (per class, percent) and
    ``cv_precision_`` (the held-out precision reached; None when the target was not
    reached and the threshold is 1).
    """

    def __init__(
        self, sec: bool = False, params: Params | None = None, rule: str = "calibrated",
        target_precision: float = 0.95, n_splits: int = 5, floor_quantile: float = 0.05,
        random_state: int = 0, alignment: str = "dtw", floor: str = "own",
        withdraw_margin: float = 5.0, decision: str = "rival", belief_chains: int = 1,
        floor_rank: int = 1, open_column: bool = True,
    ) -> None:
        self.open_column = open_column
        self.belief_chains = belief_chains
        self.floor_rank = floor_rank
        self.decision = decision
        self.floor = floor
        self.withdraw_margin = withdraw_margin
        self.sec = sec
        self.alignment = alignment
        self.params = params
        self.rule = rule
        self.target_precision = target_precision
        self.n_splits = n_splits
        self.floor_quantile = floor_quantile
        self.random_state = random_state

    def _check(self) -> None:
        check_rule(self.rule)
        check_alignment(self.alignment)
        t = self.target_precision
        if not isinstance(t, int | float) or not 0.0 < float(t) <= 1.0:
            raise ParameterError(f"target precision: expected a number in (0, 1], got {t!r}")
        q = self.floor_quantile
        if not isinstance(q, int | float) or not 0.0 <= float(q) < 1.0:
            raise ParameterError(f"floor quantile: expected a number in [0, 1), got {q!r}")
        w = self.withdraw_margin
        if not isinstance(w, int | float) or not float(w) >= 0.0:
            raise ParameterError(f"withdraw margin: expected a number >= 0 (percent "
                                 f"similarity; inf: never by it), got {w!r}")
        if self.decision not in DECISIONS:
            raise ParameterError(f"decision: expected one of {', '.join(DECISIONS)}, "
                                 f"got {self.decision!r}")
        if self.floor not in FLOORS:
            raise ParameterError(f"floor: expected one of {', '.join(FLOORS)}, got {self.floor!r}")
        for name in ("belief_chains", "floor_rank"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ParameterError(f"{name.replace('_', ' ')}: expected an integer >= 1 "
                                     f"(training chains per class), got {v!r}")
        if not isinstance(self.open_column, bool):
            raise ParameterError(f"open column: expected True or False, got {self.open_column!r}")
        if not isinstance(self.n_splits, int) or self.n_splits < 2:
            raise ParameterError(f"n_splits: expected an integer >= 2, got {self.n_splits!r}")

    def fit(self, X: Sequence[Chain], y: Sequence[str]) -> OnlinePredictor:
        self._check()
        chains = list(X)
        self.classifier_ = ChainClassifier(sec=self.sec, alignment=self.alignment).fit(chains, y)
        self.classes_: Labels = self.classifier_.classes_
        self.calibration_: Calibration | None = None
        if self.rule == "calibrated":
            classes = [str(c) for c in self.classes_]
            labels = checked_labels(len(chains), y)
            trajs = cv_trajectories(chains, labels, classes, bool(self.sec),
                                    int(self.n_splits), int(self.random_state),
                                    str(self.alignment), int(self.belief_chains),
                                    int(self.floor_rank), bool(self.open_column))
            novel = (left_out_scores(chains, labels, classes, bool(self.sec),
                                     str(self.alignment)) if self.floor == "left-out" else ())
            cal = calibration_from_trajectories(
                trajs, len(classes), float(self.target_precision), float(self.floor_quantile),
                str(self.floor), novel, float(self.withdraw_margin), str(self.decision),
                int(self.belief_chains), bool(self.open_column),
            )
            self.calibration_ = cal
            self.temperature_ = cal.temperature
            self.threshold_ = cal.threshold
            self.floors_ = dict(zip(classes, cal.floors, strict=True))
            self.cv_precision_ = cal.cv_precision
        return self

    def stream(self, on_decision: DecisionCallback | None = None) -> PredictionStream:
        """A new, empty stream of columns for one observed action; ``on_decision`` is
        called once, with the :class:`Decision`, when it decides."""
        check_is_fitted(self)
        return PredictionStream(self.classifier_, self.params, self.calibration_, on_decision)

    def predict_early(
        self, chain: Chain, first: int | None = None, last: int | None = None
    ) -> Prediction:
        """Run the rule over a finished chain's columns, one by one, exactly as a stream
        would deliver them (``accepted_frames`` are when each column became known; with
        the open column, each of ``chain.openings`` after the columns known then).
        ``first``/``last`` are the frames the hand enters and leaves (eq. 7; default:
        the chain's first and last column)."""
        check_is_fitted(self)
        if first is None:
            first = chain.frames[0] if chain.n_columns else 0
        if last is None:
            last = chain.accepted_frames[-1] if chain.n_columns else 0
        return prediction_from_chain(self.classifier_, chain, first, last, self.params,
                                     self.calibration_)

    def predict(self, X: Sequence[Chain]) -> Labels:
        """The label the online decision settles on, for every chain of ``X``."""
        return np.array([self.predict_early(c).label for c in X], dtype=np.str_)


def check_rule(rule: object) -> str:
    """``rule`` if it names a prediction rule (:data:`RULES`), else a ParameterError."""
    if rule not in RULES:
        raise ParameterError(f"rule: expected one of {', '.join(RULES)}, got {rule!r}")
    return str(rule)


class PredictionStream:
    """One observed action: feed its columns with :meth:`push`, read :attr:`decision`.

    ``model`` is a fitted :class:`ChainClassifier`; its ``sec`` flag decides whether ESEC
    columns (30 values) or SEC columns (10 touch values) are expected. With a
    ``calibration`` the calibrated rule decides (module docstring), else the thesis' rule.
    ``on_decision`` is called once, with the decision, when it is made, and once more,
    with the ``withdrawn`` decision, if :meth:`finish` withdraws it.
    """

    def __init__(
        self, model: ChainClassifier, params: Params | None = None,
        calibration: Calibration | None = None, on_decision: DecisionCallback | None = None,
    ) -> None:
        check_is_fitted(model)
        p = params if params is not None else default_params()
        self.model = model
        self.classes = [str(c) for c in model.classes_]
        self.margin = float(p.prediction_margin)
        self.min_candidates = int(p.prediction_min_candidates)
        self.calibration = calibration
        if calibration is not None and len(calibration.floors) != len(self.classes):
            raise ParameterError(
                f"predictor: the calibration has {len(calibration.floors)} floors for "
                f"{len(self.classes)} classes"
            )
        self._floors = (np.asarray(calibration.floors, dtype=np.float64)
                        if calibration is not None else None)
        self.on_decision = on_decision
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
        self._aligner = (PrefixAligner(self.stack)
                         if getattr(self.model, "alignment", "position") == "dtw" else None)
        self.decision: Decision | None = None
        #: Whether the decision was taken on a provisional column (:meth:`push_open`).
        self.open_decision = False
        self.withdrawn: Decision | None = None  # the early decision finish() withdrew
        # Per class the whole chain's similarity, set by finish() (calibrated rule).
        self.final_scores: dict[str, float] | None = None
        self.beliefs: list[Belief] = []
        #: The belief on every provisional column (:meth:`push_open`), in stream order.
        self.openings: list[Belief] = []

    @property
    def n_columns(self) -> int:
        return len(self._columns)

    @property
    def answer(self) -> str:
        """The decided label ("unknown" included), or "not yet"."""
        return self.decision.label if self.decision is not None else NOT_YET

    def _prefix_similarities(self, col: npt.NDArray[np.int8]) -> npt.NDArray[np.float64]:
        """Eq. 5 of the k observed columns against every training chain cut to its first k
        columns (thesis §4.10, "similarity of incomplete chains"), incrementally.

        Both sides then have k columns (a chain shorter than k is padded by repeating its
        last column, which the stack already holds up to its width), so eq. 4 is the sum
        over columns c < k of the d sum of column c, divided by 10 k: the same terms, added
        in the same order, as :func:`esec.compare.similarity_to_many` on the prefixes.
        Under the ``dtw`` alignment, the aligned prefix similarity instead
        (:class:`esec.compare.PrefixAligner`).
        """
        if self._aligner is not None:
            self._aligner.push(col)
            return self._aligner.prefix
        k = len(self._columns)
        c = min(k - 1, self.stack.width - 1)
        self._d_total += column_d_from_cells(col, self.stack.cells[:, c, :])
        mean_d = self._d_total / (N_PAIRS * k)
        return np.asarray((1.0 - mean_d) * 100.0, dtype=np.float64)

    def _thesis_rule(self, k: int, frame: int, cand: npt.NDArray[np.intp], label: str,
                     per_class: npt.NDArray[np.float64]) -> Decision | None:
        codes = self.model.label_codes_
        if cand.size:
            classes = np.unique(codes[cand])
            if classes.size == 1 and cand.size >= self.min_candidates:
                return Decision(self.classes[int(classes[0])], k, frame, "prefix")
            return None
        # The best class must lead every other by more than the margin (thesis: any
        # lead; a tie waits for the next column).
        top = per_class.max()
        winners = np.flatnonzero(per_class >= top - max(self.margin, 1e-9))
        if winners.size == 1:
            return Decision(label, k, frame, "similarity")
        return None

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
        best, per_class, _ = scores_from_similarities(sims, self.model.label_codes_,
                                                      self.classes)
        label = self.classes[best]
        probs = None
        cal = self.calibration
        if cal is not None:
            pooled = (per_class if cal.belief_chains <= 1 else pooled_per_class(
                sims[None, :], self.model.label_codes_, len(self.classes),
                cal.belief_chains)[0])
            probs = belief_from_scores(pooled[None, :], cal.temperature, start=k)[0]
        if self.decision is None:
            if cal is None:
                self.decision = self._thesis_rule(k, int(frame), cand, label, per_class)
            else:
                assert probs is not None and self._floors is not None
                a = answer_of_row(probs, per_class, self._floors, cal.threshold,
                                  cal.decision)
                if a is not None:
                    self.decision = Decision(self.classes[a], k, int(frame), "belief")
            if self.decision is not None and self.on_decision is not None:
                self.on_decision(self.decision)
        belief = Belief(
            k,
            int(frame),
            label,
            {c: float(s) for c, s in zip(self.classes, per_class, strict=True)},
            int(cand.size),
            self.decision is not None,
            None if probs is None else {
                c: float(v) for c, v in zip(self.classes, probs, strict=True)
            },
            self.answer,
        )
        self.beliefs.append(belief)
        return belief

    def push_open(self, column: Sequence[int] | npt.NDArray[np.integer], frame: int
                  ) -> Decision | None:
        """Observe that an event has opened at ``frame`` with the provisional column
        ``column`` (its symbol codes as the stream knows them then, :class:`~esec.chain.
        Opening`), before the column is handed out: under a calibrated rule fitted with the
        open column (:attr:`Calibration.open_column`) the rule judges the observed columns
        plus this one, and may decide (``docs/spec-notes.md``, "The open column"). The
        column is not kept: the event's final column comes with :meth:`push`. Returns the
        decision if this opening made it."""
        cal = self.calibration
        if cal is None or not cal.open_column:
            return None
        col = np.asarray(column, dtype=np.int8)
        if col.shape != (self.rows,):
            raise ChainError(f"predictor: expected a column of {self.rows} codes, got {col.shape}")
        k = len(self._columns) + 1
        known = known_rows(self.rows)
        if self._aligner is not None:
            sims = self._aligner.peek(col, known)
        else:
            c = min(k - 1, self.stack.width - 1)
            d = self._d_total + column_d_from_cells(col[known], self.stack.cells[known, c, :])
            sims = np.asarray((1.0 - d / (N_PAIRS * k)) * 100.0, dtype=np.float64)
        _, per_class, _ = scores_from_similarities(sims, self.model.label_codes_, self.classes)
        pooled = (per_class if cal.belief_chains <= 1 else pooled_per_class(
            sims[None, :], self.model.label_codes_, len(self.classes), cal.belief_chains)[0])
        probs = belief_from_scores(pooled[None, :], cal.temperature, start=k)[0]
        assert self._floors is not None
        # Judged after a decision too: the belief is recorded (Prediction.openings) so that
        # a replay at another threshold (evaluate's curve) sees what the rule would see.
        made = None
        if self.decision is None:
            a = answer_of_row(probs, per_class, self._floors, cal.threshold, cal.decision)
            if a is not None:
                made = self.decision = Decision(self.classes[a], k, int(frame), "belief")
                self.open_decision = True
        self.openings.append(Belief(
            k, int(frame), self.classes[int(np.argmax(per_class))],
            {c: float(v) for c, v in zip(self.classes, per_class, strict=True)},
            int(self._candidates.size), self.decision is not None,
            {c: float(v) for c, v in zip(self.classes, probs, strict=True)}, self.answer,
            provisional=True,
        ))
        if made is not None and self.on_decision is not None:
            self.on_decision(made)
        return made

    def end_scores(self) -> npt.NDArray[np.float64]:
        """Per class (in class order) the best similarity of the whole observed chain to
        its training chains, both ends aligned (percent): what the end of the observation
        is judged by under the calibrated rule."""
        if not self._columns:
            raise ChainError("predictor: no column was observed")
        if self._aligner is not None:
            sims = self._aligner.whole
        else:
            sims = cells_similarity_to_many(np.stack(self._columns, axis=1), self.stack,
                                            "position")
        _, per_class, _ = scores_from_similarities(sims, self.model.label_codes_,
                                                   self.classes)
        return np.asarray(per_class, dtype=np.float64)

    def finish(self, frame: int) -> Decision:
        """End of the observation: if still undecided, the best class decides at
        ``frame`` (rule "end"; under the calibrated rule the class most similar to the
        whole chain, "unknown" below its floor, rule "floor"); under the calibrated rule
        an early decision is withdrawn (rule "withdrawn"; the early one stays in
        :attr:`withdrawn`) when the whole chain's most similar class is another one, below
        its floor, or the decided class ends more than the margin below its own
        (:func:`esec.learn.calibrate.withdrawn_at_end`); the answer is then the one an
        undecided recording gets at the end (the class most similar to the whole chain,
        "unknown" below its floor). ``on_decision`` is called then."""
        d = self.decision
        end = (self.end_scores() if self.calibration is not None and self._columns
               else None)
        self.final_scores = (None if end is None else
                             {c: float(v) for c, v in zip(self.classes, end, strict=True)})
        if (d is not None and d.rule == "belief" and self._floors is not None
                and end is not None):
            assert self.calibration is not None
            if withdrawn_at_end(self.classes.index(d.label), end, self._floors,
                                self.calibration.withdraw_margin):
                self.withdrawn = d
                a = answer_at_end(end, self._floors)
                self.decision = Decision(UNKNOWN if a < 0 else self.classes[a],
                                         self.n_columns, int(frame), "withdrawn")
                if self.on_decision is not None:
                    self.on_decision(self.decision)
        if self.decision is None:
            if not self.beliefs:
                raise ChainError("predictor: no column was observed")
            last = self.beliefs[-1]
            label, rule = last.label, "end"
            if end is not None:
                assert self._floors is not None
                a = answer_at_end(end, self._floors)
                if a < 0:
                    label, rule = UNKNOWN, "floor"
                else:
                    label = self.classes[a]
            self.decision = Decision(label, self.n_columns, int(frame), rule)  # type: ignore[arg-type]
            if self.on_decision is not None:
                self.on_decision(self.decision)
        return self.decision


def prediction_from_chain(
    model: ChainClassifier, chain: Chain, first: int, last: int, params: Params | None = None,
    calibration: Calibration | None = None,
) -> Prediction:
    """The rule (the calibrated one with a ``calibration``, else the thesis') run over a
    finished chain's columns, one by one, as a stream would deliver them, against a fitted
    classifier (SEC columns when ``model.sec``)."""
    if model.sec and not chain.sec:
        chain = sec_from_chain(chain)
    stream = PredictionStream(model, params, calibration)
    # A sec+dsr chain (no measured static rows) is compared on its touch and dynamic rows.
    cells = compared_matrix(chain, model.sec) if chain.n_columns else chain.matrix
    # The events as they opened, each after the columns known then (a stream's order).
    opened: dict[int, list[Opening]] = {}
    if calibration is not None and calibration.open_column and not model.sec:
        for o in chain.openings:
            opened.setdefault(o.after, []).append(o)
    for c in range(chain.n_columns + 1):
        for o in opened.get(c, ()):
            stream.push_open(compared_column(chain, np.asarray(o.symbols)), o.frame)
        if c < chain.n_columns:
            stream.push(cells[:, c], chain.accepted_frames[c])
    return prediction_from_stream(stream, first, last)


def _tied(scores: Mapping[str, float]) -> bool:
    """Whether two or more classes share the top score."""
    top = max(scores.values(), default=None)
    return top is not None and sum(v == top for v in scores.values()) > 1


def prediction_from_stream(stream: PredictionStream, first: int, last: int) -> Prediction:
    """The summary of a stream that has seen all its columns; ``first``/``last`` are the
    frames at which the hand enters and leaves (eq. 7). Finishes the stream."""
    decision = stream.finish(last)
    beliefs = tuple(stream.beliefs)
    n = stream.n_columns
    p = Prediction(
        label=decision.label,
        decision_frame=decision.frame,
        decision_column=decision.column,
        rule=decision.rule,
        columns=n,
        prediction_power=prediction_power(decision.frame, first, last),
        event_prediction_power=(1.0 - decision.column / n) * 100.0 if n else 0.0,
        stable_from_frame=last,  # below
        beliefs=beliefs,
        first_frame=int(first),
        last_frame=int(last),
        calibration=stream.calibration,
        withdrawn=stream.withdrawn,
        end_scores=stream.final_scores,
        openings=tuple(stream.openings),
    )
    # The guess is "stable" from the first state after which it never leaves the decided
    # label (the provisional ones too: a decision on an open column is a guess from its
    # frame, newuser9); a guess that ends elsewhere is stable only at the end. A tie for
    # the top names no class (its label is only the first in class order: newuser8's
    # "stable from frame 0" where every class tied), so it ends the run.
    stable = last
    for b in reversed(p.states()):
        if b.label != decision.label or _tied(b.scores):
            break
        stable = b.frame
    return replace(p, stable_from_frame=stable)
