"""Relation rules with hand-built boxes (thesis §4.5, ch. 2 §III-C, ch. 3 §IV-B)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from esec.errors import EsecError, ParameterError, RecordingError
from esec.params import Params, default_params
from esec.relations import (
    RelationTracker,
    between_from_boxes,
    converse,
    destroyed_from_visibility,
    dynamic_from_centres,
    pair_indices,
    reference_frames,
    relations_from_recording,
    run_starts_from_visibility,
    static_from_boxes,
    touch_from_boxes,
)
from esec.symbols import Symbol
from stand_ins import Obj, Rec

S = Symbol
P = Params()
#: For rules about shape alone: unit boxes a few metres apart stay neighbours.
WIDE = P.with_(neighbour_radius=100.0)






def rec_from_boxes(boxes: np.ndarray, fps: float = 10.0, **kw: object) -> Rec:
    boxes = np.asarray(boxes, dtype=float)
    visible = ~np.isnan(boxes[..., 0])
    objects = kw.pop("objects", None) or tuple(Obj(f"o{n}") for n in range(boxes.shape[1]))
    return Rec(objects=objects, boxes=boxes, visible=visible, fps=fps, **kw)  # type: ignore[arg-type]


def box(x0: float, y0: float, z0: float, x1: float, y1: float, z1: float) -> np.ndarray:
    return np.array([x0, y0, z0, x1, y1, z1], dtype=float)


def ssr(a: np.ndarray, b: np.ndarray, touch: bool = False, params: Params = WIDE) -> S:
    return S(int(static_from_boxes(a, b, touch, params)))


J = box(0, 0, 0, 1, 1, 1)


def test_pair_indices_are_the_combinations_in_order() -> None:
    assert pair_indices(5).tolist() == [list(c) for c in itertools.combinations(range(5), 2)]
    assert pair_indices(1).shape == (0, 2)


# --- static: directions ------------------------------------------------------------------


@pytest.mark.parametrize(
    "i",
    [
        box(1.5, 0, 0, 2.5, 1, 1),  # same size, beside
        box(1.5, 0.2, 0.2, 1.7, 0.4, 0.4),  # smaller, inside j's vertical range
        box(1.5, -1, -1, 3.0, 2, 3),  # larger in every other direction
        box(1.5, 0, 0.8, 2.0, 1, 1.6),  # shifted up, still overlapping in height
        box(1.5, 0, -0.7, 2.0, 1, 0.1),  # shifted down, still overlapping in height
        box(0.6, 0, 0, 1.6, 1, 1),  # overlapping in x, shifted right (printed rule)
        box(1.0, 0, 0, 2.0, 1, 1),  # faces in contact: a zero-length overlap counts
    ],
)
def test_fig_4b_right_variants_are_around_and_left_is_the_converse(i: np.ndarray) -> None:
    assert ssr(i, J) is S.Ar
    assert ssr(J, i) is S.Ar  # Left(j, i) <=> Right(i, j)
    mirrored = i.copy()
    mirrored[[0, 3]] = 1 - i[[3, 0]]  # reflect x about 0.5: Left variants
    assert ssr(mirrored, J) is S.Ar


@pytest.mark.parametrize(
    ("i", "expected"),
    [
        (box(1.5, 0, 1.2, 2.5, 1, 2.0), S.O),  # up and to the right: no overlap in height
        (box(1.5, 1.5, 0, 2.5, 2.5, 1), S.O),  # diagonal in the lateral plane
        (box(0.2, 0.2, 1.2, 0.8, 0.8, 1.5), S.Ab),  # above: lateral overlap, height apart
        (box(0.2, 0.2, -1.5, 0.8, 0.8, -0.2), S.Be),
        (box(0.0, 1.5, 0.0, 1.0, 2.5, 1.0), S.Ar),  # front/back: axis 1
        (box(-1.0, -1.0, -1.0, 2.0, 2.0, 2.0), S.Sa),  # i surrounds j
    ],
)
def test_exception_conditions_and_other_directions(i: np.ndarray, expected: S) -> None:
    assert ssr(i, J) is expected


LATERAL = WIDE.with_(around="lateral")


@pytest.mark.parametrize(
    "i",
    [
        box(1.5, 0, 1.2, 2.5, 1, 2.0),  # up and to the right: no overlap in height
        box(1.5, 1.5, 0, 2.5, 2.5, 1),  # diagonal in the lateral plane
        box(1.5, 1.5, -2.0, 2.5, 2.5, -1.0),  # down and diagonal
    ],
)
def test_lateral_around_covers_the_space_beside_an_object_that_is_not_above_or_below(
    i: np.ndarray,
) -> None:
    # The printed exception conditions leave these neighbours without a relation; the
    # prose of §4.5 puts every lateral neighbour Around, touching or not.
    assert ssr(i, J) is S.O
    assert ssr(i, J, params=LATERAL) is S.Ar and ssr(J, i, params=LATERAL) is S.Ar
    assert ssr(i, J, touch=True, params=LATERAL) is S.ArT
    # Above, Below and Inside keep their own cells, and a pair beyond the neighbour radius
    # has no relation under either reading.
    above = box(0.2, 0.2, 1.2, 0.8, 0.8, 1.5)
    assert ssr(above, J, params=LATERAL) is S.Ab and ssr(J, above, params=LATERAL) is S.Be
    assert ssr(box(0.4, 0.4, 0.2, 0.6, 0.6, 0.5), J, params=LATERAL) is S.In
    far = LATERAL.with_(neighbour_radius=1.0)
    assert ssr(i + np.array([3.0, 0, 0, 3.0, 0, 0]), J, params=far) is S.O


def test_around_must_be_a_known_reading() -> None:
    with pytest.raises(ParameterError, match="around"):
        Params(around="diagonal")


def test_right_in_the_thesis_camera_frame_where_y_points_down() -> None:
    from esec.geometry import canonical_boxes

    # Camera frame: smaller y is higher. i has y in [-2, -1], j in [0, 1]: i is above j.
    i_cam, j_cam = box(0, -2, 0, 1, -1, 1), box(0, 0, 0, 1, 1, 1)
    i, j = canonical_boxes(i_cam, "-y"), canonical_boxes(j_cam, "-y")
    assert ssr(i, j) is S.Ab and ssr(j, i) is S.Be
    # Table 1 of ch. 2: Right is +x in the camera frame, Front +z; both merge to Around.
    assert ssr(canonical_boxes(box(2, 0, 0, 3, 1, 1), "-y"), j) is S.Ar
    assert ssr(canonical_boxes(box(0, 0, 2, 1, 1, 3), "-y"), j) is S.Ar


def test_touching_turns_above_below_around_into_top_bottom_touching_around() -> None:
    cube_on_table = box(0.2, 0.2, 1.0, 0.4, 0.4, 1.2)
    assert ssr(cube_on_table, J, touch=True) is S.To
    assert ssr(J, cube_on_table, touch=True) is S.Bo
    assert ssr(box(1.0, 0, 0, 2.0, 1, 1), J, touch=True) is S.ArT
    # Touching (3 mm diagonal gap) without any direction stays O.
    assert ssr(box(1.003, 1.003, 0, 2, 2, 1), J, touch=True) is S.O
    # Corner contact: closed intervals overlap on every axis, all shadows are 0: the tie
    # goes to Above.
    assert ssr(box(1.0, 1.0, 1.0, 2, 2, 2), J, touch=True) is S.To


def test_inside_and_surround() -> None:
    cup = box(0, 0, 0, 1, 1, 1)
    spoon = box(0.4, 0.4, 0.2, 0.6, 0.6, 1.5)  # sticks out of the top: Above also holds
    assert ssr(spoon, cup) is S.In
    assert ssr(cup, spoon) is S.Sa
    # Touching keeps In/Sa.
    assert ssr(spoon, cup, touch=True) is S.In
    # Bottoms equal counts (min_j <= min_i); resting on the rim top does not.
    assert ssr(box(0.2, 0.2, 0.0, 0.8, 0.8, 0.5), cup) is S.In
    assert ssr(box(0.2, 0.2, 1.0, 0.8, 0.8, 1.5), cup, touch=True) is S.To
    # Laterally sticking out of the cup: not inside.
    assert ssr(box(0.5, 0.4, 0.2, 1.2, 0.6, 0.8), cup) is S.Ar


def test_inside_margin_keeps_round_off_from_making_a_resting_box_inside() -> None:
    table = box(-1, -1, -0.04, 1, 1, 0.9)
    centre, half = 0.9 + 0.06, 0.06  # a cube of side 0.12 resting on the table
    resting = box(0, 0, centre - half, 0.1, 0.1, centre + half)
    assert resting[2] < table[5]  # round-off: 0.96 - 0.06 < 0.9
    assert ssr(resting, table, touch=True) is S.To
    assert ssr(resting, table, touch=True, params=P.with_(inside_margin=0.0)) is S.In


def test_same_footprint_same_bottom_lower_top_is_inside_equal_boxes_are_null() -> None:
    low, high = box(0, 0, 0, 1, 1, 0.5), box(0, 0, 0, 1, 1, 0.9)
    assert ssr(low, high) is S.In and ssr(high, low) is S.Sa
    assert ssr(J, J.copy(), touch=True) is S.O


def test_largest_shadow_chooses_the_main_relation() -> None:
    # Right and Above both hold; the face overlap decides.
    right_wins = box(0.9, 0, 0.5, 1.9, 1, 1.5)  # right-face overlap 1 x 0.5, top 0.1 x 1
    above_wins = box(0.5, 0, 0.9, 1.5, 1, 1.9)  # right-face overlap 1 x 0.1, top 0.5 x 1
    assert ssr(right_wins, J) is S.Ar and ssr(J, right_wins) is S.Ar
    assert ssr(above_wins, J) is S.Ab and ssr(J, above_wins) is S.Be
    tie = box(0.5, 0, 0.5, 1.5, 1, 1.5)  # both 0.5: Above/Below wins ties
    assert ssr(tie, J) is S.Ab and ssr(J, tie) is S.Be


def test_null_beyond_the_neighbour_radius_unless_touching() -> None:
    a = box(0, 0, 0, 0.125, 0.125, 0.125)
    assert ssr(box(1.0, 0, 0, 1.125, 0.125, 0.125), a, params=P) is S.Ar  # exactly 1 m
    assert ssr(box(1.01, 0, 0, 1.135, 0.125, 0.125), a, params=P) is S.O
    assert ssr(box(0, 0, 2, 0.125, 0.125, 2.125), a, params=P) is S.O
    # A small object touching a huge table far from the table's centre is still on top.
    table = box(-5, -5, -0.1, 5, 5, 0)
    assert ssr(box(4, 4, 0, 4.1, 4.1, 0.1), table, touch=True, params=P) is S.To
    assert ssr(box(4, 4, 0.2, 4.1, 4.1, 0.3), table, params=P) is S.O


def test_static_broadcasts_over_frames_and_pairs() -> None:
    a = np.broadcast_to(box(0.2, 0.2, 1.2, 0.8, 0.8, 1.5), (4, 3, 6))
    out = static_from_boxes(a, J, np.zeros((4, 3), dtype=bool))
    assert out.shape == (4, 3) and out.dtype == np.int8 and np.all(out == S.Ab)


def test_nan_boxes_give_null_not_an_error() -> None:
    assert ssr(np.full(6, np.nan), J) is S.O


# --- between -----------------------------------------------------------------------------


def test_between() -> None:
    a, b = box(0, 0, 0, 1, 1, 1), box(3, 0, 0, 4, 1, 1)
    assert between_from_boxes(a, b, box(1.5, 0.2, 0.2, 2.5, 0.8, 0.8))
    assert between_from_boxes(b, a, box(1.0, 0.0, 0.0, 3.0, 1.0, 1.0))  # fills the gap
    assert not between_from_boxes(a, b, box(1.5, 0.2, 0.2, 2.5, 1.2, 0.8))  # sticks out in y
    assert not between_from_boxes(a, b, box(0.5, 0.2, 0.2, 2.5, 0.8, 0.8))  # enters a
    assert not between_from_boxes(a, box(0.5, 0, 0, 4, 1, 1), box(0.6, 0.2, 0.2, 0.7, 0.8, 0.8))
    # Along the up axis (a stack with a gap) and broadcasting over several ks.
    top = box(0, 0, 3, 1, 1, 4)
    ks = np.stack((box(0.2, 0.2, 1.5, 0.8, 0.8, 2.5), box(0.2, 0.2, 0.5, 0.8, 0.8, 2.5)))
    assert between_from_boxes(a, top, ks).tolist() == [True, False]


def test_converse() -> None:
    pairs = {S.Ab: S.Be, S.To: S.Bo, S.In: S.Sa}
    for x, y in pairs.items():
        assert converse(x) == y and converse(y) == x
    others = [s for s in S if s not in pairs and s not in pairs.values()]
    assert converse(np.array(others, dtype=np.int8)).tolist() == [int(s) for s in others]
    with pytest.raises(ParameterError):
        converse(np.array([99]))


def test_touch_from_boxes_tolerance() -> None:
    assert touch_from_boxes(J, box(1.004, 0, 0, 2, 1, 1), 0.005)
    assert not touch_from_boxes(J, box(1.006, 0, 0, 2, 1, 1), 0.005)


# --- dynamic -------------------------------------------------------------------------------


def two_box_recording(pos_i: np.ndarray, pos_j: np.ndarray, size: float = 0.125) -> Rec:
    """Cubes of side ``size`` with minimum corners along the given (F, 3) tracks."""
    lo = np.stack((pos_i, pos_j), axis=1)
    return rec_from_boxes(np.concatenate((lo, lo + size), axis=-1))


def still(n: int, x: float = 0.0) -> np.ndarray:
    return np.tile([x, 0.0, 0.0], (n, 1))


def along_x(n: int, x0: float, step: float) -> np.ndarray:
    track = still(n, x0)
    track[:, 0] += step * np.arange(n)
    return track


#: The default profile with the window rule of Getting close / Moving apart (thesis §4.5
#: eq. 1-2): the distance's change over the dynamic window against ξ.
WINDOW = default_params().with_(dynamic_rule="window")


def test_getting_close_moving_apart_stable_over_the_window() -> None:
    # fps 10: K = 5. The distance shrinks by 1/32 m per frame; over the window the change
    # passes -0.1 m at the fourth frame of the window (4/32 = 0.125), before that S.
    rec = two_box_recording(along_x(12, 0.0, 1 / 32), still(12, 0.75))
    dyn = relations_from_recording(rec, WINDOW).dynamic[:, 0]
    assert [S(c) for c in dyn[:4]] == [S.S] * 4  # Δ = 0, -1/32, -2/32, -3/32
    assert all(S(c) is S.GC for c in dyn[4:])  # Δ over min(f, 5) frames <= -4/32
    back = two_box_recording(along_x(12, 0.5, -1 / 32), still(12, 0.75))
    assert [S(c) for c in relations_from_recording(back, WINDOW).dynamic[4:, 0]] == [S.MA] * 8
    parallel = two_box_recording(along_x(12, 0.0, 1 / 32), along_x(12, 0.5, 1 / 32))
    assert set(relations_from_recording(parallel).dynamic[:, 0].tolist()) == {S.S}


def _runs(codes: np.ndarray) -> list[Symbol]:
    """The symbols of ``codes`` with repeats removed."""
    return [S(int(c)) for k, c in enumerate(codes) if k == 0 or c != codes[k - 1]]


@pytest.mark.parametrize("step", [0.004, 0.016, 0.05])
def test_the_trend_rule_is_free_of_the_speed(step: float) -> None:
    # fps 10: a cube approaches another by 24 cm at 4 mm, 1.6 cm or 5 cm a frame (4, 16 or
    # 50 cm/s), then rests. Getting close once the gap has fallen by more than the trend
    # distance (3 cm) and while it still falls (by more than 5 mm over the window).
    p = default_params()
    assert p.dynamic_rule == "trend"
    n_move = round(0.24 / step)
    track = np.concatenate((along_x(n_move + 1, 0.0, step), still(20, n_move * step)))
    rec = two_box_recording(track, still(track.shape[0], 0.75))
    dyn = relations_from_recording(rec, p).dynamic[:, 0]
    assert _runs(dyn) == [S.S, S.GC, S.S]
    first = next(f for f in range(1, n_move + 1) if step * f > p.trend_distance)
    assert S(int(dyn[first - 1])) is S.S and S(int(dyn[first])) is S.GC
    # It ends once the window (K = 5 frames) holds no more motion.
    k = p.window_frames(10.0)
    assert S(int(dyn[n_move + k - 1])) is S.GC and S(int(dyn[n_move + k])) is S.S
    # Moving apart the same way.
    away = np.concatenate((track[::-1], still(20, 0.0)))
    back = two_box_recording(away, still(away.shape[0], 0.75))
    assert _runs(relations_from_recording(back, p).dynamic[:, 0]) == [S.S, S.MA, S.S]
    # The window rule sees a speed: the slow approach (2 cm over the window) stays Stable.
    window = _runs(relations_from_recording(rec, WINDOW).dynamic[:, 0])
    assert window == ([S.S] if step * k <= WINDOW.distance_threshold else [S.S, S.GC, S.S])


def test_the_trend_rule_ignores_a_wobble_below_the_trend_distance() -> None:
    # A cube swaying 2 cm to and fro (10 cm/s) beside another: its gap changes fast but
    # never by the trend distance: Stable throughout, where the window rule at a lower
    # threshold would flicker.
    n = 60
    sway = still(n)
    sway[:, 0] = 0.01 * np.sin(np.arange(n) * 2 * np.pi / 10)
    rec = two_box_recording(sway, still(n, 0.75))
    assert _runs(relations_from_recording(rec).dynamic[:, 0]) == [S.S]
    low = WINDOW.with_(distance_threshold=0.005)
    assert len(_runs(relations_from_recording(rec, low).dynamic[:, 0])) > 3


def test_touching_families_moving_halting_fixed_moving_together() -> None:
    size = 0.125
    base = still(12)
    on_top = base + np.array([0, 0, size])  # resting on the first cube
    halt = relations_from_recording(two_box_recording(base, on_top, size))
    assert set(halt.touch[:, 0].tolist()) == {S.T}
    assert set(halt.dynamic[:, 0].tolist()) == {S.HT}
    assert set(halt.static[:, 0].tolist()) == {S.Bo}
    carried = relations_from_recording(
        two_box_recording(
            along_x(12, 0, 1 / 64), along_x(12, 0, 1 / 64) + np.array([0, 0, size]), size
        )
    )
    # Moves 1/64 m per frame: more than 1 cm from the second frame of the window on.
    assert S(carried.dynamic[0, 0]) is S.HT and S(carried.dynamic[1, 0]) is S.MT
    assert set(carried.dynamic[1:, 0].tolist()) == {S.MT}
    sliding = relations_from_recording(
        two_box_recording(base, along_x(12, 0, 1 / 256) + np.array([0, 0, size]), size)
    )
    # 1/256 m per frame: the 1 cm movement threshold is passed after 3 frames.
    assert [S(c) for c in sliding.dynamic[:, 0]] == [S.HT] * 3 + [S.FMT] * 9


def test_dynamic_family_follows_the_touch_state_at_frame_f() -> None:
    # Contact begins at frame 4 while approaching fast: N frames are GC, T frames are
    # MT/FMT/HT (Appendix A eq. 13), never GC while touching.
    track = along_x(10, 0.0, 0.0625)
    track[4:, 0] = track[4, 0]
    rec = two_box_recording(track, still(10, 0.25 + 0.125))
    rel = relations_from_recording(rec)
    touch = rel.touch[:, 0] == S.T
    assert not touch[:3].any() and touch[4:].all()
    dyn = [S(c) for c in rel.dynamic[:, 0]]
    assert all(d in (S.MT, S.HT, S.FMT) for d, t in zip(dyn, touch, strict=True) if t)
    assert all(d in (S.GC, S.MA, S.S) for d, t in zip(dyn, touch, strict=True) if not t)
    assert dyn[4] is S.FMT and dyn[-1] is S.HT


def test_null_dynamic_beyond_the_neighbour_radius() -> None:
    rec = two_box_recording(still(6), still(6, 2.0))
    rel = relations_from_recording(rec)
    assert set(rel.dynamic[:, 0].tolist()) == {S.Q}
    assert set(rel.static[:, 0].tolist()) == {S.O}
    assert set(rel.touch[:, 0].tolist()) == {S.N}


def test_window_restarts_when_an_object_appears() -> None:
    # Object 1 is hidden on frames 3-4 and reappears 0.5 m closer: its window starts again,
    # so the jump is not a getting-close and the first visible frame has an empty window.
    far = still(12, 0.9)
    far[5:, 0] = 0.4
    boxes = np.concatenate(
        (np.stack((still(12), far), 1), np.stack((still(12), far), 1) + 0.125), axis=-1
    )
    boxes[3:5, 1] = np.nan
    rel = relations_from_recording(rec_from_boxes(boxes))
    assert [S(c) for c in rel.dynamic[:, 0]] == [S.S] * 3 + [S.A] * 2 + [S.S] * 7
    assert [S(c) for c in rel.touch[3:5, 0]] == [S.A, S.A]
    assert [S(c) for c in rel.static[3:5, 0]] == [S.A, S.A]


def test_reference_frames_and_run_starts() -> None:
    vis = np.array([[1, 0], [1, 1], [0, 1], [1, 1], [1, 1], [1, 1]], dtype=bool)
    starts = run_starts_from_visibility(vis)
    assert starts[:, 0].tolist()[:2] == [0, 0] and starts[3:, 0].tolist() == [3, 3, 3]
    assert starts[1:, 1].tolist() == [1, 1, 1, 1, 1]
    f = np.arange(6)
    refs = reference_frames(f, 2, starts[:, 0], starts[:, 1])
    assert refs[3:].tolist() == [3, 3, 3]  # object 0 reappears at 3; then max(f - 2, 3)
    assert reference_frames(np.arange(8), 2, np.zeros(8, int), np.zeros(8, int)).tolist() == [
        0,
        0,
        0,
        1,
        2,
        3,
        4,
        5,
    ]


def test_dynamic_from_centres_sign_of_the_distance_change() -> None:
    z = np.zeros(3)
    # j stays, i was 0.5 m away and is now 0.3 m away: Δ = -0.2 < -0.1 -> GC.
    assert dynamic_from_centres([0.3, 0, 0], z, [0.5, 0, 0], z, False) == S.GC
    assert dynamic_from_centres([0.5, 0, 0], z, [0.3, 0, 0], z, False) == S.MA
    assert dynamic_from_centres([0.35, 0, 0], z, [0.3, 0, 0], z, False) == S.S


# --- absent and destroyed -----------------------------------------------------------------


def test_absent_and_destroyed() -> None:
    objects = (Obj("hand"), Obj("cucumber"), Obj("slice", parent="cucumber"))
    boxes = np.full((6, 3, 6), np.nan)
    boxes[:, 0] = box(0, 0, 0.5, 0.1, 0.1, 0.6)
    boxes[:4, 1] = box(0, 0, 0, 0.3, 0.1, 0.1)  # the whole cucumber until frame 3
    boxes[3:5, 2] = box(0.3, 0, 0, 0.4, 0.1, 0.1)  # the slice from frame 3, gone at 5
    boxes[2, 0] = np.nan  # hand hidden at frame 2
    rel = relations_from_recording(rec_from_boxes(boxes, objects=objects))
    hc, hs, cs = 0, 1, 2  # pairs (0,1) (0,2) (1,2)
    for rows in (rel.touch, rel.static, rel.dynamic):
        col = [S(c) for c in rows[:, hc]]
        assert col[2] is S.A  # hand hidden
        assert col[3:] == [S.X] * 3  # destroyed from the slice's first frame, for good
        assert [S(c) for c in rows[:3, hs]] == [S.A] * 3
        assert [S(c) for c in rows[3:5, hs]] != [S.A] * 2
        assert S(rows[5, hs]) is S.A  # the slice is gone: absent, not destroyed
        assert [S(c) for c in rows[3:, cs]] == [S.X] * 3
    vis = ~np.isnan(boxes[..., 0])
    destroyed = destroyed_from_visibility(vis, np.array([-1, -1, 1]))
    assert destroyed[:, 1].tolist() == [False] * 3 + [True] * 3
    assert not destroyed[:, [0, 2]].any()


def test_a_fragments_pair_with_its_parent_is_destroyed_at_the_cut_under_robust() -> None:
    # The robust profile holds a change for its minimum duration, but presence changes are
    # taken at once; absent -> destroyed is one too (newuser8: the parent and its own
    # fragment stayed A for 0.1 s after the cut while the parent's other pairs were X).
    from esec.params import ROBUST

    objects = (Obj("hand"), Obj("table"), Obj("cucumber"), Obj("slice", parent="cucumber"))
    n, cut = 30, 12
    boxes = np.full((n, 4, 6), np.nan)
    boxes[:, 0] = box(0.0, 0.0, 0.3, 0.1, 0.1, 0.4)
    boxes[:, 1] = box(-1.0, -1.0, -0.1, 1.0, 1.0, 0.0)
    boxes[:cut, 2] = box(0.2, 0.0, 0.0, 0.5, 0.1, 0.1)
    boxes[cut:, 3] = box(0.2, 0.0, 0.0, 0.3, 0.1, 0.1)
    rec = rec_from_boxes(boxes, fps=30.0, objects=objects)
    assert ROBUST.duration_frames(30.0) > 1
    rel = relations_from_recording(rec, ROBUST)
    pairs = [tuple(int(v) for v in pq) for pq in rel.pairs]
    parent_slice, parent_table = pairs.index((2, 3)), pairs.index((1, 2))
    tracker = RelationTracker(objects, 30.0, "+z", ROBUST)
    streamed = [tracker.push(boxes[f], ~np.isnan(boxes[f, :, 0])) for f in range(n)]
    for name in ("touch", "static", "dynamic"):
        rows = getattr(rel, name)
        assert [S(c) for c in rows[:cut, parent_slice]] == [S.A] * cut
        assert [S(c) for c in rows[cut:, parent_slice]] == [S.X] * (n - cut)
        assert [S(c) for c in rows[cut:, parent_table]] == [S.X] * (n - cut)
        assert [getattr(r, name)[parent_slice] for r in streamed] == rows[:, parent_slice].tolist()


def test_unknown_parent_is_an_error() -> None:
    objects = (Obj("a"), Obj("b", parent="ghost"))
    with pytest.raises(ParameterError, match="ghost"):
        relations_from_recording(rec_from_boxes(np.zeros((1, 2, 6)), objects=objects))


# --- streaming -------------------------------------------------------------------------------


def test_tracker_rows_equal_batch_rows_on_a_hand_made_recording() -> None:
    rec = two_box_recording(along_x(12, 0.0, 1 / 32), still(12, 0.75))
    batch = relations_from_recording(rec)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up)
    for f in range(12):
        row = tracker.push(rec.boxes[f], rec.visible[f])
        assert row.touch.tolist() == batch.touch[f].tolist()
        assert row.static.tolist() == batch.static[f].tolist()
        assert row.dynamic.tolist() == batch.dynamic[f].tolist()


def test_tracker_bad_input_is_a_domain_error_naming_the_frame() -> None:
    objects = (Obj("a"), Obj("b"))
    tracker = RelationTracker(objects, 30.0, "+z")
    with pytest.raises(RecordingError, match="frame 0"):
        tracker.push(np.zeros((3, 6)), np.ones(3, dtype=bool))
    bad = np.zeros((2, 6))
    bad[1, 2] = np.nan
    with pytest.raises(RecordingError, match=r"frame 0\.b: visible box is not finite"):
        tracker.push(bad, np.ones(2, dtype=bool))
    with pytest.raises(RecordingError, match=r"frame 0\.points: unknown object index 5"):
        tracker.push(np.zeros((2, 6)), np.ones(2, dtype=bool), points={5: np.zeros((1, 3))})
    assert tracker.frame == 0  # nothing was consumed by the rejected frames
    with pytest.raises(ParameterError, match="up axis"):
        RelationTracker(objects, 30.0, "upwards")
    with pytest.raises(ParameterError, match="fps"):
        RelationTracker(objects, 0.0, "+z")
    assert issubclass(RecordingError, EsecError)


def test_point_clouds_refine_contact_in_batch_and_stream() -> None:
    # Two L-shaped clouds whose boxes overlap but whose points stay 0.2 m apart, then a
    # frame where the second cloud is moved onto the first.
    t = np.linspace(0, 0.5, 11)
    a = np.concatenate((np.c_[t, 0 * t, 0 * t], np.c_[0 * t, t, 0 * t]))
    b_far = np.concatenate((np.c_[t, 0 * t + 0.5, 0 * t], np.c_[0 * t + 0.5, t, 0 * t]))
    b_far = b_far + np.array([0.2, 0.2, 0])
    b_near = b_far - np.array([0.2, 0.2, 0])  # shares points with a: contact
    clouds = {0: [a, a], 1: [b_far, b_near]}
    boxes = np.array(
        [[np.r_[c.min(0), c.max(0)] for c in (a, b)] for b in (b_far, b_near)], dtype=float
    )
    rec = rec_from_boxes(boxes, points=clouds)
    rel = relations_from_recording(rec)
    assert [S(x) for x in rel.touch[:, 0]] == [S.N, S.T]
    tracker = RelationTracker(rec.objects, rec.fps, rec.up)
    for f in range(2):
        row = tracker.push(boxes[f], rec.visible[f], points={0: a, 1: clouds[1][f]})
        assert row.touch.tolist() == rel.touch[f].tolist()


def test_single_object_has_no_pairs() -> None:
    rel = relations_from_recording(rec_from_boxes(np.zeros((3, 1, 6))))
    assert rel.pairs.shape == (0, 2) and rel.touch.shape == (3, 0)


def test_with_the_recording_reader() -> None:
    from esec.recording import recording_from_json

    doc = {
        "format": "esec.recording/1",
        "fps": 10.0,
        "units": "m",
        "up": "-y",  # thesis camera frame: y points down
        "objects": [
            {"id": "hand", "role": "hand"},
            {"id": "table", "role": "ground"},
            {"id": "c1"},
        ],
        "frames": [
            {
                "t": 0.1 * f,
                "objects": {
                    "table": {"box": [-0.8, 0.0, -0.6, 0.8, 0.04, 0.6]},
                    "c1": {"box": [0.1, -0.06, 0.0, 0.16, 0.0, 0.06]},
                    # A cube turned 45 degrees about the vertical axis (camera y) coming down
                    # onto c1.
                    "hand": {
                        "cube": {
                            "center": [0.13, -0.08 - 0.06 * (5 - f), 0.03],
                            "size": [0.04, 0.04, 0.04],
                            "quat": [np.cos(np.pi / 8), 0.0, np.sin(np.pi / 8), 0.0],
                        }
                    },
                },
            }
            for f in range(6)
        ],
    }
    rec = recording_from_json(doc)
    rel = relations_from_recording(rec, WINDOW)
    hand_table, hand_c1, table_c1 = 0, 1, 2  # pairs (0, 1), (0, 2), (1, 2)
    assert set(rel.static[:, table_c1].tolist()) == {S.Bo}  # table below c1, touching
    assert set(rel.static[:, hand_table].tolist()) == {S.Ab}
    assert [S(x) for x in rel.static[:, hand_c1]] == [S.Ab] * 5 + [S.To]
    # K = 5 frames; the distance shrinks 6 cm a frame: GC once the change passes 10 cm.
    assert [S(x) for x in rel.dynamic[:, hand_c1]] == [S.S] * 2 + [S.GC] * 3 + [S.FMT]
    assert [S(x) for x in rel.touch[:, hand_c1]] == [S.N] * 5 + [S.T]
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, WINDOW)
    for f in range(rec.boxes.shape[0]):
        cubes = None if rec.cubes is None else rec.cubes[f]
        row = tracker.push(rec.boxes[f], rec.visible[f], cubes)
        assert row.static.tolist() == rel.static[f].tolist()
        assert row.dynamic.tolist() == rel.dynamic[f].tolist()


def test_blocks_of_frames_do_not_change_the_result(monkeypatch: pytest.MonkeyPatch) -> None:
    import esec.relations as relations

    rng = np.random.default_rng(11)
    lo = rng.integers(-4, 4, (1, 4, 3)) + np.cumsum(rng.integers(-1, 2, (20, 4, 3)), 0)
    boxes = np.concatenate((lo, lo + 3), axis=-1) / 32
    boxes[rng.random((20, 4)) < 0.15] = np.nan
    rec = rec_from_boxes(boxes)
    whole = relations_from_recording(rec)
    monkeypatch.setattr(relations, "_BLOCK", 7)  # one frame (6 pairs) per block
    pieces = relations_from_recording(rec)
    for name in ("touch", "static", "dynamic"):
        np.testing.assert_array_equal(getattr(pieces, name), getattr(whole, name))
    assert len(set(whole.dynamic.ravel().tolist())) > 2
