"""What "moves" measures under the robust profile: the range of the centre over the window
(back-and-forth motion is motion) and the stop window (a short rest is seen). Fixtures are
synthetic, written here."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest

from esec.errors import ParameterError
from esec.params import ROBUST, Params
from esec.recording import recording_from_boxes
from esec.relations import RelationTracker, relations_from_recording
from esec.roles import pair_lookup
from esec.symbols import Symbol

Floats = npt.NDArray[np.float64]

#: The robust profile with the thesis' measure of "moves" (displacement over the window).
DISPLACEMENT = ROBUST.with_(movement_measure="displacement", stop_window=0.0)


def _box(c: Floats, size: Floats) -> Floats:
    return np.concatenate([c - size / 2, c + size / 2], axis=-1)


def _saw(fps: float, noise: float = 0.0, seed: int = 0) -> object:
    """A hand holds a knife on a block and saws it back and forth along x, 2 cm either way
    at 2 Hz (one stroke per dynamic window, 0.5 s) from 1 s to 4 s, then rests."""
    t = np.arange(0, 5.0, 1 / fps)
    block = np.tile([0.0, 0.0, 0.03], (t.size, 1))
    knife = np.tile([0.0, 0.0, 0.08], (t.size, 1))
    sawing = (t >= 1.0) & (t < 4.0)
    knife[:, 0] += np.where(sawing, 0.02 * np.sin(2 * np.pi * 2.0 * (t - 1.0)), 0.0)
    hand = knife + np.array([0.0, 0.0, 0.04])
    table = np.tile([-0.5, -0.5, -0.02, 0.5, 0.5, 0.0], (t.size, 1))
    boxes = np.stack([_box(hand, np.array([0.04, 0.04, 0.04])), table,
                      _box(knife, np.array([0.1, 0.01, 0.04])),
                      _box(block, np.array([0.06, 0.06, 0.06]))], axis=1)
    if noise:
        rng = np.random.default_rng(seed)
        boxes[:, [0, 2, 3]] += rng.normal(0, noise, (t.size, 3, 6))
    return recording_from_boxes(["hand", "table", "knife", "block"], boxes, fps=fps,
                                roles={"hand": "hand", "ground": "table"})


def _carry_rest_carry(fps: float, rest: float) -> object:
    """A hand pushes a cube along the table at 20 cm/s for 1 s, stops for ``rest`` seconds,
    and pushes on for 1 s (from t = 0.5 s)."""
    t = np.arange(0, 4.0, 1 / fps)
    t0, t1 = 0.5, 1.5
    moved = 0.2 * (np.clip(t, t0, t1) - t0 + np.clip(t, t1 + rest, t1 + rest + 1.0)
                   - (t1 + rest))
    cube = np.stack([moved, np.zeros_like(t), np.full_like(t, 0.025)], axis=1)
    hand = cube - np.array([0.045, 0.0, 0.0])
    table = np.tile([-1.0, -0.5, -0.02, 1.0, 0.5, 0.0], (t.size, 1))
    boxes = np.stack([_box(hand, np.array([0.04, 0.04, 0.04])), table,
                      _box(cube, np.array([0.05, 0.05, 0.05]))], axis=1)
    return recording_from_boxes(["hand", "table", "cube"], boxes, fps=fps,
                                roles={"hand": "hand", "ground": "table"})


def _dynamic(rec: object, params: Params, a: int, b: int) -> npt.NDArray[np.int8]:
    rel = relations_from_recording(rec, params)  # type: ignore[arg-type]
    return np.asarray(rel.dynamic[:, pair_lookup(rec.n_objects)[a, b]])  # type: ignore[attr-defined]


@pytest.mark.parametrize("fps", [15.0, 30.0, 60.0, 90.0])
def test_sawing_is_motion_under_the_range(fps: float) -> None:
    """Over the window's displacement a stroke per window looks like rest (the knife
    halting on the block, HT); the range sees the knife move on the block (FMT)."""
    rec = _saw(fps)
    t = np.arange(rec.n_frames) / fps  # type: ignore[attr-defined]
    during = (t >= 1.6) & (t < 3.9)
    robust = _dynamic(rec, ROBUST, 2, 3)[during]
    thesis_measure = _dynamic(rec, DISPLACEMENT, 2, 3)[during]
    assert np.mean(robust == Symbol.FMT) > 0.95
    assert np.mean(thesis_measure == Symbol.HT) > 0.5


def test_sawing_with_tracker_jitter_stays_motion_and_rest_stays_rest() -> None:
    """With 2 mm of box jitter the sawing knife still moves on the block, and the resting
    knife after it (from 4.6 s) is at rest: the range's noise term keeps jitter from
    being motion."""
    rec = _saw(30.0, noise=0.002, seed=3)
    t = np.arange(rec.n_frames) / 30.0  # type: ignore[attr-defined]
    codes = _dynamic(rec, ROBUST, 2, 3)
    assert np.mean(codes[(t >= 1.6) & (t < 3.9)] == Symbol.FMT) > 0.9
    assert np.all(codes[t >= 4.7] == Symbol.HT)


def test_a_short_rest_is_seen_with_the_stop_window() -> None:
    """Pushed at 20 cm/s, a cube that rests 0.45 s: the dynamic window alone still sees it
    moving when it moves on (its displacement over 0.5 s stays above the release), the
    stop window sees the hand and cube halt together (HT) during the rest."""
    rec = _carry_rest_carry(30.0, 0.45)
    t = np.arange(rec.n_frames) / 30.0  # type: ignore[attr-defined]
    rest = (t >= 1.5) & (t < 1.95)
    assert np.any(_dynamic(rec, ROBUST, 0, 2)[rest] == Symbol.HT)
    assert not np.any(_dynamic(rec, DISPLACEMENT, 0, 2)[rest] == Symbol.HT)
    # While pushed, the two move together under both measures.
    pushed = (t >= 0.8) & (t < 1.5)
    assert np.all(_dynamic(rec, ROBUST, 0, 2)[pushed] == Symbol.MT)
    assert np.all(_dynamic(rec, DISPLACEMENT, 0, 2)[pushed] == Symbol.MT)


@pytest.mark.parametrize("noise", [0.0, 0.002])
def test_streaming_equals_batch_with_range_and_stop(noise: float) -> None:
    rec = _saw(30.0, noise=noise, seed=1)
    batch = relations_from_recording(rec, ROBUST)  # type: ignore[arg-type]
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, ROBUST)  # type: ignore[attr-defined]
    boxes = np.asarray(rec.boxes)  # type: ignore[attr-defined]
    vis = np.asarray(rec.visible)  # type: ignore[attr-defined]
    rows = [tracker.push(boxes[f], vis[f]) for f in range(boxes.shape[0])]
    for name in ("touch", "static", "dynamic"):
        assert np.array_equal(np.array([getattr(r, name) for r in rows]), getattr(batch, name))


def test_the_thesis_profile_keeps_the_displacement() -> None:
    p = Params()
    assert p.movement_measure == "displacement" and p.stop_window == 0.0
    assert ROBUST.movement_measure == "range" and ROBUST.stop_window > 0


@pytest.mark.parametrize(("changes", "word"), [
    ({"movement_measure": "speed"}, "movement_measure"),
    ({"stop_window": -0.1}, "stop_window"),
    ({"range_noise": -1.0}, "range_noise"),
])
def test_bad_motion_parameters_are_refused(changes: dict[str, object], word: str) -> None:
    with pytest.raises(ParameterError, match=word):
        Params().with_(**changes)
