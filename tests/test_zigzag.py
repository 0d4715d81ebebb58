"""The shaking test's zigzag (esec.shaking, spec-notes "Shaking"): the state machine that
both paths feed equals the zigzag written out sample by sample from the spec's words, and
the stream's zigzags carried from frame to frame (one per window start) give, at every
frame, the answer of the zigzag recomputed over that frame's window."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.shaking import SlidingShaking, feed, shaking, zigzags

NAN = float("nan")
# Multiples of 1/64: every difference of the test's values is exact, so that ties (a leg
# exactly the tolerance, a leg of now exactly the longest plus it) are met as written.
_VALUES = st.integers(-48, 48).map(lambda k: k / 64)
_SAMPLES = st.lists(st.one_of(_VALUES, _VALUES, _VALUES, st.just(NAN)), min_size=1, max_size=24)
_TOLERANCES = st.integers(0, 12).map(lambda k: k / 64)


def _reference(samples: list[float], h: float) -> bool:
    """Spec-notes "Shaking", one sample at a time: a gap holds the value before (it turns
    nothing); no leg until a sample is more than h above the least so far (up; first when
    both) or below the greatest (down), the leg starting from that extreme; a turn once a
    sample is more than h back from the leg's extreme, where the next leg starts; shaking
    once turned twice with the leg of now no longer than the longest earlier leg + h."""
    way, turns, longest = 0, 0, 0.0
    least = greatest = start = extreme = NAN
    for v in samples:
        if math.isnan(v):
            continue
        if way == 0:
            least = v if math.isnan(least) else min(least, v)
            greatest = v if math.isnan(greatest) else max(greatest, v)
            if v - least > h:
                way, start, extreme = 1, least, v
            elif greatest - v > h:
                way, start, extreme = -1, greatest, v
        elif (extreme - v) * way > h:
            longest = max(longest, abs(extreme - start))
            turns += 1
            way, start, extreme = -way, extreme, v
        else:
            extreme = max(extreme, v) if way > 0 else min(extreme, v)
    now = abs(extreme - start) if way else 0.0
    return turns >= 2 and now <= longest + h


@settings(max_examples=300, deadline=None)
@given(columns=st.lists(st.tuples(_SAMPLES, _TOLERANCES), min_size=1, max_size=6))
def test_the_state_machine_follows_the_zigzag_as_the_spec_writes_it(
        columns: list[tuple[list[float], float]]) -> None:
    """Columns of different lengths share the array: the shorter ones start with gaps."""
    n = max(len(s) for s, _ in columns)
    x = np.array([[NAN] * (n - len(s)) + s for s, _ in columns]).T
    h = np.array([t for _, t in columns])
    expected = [_reference(s, t) for s, t in columns]
    assert shaking(x, h).tolist() == expected


def test_a_shake_turns_and_one_strike_does_not() -> None:
    """Not vacuous: 3 cm either way every 0.35 s shakes, one strike and back does not, a
    wiggle within the tolerance turns nothing."""
    t = np.arange(21) * 0.05
    h = 0.01
    assert shaking(0.2 + 0.03 * np.sin(2 * np.pi * 1.5 * t)[:, None], h)[0]
    strike = 0.2 - 0.08 * np.minimum(t, 1.0 - t)
    assert not shaking(strike[:, None], h)[0]
    assert not shaking((0.2 + 0.004 * np.sin(2 * np.pi * 1.5 * t))[:, None], h)[0]


def test_feed_broadcasts_the_sample_over_window_starts() -> None:
    """One sample per pair feeds every zigzag of that pair (``(starts, pairs)``), as the
    stream does; a NaN sample changes nothing."""
    zz = zigzags((3, 2))
    before = zz[0].copy(), zz[1].copy()
    feed(zz, np.array([NAN, NAN]), 0.01)
    assert np.array_equal(zz[0], before[0], equal_nan=True)
    assert np.array_equal(zz[1], before[1])
    feed(zz, np.array([0.1, 0.2]), 0.01)
    assert np.array_equal(zz[0][0], np.array([[0.1, 0.2]] * 3))


@pytest.mark.parametrize("step", [1, 2, 3])
def test_the_stream_reads_the_window_answer_once_the_tolerance_held(step: int) -> None:
    frames = 200
    rng = np.random.default_rng(step)
    x = 0.2 + 0.03 * np.sin(np.arange(frames) * 0.4)[:, None] + rng.normal(0, 0.003, (frames, 3))
    s = SlidingShaking(step, 10, 3)
    ready = []
    for f in range(frames):
        s.push(f, x[f], slice(None), 0.01)
        ready.append(s.ready())
    assert all(ready)  # one tolerance from frame 0: every window is carried


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    step=st.integers(1, 3),
    samples=st.integers(2, 7),
    n_pairs=st.integers(1, 6),
    frames=st.integers(1, 80),
    h_changes=st.lists(st.integers(0, 79), max_size=2),
    subsets=st.booleans(),
)
def test_the_zigzags_carried_from_frame_to_frame_equal_the_recomputed_window(
    seed: int, step: int, samples: int, n_pairs: int, frames: int, h_changes: list[int],
    subsets: bool,
) -> None:
    """Every frame: samples of all pairs or of a subset (kept for a few frames, as the
    tracker keeps its candidate pairs; the others have none), gaps, and a tolerance that
    may change (then the window's answer is not ready until it held a whole window). Where
    ready, the answer is the zigzag recomputed over the frame's window."""
    rng = np.random.default_rng(seed)
    seen = np.round(np.cumsum(rng.normal(0, 0.02, (frames, n_pairs)), axis=0) * 64) / 64
    seen[rng.random(seen.shape) < 0.15] = NAN
    h = np.full(frames, 2 / 64)
    for f in h_changes:
        h[f:] = rng.integers(0, 4) / 64
    s = SlidingShaking(step, samples, n_pairs)
    cols: slice | np.ndarray = slice(None)
    ready = 0
    for f in range(frames):
        if subsets and rng.random() < 0.3:
            pick = rng.random(n_pairs) < 0.6
            cols = np.flatnonzero(pick) if rng.random() < 0.7 else slice(None)
        if not isinstance(cols, slice):
            other = np.ones(n_pairs, dtype=bool)
            other[cols] = False
            seen[f, other] = NAN  # pairs not pushed have no sample
        s.push(f, seen[f, cols], cols, float(h[f]))
        if not s.ready():
            assert any(0 < c <= f for c in h_changes)
            continue
        ready += 1
        back = f - np.arange(samples, -1, -1) * step
        window = np.where((back >= 0)[:, None], seen[np.maximum(back, 0)], NAN)
        pushed = np.arange(n_pairs)[cols]
        got = s.answer()
        assert got.tolist() == shaking(window[:, pushed], float(h[f])).tolist()
    assert ready > 0 or frames == 0
