"""Evaluation of recognition and prediction: Monte Carlo cross-validation (thesis §5.3,
§5.4.2; chapter 5: 20 repetitions, 2/3 of each class for training) or fixed train/test sets.

A *method* turns training samples into a model that classifies a whole test sample and
predicts it online. Methods are registered by name in :data:`METHODS` (ESEC and SEC here;
the HMM baseline registers itself from :mod:`esec.baselines`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from esec.chain import Chain
from esec.denoise import CausalDenoiser, check_denoiser, denoise_chain
from esec.errors import DatasetError, ParameterError
from esec.fileio import Progress
from esec.grammar import Grammar
from esec.learn.classify import ChainClassifier, Classification
from esec.learn.predict import Prediction, prediction_from_chain
from esec.learn.samples import Sample
from esec.params import Params

__all__ = [
    "METHODS",
    "ChainMethod",
    "Evaluation",
    "Method",
    "MethodPrediction",
    "chain_method",
    "denoised_stream",
    "evaluate",
    "evaluate_methods",
    "library_grammar",
    "library_samples",
    "method_from_name",
    "monte_carlo_splits",
]

Floats = npt.NDArray[np.float64]

@dataclass(frozen=True)
class MethodPrediction:
    label: str
    decision_frame: int
    prediction_power: float
    decision_column: int | None = None

class Method(Protocol):
    """What :func:`evaluate` needs of a method."""

    name: str

    def fit(self, samples: Sequence[Sample]) -> Method: ...

    def classify(self, sample: Sample) -> str: ...

    def predict(self, sample: Sample) -> MethodPrediction: ...

@functools.cache
def library_grammar() -> Grammar:
    """The grammar of Appendix A learned from the theoretical library (cached)."""
    from esec.library import library_chains

    return Grammar().fit(library_chains())


def denoised_stream(chain: Chain, denoiser: CausalDenoiser) -> Chain:
    """``chain`` corrected column by column as a stream would be (causal: no look-ahead);
    each corrected column keeps the frames of the observed column that produced it."""
    cols: list[npt.NDArray[np.int8]] = []
    frames: list[int] = []
    accepted: list[int] = []
    for c in range(chain.n_columns):
        out = denoiser.push(chain.matrix[:, c])
        if out is not None:
            cols.append(out)
            frames.append(chain.frames[c])
            accepted.append(chain.accepted_frames[c])
    if not cols:
        return chain
    return Chain(np.stack(cols, axis=1), tuple(frames), tuple(accepted), chain.roles, chain.name)


class ChainMethod:
    """ESEC (or, with ``sec``, SEC) nearest-chain classification and online prediction,
    optionally after grammar denoising (``greedy``: thesis §4.6; ``viterbi``).

    Training chains are denoised offline. A test chain is denoised offline for whole-chain
    classification and causally (column by column) for prediction, so that prediction never
    sees the future.
    """

    def __init__(self, sec: bool = False, denoise: str = "none",
                 params: Params | None = None) -> None:
        check_denoiser(denoise)
        self.sec = sec
        self.denoise = denoise
        self.params = params if params is not None else Params()
        self.name = ("sec" if sec else "esec") + ("" if denoise == "none" else f"+{denoise}")

    def _offline(self, chain: Chain) -> Chain:
        if self.denoise == "none":
            return chain
        return denoise_chain(chain, library_grammar(), self.denoise).chain  # type: ignore[arg-type]

    def fit(self, samples: Sequence[Sample]) -> ChainMethod:
        self.model_ = ChainClassifier(sec=self.sec).fit(
            [self._offline(s.chain) for s in samples], [s.label for s in samples]
        )
        return self

    def classification(self, sample: Sample) -> Classification:
        """Label, best similarity and per-class scores of the whole (denoised) chain."""
        return self.model_.classify(self._offline(sample.chain))

    def prediction(self, sample: Sample) -> Prediction:
        """The online prediction over the causally denoised stream of columns."""
        chain = sample.chain
        if self.denoise != "none":
            chain = denoised_stream(
                chain, CausalDenoiser(library_grammar(), self.denoise)  # type: ignore[arg-type]
            )
        return prediction_from_chain(self.model_, chain, sample.first, sample.last, self.params)

    def classify(self, sample: Sample) -> str:
        return self.classification(sample).label

    def predict(self, sample: Sample) -> MethodPrediction:
        p = self.prediction(sample)
        return MethodPrediction(p.label, p.decision_frame, p.prediction_power, p.decision_column)

#: Registry of evaluation methods by name: a factory per method.
METHODS: dict[str, Callable[[], Method]] = {
    "esec": lambda: ChainMethod(sec=False),
    "sec": lambda: ChainMethod(sec=True),
}

def library_samples(names: Sequence[str] | None = None) -> list[Sample]:
    """The theoretical library's ideal chains as training samples (one per action; the
    label is the action's name). Only their chains are used."""
    from esec.library import load_library

    actions = load_library()
    chosen = list(actions) if names is None else list(names)
    out = []
    for name in chosen:
        chain = actions[name].chain
        n = chain.n_columns
        out.append(Sample(f"library:{name}", name, chain, 0, max(0, n - 1), n, 1.0))
    return out


def chain_method(name: str, denoise: str = "none", params: Params | None = None) -> ChainMethod:
    """An unfitted ESEC or SEC method (``params`` carries the prediction rule)."""
    if name not in ("esec", "sec"):
        raise ParameterError(f"method: expected esec or sec, got {name!r}")
    return ChainMethod(sec=name == "sec", denoise=denoise, params=params)


def method_from_name(
    name: str, denoise: str = "none", params: Params | None = None
) -> Callable[[], Method]:
    """A factory for the registered method ``name`` (``esec``, ``sec``, ``hmm``, ...)."""
    if name in ("esec", "sec"):
        sec = name == "sec"
        check_denoiser(denoise)
        return lambda: ChainMethod(sec=sec, denoise=denoise, params=params)
    if name not in METHODS:
        raise ParameterError(
            f"method: expected one of {', '.join(sorted(METHODS))}, got {name!r}"
        )
    return METHODS[name]


def monte_carlo_splits(
    labels: Sequence[str], repetitions: int = 20, train_fraction: float = 2 / 3, seed: int = 0
) -> list[tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]]:
    """Stratified random splits: in each repetition, ``round(train_fraction · n_c)`` samples
    of every class train and the rest test (thesis ch. 5: 20 of 30 per class)."""
    if repetitions < 1:
        raise ParameterError(f"repetitions: expected an integer >= 1, got {repetitions}")
    if not 0 < train_fraction < 1:
        raise ParameterError(f"train fraction: expected a number in (0, 1), got {train_fraction}")
    classes = sorted(set(labels))
    by_class = {c: np.flatnonzero(np.asarray(labels) == c) for c in classes}
    for c, idx in by_class.items():
        if idx.size < 2:
            raise DatasetError(
                f"class {c!r}: expected at least 2 recordings for a train/test split, "
                f"got {idx.size}"
            )
    rng = np.random.default_rng(seed)
    splits = []
    for _ in range(repetitions):
        train: list[int] = []
        test: list[int] = []
        for c in classes:
            idx = rng.permutation(by_class[c])
            k = min(idx.size - 1, max(1, round(train_fraction * idx.size)))
            train.extend(idx[:k].tolist())
            test.extend(idx[k:].tolist())
        splits.append((np.array(sorted(train), dtype=np.intp), np.array(sorted(test), np.intp)))
    return splits

@dataclass(frozen=True)
class Evaluation:
    """Results of one method over all splits (the ``--json`` keys via :meth:`to_json`)."""

    method: str
    classes: tuple[str, ...]
    confusion: npt.NDArray[np.int64]  # [true, predicted] counts of whole-chain classification
    n_tests: int
    correct_classified: int
    correct_predicted: int
    power_by_class: Mapping[str, tuple[float, ...]]  # P_F of the correct predictions
    predicted_by_class: Mapping[str, tuple[int, int]]  # (correct predictions, tests)

    def to_json(self) -> dict[str, Any]:
        def stats(values: Sequence[float]) -> tuple[float | None, float | None]:
            if not values:
                return None, None
            return float(np.mean(values)), float(np.median(values))

        all_power = [p for c in self.classes for p in self.power_by_class[c]]
        mean, median = stats(all_power)
        per_class: dict[str, Any] = {}
        for i, c in enumerate(self.classes):
            row = self.confusion[i]
            n = int(row.sum())
            ok, tests = self.predicted_by_class[c]
            m, md = stats(self.power_by_class[c])
            per_class[c] = {
                "tests": n,
                "accuracy": float(row[i] / n) if n else None,
                "predicted_correctly": ok / tests if tests else None,
                "prediction_power_mean": m,
                "prediction_power_median": md,
            }
        return {
            "method": self.method,
            "tests": self.n_tests,
            "accuracy": self.correct_classified / self.n_tests if self.n_tests else None,
            "predicted_correctly": (
                self.correct_predicted / self.n_tests if self.n_tests else None
            ),
            "prediction_power_mean": mean,
            "prediction_power_median": median,
            "per_class": per_class,
            "confusion": {
                "labels": list(self.classes),
                "matrix": self.confusion.astype(int).tolist(),
            },
        }

def evaluate(
    samples: Sequence[Sample],
    method: Callable[[], Method],
    splits: Sequence[tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]],
    progress_label: str = "",
) -> Evaluation:
    """Fit a fresh method on each split's training samples; classify and predict its test
    samples. Confusion counts and prediction powers are pooled over the splits."""
    if not samples:
        raise DatasetError("evaluate: expected at least one recording, got none")
    classes = tuple(sorted({s.label for s in samples}))
    index = {c: i for i, c in enumerate(classes)}
    confusion = np.zeros((len(classes), len(classes)), dtype=np.int64)
    power: dict[str, list[float]] = {c: [] for c in classes}
    predicted: dict[str, list[int]] = {c: [0, 0] for c in classes}
    correct_classified = correct_predicted = n_tests = 0
    name = ""
    bar = Progress(sum(len(test) for _, test in splits), progress_label or "evaluating")
    try:
        for train, test in splits:
            model = method().fit([samples[i] for i in train])
            name = model.name
            for i in test:
                s = samples[i]
                label = model.classify(s)
                if label not in index:  # a class absent from this data set's labels
                    raise DatasetError(f"{s.name}: method returned unknown class {label!r}")
                confusion[index[s.label], index[label]] += 1
                correct_classified += label == s.label
                p = model.predict(s)
                predicted[s.label][1] += 1
                if p.label == s.label:
                    correct_predicted += 1
                    predicted[s.label][0] += 1
                    if not math.isnan(p.prediction_power):
                        power[s.label].append(p.prediction_power)
                n_tests += 1
                bar.advance()
    finally:
        bar.close()
    return Evaluation(
        name,
        classes,
        confusion,
        n_tests,
        correct_classified,
        correct_predicted,
        {c: tuple(v) for c, v in power.items()},
        {c: (v[0], v[1]) for c, v in predicted.items()},
    )


def evaluate_methods(
    samples: Sequence[Sample],
    splits: Sequence[tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]],
    methods: Sequence[str],
    denoisers: Sequence[str] = ("none",),
    params: Params | None = None,
) -> dict[str, Any]:
    """Every named method on the same splits — the chain methods once per denoiser — as
    the issue-5 JSON: the first method's keys at the top and all under ``"methods"``."""
    factories = [
        (m, d, method_from_name(m, d, params))
        for m in methods
        for d in (denoisers if m in ("esec", "sec") else ("none",))
    ]  # built first, so that a wrong name fails before any work
    results: dict[str, Any] = {}
    for m, d, factory in factories:
        ev = evaluate(samples, factory, splits,
                      f"evaluating {m}" + ("" if d == "none" else f"+{d}"))
        results[ev.method] = ev.to_json()
    first = next(iter(results.values()))
    return {**first, "methods": results}
