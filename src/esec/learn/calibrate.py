"""A calibrated class belief over time and a decision with a stated precision.

After every observed column the per-class best prefix similarity s_c (thesis §4.10,
"similarity of incomplete chains", in percent) becomes a probability by a softmax over the
evidence gathered so far: ``p_c ∝ exp(k · s_c / (100 · T))`` after k columns. The
prefix similarity is a mean over columns, so ``k · s_c / 100`` is the summed per-column
agreement: the belief sharpens as evidence accumulates, like a sum of log-likelihoods.

Everything is fitted on the *training* data only, by stratified cross-validation
(:func:`cv_trajectories`): each training recording is streamed against a model of the
other folds, which gives held-out belief trajectories. From them

- the temperature T minimises the mean log loss (each recording weighs the same, whatever
  its number of columns);
- the decision threshold τ is the smallest top belief at which "decide at the first
  column whose top belief reaches τ" is right in at least ``target_precision`` of the
  held-out recordings that decide (``docs/spec-notes.md``, "Calibrated prediction");
- per class, the similarity floor is a low quantile of the whole-chain similarity of
  held-out recordings of that class to it; a recording whose best class scores below that
  class' floor is "unknown" (an action the model was not trained on).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.optimize import minimize_scalar
from sklearn.model_selection import StratifiedKFold

from esec.chain import N_PAIRS, Chain, sec_from_chain
from esec.compare import column_d_from_cells
from esec.errors import DatasetError
from esec.learn.classify import ChainClassifier

__all__ = [
    "UNKNOWN",
    "Calibration",
    "CurvePoint",
    "Trajectory",
    "belief_from_scores",
    "calibration_from_trajectories",
    "curve_from_trajectories",
    "cv_trajectories",
    "decision_index",
    "prefix_scores",
]

Floats = npt.NDArray[np.float64]

#: The answer for a recording of an action the model was not trained on.
UNKNOWN = "unknown"


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One held-out recording: per-class prefix similarities after each column
    ``scores (k, C)``, the frames at which the columns became known, and the whole-chain
    best similarity per class ``final (C,)``."""

    true: int  # class index
    scores: Floats
    frames: tuple[int, ...]
    final: Floats
    first: int
    last: int


def belief_from_scores(scores: Floats, temperature: float) -> Floats:
    """Probabilities ``(k, C)`` from per-class prefix similarities ``(k, C)`` (module
    docstring): row k is the belief after k + 1 columns."""
    k = np.arange(1, scores.shape[0] + 1, dtype=np.float64)[:, None]
    z = k * np.asarray(scores, dtype=np.float64) / (100.0 * temperature)
    z -= z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return np.asarray(e / e.sum(axis=1, keepdims=True), dtype=np.float64)


def decision_index(belief: Floats, threshold: float) -> int | None:
    """The first row whose top belief reaches ``threshold`` (None: never)."""
    hit = np.flatnonzero(belief.max(axis=1) >= threshold)
    return int(hit[0]) if hit.size else None


def prefix_scores(model: ChainClassifier, chain: Chain) -> Floats:
    """Per-class best prefix similarity ``(k, C)`` after each of the chain's k columns,
    the scores :class:`~esec.learn.predict.PredictionStream` reports, for all columns at
    once (the same sums of eq. 4 over the first k columns)."""
    stack = model.stack_
    m = chain.matrix if not model.sec or chain.sec else sec_from_chain(chain).matrix
    n = m.shape[1]
    d = np.stack([
        column_d_from_cells(m[:, c], stack.cells[:, min(c, stack.width - 1), :])
        for c in range(n)
    ]) if n else np.zeros((0, stack.size))
    sims = (1.0 - np.cumsum(d, axis=0) / (N_PAIRS * np.arange(1, n + 1)[:, None])) * 100.0
    out = np.full((n, len(model.classes_)), -np.inf)
    for ci in range(len(model.classes_)):
        members = model.label_codes_ == ci
        if members.any():
            out[:, ci] = sims[:, members].max(axis=1)
    return out


def cv_trajectories(
    chains: Sequence[Chain], labels: Sequence[str], classes: Sequence[str], sec: bool,
    n_splits: int, random_state: int,
) -> list[Trajectory]:
    """Held-out belief trajectories of every training chain by stratified ``n_splits``-fold
    cross-validation on the training chains alone."""
    y = np.array(labels, dtype=np.str_)
    counts = {c: int(np.sum(y == c)) for c in classes}
    few = [c for c, n in counts.items() if n < 2]
    if few:
        raise DatasetError(
            f"calibrated rule: class {few[0]!r} has {counts[few[0]]} training recording; "
            "its belief is fitted by cross-validation and needs at least 2 "
            "(use the thesis' rule)"
        )
    k = max(2, min(int(n_splits), min(counts.values())))
    folds = StratifiedKFold(n_splits=k, shuffle=True, random_state=random_state)
    index = {c: i for i, c in enumerate(classes)}
    out: list[Trajectory] = []
    for train, test in folds.split(np.zeros(len(y)), y):
        model = ChainClassifier(sec=sec).fit([chains[i] for i in train], y[train].tolist())
        cols = [index[str(c)] for c in model.classes_]
        for i in test:
            chain = chains[i]
            rows = np.full((chain.n_columns, len(classes)), -np.inf)
            rows[:, cols] = prefix_scores(model, chain)
            final = np.full(len(classes), -np.inf)
            whole = model.classify(chain).scores
            final[cols] = [whole[str(m)] for m in model.classes_]
            out.append(Trajectory(
                index[str(y[i])], rows, tuple(chain.accepted_frames), final,
                chain.frames[0] if chain.n_columns else 0,
                chain.accepted_frames[-1] if chain.n_columns else 0,
            ))
    return out


@dataclass(frozen=True)
class Calibration:
    """The fitted belief and decision: temperature, threshold, per-class floors (percent
    similarity) and the held-out precision the threshold reached."""

    temperature: float
    threshold: float
    floors: tuple[float, ...]
    cv_precision: float | None


def _log_loss(trajs: Sequence[Trajectory], temperature: float) -> float:
    total = 0.0
    for t in trajs:
        p = belief_from_scores(t.scores, temperature)[:, t.true]
        total += float(-np.mean(np.log(np.clip(p, 1e-12, 1.0))))
    return total / max(1, len(trajs))


def _fit_temperature(trajs: Sequence[Trajectory]) -> float:
    res = minimize_scalar(
        lambda lt: _log_loss(trajs, float(np.exp(lt))), bounds=(np.log(1e-3), np.log(1e2)),
        method="bounded", options={"xatol": 1e-3},
    )
    return float(np.exp(res.x))


def _precision(trajs: Sequence[Trajectory], beliefs: Sequence[Floats], tau: float
               ) -> tuple[int, int]:
    right = decided = 0
    for t, b in zip(trajs, beliefs, strict=True):
        d = decision_index(b, tau)
        if d is None:
            continue
        decided += 1
        right += int(np.argmax(b[d])) == t.true
    return right, decided


def calibration_from_trajectories(
    trajs: Sequence[Trajectory], n_classes: int, target_precision: float, floor_quantile: float
) -> Calibration:
    """Temperature, threshold and floors from held-out trajectories (module docstring)."""
    temperature = _fit_temperature(trajs)
    beliefs = [belief_from_scores(t.scores, temperature) for t in trajs]
    # Candidate thresholds: every top belief seen, in increasing order; the smallest one
    # whose held-out precision reaches the target wins (earliest decisions).
    tops = np.unique(np.concatenate([b.max(axis=1) for b in beliefs]))
    tops = tops[tops >= 1.0 / n_classes]
    threshold, reached = 1.0, None
    for tau in tops:
        right, decided = _precision(trajs, beliefs, float(tau))
        if decided and right / decided >= target_precision:
            threshold, reached = float(tau), right / decided
            break
    floors = []
    for c in range(n_classes):
        own = np.array([t.final[c] for t in trajs if t.true == c and np.isfinite(t.final[c])])
        floors.append(float(np.quantile(own, floor_quantile)) if own.size else 0.0)
    return Calibration(temperature, threshold, tuple(floors), reached)


@dataclass(frozen=True)
class CurvePoint:
    """Earliness against correctness at one threshold: the share of recordings decided
    right (at the threshold or, never reaching it, at the end) and the mean P_F of the
    right decisions."""

    threshold: float
    predicted_correctly: float
    prediction_power_mean: float | None
    decided_early: float  # share of recordings whose belief reached the threshold


def curve_from_trajectories(
    beliefs: Sequence[tuple[int, Floats, Sequence[int], int, int, int]],
    thresholds: Sequence[float],
) -> list[CurvePoint]:
    """For each threshold: ``beliefs`` holds per recording (true class, belief (k, C),
    column frames, first, last, class at the end)."""
    from esec.learn.predict import prediction_power

    out = []
    n = max(1, len(beliefs))
    for tau in thresholds:
        right, early, powers = 0, 0, []
        for true, b, frames, first, last, end_class in beliefs:
            d = decision_index(b, tau) if b.size else None
            if d is None:
                label, power = end_class, 0.0
            else:
                early += 1
                label, power = int(np.argmax(b[d])), prediction_power(frames[d], first, last)
            if label == true:
                right += 1
                powers.append(power)
        out.append(CurvePoint(float(tau), right / n,
                              float(np.mean(powers)) if powers else None, early / n))
    return out
