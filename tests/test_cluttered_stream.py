"""The robust stream on cluttered scenes (many pairs, few of them neighbours).

The candidate bound (``RobustTracker._candidates``): the pairs that may
be neighbours or near, found from the bounds of the pairs of the objects that moved and the
per-object half diagonals carried from frame to frame, and kept without bounding while the
objects that moved stay within their allowances, equal the bound recomputed from
scratch over every pair at every frame (Hypothesis), whatever moves: one object (the
hand among resting objects, the fast path), several, none, small steps (within the
allowances or across a pair's bound), objects that vanish and come back, a reach that
changes. And the stream of a cluttered scene, which reaches the quiet
frames (the same candidate pairs for longer than the minimum duration and the trend window:
only their entries are written), equals the batch."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.evidence import RobustTracker
from esec.params import ROBUST
from esec.recording import recording_from_boxes
from esec.relations import RelationTracker, pair_indices, relations_from_recording


@dataclass(frozen=True)
class _Obj:
    id: str


def _tracker(n: int) -> RobustTracker:
    return RobustTracker([_Obj(f"o{k}") for k in range(n)], 30.0, "+z", pair_indices(n),
                         ROBUST)


def _recomputed(boxes: np.ndarray, reach: float, radius: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Half diagonals and the bound of every pair, written out from the boxes."""
    ex, ey, ez = (boxes[:, 3:] - boxes[:, :3]).T
    half = 0.5 * np.sqrt(ex * ex + ey * ey + ez * ez)
    cen = (boxes[:, :3] + boxes[:, 3:]) * 0.5
    pairs = pair_indices(boxes.shape[0])
    i, j = pairs[:, 0], pairs[:, 1]
    d = cen[i] - cen[j]
    sq = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]
    bound = np.maximum(half[i] + half[j] + reach, radius) * (1 + 1e-9)
    return half, sq <= bound * bound


@settings(max_examples=120, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(12, 24),  # more than 64 pairs: the tracker bounds them
    frames=st.integers(1, 40),
    how=st.lists(st.sampled_from(["one", "one", "one", "several", "none", "vanish",
                                  "reach", "nudge", "nudge", "nudges", "grow"]),
                 min_size=40, max_size=40),
)
def test_the_bound_carried_from_frame_to_frame_equals_the_recomputed_one(
    seed: int, n: int, frames: int, how: list[str],
) -> None:
    rng = np.random.default_rng(seed)
    tracker = _tracker(n)
    radius = float(ROBUST.neighbour_radius)
    lo = rng.uniform(-2.0, 2.0, (n, 3))
    boxes = np.concatenate((lo, lo + rng.uniform(0.02, 0.6, (n, 3))), axis=1)
    reach = 0.05
    for f in range(frames):
        step = how[f]
        if step == "one":
            o = int(rng.integers(n))
            boxes[o] = np.nan_to_num(boxes[o], nan=0.1) + rng.normal(0, 0.3, 3).repeat(2)
        elif step == "several":
            for o in rng.choice(n, int(rng.integers(2, n)), replace=False):
                boxes[o] = np.nan_to_num(boxes[o], nan=0.1) + rng.normal(0, 0.3, 3).repeat(2)
        elif step in ("nudge", "nudges"):
            # Steps of millimetres: mostly within the allowances, sometimes across.
            for o in rng.choice(n, 1 if step == "nudge" else 3, replace=False):
                boxes[o] = np.nan_to_num(boxes[o], nan=0.1) + rng.normal(0, 0.01, 3).repeat(2)
        elif step == "grow":  # the box changes its size, not its centre
            o = int(rng.integers(n))
            boxes[o] = np.nan_to_num(boxes[o], nan=0.1) + np.repeat([-1.0, 1.0], 3) * 0.01
        elif step == "vanish":
            boxes[int(rng.integers(n))] = np.nan
        elif step == "reach":
            reach = float(rng.uniform(0.0, 0.3))
        smooth = boxes.copy()
        cen = (smooth[:, :3] + smooth[:, 3:]) * 0.5
        c = tracker._candidates(smooth, cen, reach)
        half, hit = _recomputed(smooth, reach, radius)
        assert np.array_equal(tracker._half, half, equal_nan=True)
        assert np.array_equal(tracker._bound_hit, hit)
        expected = hit.nonzero()[0]
        if isinstance(c, slice):
            assert expected.size * 5 >= 4 * hit.size
        else:
            assert np.array_equal(c, expected)


def test_the_bound_keeps_near_pairs_and_drops_far_ones() -> None:
    """Not vacuous: a hand moving among resting cubes and far distractors keeps exactly
    the pairs within reach of each other."""
    n = 14
    tracker = _tracker(n)
    boxes = np.zeros((n, 6))
    boxes[:, 3:] = 0.05
    boxes[:7] += np.arange(7)[:, None] * 0.1  # a row of cubes 10 cm apart
    boxes[7:] += (5.0 + 2.0 * np.arange(7))[:, None]  # distractors 2 m apart, far away
    for x in (0.0, 0.3, 0.6):
        b = boxes.copy()
        b[0] = [x, 0.2, 0.0, x + 0.05, 0.25, 0.05]  # the hand (object 0) moves alone
        cen = (b[:, :3] + b[:, 3:]) * 0.5
        c = tracker._candidates(b, cen, 0.05)
        _, hit = _recomputed(b, 0.05, float(ROBUST.neighbour_radius))
        assert not isinstance(c, slice)
        assert np.array_equal(c, hit.nonzero()[0])
        assert 0 < c.size < hit.size
        pairs = pair_indices(n)[c]
        assert (pairs < 7).all()  # no distractor is a candidate


def test_small_steps_within_the_allowance_are_not_bounded_again() -> None:
    """Not vacuous: a hand that moves a centimetre a frame among resting cubes and far
    distractors bounds its pairs again only now and then, and the bound is the
    recomputed one at every frame, also when the hand comes within reach of a cube."""
    n = 14
    tracker = _tracker(n)
    bounded = 0
    inner = tracker._allow

    def counted(*args: object) -> None:
        nonlocal bounded
        bounded += 1
        inner(*args)  # type: ignore[arg-type]

    tracker._allow = counted  # type: ignore[method-assign]
    boxes = np.zeros((n, 6))
    boxes[:, 3:] = 0.05
    boxes[:7] += np.arange(7)[:, None] * 0.3  # a row of cubes 30 cm apart
    boxes[7:] += (5.0 + 2.0 * np.arange(7))[:, None]  # distractors 2 m apart, far away
    counts = set()
    for f in range(300):
        b = boxes.copy()
        x = -1.5 + 0.01 * f  # the hand (object 0) passes along the row and beyond it
        b[0] = [x, 0.1, 0.0, x + 0.05, 0.15, 0.05]
        cen = (b[:, :3] + b[:, 3:]) * 0.5
        c = tracker._candidates(b, cen, 0.05)
        _, hit = _recomputed(b, 0.05, float(ROBUST.neighbour_radius))
        assert np.array_equal(tracker._bound_hit, hit)
        assert not isinstance(c, slice) and np.array_equal(c, hit.nonzero()[0])
        counts.add(c.size)
    assert bounded < 150  # far fewer than the 300 frames the hand moved in
    assert len(counts) >= 3  # and the candidates changed on the way


def _cluttered(frames: int, jitter: float) -> tuple[list[str], np.ndarray]:
    """A table, a hand visiting three cubes (down on each, a push, up) and ten distractors
    2 m and more away: 105 pairs, about ten of them neighbours."""
    rng = np.random.default_rng(3)
    n = 15
    cen = np.zeros((frames, n, 3))
    cen[:, 2:5] = [[-0.2, 0.0, 0.025], [0.0, 0.1, 0.025], [0.2, -0.1, 0.025]]
    cen[:, 5:] = np.stack((3.0 + 2.0 * np.arange(10), np.full(10, 2.0), np.full(10, 0.4)), 1)
    for f in range(frames):
        k, t = divmod(f, 40)
        cube = 2 + k % 3
        down = min(1.0, min(t, 40 - t) / 10)  # 0 up, 1 on the cube's top (frames 10-30)
        cen[f, 1] = cen[f, cube] + [0.0, 0.0, 0.065 + 0.2 * (1 - down)]
        if 18 <= t < 22:  # the push: the cube goes with the hand
            cen[f:, cube, 0] += 0.003
    half = np.full((n, 3), 0.025)
    half[1] = 0.04
    boxes = np.concatenate((cen - half, cen + half), axis=-1)
    boxes[:, 0] = [-0.6, -0.4, -0.05, 0.6, 0.4, 0.0]
    boxes = boxes + rng.normal(0.0, jitter, boxes.shape)
    boxes = np.concatenate((np.minimum(boxes[..., :3], boxes[..., 3:]),
                            np.maximum(boxes[..., :3], boxes[..., 3:])), axis=-1)
    ids = ["table", "hand", *(f"cube{k}" for k in range(3)), *(f"far{k}" for k in range(10))]
    return ids, boxes


@pytest.mark.parametrize("jitter", [0.0, 0.002])
def test_the_cluttered_stream_with_its_quiet_frames_equals_the_batch(jitter: float) -> None:
    ids, boxes = _cluttered(360, jitter)
    rec = recording_from_boxes(ids, boxes, fps=30.0, roles={"hand": "hand", "ground": "table"})
    batch = relations_from_recording(rec, ROBUST)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, ROBUST)
    robust = tracker._robust
    assert robust is not None
    quiet = 0
    inner = robust._quiet_codes

    def counted(*args: object) -> object:
        nonlocal quiet
        quiet += 1
        return inner(*args)  # type: ignore[arg-type]

    robust._quiet_codes = counted  # type: ignore[method-assign]
    visible = np.ones(len(ids), dtype=bool)
    rows = [tracker.push(boxes[f], visible) for f in range(boxes.shape[0])]
    assert quiet > 100  # not vacuous: most frames are quiet
    for key in ("touch", "static", "dynamic"):
        assert np.array_equal(np.array([getattr(r, key) for r in rows]), getattr(batch, key))
    # And not a trivial scene: the hand touches each cube and lets go, and moves it.
    pairs = pair_indices(len(ids)).tolist()
    for cube in (2, 3, 4):
        col = pairs.index([1, cube])
        assert len(set(batch.touch[:, col].tolist())) == 2
    assert len(set(batch.dynamic.ravel().tolist())) >= 4
