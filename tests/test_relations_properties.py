"""Invariants of the relation rules (Hypothesis).

Coordinates are drawn on a dyadic grid (multiples of 1/32 m) so that translations, axis
permutations and sign flips are exact in floating point: the invariants are then exact
equalities, not approximate ones.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.geometry import UP_AXES, canonical_transform
from esec.params import Params
from esec.relations import (
    RelationTracker,
    converse,
    dynamic_from_boxes,
    relations_from_recording,
    static_from_boxes,
    touch_from_boxes,
)
from esec.symbols import Symbol
from stand_ins import Obj, Rec

GRID = 1 / 32
S = Symbol
P = Params()






@st.composite
def boxes(draw: st.DrawFn, shape: tuple[int, ...] = ()) -> np.ndarray:
    """Boxes on the grid, within a 0.75 m region (a few pairs beyond the 1 m radius)."""
    n = int(np.prod(shape)) if shape else 1
    lo = draw(st.lists(st.integers(-12, 12), min_size=3 * n, max_size=3 * n))
    size = draw(st.lists(st.integers(1, 16), min_size=3 * n, max_size=3 * n))
    lo_a = np.array(lo, dtype=float).reshape((*shape, 3)) * GRID
    hi_a = lo_a + np.array(size, dtype=float).reshape((*shape, 3)) * GRID
    return np.concatenate((lo_a, hi_a), axis=-1)


shift = st.lists(st.integers(-64, 64), min_size=3, max_size=3).map(
    lambda v: np.array(v, dtype=float) * GRID
)
pair_boxes = boxes(shape=(8,))


@st.composite
def partners(draw: st.DrawFn) -> np.ndarray:
    """Second boxes for :data:`pair_boxes`: independent, or nested in / around the first
    (so that Inside and Surround occur often). Returned as (2, 8, 6): first, second."""
    a = draw(pair_boxes)
    b = draw(pair_boxes)
    nest = np.array(draw(st.lists(st.booleans(), min_size=8, max_size=8)))
    inset = np.array(draw(st.lists(st.integers(0, 3), min_size=48, max_size=48))).reshape(8, 6)
    inner = a + np.concatenate((inset[:, :3], -inset[:, 3:]), axis=1) * GRID
    inner[:, 5] = np.maximum(inner[:, 5], inner[:, 2] + GRID) + inset[:, 5] * GRID
    inner[:, 3:5] = np.maximum(inner[:, 3:5], inner[:, :2])
    b = np.where(nest[:, None], inner, b)
    out: np.ndarray = np.stack((a, b))
    return out


def translated(b: np.ndarray, t: np.ndarray) -> np.ndarray:
    out: np.ndarray = b + np.concatenate((t, t))
    return out


def rotated_90_about_up(b: np.ndarray) -> np.ndarray:
    """(x, y, z) -> (-y, x, z): a 90 degree turn of the lateral axes about axis 2."""
    return np.stack((-b[..., 4], b[..., 0], b[..., 2], -b[..., 1], b[..., 3], b[..., 5]), axis=-1)


def all_relations(
    a: np.ndarray, b: np.ndarray, a_ref: np.ndarray, b_ref: np.ndarray, params: Params = P
) -> tuple[list[int], list[int], list[int]]:
    touch = touch_from_boxes(a, b, params.contact_tolerance)
    return (
        touch.tolist(),
        static_from_boxes(a, b, touch, params).tolist(),
        dynamic_from_boxes(a, b, a_ref, b_ref, touch, params).tolist(),
    )


@settings(max_examples=150, deadline=None)
@given(ab=partners(), ar=pair_boxes, br=pair_boxes, t=shift)
def test_translation_invariance(
    ab: np.ndarray, ar: np.ndarray, br: np.ndarray, t: np.ndarray
) -> None:
    a, b = ab
    moved = [translated(x, t) for x in (a, b, ar, br)]
    assert all_relations(a, b, ar, br) == all_relations(moved[0], moved[1], moved[2], moved[3])


@settings(max_examples=150, deadline=None)
@given(ab=partners(), ar=pair_boxes, br=pair_boxes)
def test_swapping_the_pair_gives_the_converse(
    ab: np.ndarray, ar: np.ndarray, br: np.ndarray
) -> None:
    a, b = ab
    touch, static, dynamic = all_relations(a, b, ar, br)
    touch_s, static_s, dynamic_s = all_relations(b, a, br, ar)
    assert touch_s == touch
    assert static_s == converse(np.array(static, dtype=np.int8)).tolist()
    assert dynamic_s == dynamic


@settings(max_examples=100, deadline=None)
@given(ab=partners(), ar=pair_boxes, br=pair_boxes)
def test_lateral_around_keeps_the_converse_and_only_fills_null_cells_of_neighbours(
    ab: np.ndarray, ar: np.ndarray, br: np.ndarray
) -> None:
    a, b = ab
    lateral = P.with_(around="lateral")
    _, static, _ = all_relations(a, b, ar, br, lateral)
    _, static_s, _ = all_relations(b, a, br, ar, lateral)
    assert static_s == converse(np.array(static, dtype=np.int8)).tolist()
    _, printed, _ = all_relations(a, b, ar, br)
    touch = touch_from_boxes(a, b, P.contact_tolerance)
    near = (np.linalg.norm((a[:, :3] + a[:, 3:]) - (b[:, :3] + b[:, 3:]), axis=1) / 2
            <= P.neighbour_radius) | touch
    for k, (x, y) in enumerate(zip(printed, static, strict=True)):
        if x != S.O:
            assert y == x
        elif near[k]:
            assert y == (S.ArT if touch[k] else S.Ar)
        else:
            assert y == S.O


@settings(max_examples=150, deadline=None)
@given(ab=partners(), ar=pair_boxes, br=pair_boxes)
def test_turning_the_lateral_axes_by_90_degrees_changes_nothing(
    ab: np.ndarray, ar: np.ndarray, br: np.ndarray
) -> None:
    a, b = ab
    turned = [rotated_90_about_up(x) for x in (a, b, ar, br)]
    assert all_relations(a, b, ar, br) == all_relations(turned[0], turned[1], turned[2], turned[3])


@settings(max_examples=60, deadline=None)
@given(ab=partners(), up=st.sampled_from(UP_AXES))
def test_same_scene_in_any_up_convention_gives_the_same_static_relations(
    ab: np.ndarray, up: str
) -> None:
    """A scene written with axis 2 up, re-expressed in the ``up`` convention and brought
    back with canonical_boxes, keeps its relations (the rotation is a proper one)."""
    from esec.geometry import canonical_boxes

    a, b = ab
    c = canonical_transform(up)

    def to_file(x: np.ndarray) -> np.ndarray:  # inverse of the canonical transform
        lo, hi = x[..., :3] @ c, x[..., 3:] @ c
        return np.concatenate((np.minimum(lo, hi), np.maximum(lo, hi)), axis=-1)

    a2, b2 = canonical_boxes(to_file(a), up), canonical_boxes(to_file(b), up)
    np.testing.assert_array_equal(a2, a)
    touch = touch_from_boxes(a, b, P.contact_tolerance)
    assert static_from_boxes(a2, b2, touch).tolist() == static_from_boxes(a, b, touch).tolist()


@st.composite
def recordings(draw: st.DrawFn) -> Rec:
    n = draw(st.integers(2, 5))
    frames = draw(st.integers(1, 24))
    fps = draw(st.sampled_from([2.0, 6.0, 10.0, 30.0]))
    up = draw(st.sampled_from(UP_AXES))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    # Random walks on the grid, small enough that pairs touch, approach and part.
    # Some objects stand still, the others move on half of the frames.
    steps = rng.integers(-2, 3, (frames, n, 3)) * (rng.random((frames, n, 1)) < 0.5)
    steps *= rng.random((1, n, 1)) < 0.6
    lo = rng.integers(-6, 6, (1, n, 3)) + np.cumsum(steps, 0)
    size = rng.integers(1, 12, (1, n, 3))
    b = np.concatenate((lo, lo + size), axis=-1).astype(float) * GRID
    b = np.broadcast_to(b, (frames, n, 6)).copy()
    visible = rng.random((frames, n)) > 0.2
    b[~visible] = np.nan
    parents: list[str | None] = [None] * n
    if draw(st.booleans()) and n >= 3:
        parents[n - 1] = "o0"  # the last object is a fragment of the first
    objects = tuple(Obj(f"o{k}", parent=parents[k]) for k in range(n))
    cubes = None
    if draw(st.booleans()):
        # Some objects as oriented cubes turned about z (contact refined by SAT).
        cubes = np.full((frames, n, 10), np.nan)
        turned = rng.random(n) < 0.5
        centre = (b[..., :3] + b[..., 3:]) / 2
        sz = b[..., 3:] - b[..., :3]
        ang = rng.uniform(0, np.pi, n)
        quat = np.stack((np.cos(ang / 2), 0 * ang, 0 * ang, np.sin(ang / 2)), -1)
        for k in np.flatnonzero(turned):
            cubes[:, k, :3], cubes[:, k, 3:6], cubes[:, k, 6:] = centre[:, k], sz[:, k], quat[k]
        cubes[~visible] = np.nan
    return Rec(objects, b, visible, fps, up, cubes)


@settings(max_examples=60, deadline=None)
@given(rec=recordings())
def test_tracker_equals_batch_on_random_recordings(rec: Rec) -> None:
    batch = relations_from_recording(rec)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up)
    for f in range(rec.boxes.shape[0]):
        row = tracker.push(
            rec.boxes[f], rec.visible[f], None if rec.cubes is None else rec.cubes[f]
        )
        assert row.touch.tolist() == batch.touch[f].tolist()
        assert row.static.tolist() == batch.static[f].tolist()
        assert row.dynamic.tolist() == batch.dynamic[f].tolist()


@settings(max_examples=30, deadline=None)
@given(rec=recordings())
def test_consistency_rule_of_appendix_a_eq_13(rec: Rec) -> None:
    """T => DSR in {HT, MT, FMT}; N => DSR in {MA, GC, S, Q}; A and X on all three rows."""
    rel = relations_from_recording(rec)
    t = rel.touch == S.T
    assert np.isin(rel.dynamic[t], [S.HT, S.MT, S.FMT]).all()
    assert np.isin(rel.dynamic[rel.touch == S.N], [S.MA, S.GC, S.S, S.Q]).all()
    for shared in (S.A, S.X):
        m = rel.touch == shared
        assert (rel.static[m] == shared).all() and (rel.dynamic[m] == shared).all()


# --- dynamic_distance "gap" (the MAVRE profile of the simulator, spec-notes "Simulator")

GAP = Params(dynamic_distance="gap")


@settings(max_examples=100, deadline=None)
@given(ab=partners(), ar=pair_boxes, br=pair_boxes, t=shift)
def test_gap_distance_translation_invariance_and_symmetry(
    ab: np.ndarray, ar: np.ndarray, br: np.ndarray, t: np.ndarray
) -> None:
    a, b = ab
    moved = [translated(x, t) for x in (a, b, ar, br)]
    rel = all_relations(a, b, ar, br, GAP)
    assert rel == all_relations(moved[0], moved[1], moved[2], moved[3], GAP)
    assert all_relations(b, a, br, ar, GAP)[2] == rel[2]
    turned = [rotated_90_about_up(x) for x in (a, b, ar, br)]
    assert all_relations(turned[0], turned[1], turned[2], turned[3], GAP) == rel


@settings(max_examples=40, deadline=None)
@given(rec=recordings())
def test_tracker_equals_batch_with_gap_distance(rec: Rec) -> None:
    batch = relations_from_recording(rec, GAP)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, GAP)
    for f in range(rec.boxes.shape[0]):
        row = tracker.push(
            rec.boxes[f], rec.visible[f], None if rec.cubes is None else rec.cubes[f]
        )
        assert row.dynamic.tolist() == batch.dynamic[f].tolist()
        assert row.static.tolist() == batch.static[f].tolist()


def test_gap_distance_sees_a_lift_off_a_large_table_and_not_a_move_above_it() -> None:
    """Thesis ch. 2 prose: "the distance between two objects' AABB"; the §4.5 formula's
    centre distance barely changes when a cube next to a 2.5 m table's edge is lifted."""
    table = np.array([-1.25, -1.25, -0.04, 1.25, 1.25, 0.0])
    cube = np.array([0.7, 0.0, 0.0, 0.76, 0.06, 0.06])
    lifted = cube + np.array([0, 0, 0.15, 0, 0, 0.15])
    slid = cube + np.array([-0.3, 0.2, 0.02, -0.3, 0.2, 0.02])
    no = np.array(False)
    assert dynamic_from_boxes(lifted, table, cube, table, no, P) == S.S
    assert dynamic_from_boxes(lifted, table, cube, table, no, GAP) == S.MA
    assert dynamic_from_boxes(cube, table, lifted, table, no, GAP) == S.GC
    assert dynamic_from_boxes(slid, table, cube, table, no, GAP) == S.S
    assert dynamic_from_boxes(slid, table, cube, table, no, P) == S.GC


def test_dynamic_distance_must_be_a_known_name() -> None:
    import pytest

    from esec.errors import ParameterError

    with pytest.raises(ParameterError, match="dynamic_distance"):
        Params(dynamic_distance="surface")
    with pytest.raises(ParameterError, match="dynamic_distance"):
        Params().with_(dynamic_distance=3)
