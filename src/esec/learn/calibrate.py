"""A calibrated class belief over time and a decision with a stated precision.

After every observed column the per-class best prefix similarity s_c (thesis §4.10,
"similarity of incomplete chains", in percent) becomes a probability by a softmax over the
evidence gathered so far: ``p_c ∝ exp(k · s_c / (100 · T))`` after k columns. The
prefix similarity is a mean over columns, so ``k · s_c / 100`` is the summed per-column
agreement: the belief sharpens as evidence accumulates, like a sum of log-likelihoods.

The similarity s_c the belief is computed from is, with ``belief_chains`` > 1, the mean of
class c's ``belief_chains`` most similar training chains (:func:`pooled_per_class`), not
the best one alone: one training chain that shares the observed prefix by luck (an exact
match to one chop of eight) does not make the belief sure on its own
(``docs/spec-notes.md``, "Pooled belief and ranked floors"). The floors, the reported
scores and the end of the observation use the best chain per class (thesis §4.9).

Everything is fitted on the *training* data only, by stratified cross-validation
(:func:`cv_trajectories`): each training recording is streamed against a model of the
other folds, which gives held-out belief trajectories. From them

- the temperature T minimises the mean log loss (each recording weighs the same, whatever
  its number of columns);
- per class c, the similarity floor is a low quantile (``floor_quantile``) of the
  similarity of held-out recordings of c to c over their whole observation (the
  whole-chain similarity, both ends aligned: :func:`end_scores`; with ``floor_rank`` > 1
  to c's ``floor_rank``-th most similar training chain, :func:`ranked_per_class`). A
  class below its floor is never named: a recording whose best class is below that
  class' floor at its end is "unknown" (an action the model was not trained on);
- the decision threshold τ is the smallest *rival belief* (:func:`rival_belief`: the top
  class' probability against its closest rival's, ``p1 / (p1 + p2)``) from which on
  (every higher threshold too) "decide at the first column whose rival belief reaches τ"
  names the right class in at least ``target_precision`` of the held-out recordings that
  decide (``docs/spec-notes.md``, "Calibrated prediction" and "The rival belief").
  ``decision="top"`` decides on the top probability ``p1`` itself instead.

The rule per column (:func:`answer_of_row`): the top class when it leads (no tie), its
rival belief reaches τ and its prefix similarity is at or above its floor; else "not yet".
At the end of the observation (:func:`answer_at_end`) an undecided recording gets the
class most similar to the whole chain if that is at or above its floor, else "unknown".
An early decision is
withdrawn at the end (:func:`withdrawn_at_end`) when the whole chain's most similar class
is another one and that class is below its floor (the observation went on to an action
none of the trained ones explains, so the early class, chosen on a prefix it shared with
them, was a guess about an unknown action), or when the decided class ends more than
``withdraw_margin`` points below its own floor; the answer is then the one an undecided
recording gets at the end (:func:`answer_at_end`: the class most similar to the whole
chain, or "unknown" below its floor), taken at the end (``docs/spec-notes.md``,
"Withdrawn decisions"). "At the end" compares the whole chains,
both ends aligned: a finished recording that matches only the first part of a trained
chain (a put_on_top that a chop starts like) is not similar to that chain as a whole.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.optimize import minimize_scalar
from sklearn.model_selection import StratifiedKFold

from esec.chain import N_PAIRS, Chain, sec_from_chain
from esec.compare import PrefixAligner, column_d_from_cells, compared_matrix
from esec.errors import DatasetError
from esec.learn.classify import ChainClassifier
from esec.params import SIMILARITY_FLOORS

__all__ = [
    "CURVE_THRESHOLDS",
    "DECISIONS",
    "FLOORS",
    "NOT_YET",
    "UNKNOWN",
    "Calibration",
    "CurvePoint",
    "States",
    "Trajectory",
    "answer_at_end",
    "answer_of_row",
    "belief_from_scores",
    "calibration_from_trajectories",
    "compared_column",
    "curve_from_outcomes",
    "cv_trajectories",
    "decision_index",
    "end_scores",
    "known_rows",
    "left_out_scores",
    "outcomes_over_thresholds",
    "pooled_per_class",
    "prefix_scores",
    "prefix_states",
    "ranked_per_class",
    "rival_belief",
    "withdrawn_at_end",
]

Floats = npt.NDArray[np.float64]

#: How the similarity floors are fitted (:func:`calibration_from_trajectories`).
FLOORS: tuple[str, ...] = SIMILARITY_FLOORS
#: What the decision threshold is compared with (:func:`answer_of_row`): the top class'
#: probability against its closest rival's (:func:`rival_belief`, the default) or the top
#: probability itself.
DECISIONS: tuple[str, ...] = ("rival", "top")
#: The answer for a recording of an action the model was not trained on.
UNKNOWN = "unknown"
#: The answer before the belief has reached the threshold.
NOT_YET = "not yet"
#: The thresholds of the earliness/accuracy curve (``esec evaluate``).
CURVE_THRESHOLDS: tuple[float, ...] = (
    0.3, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 0.98, 0.99, 0.995, 0.999, 0.9999,
)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One held-out recording: per-class prefix similarities after each column
    ``scores (k, C)``, the frames at which the columns became known and the per-class
    similarity of the whole chain ``end (C,)`` (:func:`end_scores`; None: the last
    prefix row stands for it)."""

    true: int  # class index
    scores: Floats
    frames: tuple[int, ...]
    first: int
    last: int
    end: Floats | None = None
    #: Per class the mean prefix similarity of its ``belief_chains`` most similar training
    #: chains ``(k, C)`` (:func:`prefix_scores`), what the belief is computed from; None:
    #: ``scores`` (one chain per class).
    pooled: Floats | None = None
    #: Per class the similarity of the whole chain to its ``floor_rank``-th most similar
    #: training chain ``(C,)`` (:func:`end_scores`), what the floors are fitted on; None:
    #: ``end_row`` (the most similar one).
    end_ranked: Floats | None = None
    #: Per row how many columns the state holds, the provisional one included
    #: (:func:`prefix_states`); None: row i holds i + 1 columns (no provisional states).
    counts: Floats | None = None

    @property
    def end_row(self) -> Floats:
        """The per-class similarity over the whole observation."""
        return self.end if self.end is not None else self.scores[-1]

    @property
    def belief_rows(self) -> Floats:
        """The per-class prefix similarities the belief is computed from."""
        return self.pooled if self.pooled is not None else self.scores

    @property
    def floor_row(self) -> Floats:
        """The per-class whole-chain similarity the floors are fitted on."""
        return self.end_ranked if self.end_ranked is not None else self.end_row


def belief_from_scores(scores: Floats, temperature: float, start: int = 1,
                       counts: Floats | None = None) -> Floats:
    """Probabilities ``(k, C)`` from per-class prefix similarities ``(k, C)`` (module
    docstring): row i is the belief after ``start + i`` columns, or after ``counts[i]``
    columns when given (states with a provisional column, :func:`prefix_states`)."""
    s = np.asarray(scores, dtype=np.float64)
    k = (np.arange(start, start + s.shape[0], dtype=np.float64)[:, None] if counts is None
         else np.asarray(counts, dtype=np.float64)[:, None])
    # A class absent from a training fold has score -inf: probability 0.
    z = np.where(np.isfinite(s), k * s / (100.0 * temperature), -np.inf)
    z -= z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return np.asarray(e / e.sum(axis=1, keepdims=True), dtype=np.float64)


def rival_belief(probabilities: Floats) -> Floats:
    """The top class' probability against its closest rival's, ``p1 / (p1 + p2)``, per
    row of ``probabilities (k, C)`` (or of one row ``(C,)``): in [0.5, 1], 0.5 when two
    classes tie. Unlike ``p1`` it does not shrink when many classes trail the top one by
    the same amount (a prefix several actions share, which one column has just left):
    ``docs/spec-notes.md``, "The rival belief"."""
    p = np.asarray(probabilities, dtype=np.float64)
    if p.shape[-1] < 2:
        return np.ones(p.shape[:-1])
    two = -np.partition(-p, 1, axis=-1)[..., :2]
    total = two.sum(axis=-1)
    return np.asarray(np.where(total > 0, two[..., 0] / np.where(total > 0, total, 1.0), 1.0),
                      dtype=np.float64)


def _decided_on(probabilities: Floats, decision: str, rival: Floats) -> Floats:
    """What the threshold is compared with, per row (:data:`DECISIONS`); ``rival`` is
    :func:`rival_belief` of ``probabilities``."""
    if decision == "top":
        return np.asarray(np.max(probabilities, axis=-1), dtype=np.float64)
    return rival


def decision_index(belief: Floats, threshold: float) -> int | None:
    """The first row whose top belief reaches ``threshold`` (None: never)."""
    hit = np.flatnonzero(belief.max(axis=1) >= threshold)
    return int(hit[0]) if hit.size else None


@dataclass(frozen=True)
class Calibration:
    """The fitted belief and decision: temperature, threshold, per-class floors (percent
    similarity, in class order), the held-out precision the threshold reached (None:
    the target was not reached, and the threshold is 1) and the withdrawal margin
    (:func:`withdrawn_at_end`, percent similarity; inf: only the other-class test).

    ``decision`` says what the threshold is compared with (:data:`DECISIONS`).

    Units: ``threshold`` is a **fraction** (the rival belief or the top class
    probability, 0-1, that decides); ``cv_precision`` a fraction (0-1); ``floors``
    similarities in **percent** (0-100); ``temperature`` scales percent similarities
    before the softmax."""

    temperature: float
    threshold: float
    floors: tuple[float, ...]
    cv_precision: float | None
    withdraw_margin: float = float("inf")
    decision: str = "rival"
    #: How many of a class' most similar training chains the belief pools
    #: (:func:`pooled_per_class`).
    belief_chains: int = 1
    #: Whether the rule also judges each event's provisional column at the frame it opens
    #: (:func:`prefix_states`; ``docs/spec-notes.md``, "The open column").
    open_column: bool = False


def answer_of_row(
    probabilities: Floats, scores: Floats, floors: Floats, threshold: float,
    decision: str = "rival",
) -> int | None:
    """The rule at one column (module docstring): the top class' index, or None for
    "not yet". A class that does not lead (tied with another) is never decided."""
    top = int(np.argmax(probabilities))
    rival = rival_belief(probabilities)
    if (float(rival) > 0.5 and scores[top] >= floors[top]
            and float(_decided_on(probabilities, decision, rival)) >= threshold):
        return top
    return None


def answer_at_end(end: Floats, floors: Floats) -> int:
    """The answer of a recording undecided when its observation ends (module docstring):
    the class most similar to the whole chain (``end``, per class, percent) if it is at
    or above its floor, else -1 ("unknown")."""
    best = int(np.argmax(end))
    return best if end[best] >= floors[best] else -1


def withdrawn_at_end(decided: int, last_scores: Floats, floors: Floats,
                     margin: float = float("inf")) -> bool:
    """Whether an early decision for class ``decided`` is withdrawn at the end of the
    observation (module docstring): the whole chain's most similar class (``last_scores``,
    per class the similarity of the whole chain, :func:`end_scores`) is another class and
    it is below its floor, or the decided class ends more than ``margin`` points (percent
    similarity) below its own floor. A decision the whole chain still supports within the margin, or
    one contradicted by another trained class that is similar enough, stands."""
    return bool(_withdrawn(np.array([decided]), last_scores, floors, margin)[0])


def _withdrawn(decided: npt.NDArray[np.intp], last_scores: Floats, floors: Floats,
               margin: float) -> npt.NDArray[np.bool_]:
    """:func:`withdrawn_at_end` for each class index of ``decided``."""
    best = int(np.argmax(last_scores))
    other = (decided != best) & bool(last_scores[best] < floors[best])
    out: npt.NDArray[np.bool_] = other | (last_scores[decided] < floors[decided] - margin)
    return out


def outcomes_over_thresholds(
    probs: Floats, scores: Floats, floors: Floats, thresholds: Sequence[float] | Floats,
    withdraw: bool = True, margin: float = float("inf"), end: Floats | None = None,
    decision: str = "rival",
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """For each threshold, the row at which the rule decides (``len(probs)``: not before
    the end) and the answer there (a class index, -1 "unknown"), all at once; the same
    answers as :func:`answer_of_row` column by column and :func:`answer_at_end` (on
    ``end``, the whole chain's per-class similarity; None: the last prefix row), an early
    decision withdrawn at the end (:func:`withdrawn_at_end` with ``margin``) answering as
    an undecided recording does, at the end (row ``len(probs)``), unless ``withdraw`` is
    False (the answer when it was taken)."""
    n = probs.shape[0]
    taus = np.asarray(thresholds, dtype=np.float64)
    if n == 0:
        return np.zeros(taus.size, dtype=np.intp), np.full(taus.size, -1, dtype=np.intp)
    whole = scores[-1] if end is None else np.asarray(end, dtype=np.float64)
    rows = np.arange(n)
    top = np.argmax(probs, axis=1)
    rival = rival_belief(probs)
    known = (scores[rows, top] >= floors[top]) & (rival > 0.5)
    eligible = np.where(known, _decided_on(probs, decision, rival), -1.0)
    reach = np.maximum.accumulate(eligible)  # non-decreasing: first row reaching each τ
    row = np.searchsorted(reach, taus, side="left").astype(np.intp)
    at_end = answer_at_end(whole, floors)
    label = np.where(row < n, top[np.minimum(row, n - 1)], at_end).astype(np.intp)
    if withdraw:
        early = (row < n) & _withdrawn(np.maximum(label, 0), whole, floors, margin)
        label = np.where(early, at_end, label).astype(np.intp)
        row = np.where(early, n, row).astype(np.intp)
    return row, label


def prefix_scores(model: ChainClassifier, chain: Chain, chains: int = 1) -> Floats:
    """Per-class best prefix similarity ``(k, C)`` after each of the chain's k columns,
    the scores :class:`~esec.learn.predict.PredictionStream` reports, for all columns at
    once (the same sums of eq. 4 over the first k columns, on the same rows); with
    ``chains`` > 1 per class the mean of its ``chains`` most similar training chains
    (:func:`pooled_per_class`), what the belief is computed from."""
    stack = model.stack_
    if model.sec and not chain.sec:
        chain = sec_from_chain(chain)
    m = compared_matrix(chain, model.sec) if chain.n_columns else chain.matrix
    n = m.shape[1]
    if getattr(model, "alignment", "position") == "dtw":
        aligner = PrefixAligner(stack)
        rows = []
        for c in range(n):
            aligner.push(m[:, c])
            rows.append(aligner.prefix)
        sims = np.stack(rows) if rows else np.zeros((0, stack.size))
        return pooled_per_class(sims, model.label_codes_, len(model.classes_), chains)
    d = np.stack([
        column_d_from_cells(m[:, c], stack.cells[:, min(c, stack.width - 1), :])
        for c in range(n)
    ]) if n else np.zeros((0, stack.size))
    sims = (1.0 - np.cumsum(d, axis=0) / (N_PAIRS * np.arange(1, n + 1)[:, None])) * 100.0
    return pooled_per_class(sims, model.label_codes_, len(model.classes_), chains)


def compared_column(chain: Chain, symbols: npt.NDArray[np.int8]) -> npt.NDArray[np.int8]:
    """The rows of one column of ``chain`` (30 codes) that similarity compares
    (:func:`esec.compare.compared_matrix`): touch and dynamic rows of a ``sec+dsr`` chain,
    else all."""
    if not chain.sec and not chain.static_rows:
        return np.concatenate((symbols[:N_PAIRS], symbols[2 * N_PAIRS:]))
    return symbols


def known_rows(n_rows: int) -> slice:
    """The rows of a provisional column (compared rows, ``n_rows`` of them) that are final
    when it is known: touch and static (30 rows), touch (20: a ``sec+dsr`` chain); the
    dynamic rows still settle (``docs/spec-notes.md``, "The open column")."""
    return slice(0, (n_rows // N_PAIRS - 1) * N_PAIRS)


@dataclass(frozen=True, eq=False)
class States:
    """What the rule judges of one chain, in the order a stream knows it: after every
    column and, with the open column, every event's provisional column at the frame it
    opened (:class:`~esec.chain.Opening`) on top of the columns known then.
    ``scores (S, C)`` per class the best prefix similarity, ``pooled (S, C)`` what the
    belief is computed from (:func:`pooled_per_class`), ``counts (S,)`` the columns each
    state holds, ``frames`` the frame each became known, ``provisional (S,)`` which states
    hold a provisional column."""

    scores: Floats
    pooled: Floats
    counts: Floats
    frames: tuple[int, ...]
    provisional: npt.NDArray[np.bool_]


def prefix_states(model: ChainClassifier, chain: Chain, chains: int = 1,
                  open_column: bool = True) -> States:
    """The states of ``chain`` (:class:`States`) against a fitted classifier: the rows of
    :func:`prefix_scores` after every column, and with ``open_column`` (ESEC chains that
    recorded their openings) before column c + 1 every event opened after c columns, its
    prefix similarity with the provisional column appended (the same sums as
    :class:`~esec.learn.predict.PredictionStream`, in the same order)."""
    codes, n_classes = model.label_codes_, len(model.classes_)
    openings = chain.openings if open_column and not model.sec and not chain.sec else ()
    if not openings:
        scores = prefix_scores(model, chain)
        pooled = scores if chains <= 1 else prefix_scores(model, chain, chains)
        n = scores.shape[0]
        return States(scores, pooled, np.arange(1, n + 1, dtype=np.float64),
                      tuple(chain.accepted_frames), np.zeros(n, dtype=np.bool_))
    stack = model.stack_
    m = compared_matrix(chain, model.sec) if chain.n_columns else chain.matrix
    dtw = getattr(model, "alignment", "position") == "dtw"
    aligner = PrefixAligner(stack) if dtw else None
    total = np.zeros(stack.size)
    sims_rows: list[Floats] = []
    counts: list[int] = []
    frames: list[int] = []
    provisional: list[bool] = []
    by_after: dict[int, list[int]] = {}
    for i, o in enumerate(openings):
        by_after.setdefault(o.after, []).append(i)

    known = known_rows(int(stack.cells.shape[0]))

    def peek(col: npt.NDArray[np.int8], k: int) -> Floats:
        if aligner is not None:
            return aligner.peek(col, known)
        c = min(k, stack.width - 1)
        d = column_d_from_cells(col[known], stack.cells[known, c, :])
        return np.asarray((1.0 - (total + d) / (N_PAIRS * (k + 1))) * 100.0)

    for k in range(m.shape[1] + 1):
        for i in by_after.get(k, ()):
            o = openings[i]
            sims_rows.append(peek(compared_column(chain, np.asarray(o.symbols)), k))
            counts.append(k + 1)
            frames.append(o.frame)
            provisional.append(True)
        if k == m.shape[1]:
            break
        col = m[:, k]
        if aligner is not None:
            aligner.push(col)
            sims_rows.append(aligner.prefix)
        else:
            total += column_d_from_cells(col, stack.cells[:, min(k, stack.width - 1), :])
            sims_rows.append(np.asarray((1.0 - total / (N_PAIRS * (k + 1))) * 100.0))
        counts.append(k + 1)
        frames.append(chain.accepted_frames[k])
        provisional.append(False)
    sims = np.stack(sims_rows)
    scores = pooled_per_class(sims, codes, n_classes)
    pooled = scores if chains <= 1 else pooled_per_class(sims, codes, n_classes, chains)
    return States(scores, pooled, np.array(counts, dtype=np.float64), tuple(frames),
                  np.array(provisional, dtype=np.bool_))


def end_scores(model: ChainClassifier, chain: Chain, rank: int = 1) -> Floats:
    """Per-class best similarity ``(C,)`` of the whole chain (both ends aligned; the
    classifier's scores, :meth:`ChainClassifier.classify`): what a finished observation
    is judged by at its end (module docstring). With ``rank`` > 1 per class the
    similarity to its ``rank``-th most similar training chain instead (the class' least
    similar one when it has fewer), what the floors are fitted on."""
    if not chain.n_columns:
        return np.full(len(model.classes_), -np.inf)
    out: Floats = ranked_per_class(model.similarities(chain)[None, :], model.label_codes_,
                                   len(model.classes_), rank)[0]
    return out


def _sorted_members(sims: Floats, codes: npt.NDArray[np.intp], ci: int) -> Floats:
    """The similarities ``(k, m)`` to class ``ci``'s m training chains, most similar first."""
    return np.asarray(-np.sort(-sims[:, codes == ci], axis=1), dtype=np.float64)


def pooled_per_class(sims: Floats, codes: npt.NDArray[np.intp], n_classes: int,
                     chains: int = 1) -> Floats:
    """Per class the mean of its ``chains`` most similar training chains (all of them when
    it has fewer), per row of ``sims (k, n_train)``; ``codes`` are the training chains'
    class indices. ``chains=1`` is the best per class (thesis §4.9, "the maximal
    similarity score"): the scores the thesis' rule and the floors use."""
    out = np.full((sims.shape[0], n_classes), -np.inf)
    for ci in range(n_classes):
        if np.any(codes == ci):
            out[:, ci] = _sorted_members(sims, codes, ci)[:, :max(1, chains)].mean(axis=1)
    return out


def ranked_per_class(sims: Floats, codes: npt.NDArray[np.intp], n_classes: int,
                     rank: int = 1) -> Floats:
    """Per class the similarity to its ``rank``-th most similar training chain (its least
    similar one when it has fewer), per row of ``sims (k, n_train)``."""
    out = np.full((sims.shape[0], n_classes), -np.inf)
    for ci in range(n_classes):
        if np.any(codes == ci):
            member = _sorted_members(sims, codes, ci)
            out[:, ci] = member[:, min(max(1, rank), member.shape[1]) - 1]
    return out


def cv_trajectories(
    chains: Sequence[Chain], labels: Sequence[str], classes: Sequence[str], sec: bool,
    n_splits: int, random_state: int, alignment: str = "position", belief_chains: int = 1,
    floor_rank: int = 1, open_column: bool = False,
) -> list[Trajectory]:
    """Held-out belief trajectories of every training chain by stratified ``n_splits``-fold
    cross-validation on the training chains alone (fewer folds when a class has fewer
    recordings, at least 2 each). ``belief_chains`` > 1 also keeps the pooled prefix
    similarities the belief is computed from (:attr:`Trajectory.pooled`), ``floor_rank``
    > 1 the whole-chain similarity to each class' ``floor_rank``-th most similar chain
    (:attr:`Trajectory.end_ranked`). ``open_column`` streams each held-out recording's
    provisional columns too (:func:`prefix_states`), so that the fit sees the states the
    rule will judge."""
    y = np.array(labels, dtype=np.str_)
    # SEC columns are their own events (fewer, other frames): stream those.
    chains = [sec_from_chain(c) if sec and not c.sec else c for c in chains]
    counts = {c: int(np.sum(y == c)) for c in classes}
    few = [c for c, n in counts.items() if n < 2]
    if few:
        raise DatasetError(
            f"calibrated rule: class {few[0]!r} has {counts[few[0]]} training recording(s); "
            "its belief, threshold and floor are fitted by cross-validation on the training "
            "data and need at least 2 per class: train on more recordings, or use the "
            'thesis\' rule (--rule thesis; in Python, rule="thesis")'
        )
    k = max(2, min(int(n_splits), min(counts.values())))
    folds = StratifiedKFold(n_splits=k, shuffle=True, random_state=random_state)
    index = {c: i for i, c in enumerate(classes)}
    out: list[Trajectory] = []
    for train, test in folds.split(np.zeros(len(y)), y):
        model = ChainClassifier(sec=sec, alignment=alignment).fit(
            [chains[i] for i in train], y[train].tolist())
        cols = [index[str(c)] for c in model.classes_]
        for i in test:
            chain = chains[i]
            states = prefix_states(model, chain, belief_chains, open_column)
            n_states = states.scores.shape[0]
            rows = np.full((n_states, len(classes)), -np.inf)
            rows[:, cols] = states.scores
            end = np.full(len(classes), -np.inf)
            end[cols] = end_scores(model, chain)
            pooled = ranked = None
            if belief_chains > 1:
                pooled = np.full((n_states, len(classes)), -np.inf)
                pooled[:, cols] = states.pooled
            if floor_rank > 1:
                ranked = np.full(len(classes), -np.inf)
                ranked[cols] = end_scores(model, chain, floor_rank)
            has_open = bool(states.provisional.any())
            out.append(Trajectory(
                index[str(y[i])], rows, states.frames,
                chain.frames[0] if chain.n_columns else 0,
                chain.accepted_frames[-1] if chain.n_columns else 0, end, pooled, ranked,
                states.counts if has_open else None,
            ))
    return out


def _log_loss(trajs: Sequence[Trajectory], temperature: float) -> float:
    total = 0.0
    for t in trajs:
        p = belief_from_scores(t.belief_rows, temperature, counts=t.counts)[:, t.true]
        total += float(-np.mean(np.log(np.clip(p, 1e-12, 1.0))))
    return total / max(1, len(trajs))


def _fit_temperature(trajs: Sequence[Trajectory]) -> float:
    res = minimize_scalar(
        lambda lt: _log_loss(trajs, float(np.exp(lt))), bounds=(np.log(1e-3), np.log(1e2)),
        method="bounded", options={"xatol": 1e-3},
    )
    return float(np.exp(res.x))


def _own(trajs: Sequence[Trajectory], c: int) -> list[float]:
    """The similarity to class c of its held-out recordings over their whole observation."""
    return [float(t.floor_row[c]) for t in trajs
            if t.true == c and t.scores.size and np.isfinite(t.floor_row[c])]


def _floors(trajs: Sequence[Trajectory], n_classes: int, quantile: float) -> Floats:
    floors = np.zeros(n_classes)
    for c in range(n_classes):
        lowest = _own(trajs, c)
        # A class never held out with finite scores keeps floor 0: never "unknown" by it.
        floors[c] = float(np.quantile(lowest, quantile)) if lowest else 0.0
    return floors


def left_out_scores(
    chains: Sequence[Chain], labels: Sequence[str], classes: Sequence[str], sec: bool,
    alignment: str = "position",
) -> list[tuple[int, Floats]]:
    """Every training chain as an action the model was not trained on: its per-class
    similarity over its whole observation (:func:`end_scores`) against a model of the
    other classes' training chains only (its own class scores -inf). Simulates unknown
    actions without any test recording."""
    y = np.array(labels, dtype=np.str_)
    chains = [sec_from_chain(c) if sec and not c.sec else c for c in chains]
    index = {c: i for i, c in enumerate(classes)}
    out: list[tuple[int, Floats]] = []
    for c in classes:
        rest = np.flatnonzero(y != c)
        if rest.size == 0:
            continue
        model = ChainClassifier(sec=sec, alignment=alignment).fit(
            [chains[i] for i in rest], y[rest].tolist())
        cols = [index[str(k)] for k in model.classes_]
        for i in np.flatnonzero(y == c):
            if not chains[i].n_columns:
                continue
            row = np.full(len(classes), -np.inf)
            row[cols] = end_scores(model, chains[i])
            out.append((index[c], row))
    return out


def _floors_left_out(
    trajs: Sequence[Trajectory], novel: Sequence[tuple[int, Floats]], n_classes: int,
    quantile: float,
) -> Floats:
    """Per class c, the floor that best separates c's own held-out recordings (kept: at or
    above it) from the left-out recordings of other classes that c would take (their best
    class is c; rejected: below it), each side weighing the same; the lowest such floor.
    A class that takes no left-out recording keeps the ``quantile`` floor of its own."""
    floors = _floors(trajs, n_classes, quantile)
    for c in range(n_classes):
        own = np.array(_own(trajs, c))
        taken = np.array([float(s[c]) for _, s in novel if int(np.argmax(s)) == c])
        if not own.size or not taken.size:
            continue
        candidates = np.unique(np.concatenate([own, taken]))
        kept = (own[None, :] >= candidates[:, None]).mean(axis=1)
        rejected = (taken[None, :] < candidates[:, None]).mean(axis=1)
        floors[c] = float(candidates[int(np.argmax(kept + rejected))])
    return floors


def calibration_from_trajectories(
    trajs: Sequence[Trajectory], n_classes: int, target_precision: float, floor_quantile: float,
    floor: str = "own", novel: Sequence[tuple[int, Floats]] = (),
    withdraw_margin: float = float("inf"), decision: str = "rival", belief_chains: int = 1,
    open_column: bool = False,
) -> Calibration:
    """Temperature, floors and threshold from held-out trajectories (module docstring);
    ``floor`` ("own", "left-out" with the :func:`left_out_scores` ``novel``, "none")
    chooses how the floors are fitted, ``decision`` (:data:`DECISIONS`) what the
    threshold is compared with."""
    temperature = _fit_temperature(trajs)
    if floor == "none":
        floors = np.zeros(n_classes)  # similarities are in [0, 100]: never "unknown"
    elif floor == "left-out":
        floors = _floors_left_out(trajs, novel, n_classes, floor_quantile)
    else:
        floors = _floors(trajs, n_classes, floor_quantile)
    beliefs = [belief_from_scores(t.belief_rows, temperature, counts=t.counts) for t in trajs]
    # Candidate thresholds: every decided-on belief seen (and above chance), increasing.
    seen = [_decided_on(b, decision, rival_belief(b)) for b in beliefs if b.size]
    tops = np.unique(np.concatenate(seen)) if seen else np.zeros(0)
    tops = tops[tops > 0.5] if decision == "rival" else tops[tops >= 1.0 / n_classes]
    right = np.zeros(tops.size)
    decided = np.zeros(tops.size)
    for t, b in zip(trajs, beliefs, strict=True):
        # The precision is that of the decisions when they are taken (a robot acts on
        # them), so a decision withdrawn later still counts.
        row, label = outcomes_over_thresholds(b, t.scores, floors, tops, withdraw=False,
                                              end=t.end, decision=decision)
        named = (row < b.shape[0]) & (label >= 0)  # a class named before the end
        decided += named
        right += named & (label == t.true)
    with np.errstate(invalid="ignore", divide="ignore"):
        precision = np.where(decided > 0, right / np.maximum(decided, 1), 1.0)
    # The smallest τ from which on the held-out precision stays at or above the target, so
    # that one lucky threshold below a worse stretch is not chosen.
    good = precision >= target_precision
    from_here = np.flip(np.logical_and.accumulate(np.flip(good)))
    usable = from_here & (decided > 0)
    if usable.any():
        i = int(np.flatnonzero(usable)[0])
        threshold, reached = float(tops[i]), float(precision[i])
    else:
        threshold, reached = 1.0, None
    return Calibration(temperature, threshold, tuple(float(f) for f in floors), reached,
                       float(withdraw_margin), decision, int(belief_chains), bool(open_column))


@dataclass(frozen=True)
class CurvePoint:
    """Earliness against correctness at one threshold: the share of recordings answered
    right (decided at the threshold or, never reaching it, by the end), the mean P_F of
    the right answers (percent) and the share decided before the end.

    Units: ``threshold``, ``predicted_correctly`` and ``decided_early`` are **fractions**
    (0-1); ``prediction_power_mean`` is P_F in **percent** (0-100; a fraction in the
    CLI's ``--json``)."""

    threshold: float
    predicted_correctly: float
    prediction_power_mean: float | None
    decided_early: float


def curve_from_outcomes(
    outcomes: Sequence[Sequence[tuple[bool, bool, float]]], thresholds: Sequence[float]
) -> list[CurvePoint]:
    """The curve from per-recording outcomes at each threshold: (right, decided before
    the end, P_F)."""
    out = []
    n = max(1, len(outcomes))
    for j, tau in enumerate(thresholds):
        rows = [o[j] for o in outcomes]
        powers = [p for right, _, p in rows if right]
        out.append(CurvePoint(
            float(tau), sum(r for r, _, _ in rows) / n,
            float(np.mean(powers)) if powers else None, sum(e for _, e, _ in rows) / n,
        ))
    return out
