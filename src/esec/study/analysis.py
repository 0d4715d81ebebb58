"""Analysis of the human prediction study (thesis ch. 5, §5.0.6-5.0.7, Figs. 5.7-5.15).

*Predictability* of a correct trial: ``100 × (1 − max(0, time − motor) / duration)``, with
``duration`` the scene's length (first to last frame) and ``motor`` the motor reaction time
(0.3 s, thesis §5.0.7; 0 gives the uncorrected figures of Fig. 5.12). A press after the end
of the scene gives 0 (the thesis: "0% means prediction happened exactly when the displayed
action has ended"), never a negative value.

*Low performers* (thesis Fig. 5.7: one of 50 removed for "a significant number of
mistakes"): a participant whose error rate (wrong answers / answers) is above
``Q3 + max(removal_iqr_factor × IQR, removal_min_excess)`` of all participants' error
rates is removed from everything below. Tukey's far-out fence (factor 3) flags only a
participant far from the rest; the minimum excess keeps a group in which nearly everyone is
perfect (IQR 0) from losing whoever made one mistake.

Per action, over the kept participants: ``trials`` (their answers on scenes of the action),
``accuracy`` (fraction right), ``predictability_mean`` (mean over their correct trials) and
``predictability_median`` (the median over participants of each one's median over their
correct trials, as Figs. 5.10-5.13 plot); the same two over all actions.

*Decision column* (Fig. 5.14): the time of a correct answer less the motor time, placed on
the scene's ESEC: the number of event columns that had started by then. With a trained
classifier, ESEC's own decision column on the same scene is subtracted (0 = the same column
as the algorithm, +1 = one column later) and ESEC's predictability on the scene is computed
with the same formula (motor time 0: the algorithm has no button to press).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from statistics import mean, median, pstdev
from typing import Any, Final

import numpy as np

from esec.chain import Chain, chain_from_recording
from esec.errors import ParameterError, StudyError
from esec.learn.classify import ChainClassifier
from esec.params import Params
from esec.study.results import Trial
from esec.study.scenes import SceneCatalogue, action_key
from esec.viz.matrix import column_times
from esec.viz.predict import timed_prediction

__all__ = [
    "AnalysisParams",
    "StudyAnalysis",
    "analyse",
    "decision_column",
    "low_performers",
    "predictability",
]

#: Bin width of the per-person histograms in predictability points (thesis Fig. 5.10: 3).
HISTOGRAM_BIN: Final = 3.0


@dataclass(frozen=True)
class AnalysisParams:
    """The analysis' thresholds (module docstring; ``docs/spec-notes.md``, "Study")."""

    #: Motor reaction time subtracted from every human time, seconds (thesis §5.0.7: 0.3).
    motor_time: float = 0.3
    #: Removal fence: error rate above Q3 + factor × IQR of all participants' rates.
    removal_iqr_factor: float = 3.0
    #: ... and at least this far (error-rate fraction) above Q3.
    removal_min_excess: float = 0.10

    def __post_init__(self) -> None:
        for name in ("motor_time", "removal_iqr_factor", "removal_min_excess"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0:
                raise ParameterError(f"{name}: expected a number >= 0, got {v!r}")


def predictability(time: float, duration: float, motor: float) -> float:
    """``100 × (1 − max(0, time − motor) / duration)``, at least 0 (module docstring)."""
    if duration <= 0:
        raise ParameterError(f"scene duration must be > 0 s, got {duration}")
    return max(0.0, 100.0 * (1.0 - max(0.0, time - motor) / duration))


def low_performers(
    error_rates: Mapping[str, float], params: AnalysisParams
) -> list[str]:
    """Participants whose error rate is above the fence (module docstring), by id."""
    if not error_rates:
        return []
    q1, q3 = (float(v) for v in np.percentile(list(error_rates.values()), [25, 75]))
    fence = q3 + max(params.removal_iqr_factor * (q3 - q1), params.removal_min_excess)
    return sorted(p for p, r in error_rates.items() if r > fence + 1e-12)


def decision_column(starts: Sequence[float], time: float) -> int:
    """1-based index of the last column that had started by ``time`` (0: none yet)."""
    return int(np.searchsorted(np.asarray(starts, dtype=np.float64), time + 1e-9, "right"))


def _median(values: Sequence[float]) -> float | None:
    return float(median(values)) if values else None


def _mean(values: Sequence[float]) -> float | None:
    return float(mean(values)) if values else None


def _learning(by_k: Mapping[int, Sequence[float]]) -> list[dict[str, float | int]]:
    return [{"trial": k, "n": len(v), "predictability_mean": float(mean(v)),
             "predictability_std": float(pstdev(v))} for k, v in sorted(by_k.items())]


@dataclass(frozen=True)
class StudyAnalysis:
    """Everything :func:`analyse` found; :meth:`to_dict` is the ``--json`` output."""

    participants: tuple[str, ...]
    removed: tuple[str, ...]
    params: AnalysisParams
    actions: tuple[str, ...]
    per_action: Mapping[str, Mapping[str, Any]]
    predictability_mean: float | None
    predictability_median: float | None
    error_rates: Mapping[str, float]
    speed: Mapping[str, float | None]  # each participant's mean predictability (Fig. 5.7)
    person_medians: Mapping[str, Mapping[str, float]]  # action -> participant -> median
    learning: Mapping[str, list[dict[str, float | int]]]  # action or "all" -> per trial k
    human_columns: Mapping[str, Mapping[int, int]]  # action -> column (or offset) -> count
    columns_relative: bool  # True: human_columns holds offsets from ESEC's column
    esec: Mapping[str, Mapping[str, Any]] | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)

    def histogram(self, action: str) -> dict[float, int]:
        """Fig. 5.10: number of participants per bin of width 3 of their medians."""
        counts: dict[float, int] = {}
        for v in self.person_medians.get(action, {}).values():
            lo = math.floor(v / HISTOGRAM_BIN) * HISTOGRAM_BIN
            counts[lo] = counts.get(lo, 0) + 1
        return dict(sorted(counts.items()))

    def to_dict(self) -> dict[str, Any]:
        """The analysis on the library's percent scale; the command line's ``--json``
        turns every ``predictability_*`` and ``person_medians`` value into a fraction."""
        out: dict[str, Any] = {
            "participants": list(self.participants),
            "removed": list(self.removed),
            "motor_time_s": self.params.motor_time,
            "per_action": {a: dict(v) for a, v in self.per_action.items()},
            "predictability_mean": self.predictability_mean,
            "predictability_median": self.predictability_median,
            "removal_rule": {
                "error_rates": dict(self.error_rates),
                "iqr_factor": self.params.removal_iqr_factor,
                "min_excess": self.params.removal_min_excess,
            },
            "learning_effect": {a: v for a, v in self.learning.items()},
            "person_medians": {a: dict(v) for a, v in self.person_medians.items()},
            "decision_columns": {
                "relative_to_esec": self.columns_relative,
                "per_action": {a: {str(k): n for k, n in sorted(v.items())}
                               for a, v in self.human_columns.items()},
            },
        }
        if self.esec is not None:
            out["esec"] = {a: dict(v) for a, v in self.esec.items()}
        return out


@dataclass(frozen=True)
class _EsecScene:
    label: str
    column: int
    time: float


def analyse(
    trials: Sequence[Trial],
    catalogue: SceneCatalogue,
    params: AnalysisParams | None = None,
    model: ChainClassifier | None = None,
    chain_params: Params | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> StudyAnalysis:
    """The study's figures from its trials (module docstring). ``model``, a classifier
    trained on other recordings, adds ESEC's decisions; ``progress(label, done, total)``
    is called as scenes are extracted."""
    p = params if params is not None else AnalysisParams()
    if not trials:
        raise StudyError(str(catalogue.root), 0, "no trials to analyse")
    by: dict[str, list[Trial]] = {}
    for t in trials:
        by.setdefault(t.participant, []).append(t)
    for ts in by.values():
        ts.sort(key=lambda t: t.index)
    rates = {pid: sum(not t.correct for t in ts) / len(ts) for pid, ts in by.items()}
    removed = low_performers(rates, p)
    kept = sorted(pid for pid in by if pid not in removed)

    def score(t: Trial) -> float:
        return predictability(t.time, catalogue.scene(t.scene).duration, p.motor_time)

    actions = tuple(a for a in catalogue.actions if any(
        action_key(t.action) == action_key(a) for pid in kept for t in by[pid]))
    per_action: dict[str, dict[str, Any]] = {}
    person_medians: dict[str, dict[str, float]] = {}
    learning: dict[str, list[dict[str, float | int]]] = {}
    pooled_by_k: dict[int, list[float]] = {}
    all_scores: list[float] = []
    all_medians: list[float] = []
    for a in actions:
        scores: list[float] = []
        n_trials = n_right = 0
        medians: dict[str, float] = {}
        by_k: dict[int, list[float]] = {}
        for pid in kept:
            mine = [t for t in by[pid] if action_key(t.action) == action_key(a)]
            n_trials += len(mine)
            right = []
            for k, t in enumerate(mine, start=1):
                if t.correct:
                    s = score(t)
                    right.append(s)
                    by_k.setdefault(k, []).append(s)
                    pooled_by_k.setdefault(k, []).append(s)
            n_right += len(right)
            scores.extend(right)
            if right:
                medians[pid] = float(median(right))
        per_action[a] = {
            "trials": n_trials,
            "accuracy": n_right / n_trials if n_trials else None,
            "predictability_mean": _mean(scores),
            "predictability_median": _median(list(medians.values())),
        }
        person_medians[a] = medians
        learning[a] = _learning(by_k)
        all_scores.extend(scores)
    learning["all"] = _learning(pooled_by_k)
    speed: dict[str, float | None] = {}
    for pid in sorted(by):
        right = [score(t) for t in by[pid] if t.correct]
        speed[pid] = _mean(right)
        if pid in kept and right:
            all_medians.append(float(median(right)))

    # Decision columns need each answered scene's ESEC (and, with a model, ESEC's decision).
    sids = sorted({t.scene for pid in kept for t in by[pid]})
    chains: dict[str, Chain] = {}
    esec_scene: dict[str, _EsecScene] = {}
    for i, sid in enumerate(sids):
        rec = catalogue.recording(sid)
        chain = chain_from_recording(rec, chain_params)
        chains[sid] = chain
        if model is not None:
            tp = timed_prediction(model, rec, chain, chain_params)
            esec_scene[sid] = _EsecScene(tp.label, tp.column, tp.time)
        if progress is not None:
            progress("extracting scenes", i + 1, len(sids))
    starts = {sid: column_times(c, catalogue.recording(sid)) for sid, c in chains.items()}
    columns: dict[str, dict[int, int]] = {}
    for a in actions:
        hist: dict[int, int] = {}
        for pid in kept:
            for t in by[pid]:
                if not t.correct or action_key(t.action) != action_key(a):
                    continue
                col = decision_column(starts[t.scene], max(0.0, t.time - p.motor_time))
                if model is not None:
                    col -= esec_scene[t.scene].column
                hist[col] = hist.get(col, 0) + 1
        columns[a] = hist

    esec: dict[str, dict[str, Any]] | None = None
    if model is not None:
        esec = {}
        for a in actions:
            shown = [s for s in sids if action_key(catalogue.scene(s).label) == action_key(a)]
            hits = [s for s in shown if action_key(esec_scene[s].label) == action_key(a)]
            vals = [predictability(esec_scene[s].time, catalogue.scene(s).duration, 0.0)
                    for s in hits]
            esec[a] = {
                "scenes": len(shown),
                "accuracy": len(hits) / len(shown) if shown else None,
                "predictability_mean": _mean(vals),
                "predictability_median": _median(vals),
                "human_predictability_median": per_action[a]["predictability_median"],
            }

    return StudyAnalysis(
        participants=tuple(kept), removed=tuple(removed), params=p, actions=actions,
        per_action=per_action, predictability_mean=_mean(all_scores),
        predictability_median=_median(all_medians), error_rates=rates, speed=speed,
        person_medians=person_medians, learning=learning, human_columns=columns,
        columns_relative=model is not None, esec=esec,
    )
