"""Streaming == batch: the ChainBuilder pushed one frame at a time gives exactly the chain of
chain_from_recording (columns, start frames, accepted frames, roles), filter on and off."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from esec.chain import (
    Chain,
    ChainBuilder,
    ChainCore,
    Column,
    EventGrouper,
    esec_from_relations,
    event_columns,
    extraction_from_recording,
)
from esec.errors import ChainError, ParameterError, RecordingError
from esec.params import Params
from esec.recording import Frame, ObjectInfo, Recording, read_recording, recording_from_boxes
from esec.symbols import Symbol

TABLE = np.array([-1.0, -1.0, -0.05, 1.0, 1.0, 0.0])


def make_scene(seed: int, n_cubes: int = 3, n_frames: int = 15, fps: float = 10.0,
               fragment: bool = False, declared: bool = True) -> Recording:
    """A table, a hand and 1-4 cubes on a 5 cm grid (so that faces meet and touch often),
    random-walking; some cubes hide for a while; maybe a fragment of one cube appears."""
    rng = np.random.default_rng(seed)
    n = 2 + n_cubes + int(fragment)
    size = 0.05
    pos = rng.integers(-3, 4, size=(n, 3)).astype(float)
    pos[:, 2] = rng.integers(0, 3, size=n)
    boxes = np.full((n_frames, n, 6), np.nan)
    visible = np.ones((n_frames, n), dtype=bool)
    for f in range(n_frames):
        if f:
            pos[1:] += rng.integers(-1, 2, size=(n - 1, 3)) * (rng.random((n - 1, 1)) < 0.5)
            pos[:, 2] = np.clip(pos[:, 2], 0, 4)
        boxes[f, 0] = TABLE
        lo = pos[1:] * size
        boxes[f, 1:, :3] = lo
        boxes[f, 1:, 3:] = lo + size
    hide = rng.random((n_frames, n)) < 0.1
    hide[:, :2] = False
    visible &= ~hide
    parents = None
    if fragment:
        start = int(rng.integers(1, n_frames)) if n_frames > 1 else 0
        visible[:start, n - 1] = False
        parents = {f"c{n - 2}": "c1"}
    boxes[~visible] = np.nan
    ids = ["table", "hand", *(f"c{k}" for k in range(1, n - 1))]
    roles = {"hand": "hand", "ground": "table"} if declared else {"hand": "hand"}
    return recording_from_boxes(ids, boxes, visible, fps=fps, roles=roles, parents=parents)


box_scenes = st.builds(
    make_scene, st.integers(0, 2**31 - 1), st.integers(1, 4), st.integers(2, 18),
    st.sampled_from([4.0, 10.0]), st.booleans(), st.booleans(),
)


def stream(rec: Recording, params: Params, roles: dict[str, str] | None = None
           ) -> tuple[ChainBuilder, list[Column], Chain]:
    builder = ChainBuilder(rec.objects, rec.fps, rec.up, params, roles=roles)
    emitted: list[Column] = []
    for f in range(rec.n_frames):
        emitted.extend(builder.push(rec.frame(f)))
    return builder, emitted, builder.finish()


@settings(max_examples=150, deadline=None)
@given(box_scenes, st.sampled_from([1, 2, 3]))
def test_streaming_equals_batch_on_random_box_scenes(rec: Recording, hold: int) -> None:
    params = Params(min_hold_frames=hold)
    batch = extraction_from_recording(rec, params)
    builder, emitted, final = stream(rec, params)
    assert final.equals(batch.chain)
    assert final.frames == batch.chain.frames
    assert final.accepted_frames == batch.chain.accepted_frames
    assert final.roles == batch.chain.roles
    assert builder.roles.starts == batch.roles.starts
    # Each column was handed out exactly once, at the frame that accepted it.
    assert [c.accepted_frame for c in emitted] == list(final.accepted_frames)
    assert all(c.accepted_frame - c.frame == (hold - 1 if c.frame else 0) for c in emitted)


def test_random_scenes_do_touch() -> None:
    # Guard against a generator that never produces contacts (the property would be weak).
    rng_recs = [make_scene(seed, fragment=seed % 2 == 0) for seed in range(20)]
    touched = sum(
        bool(np.any(extraction_from_recording(r).chain.matrix[:10] == Symbol.T))
        for r in rng_recs
    )
    assert touched >= 5


def test_columns_lag_by_min_hold_minus_one() -> None:
    # The hand comes down onto a cube at frame 5 and stays.
    n_frames = 12
    boxes = np.zeros((n_frames, 3, 6))
    boxes[:, 0] = TABLE
    boxes[:, 2] = [0, 0, 0, 0.05, 0.05, 0.05]
    for f in range(n_frames):
        z = max(0.05, 0.3 - 0.05 * f)
        boxes[f, 1] = [0, 0, z, 0.05, 0.05, z + 0.05]
    rec = recording_from_boxes(["table", "hand", "c"], boxes, fps=10.0,
                               roles={"hand": "hand", "ground": "table"})
    for hold in (1, 3):
        builder = ChainBuilder(rec.objects, rec.fps, rec.up, Params(min_hold_frames=hold))
        got = {f: builder.push(rec.frame(f)) for f in range(n_frames)}
        touch_cols = [
            (f, c) for f, cols in got.items() for c in cols if c.symbols[0] == Symbol.T
        ]
        first_f, first_c = touch_cols[0]
        assert first_c.frame == 5 and first_f == 5 + hold - 1


@settings(max_examples=150, deadline=None)
@given(
    st.integers(3, 6), st.integers(1, 20), st.integers(0, 2**31 - 1), st.sampled_from([1, 2, 4])
)
def test_core_streaming_equals_batch_on_random_codes(n: int, n_frames: int, seed: int,
                                                     hold: int) -> None:
    rng = np.random.default_rng(seed)
    n_pairs = n * (n - 1) // 2
    objs = [ObjectInfo("h", "hand"), ObjectInfo("g", "ground"),
            *(ObjectInfo(f"o{k}", None, "o0" if k == n - 3 and k else None)
              for k in range(n - 2))]
    touch = np.where(rng.random((n_frames, n_pairs)) < 0.3, Symbol.T, Symbol.N).astype(np.int8)
    static = rng.choice([Symbol.O, Symbol.Ab, Symbol.Be, Symbol.Ar, Symbol.In],
                        size=(n_frames, n_pairs)).astype(np.int8)
    dynamic = rng.choice([Symbol.Q, Symbol.S, Symbol.MT], size=(n_frames, n_pairs)).astype(np.int8)
    visible = rng.random((n_frames, n)) < 0.9
    boxes = rng.random((n_frames, n, 6))
    boxes[..., 3:] += 1.0
    params = Params(min_hold_frames=hold)
    batch, roles = esec_from_relations(touch, static, dynamic, visible, objs, boxes=boxes,
                                       params=params)
    core = ChainCore(objs, params)
    for f in range(n_frames):
        core.push(touch[f], static[f], dynamic[f], visible[f], boxes[f])
    got = core.finish()
    assert got.equals(batch) and got.frames == batch.frames
    assert got.accepted_frames == batch.accepted_frames and got.roles == batch.roles
    assert core.roles.starts == roles.starts


def test_stream_needs_a_hand_and_refuses_push_after_finish() -> None:
    objs = [ObjectInfo("a"), ObjectInfo("b")]
    with pytest.raises(ChainError, match=r"no hand: declare role .hand. in the recording"):
        ChainBuilder(objs, 10.0)
    builder = ChainBuilder(objs, 10.0, roles={"hand": "a"})
    builder.push(Frame(0.0, np.tile([0.0, 0, 0, 1, 1, 1], (2, 1)), np.ones(2, bool)))
    builder.finish()
    with pytest.raises(ChainError, match="push after finish"):
        builder.push(Frame(0.1, np.zeros((2, 6)), np.ones(2, bool)))


def test_stream_with_inferred_hand_passed_as_roles() -> None:
    rec = make_scene(7, n_cubes=4, n_frames=18)
    undeclared = recording_from_boxes(rec.ids, rec.boxes, rec.visible, fps=rec.fps)
    batch = extraction_from_recording(undeclared, Params())
    hand = batch.roles.as_ids()["hand"]
    assert hand is not None
    _, _, final = stream(undeclared, Params(), roles={"hand": hand})
    assert final.equals(batch.chain) and final.roles == batch.chain.roles


@settings(max_examples=100, deadline=None)
@given(box_scenes, st.sampled_from([1, 2]), st.sampled_from([0.2, 0.5, 1.0]),
       st.sampled_from([0.0, 3.0]))
def test_streaming_equals_batch_with_an_event_window(
    rec: Recording, hold: int, window: float, settle: float
) -> None:
    params = Params(min_hold_frames=hold, event_window=window,
                    dynamic_settling=settle * window)
    batch = extraction_from_recording(rec, params)
    _, emitted, final = stream(rec, params)
    assert final.equals(batch.chain)
    assert final.frames == batch.chain.frames
    assert final.accepted_frames == batch.chain.accepted_frames
    # Every column but possibly the last (its window still open at the end) was handed out
    # while streaming, at the frame its window closed.
    n = len(emitted)
    assert final.n_columns - n in (0, 1)
    assert [c.accepted_frame for c in emitted] == list(final.accepted_frames[:n])
    # With a window, no two events open closer than the window; a column dated at its
    # touch change (the default) starts at most a window after its event opened, and only
    # the date moves.
    k = params.event_frames(rec.fps)
    opened = extraction_from_recording(rec, replace(params, event_date="first")).chain
    assert opened.equals(final) and opened.accepted_frames == final.accepted_frames
    starts = opened.frames
    assert all(b - a >= k for a, b in itertools.pairwise(starts[1:])) or hold > 1
    assert all(0 <= d - o < k for d, o in zip(final.frames, starts, strict=True))


def test_event_columns_merge_changes_within_the_window() -> None:

    # Three rows over 12 frames: row 0 changes at 3, row 1 at 5 (same event with a window
    # of 4), row 2 changes at 8 and back at 9 (undone inside its window: no column).
    m = np.zeros((12, 3), dtype=np.int8)
    m[3:, 0] = 1
    m[5:, 1] = 1
    m[8:9, 2] = 1
    assert event_columns(m, 1) == ([0, 3, 5, 8, 9], [0, 3, 5, 8, 9])
    starts, ends = event_columns(m, 4)
    assert starts == [0, 3]
    assert ends == [0, 6]
    # A window running past the end closes at the last frame.
    assert event_columns(m[:5], 4) == ([0, 3], [0, 4])


@pytest.mark.parametrize("action", ["put_on_top", "stir", "take_down"])
def test_the_temporal_filter_keeps_each_pair_consistent(action: str) -> None:
    # The filter accepts a pair's (touch, static, dynamic) triple as a whole, so a noisy
    # recording's filtered chain never has, e.g., touch T with a non-touching dynamic
    # relation (Appendix A eq. 13), as a per-row filter would.
    from esec.consistency import Rule, chain_problems
    from esec.sim import simulate_action

    rec = simulate_action(action, seed=2, noise="high")
    for hold in (3, 6):
        chain = extraction_from_recording(rec, Params(min_hold_frames=hold)).chain
        bad = [p for p in chain_problems(chain, start=False)
               if p.rule in (Rule.SHARED, Rule.TOUCH_DYNAMIC, Rule.NO_TOUCH_DYNAMIC,
                             Rule.TOUCH_STATIC)]
        assert bad == []


def test_the_old_push_form_warns_and_a_frame_must_come_alone() -> None:
    objs = [ObjectInfo("a", role="hand"), ObjectInfo("b", role="ground")]
    boxes = np.array([[0.0, 0, 0.5, 1, 1, 1.5], [0.0, 0, 0, 1, 1, 0.5]])
    new, old = ChainBuilder(objs, 10.0), ChainBuilder(objs, 10.0)
    new.push(Frame(0.0, boxes, np.ones(2, bool)))
    with pytest.warns(DeprecationWarning, match="push a Frame"):
        old.push(boxes, np.ones(2, bool))
    assert new.finish().equals(old.finish())
    with pytest.raises(TypeError, match="pass a Frame alone"):
        ChainBuilder(objs, 10.0).push(Frame(0.0, boxes, np.ones(2, bool)), np.ones(2, bool))
    with pytest.raises(TypeError, match="expected a Frame"):
        ChainBuilder(objs, 10.0).push(boxes)


def reference_events(
    m: np.ndarray, window: int, settle: int = 1, rows: np.ndarray | None = None,
    date: np.ndarray | None = None, code: int = 1,
) -> tuple[list[int], list[int]]:
    """The event rule written frame by frame from its statement (``event_columns``): an
    event spans ``window`` frames, then goes on while only the ``rows`` that settle change,
    up to ``settle`` frames in all; a column in which ``date`` rows hold ``code`` where
    the last column does not starts at the event's first frame at which one of those rows
    did. Returns each column's first frame and the frame at which it is known."""
    starts, ends = [0], [0]
    current = m[0]
    f = 1
    n = m.shape[0]
    fixed = np.ones(m.shape[1], dtype=bool) if rows is None else ~rows
    while f < n:
        if np.array_equal(m[f], current):
            f += 1
            continue
        e = min(f + window - 1, n - 1)
        while (e + 1 < min(f + settle, n)
               and np.array_equal(m[e + 1][fixed], m[e][fixed])):
            e += 1
        # The column holds frame e; it is known at e, or at e + 1 when the change of a row
        # that does not settle cut the settling short (only then can it be final).
        known = e + 1 if e + 1 < min(f + settle, n) else e
        if not np.array_equal(m[e], current):
            start = f
            if date is not None:
                # The rows that begin to hold `code` in the column date it: the first frame
                # of the event at which one of them held it.
                rows_begun = [r for r in np.flatnonzero(date)
                              if m[e][r] == code and current[r] != code]
                if rows_begun:
                    start = min(next(g for g in range(f, e + 1) if m[g][r] == code)
                                for r in rows_begun)
            starts.append(start)
            ends.append(known)
            current = m[e]
        f = e + 1
    return starts, ends


def _grouped(grouper: EventGrouper, m: np.ndarray, size_of: Callable[[int], int]
             ) -> tuple[list[int], list[int]]:
    """The grouper's events over ``m`` pushed in blocks of ``size_of(k)`` frames, then
    finished: each column's first frame and the frame it is known at."""
    events, f, k = [], 0, 0
    while f < m.shape[0]:
        size = size_of(k)
        events.extend(grouper.push_block(m[f:f + size]))
        f, k = f + size, k + 1
    last = grouper.finish()
    events += [] if last is None else [last]
    return [e[0] for e in events], [e[1] for e in events]


@settings(max_examples=200, deadline=None)
@given(
    hnp.arrays(np.int8, st.tuples(st.integers(1, 30), st.integers(1, 3)),
               elements=st.integers(0, 2)),
    st.integers(1, 5),
    st.lists(st.integers(1, 7), min_size=1, max_size=8),
)
def test_event_grouper_follows_the_rule_in_any_block_split(
    m: np.ndarray, window: int, cuts: list[int]
) -> None:
    want = reference_events(m, window)
    assert event_columns(m, window) == want
    assert _grouped(EventGrouper(window), m, lambda k: cuts[k % len(cuts)]) == want


@settings(max_examples=300, deadline=None)
@given(
    hnp.arrays(np.int8, st.tuples(st.integers(1, 30), st.integers(2, 4)),
               elements=st.integers(0, 2)),
    st.integers(1, 4),
    st.integers(0, 6),
    st.lists(st.integers(1, 7), min_size=1, max_size=8),
)
def test_settling_follows_the_rule_in_any_block_split(
    m: np.ndarray, window: int, extra: int, cuts: list[int]
) -> None:
    rows = np.arange(m.shape[1]) >= m.shape[1] // 2  # the last rows settle
    settle = window + extra
    want = reference_events(m, window, settle, rows)
    assert event_columns(m, window, settle, rows) == want
    for size_of in (lambda k: cuts[k % len(cuts)], lambda k: 1):
        assert _grouped(EventGrouper(window, settle, rows), m, size_of) == want


@settings(max_examples=300, deadline=None)
@given(
    hnp.arrays(np.int8, st.tuples(st.integers(1, 30), st.integers(2, 4)),
               elements=st.integers(0, 2)),
    st.integers(1, 5),
    st.integers(0, 6),
    st.lists(st.integers(1, 7), min_size=1, max_size=8),
)
def test_touch_dating_follows_the_rule_in_any_block_split(
    m: np.ndarray, window: int, extra: int, cuts: list[int]
) -> None:
    rows = np.arange(m.shape[1]) >= m.shape[1] // 2  # the last rows settle
    date = np.arange(m.shape[1]) == 0  # the first row dates
    settle = window + extra
    want = reference_events(m, window, settle, rows, date)
    assert event_columns(m, window, settle, rows, date) == want
    # Only the dates move: the frames each column is known at are those without dating.
    assert want[1] == reference_events(m, window, settle, rows)[1]
    for size_of in (lambda k: cuts[k % len(cuts)], lambda k: 1):
        assert _grouped(EventGrouper(window, settle, rows, date), m, size_of) == want


def test_an_event_in_which_a_touch_begins_is_dated_at_it() -> None:
    # Row 1 (dynamic: the cube slows down) changes at 3, row 0 (touch, 1 = touching: it
    # lands) at 6, within the window of 4 opened at 3: one event.
    m = np.zeros((14, 2), dtype=np.int8)
    m[3:, 1] = 1
    m[6:, 0] = 1
    m[11:, 1] = 2  # a dynamic-only change later: dated at its own first frame
    rows, date = np.array([False, True]), np.array([True, False])
    assert event_columns(m, 4, 4, rows) == ([0, 3, 11], [0, 6, 13])
    assert event_columns(m, 4, 4, rows, date) == ([0, 6, 11], [0, 6, 13])
    # A touch change undone within the window leaves the column's touch as it was: the
    # event keeps its first frame.
    m2 = m.copy()
    m2[:, 0] = 0
    m2[4, 0] = 1
    assert event_columns(m2, 4, 4, rows, date) == event_columns(m2, 4, 4, rows)
    assert event_columns(m2, 4, 4, rows, date)[0] == [0, 3, 11]
    # A touch that begins and ends within the event does not date it; the one the column
    # holds does (row 0 touches briefly at 3, row 2 from 5; the dynamic row opened at 2).
    m4 = np.zeros((10, 3), dtype=np.int8)
    m4[2:, 1] = 1
    m4[3, 0] = 1
    m4[5:, 2] = 1
    rows4, date4 = np.array([False, True, False]), np.array([True, False, True])
    assert event_columns(m4, 5, 5, rows4, date4) == ([0, 5], [0, 6])
    # A touch that ends (the lift: a release is detected late, past its motion) keeps the
    # change that opened its event.
    m3 = np.zeros((14, 2), dtype=np.int8)
    m3[:, 0] = 1
    m3[3:, 1] = 1
    m3[6:, 0] = 0
    assert event_columns(m3, 4, 4, rows, date) == event_columns(m3, 4, 4, rows) == (
        [0, 3], [0, 6])


def test_settling_joins_later_changes_of_settling_rows_until_another_row_changes() -> None:
    # Row 0 (touch) changes at 2; row 1 (dynamic) follows at 5 and again at 9; row 0
    # changes back at 12.
    m = np.zeros((16, 2), dtype=np.int8)
    m[2:12, 0] = 1
    m[5:, 1] = 1
    m[9:, 1] = 2
    rows = np.array([False, True])
    # Without settling the dynamic row's changes are columns of their own.
    assert event_columns(m, 2) == ([0, 2, 5, 9, 12], [0, 3, 6, 10, 13])
    # Settling over 5 frames: the change at 5 joins the event of 2 (its symbols at 6);
    # the one at 9 is past the settling and opens a column, which the touch change at 12
    # ends with the symbols of 11, known at 12.
    assert event_columns(m, 2, 5, rows) == ([0, 2, 9, 12], [0, 6, 12, 15])
    # Settling over 12 frames: the touch change at 12 ends the event of 2 before it.
    assert event_columns(m, 2, 12, rows) == ([0, 2, 12], [0, 12, 15])
    # A change of a row that does not settle is never joined past the window.
    assert event_columns(m, 2, 12, np.array([False, False])) == event_columns(m, 2)


@settings(max_examples=100, deadline=None)
@given(
    st.integers(3, 6), st.integers(1, 24), st.integers(0, 2**31 - 1), st.sampled_from([1, 3]),
    st.sampled_from([0.0, 0.3]), st.lists(st.integers(1, 9), min_size=1, max_size=6),
    st.sampled_from([0.0, 0.7]),
)
def test_core_gives_the_same_chain_however_frames_are_blocked(
    n: int, n_frames: int, seed: int, hold: int, window: float, cuts: list[int],
    settle: float,
) -> None:
    rng = np.random.default_rng(seed)
    n_pairs = n * (n - 1) // 2
    objs = [ObjectInfo("h", "hand"), ObjectInfo("g", "ground"),
            *(ObjectInfo(f"o{k}") for k in range(n - 2))]
    touch = np.where(rng.random((n_frames, n_pairs)) < 0.3, Symbol.T, Symbol.N).astype(np.int8)
    static = rng.choice([Symbol.O, Symbol.Ab, Symbol.Be], size=(n_frames, n_pairs)).astype(np.int8)
    dynamic = rng.choice([Symbol.Q, Symbol.S], size=(n_frames, n_pairs)).astype(np.int8)
    visible = rng.random((n_frames, n)) < 0.9
    boxes = rng.random((n_frames, n, 6))
    boxes[..., 3:] += 1.0
    params = Params(min_hold_frames=hold, event_window=window, dynamic_settling=settle)
    one = ChainCore(objs, params, fps=10.0)
    one.push_block(touch, static, dynamic, visible, boxes)
    want = one.finish()
    per_frame, blocked = ChainCore(objs, params, fps=10.0), ChainCore(objs, params, fps=10.0)
    for f in range(n_frames):
        per_frame.push(touch[f], static[f], dynamic[f], visible[f], boxes[f])
    f, k = 0, 0
    while f < n_frames:
        b = slice(f, f + cuts[k % len(cuts)])
        blocked.push_block(touch[b], static[b], dynamic[b], visible[b], boxes[b])
        f, k = b.stop, k + 1
    for got in (per_frame.finish(), blocked.finish()):
        assert got.equals(want) and got.frames == want.frames
        assert got.accepted_frames == want.accepted_frames and got.roles == want.roles


FIXTURE = Path(__file__).parent / "fixtures" / "put_on_top.json"


@pytest.mark.parametrize("times", [(0.0, float("nan")), (0.0, float("inf")), (1.0, 0.5),
                                   (0.5, 0.5)])
def test_a_stream_refuses_frame_times_a_file_may_not_hold(times: tuple[float, float]) -> None:
    rec = read_recording(FIXTURE)
    builder = ChainBuilder(rec.objects, rec.fps, rec.up)
    first, second = rec.frame(0), rec.frame(1)
    builder.push(Frame(times[0], first.boxes, first.visible))
    with pytest.raises(RecordingError, match=r"frame 1: t: expected"):
        builder.push(Frame(times[1], second.boxes, second.visible))


@pytest.mark.parametrize(("action", "index"), [("push", 1), ("take_down", 1)])
def test_a_hand_given_as_roles_gives_the_chain_of_a_declared_hand(action: str,
                                                                   index: int) -> None:
    # The relations read who the hand is (pairs with a hand may begin touching by
    # arrival): roles= must reach them, in batch and in the stream (a camera take read
    # in Python has no declared hand; newuser4: 25 columns instead of 31).
    import dataclasses

    import esec

    rec = esec.simulate_action(action, seed=11, index=index, tracker="rgbd", noise="low")
    hand = next(o.id for o in rec.objects if o.role == "hand")
    bare = dataclasses.replace(rec, objects=tuple(
        ObjectInfo(o.id, None if o.role == "hand" else o.role, o.parent, o.color)
        for o in rec.objects))
    declared = esec.chain_from_recording(rec)
    given = esec.extraction_from_recording(bare, roles={"hand": hand})
    assert given.chain.equals(declared) and given.roles.how["hand"] == "given by the caller"
    builder = esec.ChainBuilder(bare.objects, bare.fps, bare.up, roles={"hand": hand})
    for frame in bare.frames():
        builder.push(frame)
    assert builder.finish().equals(declared)


def test_the_event_date_is_a_closed_choice() -> None:
    with pytest.raises(ParameterError, match="event_date: expected one of touch, first"):
        Params(event_date="landing")
