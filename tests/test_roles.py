"""Role assignment (thesis §4.3 Table 1, read with the matrices of ch. 5) on hand-made
touch sequences: which object becomes 1, 2, 3, at which frame, and who stays a distractor."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.errors import ChainError
from esec.recording import ObjectInfo
from esec.roles import (
    RoleAssignment,
    RoleTracker,
    declared_roles_from_objects,
    ground_from_frame,
    hand_from_sequence,
    pair_lookup,
    roles_from_relations,
)
from esec.symbols import Symbol

Contacts = Sequence[tuple[int, int]]


def touch_codes(n: int, frames: Sequence[Contacts], hidden: Sequence[set[int]] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """(F, P) touch codes and (F, N) visibility from per-frame contact lists."""
    ii, jj = np.triu_indices(n, 1)
    lut = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(ii, jj, strict=True))}
    touch = np.full((len(frames), ii.size), Symbol.N, dtype=np.int8)
    vis = np.ones((len(frames), n), dtype=bool)
    for f, contacts in enumerate(frames):
        for a, b in contacts:
            touch[f, lut[(min(a, b), max(a, b))]] = Symbol.T
        if hidden is not None:
            for o in hidden[f]:
                vis[f, o] = False
        gone = ~vis[f]
        touch[f, gone[ii] | gone[jj]] = Symbol.A
    return touch, vis


def objects(*ids: str, parents: dict[str, str] | None = None) -> list[ObjectInfo]:
    parents = parents or {}
    out = []
    for i in ids:
        role = "hand" if i == "hand" else "ground" if i == "table" else None
        out.append(ObjectInfo(i, role, parents.get(i)))  # type: ignore[arg-type]
    return out


def assign(objs: list[ObjectInfo], frames: Sequence[Contacts],
           hidden: Sequence[set[int]] | None = None,
           volumes: np.ndarray | None = None) -> RoleAssignment:
    n = len(objs)
    touch, vis = touch_codes(n, frames, hidden)
    vol = np.ones((len(frames), n)) if volumes is None else volumes
    hand, ground = declared_roles_from_objects(objs)
    return roles_from_relations(objs, touch, vis, vol, hand, ground)


def test_pair_lookup_matches_triu_order() -> None:
    lut = pair_lookup(4)
    assert [lut[0, 1], lut[0, 2], lut[0, 3], lut[1, 2], lut[1, 3], lut[2, 3]] == list(range(6))
    assert lut[3, 1] == lut[1, 3] and lut[2, 2] == -1


def test_put_on_top_order_and_distractor() -> None:
    # hand=0 table=1 c1=2 c2=3 cup(distractor)=4; c1,c2,cup rest on the table throughout.
    base = [(1, 2), (1, 3), (1, 4)]
    frames = [base] * 3 + [[*base, (0, 2)]] * 2 + [[(1, 3), (1, 4), (0, 2)]] * 2 \
        + [[(1, 3), (1, 4), (0, 2), (2, 3)]] * 2 + [[(1, 3), (1, 4), (2, 3)]] * 2
    ra = assign(objects("hand", "table", "c1", "c2", "cup"), frames)
    assert ra.as_ids() == {"hand": "hand", "ground": "table", "1": "c1", "2": "c2", "3": None}
    assert ra.starts["1"] == 3  # the frame the hand touches c1
    assert ra.starts["2"] == 7  # the frame c1 touches c2 (Fig. 5.23 col 5)
    assert "cup" not in {ra.ids[o] for o in ra.objects.values()}


def test_take_down_lower_object_defined_with_the_upper_one() -> None:
    # Fig. 5.24: c1 lies on c2; the hand touches c1 at frame 2 -> c1 is 1 AND c2 is 2 at 2.
    frames = [[(1, 3), (2, 3)]] * 2 + [[(1, 3), (2, 3), (0, 2)]] * 2 + [[(1, 3), (0, 2)]] * 3
    ra = assign(objects("hand", "table", "c1", "c2"), frames)
    assert ra.as_ids()["1"] == "c1" and ra.as_ids()["2"] == "c2"
    assert ra.starts["1"] == ra.starts["2"] == 2


def test_tie_same_frame_recording_order() -> None:
    # The hand touches b (index 3) and a (index 2) in the same frame: recording order.
    frames: Sequence[Contacts] = [[]] * 2 + [[(0, 2), (0, 3)]] * 3
    ra = assign(objects("hand", "table", "a", "b"), frames)
    assert (ra.as_ids()["1"], ra.as_ids()["2"]) == ("a", "b")
    assert ra.starts["1"] == ra.starts["2"] == 2
    assert "first of several" in ra.how["1"]


def test_tie_objects_touching_the_hand_go_first() -> None:
    # Frame 2: hand touches a -> 1. Frame 4: 1 touches b (index 3) and hand touches c
    # (index 4) at once: c (touching the hand) takes 2 before b.
    frames: Sequence[Contacts] = [[]] * 2 + [[(0, 2)]] * 2 + [[(0, 2), (2, 3), (0, 4)]] * 2
    ra = assign(objects("hand", "table", "a", "b", "c"), frames)
    assert [ra.as_ids()[r] for r in "123"] == ["a", "c", "b"]
    assert ra.starts["2"] == ra.starts["3"] == 4


def test_touching_only_the_ground_never_engages() -> None:
    frames = [[(1, 2), (1, 3)]] * 5
    ra = assign(objects("hand", "table", "a", "b"), frames)
    assert ra.as_ids()["1"] is None and ra.as_ids()["2"] is None


def test_uncover_hidden_object_becomes_2_when_it_appears_touching_1() -> None:
    # Fig. 5.22: box (2) covers toy (3, invisible); hand lifts the box, the toy appears at 4
    # touching the box.
    hidden = [{3}] * 4 + [set()] * 3
    frames = [[(1, 2)]] * 2 + [[(1, 2), (0, 2)]] * 1 + [[(0, 2)]] * 1 \
        + [[(0, 2), (2, 3), (1, 3)]] * 2 + [[(0, 2), (1, 3)]]
    ra = assign(objects("hand", "table", "box", "toy"), frames, hidden)
    assert ra.as_ids()["2"] == "toy" and ra.starts["2"] == 4


def test_fragment_of_destroyed_object_takes_next_role_largest_first() -> None:
    # Chop (Fig. 5.19): hand 0, table 1, knife 2, cucumber 3, halves 4 (small) and 5 (large)
    # appear at frame 6; the knife touches both halves.
    hidden = [{4, 5}] * 6 + [{3}] * 3
    frames = [[(1, 2), (1, 3)]] * 2 + [[(1, 2), (1, 3), (0, 2)]] + [[(1, 3), (0, 2)]] \
        + [[(1, 3), (0, 2), (2, 3)]] * 2 + [[(0, 2), (2, 4), (2, 5), (1, 4), (1, 5)]] * 3
    vol = np.ones((9, 6))
    vol[:, 5] = 2.0
    objs = objects("hand", "table", "knife", "cuc", "half_a", "half_b",
                   parents={"half_a": "cuc", "half_b": "cuc"})
    ra = assign(objs, frames, hidden, vol)
    assert [ra.as_ids()[r] for r in "123"] == ["knife", "cuc", "half_b"]
    assert ra.starts["3"] == 6
    assert "fragment" in ra.how["3"] and "largest" in ra.how["3"]


def test_fragment_of_a_distractor_gets_no_role() -> None:
    hidden = [{4}] * 4 + [{3}] * 3
    frames: Sequence[Contacts] = [[]] * 2 + [[(0, 2)]] * 2 + [[(0, 2), (1, 4)]] * 3
    objs = objects("hand", "table", "a", "vase", "shard", parents={"shard": "vase"})
    ra = assign(objs, frames, hidden)
    assert ra.as_ids()["2"] is None


def test_no_hand_no_fundamental_objects() -> None:
    objs = [ObjectInfo("a"), ObjectInfo("b"), ObjectInfo("table", "ground")]
    touch, vis = touch_codes(3, [[(0, 1)]] * 3)
    ra = roles_from_relations(objs, touch, vis, np.ones((3, 3)), None, 2)
    assert ra.as_ids() == {"hand": None, "ground": "table", "1": None, "2": None, "3": None}


def test_two_declared_hands_is_an_error() -> None:
    objs = [ObjectInfo("a", "hand"), ObjectInfo("b", "hand")]
    with pytest.raises(ChainError, match="second hand"):
        declared_roles_from_objects(objs, "x.json")


def test_ground_inferred_supports_most_then_footprint() -> None:
    # table under two cubes; a big board lying apart supports nothing.
    boxes = np.array([
        [-1, -1, -0.05, 1, 1, 0.0],        # table
        [0, 0, 0, 0.1, 0.1, 0.1],          # cube on the table
        [0.3, 0, 0, 0.4, 0.1, 0.1],        # cube on the table
        [2, 2, -0.05, 4, 4, -0.04],        # large board, nothing on it
        [0, 0, 0.5, 0.1, 0.1, 0.6],        # hand in the air
    ], dtype=float)
    touch, vis = touch_codes(5, [[(0, 1), (0, 2)]])
    g, how = ground_from_frame(boxes, vis[0], touch[0])
    assert g == 0 and "supports 2" in how
    # With no support anywhere, the largest footprint wins.
    touch0, _ = touch_codes(5, [[]])
    g2, _ = ground_from_frame(boxes, vis[0], touch0[0])
    assert g2 == 3


def test_hand_inferred_free_at_ends_touching_and_moving_most() -> None:
    n_frames = 10
    boxes = np.zeros((n_frames, 4, 6))
    boxes[:, 0] = [-1, -1, -0.05, 1, 1, 0]                 # table
    boxes[:, 1] = [0, 0, 0, 0.1, 0.1, 0.1]                 # cube, still
    xs = np.linspace(0.5, 0.0, n_frames)
    boxes[:, 2, :] = np.stack([xs, 0 * xs, 0.1 + 0 * xs, xs + 0.1, 0.1 + 0 * xs,
                               0.2 + 0 * xs], axis=1)      # hand: moves 0.5 m
    boxes[:, 3] = [0.5, 0.5, 0.5, 0.6, 0.6, 0.6]
    boxes[:, 3, [0, 3]] += np.linspace(0, 2, n_frames)[:, None]  # flies far, touches nothing
    frames = [[(0, 1)]] * 3 + [[(0, 1), (1, 2)]] * 4 + [[(0, 1)]] * 3
    touch, vis = touch_codes(4, frames)
    h, how = hand_from_sequence(boxes, vis, touch, exclude=0)
    assert h == 2 and "free at its first and last frame" in how


@st.composite
def contact_scenes(draw: st.DrawFn) -> tuple[int, list[list[tuple[int, int]]]]:
    n = draw(st.integers(3, 6))
    n_frames = draw(st.integers(1, 12))
    pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
    frames = [draw(st.lists(st.sampled_from(pairs), max_size=4, unique=True))
              for _ in range(n_frames)]
    return n, frames


@settings(max_examples=150, deadline=None)
@given(contact_scenes())
def test_roles_are_causal_and_justified(scene: tuple[int, list[list[tuple[int, int]]]]) -> None:
    n, frames = scene
    ids = ["hand", "table", *(f"o{k}" for k in range(n - 2))]
    objs = objects(*ids)
    touch, vis = touch_codes(n, frames)
    full = roles_from_relations(objs, touch, vis, np.ones((len(frames), n)), 0, 1)
    lut = pair_lookup(n)
    fundamental: list[int] = [0]
    for r in "123":
        if r not in full.objects:
            assert all(q not in full.objects for q in "123"[int(r):])
            break
        o, f = full.objects[r], full.starts[r]
        assert o not in (0, 1)
        # It touches the hand or an earlier fundamental object at its start frame ...
        assert any(touch[f, lut[o, e]] == Symbol.T for e in fundamental)
        # ... and at no earlier frame did it touch one that was fundamental then.
        for g in range(f):
            engaged = [0] + [full.objects[q] for q in "123"[: int(r) - 1]
                             if full.starts[q] <= g]
            assert not any(touch[g, lut[o, e]] == Symbol.T for e in engaged)
        fundamental.append(o)
    # Causality: the roles seen on a prefix are the roles whose start lies in it.
    cut = len(frames) // 2
    part = roles_from_relations(objs, touch[:cut], vis[:cut], np.ones((cut, n)), 0, 1)
    expected = {r: full.objects[r] for r in "123" if r in full.objects and full.starts[r] < cut}
    assert {r: part.objects[r] for r in "123" if r in part.objects} == expected


def test_tracker_skips_unchanged_frames_but_stays_exact() -> None:
    t, vis = touch_codes(4, [[]] * 3 + [[(0, 2)]] * 3)
    tr = RoleTracker(["hand", "table", "a", "b"], [None] * 4, 0, 1)
    got = [tr.step(f, t[f], vis[f], np.ones(4)) for f in range(6)]
    assert got[3] == [("1", 2)] and all(not g for k, g in enumerate(got) if k != 3)


def test_a_hand_alone_is_told_as_such_when_no_ground_can_be_inferred() -> None:
    boxes = np.array([[0.0, 0, 0, 0.1, 0.1, 0.1], [1.0, 1, 1, 1.1, 1.1, 1.1]])
    ground, how = ground_from_frame(boxes, np.array([True, False]), np.zeros(1, np.int8),
                                    exclude=0)
    assert ground is None and how == "no visible object besides the hand in the first frame"
    ground, how = ground_from_frame(boxes, np.array([False, False]), np.zeros(1, np.int8))
    assert ground is None and how == "no visible object in the first frame"
