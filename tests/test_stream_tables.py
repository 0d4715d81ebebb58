"""The stream's table lookups give the codes of the decision functions they stand for."""

from __future__ import annotations

import numpy as np
import pytest

from esec.evidence import _codes, _codes_step
from esec.params import PROFILES
from esec.relations import _SMALL, static_from_planes


@pytest.mark.parametrize("size", [1, 7, 64, 300])
def test_dynamic_table_gives_the_codes_of_every_combination(size: int) -> None:
    rng = np.random.default_rng(size)
    # Every combination of the six conditions, then random ones in a longer array.
    bits = (np.arange(64)[:, None] >> np.arange(5, -1, -1)) & 1 == 1
    conds = [np.concatenate((bits[:, k], rng.random(size) < 0.5)) for k in range(6)]
    expected = _codes(*conds)
    got = _codes_step(*conds)
    assert got.dtype == expected.dtype
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_static_small_arrays_agree_with_the_large_array_path(profile: str) -> None:
    params = PROFILES[profile]
    rng = np.random.default_rng(3)
    n = 2000
    lo = rng.integers(0, 5, (3, n)) * 0.1
    a = np.concatenate((lo, lo + rng.integers(0, 4, (3, n)) * 0.1))
    lo = rng.integers(0, 5, (3, n)) * 0.1
    b = np.concatenate((lo, lo + rng.integers(0, 4, (3, n)) * 0.1))
    b[:, ::7] = a[:, ::7]  # equal boxes
    a[0, ::11] = np.nan  # an invisible object
    touch = rng.random(n) < 0.3
    near = rng.random(n) < 0.8
    # Repeated past the small-array size, the same pairs take the masks' path.
    reps = _SMALL // n + 1
    big = static_from_planes(np.tile(a, reps), np.tile(b, reps), np.tile(touch, reps),
                             params, 0.01, near=np.tile(near, reps))
    small = static_from_planes(a, b, touch, params, 0.01, near=near)
    np.testing.assert_array_equal(small, big[:n])
    assert len(set(small.tolist())) >= 5  # several relations occur
