"""Settling of an event's dynamic rows (``Params.dynamic_settling``; spec-notes "Settling")
on a hand-made scene with smooth (minimum-jerk) motion: a hand decelerates onto the side
of a cube, rests, lifts it, sets it down, rests, lets go and draws back quickly."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest

from esec.chain import Chain, ChainBuilder, chain_from_recording
from esec.params import ROBUST
from esec.recording import recording_from_boxes
from esec.symbols import Symbol

Floats = npt.NDArray[np.float64]
#: The hand touches the cube's side (gap 0) at 2.0 s, lifts it 25 cm from 3.0 s (in 1 s),
#: holds it there for 1 s, sets it down at 6.0 s (from 5.0 s), lets go at 7.0 s and is
#: 40 cm away by 7.6 s.
GRASP, LIFT, DOWN, RELEASE = 2.0, 3.0, 6.0, 7.0


def _mj(t: Floats, t0: float, t1: float) -> Floats:
    """Minimum-jerk progress from 0 at ``t0`` to 1 at ``t1``."""
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    out: Floats = 10 * s**3 - 15 * s**4 + 6 * s**5
    return out


def _box(c: Floats, half: Floats) -> Floats:
    return np.concatenate([c - half, c + half], axis=-1)


def _scene(fps: float) -> object:
    t = np.arange(0.0, 9.0, 1.0 / fps)
    cube = np.zeros((t.size, 3))
    cube[:, 2] = 0.025 + 0.25 * (_mj(t, LIFT, LIFT + 1.0) - _mj(t, DOWN - 1.0, DOWN))
    hand = cube + np.array([0.05, 0.0, 0.01])  # its face on the cube's +x face
    # The approach from 30 cm off decelerates into the contact; the retreat is quick.
    hand[:, 0] += 0.3 * (1.0 - _mj(t, GRASP - 1.0, GRASP))
    hand[:, 0] += 0.4 * _mj(t, RELEASE, RELEASE + 0.6)
    table = np.tile([-0.5, -0.5, -0.02, 0.5, 0.5, 0.0], (t.size, 1))
    boxes = np.stack([_box(hand, np.full(3, 0.025)), table, _box(cube, np.full(3, 0.025))],
                     axis=1)
    return recording_from_boxes(["hand", "table", "cube"], boxes, fps=fps,
                                roles={"hand": "hand", "ground": "table"})


def _column_at(chain: Chain, fps: float, t: float) -> dict[str, Symbol]:
    """The column whose event began closest after ``t`` (within 0.3 s), by row label."""
    c = min(range(chain.n_columns), key=lambda k: abs(chain.frames[k] / fps - t - 0.1))
    assert abs(chain.frames[c] / fps - t) < 0.3
    return {label: Symbol(int(chain.matrix[r, c])) for r, label in enumerate(chain.row_labels)}


def _dynamic_only_columns(chain: Chain) -> int:
    m = chain.matrix
    return sum(1 for c in range(1, chain.n_columns) if np.array_equal(m[:20, c], m[:20, c - 1]))


@pytest.mark.parametrize("fps", [30.0, 60.0])
def test_settled_columns_hold_what_follows_each_event(fps: float) -> None:
    rec = _scene(fps)
    settled = chain_from_recording(rec, ROBUST)
    grasp = _column_at(settled, fps, GRASP)
    assert grasp["tn:H,1"] is Symbol.T and grasp["dsr:H,1"] is Symbol.HT  # not FMT
    lift = _column_at(settled, fps, LIFT)
    assert lift["tn:1,G"] is Symbol.N and lift["dsr:1,G"] is Symbol.MA  # not S
    assert lift["dsr:H,1"] is Symbol.MT
    down = _column_at(settled, fps, DOWN)
    assert down["tn:1,G"] is Symbol.T and down["dsr:H,1"] is Symbol.HT  # not MT
    release = _column_at(settled, fps, RELEASE)
    assert release["tn:H,1"] is Symbol.N and release["dsr:H,1"] is Symbol.MA  # not S
    # What is left of dynamic-only columns is motion itself: the cube stops in the air,
    # it starts down, the hand comes to rest after drawing back.
    assert _dynamic_only_columns(settled) == 3
    # The window rule of Getting close / Moving apart (a speed: thesis eq. 1-2) settles to
    # the same chain. Without settling its relations arrive later, as columns of their
    # own: after the grasp (HT), the lift (MA), the start down (GC) and the set-down (HT).
    window = ROBUST.with_(dynamic_rule="window")
    assert chain_from_recording(rec, window).equals(settled)
    unsettled = chain_from_recording(rec, window.with_(dynamic_settling=0.0))
    assert _column_at(unsettled, fps, GRASP)["dsr:H,1"] is Symbol.FMT
    assert _column_at(unsettled, fps, LIFT)["dsr:1,G"] is Symbol.S
    assert unsettled.n_columns == settled.n_columns + 4
    # The trend rule (the default) sees the lift's Moving apart at once, settled or not;
    # without settling only the grasp's and set-down's halts come late.
    trend = chain_from_recording(rec, ROBUST.with_(dynamic_settling=0.0))
    assert _column_at(trend, fps, LIFT)["dsr:1,G"] is Symbol.MA
    assert trend.n_columns == settled.n_columns + 2


def test_settled_chain_streams_as_it_batches_and_keeps_touch_changes_apart() -> None:
    rec = _scene(30.0)
    batch = chain_from_recording(rec, ROBUST)
    builder = ChainBuilder(rec.objects, rec.fps, rec.up, ROBUST)  # type: ignore[attr-defined]
    for f in range(rec.n_frames):  # type: ignore[attr-defined]
        builder.push(rec.frame(f))  # type: ignore[attr-defined]
    streamed = builder.finish()
    assert streamed.equals(batch) and streamed.frames == batch.frames
    # A long settling still never joins two touch changes: grasp, lift, set down and
    # release stay four columns.
    long = chain_from_recording(rec, ROBUST.with_(dynamic_settling=5.0))
    touch = long.matrix[:10]
    changes = [c for c in range(1, long.n_columns)
               if not np.array_equal(touch[:, c], touch[:, c - 1])]
    assert len(changes) == 4
