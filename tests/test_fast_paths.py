"""The speed-ups give exactly the answers of the plain computations.

Each fast path is compared, as a property over random inputs, with a reference written
here from the definitions (or with the unoptimised path it replaces): the streaming
neighbour prefilter, the point-cloud cache, the canonical-frame gather, the AABB of a cloud,
the threaded similarity kernel and the incremental prefix similarity of the predictor.
No timing is asserted.
"""

from __future__ import annotations

import multiprocessing
import sys

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec import compare as sim
from esec.chain import Chain
from esec.compare import ChainStack, similarity, similarity_to_many, stack_from_chains
from esec.geometry import (
    UP_AXES,
    CloudCache,
    aabb_from_points,
    box_gap,
    canonical_boxes,
    cloud_gap,
    touch_from_geometry,
)
from esec.learn.classify import ChainClassifier
from esec.learn.predict import PredictionStream
from esec.params import Params
from esec.relations import (
    RelationTracker,
    centres_from_boxes,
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

Floats = npt.NDArray[np.float64]






def _spread_scene(seed: int, n: int, n_frames: int, up: str) -> Rec:
    """Objects scattered over a few metres (many pairs beyond the 1 m radius), a large slab
    that touches boxes whose centres are more than 1 m away from its own, random sizes,
    random visibility, and boxes that sometimes rest exactly on one another."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-2.5, 2.5, size=(n, 3)) + np.cumsum(
        rng.normal(0, 0.15, size=(n_frames, n, 3)), axis=0
    )
    half = rng.uniform(0.02, 0.4, size=(n, 3))
    boxes = np.concatenate((centres - half, centres + half), axis=-1)
    # Object 0: a 4 m slab; object 1 rests on it far from its centre (touching, > 1 m).
    boxes[:, 0] = [-2.0, -2.0, -0.1, 2.0, 2.0, 0.0]
    boxes[:, 1, 2], boxes[:, 1, 5] = 0.0, 0.1
    boxes[:, 1, [0, 3]] = np.array([1.7, 1.9])
    # Object 2 sits exactly on top of object 3 in every frame (gap 0).
    boxes[:, 2] = boxes[:, 3]
    lift = boxes[:, 3, 5] - boxes[:, 3, 2]
    boxes[:, 2, 2] += lift
    boxes[:, 2, 5] += lift
    boxes = np.round(boxes, 3)
    visible = rng.random((n_frames, n)) > 0.15
    boxes = np.where(visible[..., None], boxes, np.nan)
    return Rec(tuple(Obj(f"o{k}") for k in range(n)), boxes, visible, up=up)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 2**31 - 1), st.integers(4, 9), st.integers(1, 12), st.sampled_from(UP_AXES),
    st.sampled_from(["centre", "gap"]),
)
def test_neighbour_prefilter_gives_the_full_relations(
    seed: int, n: int, n_frames: int, up: str, distance: str
) -> None:
    rec = _spread_scene(seed, n, n_frames, up)
    params = Params(dynamic_distance=distance)
    # Reference: every rule over every pair, from the definitions' functions.
    pairs = pair_indices(n)
    i, j = pairs[:, 0], pairs[:, 1]
    canon = canonical_boxes(rec.boxes, up)
    centres = centres_from_boxes(canon)
    starts = run_starts_from_visibility(rec.visible)
    window = params.window_frames(rec.fps)
    tracker = RelationTracker(rec.objects, rec.fps, up, params)
    for f in range(n_frames):
        touch = touch_from_boxes(rec.boxes[f, i], rec.boxes[f, j], params.contact_tolerance)
        static = static_from_boxes(canon[f, i], canon[f, j], touch, params)
        refs = reference_frames(np.intp(f), window, starts[f, i], starts[f, j])
        gaps = (box_gap(canon[f, i], canon[f, j]), box_gap(canon[refs, i], canon[refs, j]))
        dynamic = dynamic_from_centres(
            centres[f, i], centres[f, j], centres[refs, i], centres[refs, j], touch, params,
            gaps if distance == "gap" else None,
        )
        absent = ~(rec.visible[f, i] & rec.visible[f, j])
        row = tracker.push(rec.boxes[f], rec.visible[f])
        t_ref = np.where(absent, Symbol.A, np.where(touch, Symbol.T, Symbol.N))
        assert row.touch.tolist() == t_ref.tolist()
        assert row.static.tolist() == np.where(absent, Symbol.A, static).tolist()
        assert row.dynamic.tolist() == np.where(absent, Symbol.A, dynamic).tolist()


def test_spread_scenes_have_far_pairs_and_far_touching_pairs() -> None:
    # The property above is only worth something if the scenes exercise the prefilter.
    rec = _spread_scene(0, 8, 6, "+z")
    rel = relations_from_recording(rec)
    pairs = pair_indices(8)
    canon = canonical_boxes(rec.boxes, "+z")
    c = centres_from_boxes(canon)
    dist = np.linalg.norm(c[:, pairs[:, 0]] - c[:, pairs[:, 1]], axis=-1)
    assert np.any((rel.static == Symbol.O) & (dist > 1.0))
    assert np.any((rel.touch == Symbol.T) & (dist > 1.0))


def test_touching_pair_beyond_the_radius_is_still_a_neighbour() -> None:
    # A 4 m table and a cup on its corner: centres 2.6 m apart, yet touching (To/Bo, HT).
    table = [-2.0, -2.0, -0.1, 2.0, 2.0, 0.0]
    cup = [1.8, 1.8, 0.0, 1.9, 1.9, 0.1]
    objs = (Obj("table"), Obj("cup"))
    tracker = RelationTracker(objs, 10.0, "+z")
    row = tracker.push(np.array([table, cup]), np.ones(2, dtype=bool))
    assert (row.touch[0], row.static[0], row.dynamic[0]) == (Symbol.T, Symbol.Bo, Symbol.HT)
    far = np.array([table, [4.0, 4.0, 0.5, 4.1, 4.1, 0.6]])
    row = tracker.push(far, np.ones(2, dtype=bool))
    assert (row.touch[0], row.static[0], row.dynamic[0]) == (Symbol.N, Symbol.O, Symbol.Q)


def _cloud(rng: np.random.Generator, centre: Floats, m: int) -> Floats:
    return centre + rng.uniform(-0.05, 0.05, size=(m, 3))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 5), st.integers(2, 10), st.booleans())
def test_cloud_cache_gives_the_uncached_touch(
    seed: int, n: int, n_frames: int, refill: bool
) -> None:
    # Clouds that stay unchanged for runs of frames (the cache keeps their trees and pair
    # answers) and move otherwise; with ``refill`` a moved cloud is written into the same
    # buffer, so identity alone would wrongly say "unchanged".
    rng = np.random.default_rng(seed)
    tol = 0.005
    centres = rng.uniform(-0.08, 0.08, size=(n, 3))
    buffers = [_cloud(rng, centres[k], int(rng.integers(5, 60))) for k in range(n)]
    cache = CloudCache()
    pairs = pair_indices(n)
    for f in range(n_frames):
        for k in range(n):
            if rng.random() < 0.4:
                shift = rng.normal(0, 0.03, 3)
                if refill:
                    buffers[k] += shift
                else:
                    buffers[k] = buffers[k] + shift
        clouds = {k: [buffers[k]] for k in range(n)}
        boxes = np.array([aabb_from_points(buffers[k]) for k in range(n)])[None]
        fast = touch_from_geometry(boxes, pairs, tol, None, clouds, cache=cache, first_frame=f)
        plain = touch_from_geometry(boxes, pairs, tol, None, clouds)
        assert fast.tolist() == plain.tolist()
        for p, (a, b) in enumerate(pairs):
            assert bool(plain[0, p]) == (cloud_gap(buffers[a], buffers[b], tol) <= tol)


def test_cloud_cache_sees_contact_appear_between_unchanged_and_moving_clouds() -> None:
    rng = np.random.default_rng(3)
    table = rng.uniform([-0.5, -0.5, -0.001], [0.5, 0.5, 0.0], size=(4000, 3))
    cube = rng.uniform([0.0, 0.0, 0.002], [0.05, 0.05, 0.05], size=(500, 3))
    cache = CloudCache()
    pairs = pair_indices(2)
    seen = []
    for f, lift in enumerate([0.05, 0.05, 0.02, 0.0, 0.0, 0.03]):
        moved = cube + np.array([0.0, 0.0, lift])
        boxes = np.array([aabb_from_points(table), aabb_from_points(moved)])[None]
        clouds = {0: [table], 1: [moved]}
        seen.append(bool(touch_from_geometry(boxes, pairs, 0.005, None, clouds,
                                             cache=cache, first_frame=f)[0, 0]))
    assert seen == [False, False, False, True, True, False]


_boxes = st.lists(st.floats(-5, 5, allow_nan=False, width=32), min_size=6, max_size=6)


@given(st.lists(_boxes, min_size=1, max_size=5), st.sampled_from(UP_AXES))
def test_canonical_boxes_is_the_axis_permutation_with_min_max_swaps(
    rows: list[list[float]], up: str
) -> None:
    b = np.array(rows)
    out = canonical_boxes(b, up)
    sign = -1.0 if up[0] == "-" else 1.0
    axis = "xyz".index(up[1])
    # Canonical axis 2 is the up axis (negated for "-"): zmin = sign * (min or max).
    lo, hi = (b[:, axis], b[:, axis + 3]) if sign > 0 else (-b[:, axis + 3], -b[:, axis])
    assert out[:, 2].tolist() == lo.tolist() and out[:, 5].tolist() == hi.tolist()
    # Extents along every axis are kept (a rotation), and the other two axes are the
    # remaining source axes.
    ext_in = sorted((b[:, 3:] - b[:, :3]).T.tolist())
    ext_out = sorted(np.abs(out[:, 3:] - out[:, :3]).T.tolist())
    assert np.allclose(np.sort(np.abs(ext_in), axis=0), np.sort(ext_out, axis=0))


@given(st.lists(st.tuples(*[st.floats(-1e3, 1e3, allow_nan=False)] * 3), min_size=1,
                max_size=40))
def test_aabb_from_points_is_min_and_max(points: list[tuple[float, float, float]]) -> None:
    p = np.array(points)
    assert aabb_from_points(p).tolist() == [*np.min(p, 0).tolist(), *np.max(p, 0).tolist()]


def _random_chains(rng: np.random.Generator, n: int, max_cols: int) -> list[Chain]:
    base = [rng.integers(3, 21, size=(30, int(rng.integers(1, max_cols + 1))))
            for _ in range(7)]
    chains = []
    for k in range(n):
        m = base[k % len(base)][:, : int(rng.integers(1, base[k % len(base)].shape[1] + 1))]
        m = m.copy()
        hit = rng.random(m.shape) < 0.1
        m[hit] = rng.integers(3, 21, int(hit.sum()))
        chains.append(Chain(m.astype(np.int8)))
    return chains


def test_threaded_similarity_equals_one_chain_at_a_time() -> None:
    rng = np.random.default_rng(11)
    chains = _random_chains(rng, sim._PARALLEL_MIN + 300, 6)
    stack = stack_from_chains(chains)
    for q in _random_chains(rng, 3, 8):
        many = similarity_to_many(q, stack)
        single = [similarity(q, c, alignment="position") for c in chains[:: 97]]
        assert many[:: 97].tolist() == single


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 14), st.booleans())
def test_incremental_prefix_similarity_equals_recomputing_the_prefix(
    seed: int, n_query: int, sec: bool
) -> None:
    rng = np.random.default_rng(seed)
    chains = _random_chains(rng, 25, 9)
    labels = [f"c{k % 4}" for k in range(len(chains))]
    model = ChainClassifier(sec=sec, alignment="position").fit(chains, labels)
    rows = 10 if sec else 30
    query = rng.integers(3, 21, size=(rows, n_query)).astype(np.int8)
    for k in range(1, n_query):  # consecutive columns must differ
        if query[0, k] == query[0, k - 1]:
            query[0, k] = query[0, k] % 20 + 1
    predictor = PredictionStream(model)
    st_ = model.stack_
    for k in range(1, n_query + 1):
        belief = predictor.push(query[:, k - 1], k)
        view = (
            ChainStack(st_.cells[:, :k], np.minimum(st_.lengths, k), st_.names, st_.sec)
            if k <= st_.width else st_
        )
        ref = similarity_to_many(Chain(query[:, :k], sec=sec), view)
        best = {c: float(np.max(ref[[i for i, lab in enumerate(labels) if lab == c]]))
                for c in sorted(set(labels))}
        assert belief.scores == best


_FORK_STACK: list[ChainStack] = []


def _child_query(seed: int) -> list[float]:
    q = _random_chains(np.random.default_rng(seed), 1, 5)[0]
    return similarity_to_many(q, _FORK_STACK[0]).tolist()


@pytest.mark.skipif(sys.platform != "linux", reason="fork start method")
def test_threaded_similarity_works_in_a_forked_child() -> None:
    # The parent's thread pool does not survive fork; the child must get its own.
    rng = np.random.default_rng(5)
    _FORK_STACK[:] = [stack_from_chains(_random_chains(rng, sim._PARALLEL_MIN + 10, 4))]
    parent = _child_query(1)  # starts the parent's pool
    with multiprocessing.get_context("fork").Pool(1) as pool:
        child = pool.apply_async(_child_query, (1,)).get(timeout=120)
    assert child == parent


# Reference forms of the robust rules' frame filters, one frame at a time as the stream
# applies them (esec.evidence.latch, dwell).


def _latch_by_frame(on: npt.NDArray[np.bool_], off: npt.NDArray[np.bool_],
                    initial: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
    out = np.empty_like(on)
    state = initial.copy()
    for f in range(on.shape[0]):
        state = on[f] | (state & ~off[f])
        out[f] = state
    return out


def _dwell_by_frame(codes: npt.NDArray[np.int16], frames: int,
                    at_once: npt.NDArray[np.bool_]) -> npt.NDArray[np.int16]:
    out = np.empty_like(codes)
    run = np.zeros(codes.shape[1:], dtype=np.int64)
    for f in range(codes.shape[0]):
        run = np.where(codes[f] == codes[f - 1], run + 1, 1) if f else np.ones_like(run)
        take = (run >= frames) | at_once[f] | (f == 0)
        out[f] = np.where(take, codes[f], out[f - 1] if f else codes[f])
    return out


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.integers(1, 6), st.integers(2, 9))
def test_latch_and_dwell_equal_their_frame_by_frame_rules(
    seed: int, n_frames: int, n_pairs: int, frames: int
) -> None:
    from esec.evidence import dwell, latch

    rng = np.random.default_rng(seed)
    on = rng.random((n_frames, n_pairs)) < rng.random()
    off = rng.random((n_frames, n_pairs)) < rng.random()
    initial = rng.random(n_pairs) < 0.5
    assert np.array_equal(latch(on, off, initial), _latch_by_frame(on, off, initial))
    # Few distinct codes, so that runs of every length occur; negative codes too.
    codes = rng.integers(-2, 3, (n_frames, n_pairs)).astype(np.int16)
    codes[rng.random(codes.shape) < 0.5] = 7
    at_once = rng.random(codes.shape) < 0.1
    got = dwell(codes, frames, at_once)
    assert got.dtype == np.int16
    assert np.array_equal(got, _dwell_by_frame(codes, frames, at_once))
    wide = dwell(codes.astype(np.int64), frames, at_once)  # the general (gather) path
    assert np.array_equal(wide, got.astype(np.int64))


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40), st.sampled_from(["faces", "lateral"]))
def test_static_from_planes_is_static_from_boxes(seed: int, n: int, around: str) -> None:
    """The planes form (the hot path's layout, with the overlap and neighbour test passed
    in) gives the codes of the boxes form, box for box."""
    from esec.evidence import _overlap
    from esec.relations import static_from_planes

    rng = np.random.default_rng(seed)
    params = Params(around=around)
    # Coarse grid coordinates: equal bounds, shared faces and nested boxes are common.
    lo = rng.integers(0, 6, (2, n, 3)) * 0.1
    boxes = np.concatenate([lo, lo + rng.integers(0, 5, (2, n, 3)) * 0.1], axis=-1)
    a, b = boxes
    same = rng.random(n) < 0.2
    b[same] = a[same]
    touch = rng.random(n) < 0.3
    margin = rng.random(n) * 0.05
    want = static_from_boxes(a, b, touch, params, margin)
    pa, pb = np.ascontiguousarray(a.T), np.ascontiguousarray(b.T)
    assert np.array_equal(static_from_planes(pa, pb, touch, params, margin), want)
    d = centres_from_boxes(a) - centres_from_boxes(b)
    near = (np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
            <= params.neighbour_radius) | touch
    got = static_from_planes(pa, pb, touch, params, margin, overlap=_overlap(pa, pb),
                             near=near)
    assert np.array_equal(got, want)
