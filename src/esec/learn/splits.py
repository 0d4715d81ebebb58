"""The thesis' Monte Carlo cross-validation split (ch. 5: in each of 20 repetitions, 20 of
the 30 recordings of every class train and the other 10 test), as a scikit-learn splitter.

:class:`PerClassShuffleSplit` draws *per class* a fixed number of training and test
samples. scikit-learn's :class:`~sklearn.model_selection.StratifiedShuffleSplit` gives the
same counts on balanced data but allocates a *total* size proportionally: with 5, 5 and 5
recordings and ``train_size=0.5`` one class gets 3 training recordings in one repetition
and another class in the next, and "20 train / 10 test per class" cannot be asked for when
classes differ in size (``docs/spec-notes.md``, "Monte Carlo split"). The splitter follows
sklearn's splitter API (``split``, ``get_n_splits``), so it works with ``cross_validate``.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from sklearn.utils import check_random_state

from esec.errors import DatasetError, ParameterError

__all__ = ["PerClassShuffleSplit", "Split", "monte_carlo_splits"]

Indices = npt.NDArray[np.intp]
Split = tuple[Indices, Indices]


def _check_size(name: str, value: float | int | None, allow_none: bool) -> None:
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(
            f"{name}: expected an integer >= 1 or a fraction in (0, 1), got {value!r}"
        )
    if isinstance(value, int) and value < 1:
        raise ParameterError(f"{name}: expected an integer >= 1, got {value}")
    if isinstance(value, float) and not 0.0 < value < 1.0:
        raise ParameterError(f"{name}: expected a fraction in (0, 1), got {value}")


class PerClassShuffleSplit:
    """Repeated random splits with fixed per-class counts (thesis ch. 5).

    ``train_size``: per class, an integer N or a fraction f (then ``round(f·n_c)``, at
    least 1 and at most ``n_c − 1``). ``test_size``: per class, an integer M, a fraction,
    or ``None`` for all recordings not used for training. ``random_state`` as in sklearn.
    """

    def __init__(
        self,
        n_splits: int = 20,
        *,
        train_size: float | int = 2 / 3,
        test_size: float | int | None = None,
        random_state: int | np.random.RandomState | None = None,
    ) -> None:
        self.n_splits = n_splits
        self.train_size = train_size
        self.test_size = test_size
        self.random_state = random_state

    def get_n_splits(self, X: Any = None, y: Any = None, groups: Any = None) -> int:
        return int(self.n_splits)

    def _counts(self, n: int, label: str) -> tuple[int, int]:
        if n < 2:
            raise DatasetError(
                f"class {label!r}: expected at least 2 recordings for a train/test split, "
                f"got {n}"
            )
        if isinstance(self.train_size, float):
            k = min(n - 1, max(1, round(self.train_size * n)))
        else:
            k = int(self.train_size)
        if self.test_size is None:
            m = n - k
        elif isinstance(self.test_size, float):
            m = max(1, round(self.test_size * n))
        else:
            m = int(self.test_size)
        if k + m > n or m < 1:
            raise DatasetError(
                f"class {label!r}: expected at least {k + max(m, 1)} recordings for {k} "
                f"training and {max(m, 1)} test recordings, got {n}"
            )
        return k, m

    def split(
        self, X: Any, y: Sequence[str] | npt.ArrayLike, groups: Any = None
    ) -> Iterator[Split]:
        """Yield ``(train, test)`` index arrays (sorted) for each repetition."""
        n = self.n_splits
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ParameterError(f"repetitions: expected an integer >= 1, got {n!r}")
        _check_size("train size", self.train_size, allow_none=False)
        _check_size("test size", self.test_size, allow_none=True)
        labels = np.asarray(y).astype(str)
        classes = sorted(set(labels.tolist()))
        by_class = {c: np.flatnonzero(labels == c) for c in classes}
        counts = {c: self._counts(idx.size, c) for c, idx in by_class.items()}
        rng = check_random_state(self.random_state)
        for _ in range(self.n_splits):
            train: list[Indices] = []
            test: list[Indices] = []
            for c in classes:
                k, m = counts[c]
                idx = rng.permutation(by_class[c])
                train.append(idx[:k])
                test.append(idx[k : k + m])
            yield (
                np.sort(np.concatenate(train)).astype(np.intp),
                np.sort(np.concatenate(test)).astype(np.intp),
            )


def monte_carlo_splits(
    labels: Sequence[str], repetitions: int = 20, train_fraction: float = 2 / 3, seed: int = 0
) -> list[Split]:
    """The thesis' evaluation splits: ``repetitions`` times, ``round(train_fraction · n_c)``
    recordings of every class train and the rest test (ch. 5: 20 of 30 per class)."""
    if not isinstance(train_fraction, int | float) or not 0 < train_fraction < 1:
        raise ParameterError(f"train fraction: expected a number in (0, 1), got {train_fraction}")
    splitter = PerClassShuffleSplit(
        repetitions, train_size=float(train_fraction), random_state=seed
    )
    return list(splitter.split(None, list(labels)))
