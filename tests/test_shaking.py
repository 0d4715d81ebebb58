"""The shaking test of the robust default (``Params.trend_oscillation``): a distance that
turns again and again within ``oscillation_window`` is Stable (the printed shake,
Fig. 5.27), one that turns once — a chop's strike and back, a lift and a set-down — stays
Getting close / Moving apart; the same at 15/30/60/90 fps, with jitter, streaming as batch.
Fixtures are synthetic (tests/held_cube.py)."""

from __future__ import annotations

import numpy as np
import pytest

from esec.errors import ParameterError
from esec.params import ROBUST, Params
from esec.recording import Recording
from esec.relations import RelationTracker, relations_from_recording
from esec.symbols import Symbol
from held_cube import cube_table, held_cube, ramp, shake, times

#: The robust default without the shaking test.
WITHOUT = ROBUST.with_(trend_oscillation=0.0)


def _strike(fps: float) -> Recording:
    """One strike in the air from 2.5 s: 8 cm down in 0.25 s and back up in 0.35 s (a
    chop's stroke: one turn)."""
    t = times(fps)
    down = -0.08 * (ramp(t, 2.5, 2.75) - ramp(t, 2.75, 3.1))
    return held_cube(fps, down)


@pytest.mark.parametrize("fps", [15.0, 30.0, 60.0, 90.0])
def test_a_shake_is_stable_between_the_lift_and_the_put_down(fps: float) -> None:
    """Fig. 5.27: MA as the block is lifted, S while it is shaken, GC as it is put back;
    without the test the shake reads GC / MA."""
    rec = shake(fps)
    t = times(fps)
    codes = cube_table(rec, ROBUST)
    # Recognised within one shaking window of its start (two turns are needed).
    assert np.mean(codes[(t >= 3.0) & (t < 4.0)] == Symbol.S) > 0.95
    assert np.mean(codes[(t >= 1.0) & (t < 1.4)] == Symbol.MA) > 0.9
    assert np.mean(codes[(t >= 4.9) & (t < 5.3)] == Symbol.GC) > 0.9
    without = cube_table(rec, WITHOUT)
    assert np.mean(np.isin(without[(t >= 2.7) & (t < 4.0)], (Symbol.GC, Symbol.MA))) > 0.3


@pytest.mark.parametrize("fps", [15.0, 30.0, 90.0])
def test_one_strike_and_back_stays_getting_close_then_moving_apart(fps: float) -> None:
    """A single turn varies the distance by at most twice its range: no shake, so the
    strike reads GC on its way down and MA on its way back, as without the test."""
    rec = _strike(fps)
    t = times(fps)
    codes = cube_table(rec, ROBUST)
    assert np.array_equal(codes, cube_table(rec, WITHOUT))
    stroke = codes[(t >= 2.5) & (t < 3.4)]
    assert np.any(stroke == Symbol.GC) and np.any(stroke == Symbol.MA)
    assert np.flatnonzero(stroke == Symbol.GC)[0] < np.flatnonzero(stroke == Symbol.MA)[-1]


def test_a_slow_up_and_down_turning_once_per_window_is_a_trend() -> None:
    """0.4 Hz: a turn every 1.25 s, at most one within the 1 s window, so GC and MA."""
    rec = shake(30.0, freq=0.4)
    codes = cube_table(rec, ROBUST)[(times(30.0) >= 2.0) & (times(30.0) < 4.0)]
    assert np.any(codes == Symbol.GC) and np.any(codes == Symbol.MA)


def test_jitter_keeps_the_lift_and_theshake() -> None:
    """2 mm of box jitter: the lift is still MA, a shake 4 cm either way still S."""
    rec = shake(30.0, amplitude=0.04, noise=0.002)
    t = times(30.0)
    codes = cube_table(rec, ROBUST)
    assert np.mean(codes[(t >= 1.0) & (t < 1.4)] == Symbol.MA) > 0.9
    assert np.mean(codes[(t >= 3.0) & (t < 4.0)] == Symbol.S) > 0.9


@pytest.mark.parametrize(("noise", "params"), [
    (0.0, ROBUST), (0.002, ROBUST), (0.0, ROBUST.with_(trend_window=0.2)),
    (0.0, ROBUST.with_(trend_reversal=0.01, oscillation_window=0.3)),
])
def test_streaming_equals_batch_with_the_shaking_test(noise: float, params: Params) -> None:
    """Also with a trend window shorter than the shaking window (the rows kept cover
    both) and with the back-and-forth test beside it."""
    for rec in (shake(30.0, noise=noise), _strike(30.0)):
        batch = relations_from_recording(rec, params)
        tracker = RelationTracker(rec.objects, rec.fps, rec.up, params)
        rows = [tracker.push(rec.boxes[f], rec.visible[f]) for f in range(rec.n_frames)]
        for name in ("touch", "static", "dynamic"):
            assert np.array_equal(np.array([getattr(r, name) for r in rows]),
                                  getattr(batch, name))


def test_the_thesis_rules_have_no_shaking_test_and_bad_values_are_refused() -> None:
    assert Params().trend_oscillation == 0.0 and ROBUST.trend_oscillation > 0.0
    with pytest.raises(ParameterError, match="trend_oscillation"):
        Params().with_(trend_oscillation=-0.01)
    with pytest.raises(ParameterError, match="oscillation_window"):
        Params().with_(oscillation_window=0.0)
