"""Getting close / Moving apart under the trend rule when the distance goes back and forth
(``Params.trend_reversal``, an option, off in every profile): a shake in the air is
Stable, a lift and a put-down stay Moving apart and Getting close, at any frame rate,
streaming as batch. Fixtures are synthetic (tests/held_cube.py)."""

from __future__ import annotations

import numpy as np
import pytest

from esec.errors import ParameterError
from esec.params import ROBUST, Params
from esec.relations import RelationTracker, relations_from_recording
from esec.symbols import Symbol
from held_cube import cube_table, shake

#: The robust profile with the back-and-forth test (spec-notes "Back-and-forth distance").
REVERSAL = ROBUST.with_(trend_reversal=0.01)
#: The robust profile without the test and without the shaking test of the default
#: (tests/test_shaking.py), which also reads this shake as Stable.
NO_REVERSAL = ROBUST.with_(trend_oscillation=0.0)


@pytest.mark.parametrize("fps", [15.0, 30.0, 60.0, 90.0])
def test_a_shake_in_the_air_is_stable_and_lift_and_put_down_are_trends(fps: float) -> None:
    """The printed shake (Fig. 5.27): MA as the block is lifted, S while it is shaken,
    GC as it is put back. Without the test the shake is read as GC / MA."""
    rec = shake(fps)
    t = np.arange(rec.n_frames) / fps
    codes = cube_table(rec, REVERSAL)
    assert np.mean(codes[(t >= 2.6) & (t < 4.0)] == Symbol.S) > 0.95
    assert np.mean(codes[(t >= 1.0) & (t < 1.4)] == Symbol.MA) > 0.9
    assert np.mean(codes[(t >= 4.9) & (t < 5.3)] == Symbol.GC) > 0.9
    without = cube_table(rec, NO_REVERSAL)
    assert np.mean(np.isin(without[(t >= 2.6) & (t < 4.0)], (Symbol.GC, Symbol.MA))) > 0.3


def test_a_slow_up_and_down_beyond_the_window_is_still_a_trend() -> None:
    """0.4 Hz, 3 cm either way: each half stroke lasts longer than the dynamic window and
    goes one way within it, so it is Getting close / Moving apart, not back-and-forth."""
    rec = shake(30.0, amplitude=0.03, freq=0.4)
    t = np.arange(rec.n_frames) / 30.0
    codes = cube_table(rec, REVERSAL)[(t >= 2.0) & (t < 4.0)]
    assert np.any(codes == Symbol.GC) and np.any(codes == Symbol.MA)


def test_jitter_does_not_break_a_lift() -> None:
    """2 mm of box jitter: the lift is still Moving apart and a shake 4 cm either way is
    Stable (the tolerances take 3σ of the measured noise, about 8 mm here)."""
    rec = shake(30.0, amplitude=0.04, noise=0.002)
    t = np.arange(rec.n_frames) / 30.0
    codes = cube_table(rec, REVERSAL)
    assert np.mean(codes[(t >= 1.0) & (t < 1.4)] == Symbol.MA) > 0.9
    assert np.mean(codes[(t >= 2.6) & (t < 4.0)] == Symbol.S) > 0.9


@pytest.mark.parametrize("noise", [0.0, 0.002])
def test_streaming_equals_batch_with_the_reversal_test(noise: float) -> None:
    rec = shake(30.0, noise=noise)
    batch = relations_from_recording(rec, REVERSAL)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, REVERSAL)
    rows = [tracker.push(rec.boxes[f], rec.visible[f]) for f in range(rec.n_frames)]
    for name in ("touch", "static", "dynamic"):
        assert np.array_equal(np.array([getattr(r, name) for r in rows]), getattr(batch, name))


def test_a_trend_window_shorter_than_the_dynamic_window_keeps_stream_equal_to_batch() -> None:
    """The rows kept for the test cover the dynamic window even when the trend window is
    shorter."""
    p = REVERSAL.with_(trend_window=0.2)
    rec = shake(30.0)
    batch = relations_from_recording(rec, p)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, p)
    rows = [tracker.push(rec.boxes[f], rec.visible[f]) for f in range(rec.n_frames)]
    assert np.array_equal(np.array([r.dynamic for r in rows]), batch.dynamic)


def test_no_profile_has_the_reversal_test_and_a_negative_one_is_refused() -> None:
    assert Params().trend_reversal == 0.0 and ROBUST.trend_reversal == 0.0
    with pytest.raises(ParameterError, match="trend_reversal"):
        Params().with_(trend_reversal=-0.01)
