"""The recognisers follow scikit-learn's estimator contract: ``__init__`` only stores its
parameters (so ``clone`` and ``set_params`` work), ``fit`` validates and returns ``self``,
learned attributes end in ``_`` and an unfitted model raises sklearn's NotFittedError."""

from __future__ import annotations

import subprocess
import sys
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.model_selection import StratifiedShuffleSplit

from esec.baselines.hmm import HMMClassifier, HMMMethod
from esec.chain import Chain
from esec.errors import DatasetError, ParameterError
from esec.learn.chain_method import ChainMethod
from esec.learn.classify import ChainClassifier
from esec.learn.evaluate import evaluate
from esec.learn.predict import OnlinePredictor
from esec.learn.registry import METHODS, method_factory
from esec.learn.samples import Sample
from esec.learn.splits import PerClassShuffleSplit, monte_carlo_splits
from esec.params import Params
from learn_helpers import C0, C1, C2, C3, C4, chain_of

CHAINS = [
    chain_of([C0, C1, C2], "a1"),
    chain_of([C0, C1, C2, C4], "a2"),
    chain_of([C0, C1, C3], "b1"),
    chain_of([C0, C1, C3, C4], "b2"),
]
LABELS = ["a", "a", "b", "b"]


def _samples() -> list[Sample]:
    return [
        Sample(f"{c.name}.json", lab, Chain(c.matrix, (0, 10, 20, 30)[: c.n_columns]),
               0, 40, 41, 10.0)
        for c, lab in zip(CHAINS, LABELS, strict=True)
    ]


ESTIMATORS: list[tuple[Callable[[], Any], Callable[[], tuple[Any, Any]], str]] = [
    (lambda: ChainClassifier(sec=True), lambda: (CHAINS, LABELS), "sec"),
    (lambda: OnlinePredictor(sec=False, params=Params(prediction_margin=1.0)),
     lambda: (CHAINS, LABELS), "params"),
    (lambda: ChainMethod(sec=False, denoise="greedy"), lambda: (_samples(), None), "denoise"),
    (lambda: HMMClassifier(n_states=3, n_iter=2), None, "n_states"),
    (lambda: HMMMethod(HMMClassifier(n_states=3)), None, "classifier"),
]


@pytest.mark.parametrize(("make", "_data", "param"), ESTIMATORS)
def test_clone_and_set_params_round_trip(make: Callable[[], Any], _data: Any, param: str) -> None:
    est = make()
    twin = clone(est)
    assert type(twin) is type(est) and twin is not est
    assert twin.get_params(deep=False).keys() == est.get_params(deep=False).keys()
    assert repr(twin.get_params(deep=False)) == repr(est.get_params(deep=False))
    value = est.get_params()[param]
    assert est.set_params(**{param: value}) is est


@pytest.mark.parametrize(
    ("make", "data"), [(m, d) for m, d, _ in ESTIMATORS if d is not None]
)
def test_fit_returns_self_and_unfitted_raises_not_fitted(
    make: Callable[[], Any], data: Callable[[], tuple[Any, Any]]
) -> None:
    x, y = data()
    est = make()
    with pytest.raises(NotFittedError):
        est.predict(x)
    assert est.fit(x, y) is est
    assert list(est.classes_) == ["a", "b"]
    fitted = [k for k in vars(est) if k.endswith("_") and not k.startswith("_")]
    assert fitted, "learned attributes end in _"
    assert len(est.predict(x)) == len(x)
    # A clone of a fitted estimator is unfitted again.
    with pytest.raises(NotFittedError):
        clone(est).predict(x)


def test_invalid_parameters_fail_at_fit_not_at_construction() -> None:
    bad = ChainMethod(denoise="smooth")  # stored as given
    assert clone(bad).denoise == "smooth"
    with pytest.raises(ParameterError, match="smooth"):
        bad.fit(_samples())


def test_online_predictor_predict_is_the_early_decision_label() -> None:
    model = OnlinePredictor().fit(CHAINS, LABELS)
    query = chain_of([C0, C1, C3], frames=[0, 10, 20])
    early = model.predict_early(query, 0, 30)
    assert (early.label, early.decision_column) == ("b", 3)
    assert model.predict([query]).tolist() == ["b"]
    assert model.score([query], ["a"]) == 0.0


def test_registry_is_explicit_and_importing_it_does_not_load_the_baseline() -> None:
    code = (
        "import sys; from esec.learn.registry import METHODS; "
        "assert sorted(METHODS) == ['esec', 'hmm', 'sec'], sorted(METHODS); "
        "assert 'esec.baselines' not in sys.modules; print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert not METHODS["hmm"].denoisable and METHODS["esec"].denoisable
    with pytest.raises(ParameterError, match="lstm"):
        method_factory("lstm")
    with pytest.raises(ParameterError, match="no denoiser"):
        method_factory("hmm", "greedy")


# -- the thesis' Monte Carlo split (ch. 5: 20 repetitions, 20 of 30 per class train) --

def _per_class(y: np.ndarray, idx: np.ndarray) -> list[int]:
    return [int(np.sum(y[idx] == c)) for c in sorted(set(y.tolist()))]


def test_thesis_split_is_twenty_train_ten_test_per_class_like_sklearn() -> None:
    y = np.array([c for c in ("put", "push", "shake") for _ in range(30)])
    splitter = PerClassShuffleSplit(20, train_size=20, test_size=10, random_state=0)
    ours = list(splitter.split(None, y))
    assert len(ours) == 20
    sss = StratifiedShuffleSplit(n_splits=20, train_size=60, test_size=30, random_state=0)
    for (train, test), (s_train, s_test) in zip(ours, sss.split(np.zeros(len(y)), y), strict=True):
        assert _per_class(y, train) == _per_class(y, s_train) == [20, 20, 20]
        assert _per_class(y, test) == _per_class(y, s_test) == [10, 10, 10]
        assert not set(train.tolist()) & set(test.tolist())


def test_per_class_counts_stay_fixed_where_stratified_shuffle_split_varies() -> None:
    y = np.array([c for c in "abc" for _ in range(5)])
    ours = {tuple(_per_class(y, tr)) for tr, _ in monte_carlo_splits(y.tolist(), 6, 0.5, 0)}
    assert ours == {(2, 2, 2)}  # round(0.5 · 5) = 2 for every class, every repetition
    theirs = {
        tuple(_per_class(y, tr))
        for tr, _ in StratifiedShuffleSplit(6, train_size=0.5, random_state=0).split(y, y)
    }
    assert len(theirs) > 1


def test_splits_are_seeded_and_differ_between_repetitions() -> None:
    y = [c for c in "ab" for _ in range(9)]
    one = monte_carlo_splits(y, 3, 2 / 3, seed=4)
    two = monte_carlo_splits(y, 3, 2 / 3, seed=4)
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(one, two, strict=True))
    assert not np.array_equal(one[0][0], one[1][0])
    with pytest.raises(DatasetError, match=r"class 'c'.*at least 2"):
        monte_carlo_splits([*y, "c"], 2)
    with pytest.raises(ParameterError):
        monte_carlo_splits(y, 0)


def test_evaluate_on_one_class_warns_of_nothing() -> None:
    # A data set of one class gives a 1 x 1 confusion matrix; scikit-learn's warning about
    # it is for callers that pass no labels, and must not reach the user.
    one = [s for s in _samples() if s.label == _samples()[0].label]
    assert len(one) >= 2
    splits = [(np.array([0]), np.array([1])), (np.array([1]), np.array([0]))]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ev = evaluate(one, method_factory("esec", rule="thesis"), splits)
    assert ev.confusion.shape == (1, 1) and ev.confusion.sum() == 2


def test_evaluate_reports_progress_and_prints_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    samples = _samples()
    calls: list[tuple[str, int, int]] = []
    splits = [(np.array([0, 2]), np.array([1, 3])), (np.array([1, 3]), np.array([0, 2]))]
    ev = evaluate(samples, method_factory("esec", rule="thesis"), splits,
                  lambda label, d, t: calls.append((label, d, t)), "ev")
    assert calls == [("ev", k, 4) for k in range(5)]
    assert capsys.readouterr() == ("", "")
    # Confusion rows are true classes, columns predicted, pooled over both splits.
    assert ev.confusion.sum() == 4
    assert ev.confusion.tolist() == [
        [sum(r.label == "a" for r in ev.results if r.true_label == "a"),
         sum(r.label == "b" for r in ev.results if r.true_label == "a")],
        [sum(r.label == "a" for r in ev.results if r.true_label == "b"),
         sum(r.label == "b" for r in ev.results if r.true_label == "b")],
    ]
