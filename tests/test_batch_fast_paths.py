"""The robust batch path's shortcuts give the numbers of the expressions they skip: the
trend test's window extremes computed only over the pairs where a rate test passes, the
movement ranges of recordings whose runs all start at frame 0 by shifted planes instead of
a gather, and relations that do not depend on how the frames are cut into blocks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import esec.evidence as evidence
from esec.evidence import _extremes, _ranges, _tolerances, _trend, _trend_where
from esec.params import ROBUST
from esec.relations import relations_from_recording
from esec.sim import simulate_action


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 30), back=st.integers(0, 40),
       pairs=st.integers(1, 12), frames=st.integers(1, 60), hot=st.floats(0.0, 1.0))
def test_the_trend_test_on_the_pairs_that_need_it_equals_the_dense_one(
    seed: int, rows: int, back: int, pairs: int, frames: int, hot: float,
) -> None:
    rng = np.random.default_rng(seed)
    # Distances on a coarse grid (ties and exact trend distances are common), NaN where the
    # pair was no candidate, and a tolerance per row (the noise window).
    seen = rng.integers(0, 12, (back + rows, pairs)) * 0.01
    seen[rng.random(seen.shape) < 0.2] = np.nan
    cur = seen[back:].copy()
    tol = _tolerances(rng.choice([0.0, 0.001, 0.01], (rows, 1)),
                      np.zeros((rows, 1), dtype=np.bool_), ROBUST)
    rate = rng.random((rows, pairs)) < hot
    down = rng.random((rows, pairs)) < 0.5
    gc_on, ma_on = rate & down, rate & ~down
    lo, hi = _extremes(seen, frames, rows)
    rise, fall = _trend(cur, lo, hi, tol)
    expected = (gc_on & fall, ma_on & rise)
    _trend_where(seen, cur, gc_on, ma_on, frames, tol)
    assert np.array_equal(gc_on, expected[0]) and np.array_equal(ma_on, expected[1])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_frames=st.integers(1, 40),
       lags=st.lists(st.integers(1, 50), min_size=1, max_size=3, unique=True))
def test_ranges_by_shifted_planes_equal_the_gathered_ones(seed: int, n_frames: int,
                                                          lags: list[int]) -> None:
    """Runs that all start at frame 0 take the shifted planes; one more object whose run
    starts later makes the whole array take the gather, with the same references for
    the others."""
    rng = np.random.default_rng(seed)
    cen = rng.normal(0.0, 0.1, (n_frames, 4, 3)).round(3)
    starts = np.zeros((n_frames, 4), dtype=np.intp)
    shifted = _ranges(cen, starts, lags)
    late = np.concatenate((cen, np.full((n_frames, 1, 3), 0.5)), axis=1)
    late_starts = np.concatenate((starts, np.full((n_frames, 1), n_frames // 2)), axis=1)
    if n_frames > 1:
        late_starts[0, 4] = 1  # a start after frame 0 somewhere, whatever the length
    gathered = _ranges(late, late_starts, lags)
    for a, b in zip(shifted, gathered, strict=True):
        assert np.array_equal(a, b[:, :4])
    assert any(np.count_nonzero(a) for a in shifted) or n_frames == 1


@pytest.mark.parametrize(("action", "noise"), [("shake", "low"), ("stir", "high"),
                                                ("put_on_top", "none")])
def test_robust_relations_do_not_depend_on_the_blocks(action: str, noise: str,
                                                      monkeypatch: pytest.MonkeyPatch
                                                      ) -> None:
    """Blocks of one frame, of a few and of the default size carry their windows (trend,
    shaking, ranges, hysteresis) over to the next block: the same codes."""
    rec = simulate_action(action, seed=4, noise=noise, fps=30.0)
    default = relations_from_recording(rec, ROBUST)
    n_pairs = default.pairs.shape[0]
    for block in (1, 7 * n_pairs):
        monkeypatch.setattr(evidence, "_BLOCK", block)
        other = relations_from_recording(rec, ROBUST)
        for key in ("touch", "static", "dynamic"):
            assert np.array_equal(getattr(other, key), getattr(default, key)), (block, key)
    # Not a still scene: the relations change.
    assert len({tuple(r) for r in default.dynamic.tolist()}) >= 3
