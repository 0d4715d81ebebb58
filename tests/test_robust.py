"""Robust relations: hysteresis, measured noise, frame-rate invariance, co-motion contact,
and streaming = batch under the robust profile. Fixtures are synthetic, written here."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.chain import ChainBuilder, chain_from_recording
from esec.errors import ParameterError
from esec.evidence import bridge_gaps, dwell, latch, support_from_boxes
from esec.params import PROFILES, ROBUST, Params
from esec.recording import recording_from_boxes
from esec.relations import RelationTracker, relations_from_recording
from esec.roles import pair_lookup
from esec.symbols import Symbol
from esec.tracker_noise import noise_per_frame

Floats = npt.NDArray[np.float64]


def _box(c: Floats, size: float) -> Floats:
    h = size / 2
    return np.concatenate([c - h, c + h], axis=-1)


def test_latch_keeps_state_between_thresholds() -> None:
    x = np.array([0.0, 6.0, 12.0, 8.0, 12.0, 16.0, 8.0, 3.0])
    on, off = x <= 5.0, x > 15.0  # enter at 5, leave beyond 15
    assert latch(on, off).tolist() == [True, True, True, True, True, False, False, True]


def test_dwell_needs_the_duration() -> None:
    codes = np.array([1, 2, 1, 2, 2, 2, 1, 1])
    assert dwell(codes, 3).tolist() == [1, 1, 1, 1, 1, 2, 2, 2]


def test_support_is_resting_on_not_beside() -> None:
    table = np.array([-1, -1, -0.02, 1, 1, 0.0])
    on_top = np.array([0, 0, 0.0, 0.05, 0.05, 0.05])
    beside = np.array([0.049, 0, 0, 0.1, 0.05, 0.05])
    cube = np.array([0, 0, 0, 0.05, 0.05, 0.05])
    assert support_from_boxes(on_top, table)
    assert not support_from_boxes(beside, cube)


def test_bridge_gaps_keeps_short_dropouts() -> None:
    boxes = np.zeros((6, 1, 6))
    boxes[:, 0, 0] = np.arange(6.0)
    vis = np.array([[True], [False], [True], [False], [False], [False]])
    out, v = bridge_gaps(np.where(vis[..., None], boxes, np.nan), vis, 2)
    assert v[:, 0].tolist() == [True, True, True, True, True, False]
    assert out[1, 0, 0] == 0.0 and out[4, 0, 0] == 2.0


def test_contact_hysteresis_stops_flicker() -> None:
    """A hand whose gap to a cube wobbles between 4 and 9 mm: the thesis' single threshold
    flickers, the robust rule touches once and stays touching."""
    n = 90
    gap = np.where(np.arange(n) % 4 < 2, 0.004, 0.009)
    gap[:10] = 0.05
    cube = np.tile([0.0, 0, 0, 0.05, 0.05, 0.05], (n, 1))
    hand = np.stack([0.05 + gap, np.zeros(n), np.zeros(n), 0.1 + gap,
                     np.full(n, 0.05), np.full(n, 0.05)], axis=1)
    rec = recording_from_boxes(["hand", "cube"], np.stack([hand, cube], axis=1))
    thesis = relations_from_recording(rec, Params()).touch[:, 0]
    robust = relations_from_recording(rec, ROBUST).touch[:, 0]
    changes = lambda t: int(np.sum(t[1:] != t[:-1]))  # noqa: E731
    assert changes(thesis) > 10
    assert changes(robust) == 1 and robust[-1] == Symbol.T


def test_noise_estimate_measures_jitter() -> None:
    rng = np.random.default_rng(3)
    n, sigma = 120, 0.004
    centres = np.array([[0.0, 0, 0], [0.3, 0, 0], [0.6, 0, 0], [0.9, 0, 0]])
    boxes = _box(np.broadcast_to(centres, (n, 4, 3)), 0.1) + rng.normal(0, sigma, (n, 4, 6))
    vis = np.ones((n, 4), dtype=bool)
    _, _, exact, est = noise_per_frame(boxes, vis, 30.0, ROBUST)
    # Faces jitter by sigma: centres by sigma/sqrt(2), edge lengths by sigma*sqrt(2).
    assert abs(est.position - sigma / np.sqrt(2)) < 0.25 * sigma
    assert abs(est.size - sigma * np.sqrt(2)) < 0.25 * sigma
    assert not est.exact and not exact[-1]
    clean = _box(np.broadcast_to(centres, (n, 4, 3)), 0.1)
    _, _, exact0, est0 = noise_per_frame(clean, vis, 30.0, ROBUST)
    assert est0.gap == 0.0 and est0.exact and exact0.all()


def _pick_and_place(fps: float, noise: float = 0.0, seed: int = 0) -> object:
    """A hand comes down onto a cube, holds it 0.7 s, lifts it 10 cm, puts it back and
    leaves (seconds). The hold is not the dynamic window (0.5 s) itself, where the
    relation of the grasp flips at the lift's first frame and the frame rate decides."""
    t = np.arange(0, 6.0, 1 / fps)
    rng = np.random.default_rng(seed)
    cube_c = np.tile([0.0, 0.0, 0.025], (t.size, 1))
    lift = np.clip(np.minimum(t - 2.2, 4.2 - t), 0, 0.25) * 0.4  # up 10 cm, then down
    cube_c[:, 2] += lift
    hand_c = cube_c + np.array([0.0, 0.0, 0.05])
    approach = np.clip(1.5 - t, 0, None) * 0.3  # from 45 cm above, touching at 1.5 s
    leave = np.clip(t - 4.5, 0, None) * 0.3
    hand_c[:, 2] += approach + leave
    table = np.tile([-0.5, -0.5, -0.02, 0.5, 0.5, 0.0], (t.size, 1))
    boxes = np.stack([_box(hand_c, 0.05), table, _box(cube_c, 0.05)], axis=1)
    if noise:
        boxes[:, [0, 2]] += rng.normal(0, noise, (t.size, 2, 6))
    return recording_from_boxes(["hand", "table", "cube"], boxes, fps=fps,
                                roles={"hand": "hand", "ground": "table"})


def test_fps_invariance() -> None:
    chains = [chain_from_recording(_pick_and_place(fps), ROBUST) for fps in (15, 30, 60, 90)]
    assert chains[0].n_columns >= 4
    for c in chains[1:]:
        assert c.equals(chains[0])


def test_comotion_contact_on_a_noisy_box_tracker() -> None:
    """Camera-like boxes (1 cm jitter): a hand box overlapping a resting bowl without moving
    it is not touching; a hand that moves a cup with it holds it."""
    rng = np.random.default_rng(7)
    fps, n = 30.0, 240
    t = np.arange(n) / fps
    bowl = np.tile([0.0, 0, 0.06], (n, 1))
    cup = np.tile([0.5, 0, 0.05], (n, 1))
    hand = np.tile([0.12, 0, 0.06], (n, 1))  # overlaps the bowl's box, idle
    moving = (t > 3) & (t < 6)
    cup[moving, 1] += (t[moving] - 3) * 0.1
    cup[t >= 6, 1] += 0.3
    other = np.tile([0.5, 0, 0.13], (n, 1))
    other[:, 1] = cup[:, 1]
    other[t < 2, 0] += 0.4  # comes to the cup at 2 s, moves it from 3 to 6 s, stays
    other[(t >= 2) & (t < 2.5), 0] += 0.4 * (2.5 - t[(t >= 2) & (t < 2.5)]) / 0.5
    table = np.tile([-1, -1, -0.02, 1, 1, 0.0], (n, 1))
    boxes = np.stack([_box(hand, 0.1), _box(other, 0.08), _box(bowl, 0.12),
                      _box(cup, 0.1), table], axis=1)
    boxes[:, :4] += rng.normal(0, 0.01, (n, 4, 6))
    rec = recording_from_boxes(["h1", "h2", "bowl", "cup", "table"], boxes, fps=fps,
                               roles={"ground": "table"})
    rel = relations_from_recording(rec, ROBUST)
    assert rel.noise is not None and not rel.noise.exact
    lut = pair_lookup(5)
    exact = relations_from_recording(rec, ROBUST.with_(comotion_ratio=0.0))
    assert np.mean(exact.touch[:, lut[0, 2]] == Symbol.T) > 0.5  # overlap alone: touching
    assert not np.any(rel.touch[:, lut[0, 2]] == Symbol.T)  # resting beside: idle
    held = rel.touch[:, lut[1, 3]] == Symbol.T
    assert held[(t > 4) & (t < 6)].all()
    assert not held[t < 2].any()


def test_a_blade_in_what_it_cuts_touches_it_on_a_noisy_box_tracker() -> None:
    """Camera-like boxes (3 mm jitter): the knife a hand saws into a resting block, its box
    entered into the block's from above, touches the block although neither the support
    test (the overlap along the up axis is not the smallest) nor co-motion says so; a
    block resting beside it, their inflated boxes overlapping, does not."""
    rng = np.random.default_rng(11)
    fps, n = 30.0, 240
    t = np.arange(n) / fps
    block = np.tile([0.0, 0.0, 0.04], (n, 1))  # 8 cm high, on the table
    beside = np.tile([0.085, 0.0, 0.04], (n, 1))  # 1.5 cm into the block's box, same bottom
    # The knife comes down from 10 cm above the block (0-2 s), then saws 2.5 cm into it
    # along x at 2 Hz (2-6 s), then is drawn back up (6-8 s).
    depth = 0.08 + 0.02 - 0.025  # the blade's centre
    knife = np.tile([0.0, 0.0, 0.0], (n, 1))
    knife[:, 2] = np.interp(t, [0, 2, 6, 8], [depth + 0.1, depth, depth, depth + 0.1])
    sawing = (t >= 2) & (t < 6)
    knife[sawing, 0] += 0.015 * np.sin(2 * np.pi * 2.0 * (t[sawing] - 2))
    hand = knife + np.array([0.0, 0.0, 0.04])
    table = np.tile([-1, -1, -0.02, 1, 1, 0.0], (n, 1))
    boxes = np.stack([_box(hand, 0.04), table, _box(knife, 0.04), _box(block, 0.08),
                      _box(beside, 0.08)], axis=1)
    blade = np.array([0.05, 0.01, 0.02])  # half sizes: 10 cm long, 2 cm thick, 4 cm high
    boxes[:, 2] = np.concatenate([knife - blade, knife + blade], axis=-1)
    boxes[:, [0, 2, 3, 4]] += rng.normal(0, 0.003, (n, 4, 6))
    rec = recording_from_boxes(["hand", "table", "knife", "block", "beside"], boxes, fps=fps,
                               roles={"hand": "hand", "ground": "table"})
    rel = relations_from_recording(rec, ROBUST)
    assert rel.noise is not None and not rel.noise.exact
    lut = pair_lookup(5)
    cutting = rel.touch[(t >= 2.5) & (t < 5.5), lut[2, 3]] == Symbol.T
    assert cutting.mean() > 0.9
    assert not np.any(rel.touch[:, lut[3, 4]] == Symbol.T)
    assert not np.any(rel.touch[t < 1.0, lut[2, 3]] == Symbol.T)  # still 10 cm above
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, ROBUST)
    rows = [tracker.push(rec.boxes[f], rec.visible[f]) for f in range(n)]
    assert np.array_equal(np.array([r.touch for r in rows]), rel.touch)


def test_robust_is_the_default_profile_and_thesis_stays() -> None:
    assert PROFILES["robust"] is ROBUST and ROBUST.robust
    assert not PROFILES["thesis"].robust and PROFILES["thesis"] == Params()


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    fps=st.sampled_from([15.0, 30.0, 60.0]),
    noise=st.sampled_from([0.0, 0.002, 0.005]),
    drop=st.floats(0.0, 0.2),
)
def test_streaming_equals_batch_robust(seed: int, fps: float, noise: float, drop: float) -> None:
    rec = _pick_and_place(fps, noise, seed)
    rng = np.random.default_rng(seed)
    vis = np.asarray(rec.visible).copy()  # type: ignore[attr-defined]
    vis[:, 2] &= rng.random(vis.shape[0]) >= drop
    boxes = np.asarray(rec.boxes)  # type: ignore[attr-defined]
    rec = recording_from_boxes(["hand", "table", "cube"], boxes, vis, fps=fps,
                               roles={"hand": "hand", "ground": "table"})
    batch = relations_from_recording(rec, ROBUST)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, ROBUST)
    rows = [tracker.push(boxes[f], vis[f]) for f in range(rec.n_frames)]
    assert np.array_equal(np.array([r.touch for r in rows]), batch.touch)
    assert np.array_equal(np.array([r.static for r in rows]), batch.static)
    assert np.array_equal(np.array([r.dynamic for r in rows]), batch.dynamic)
    builder = ChainBuilder(rec.objects, rec.fps, rec.up, ROBUST)
    for f in range(rec.n_frames):
        builder.push(rec.frame(f))
    assert builder.finish().equals(chain_from_recording(rec, ROBUST))


def _readme_like(fps: float = 2.0) -> object:
    """Exact boxes at 2 fps, written by hand: the hand jumps tens of centimetres a frame,
    the blue cube rests throughout."""
    hand = [[-0.2, 0, 0.4], [-0.2, 0, 0.1], [-0.2, 0, 0.2], [0.2, 0, 0.26], [0.2, 0, 0.16],
            [0.2, 0, 0.36]]
    red = [[-0.2, 0, 0.03], [-0.2, 0, 0.03], [-0.2, 0, 0.13], [0.2, 0, 0.19], [0.2, 0, 0.09],
           [0.2, 0, 0.09]]
    blue = [[0.2, 0, 0.03]] * 6
    table = np.tile([-0.5, -0.5, -0.04, 0.5, 0.5, 0.0], (6, 1))
    boxes = np.stack([_box(np.array(hand), 0.08), table, _box(np.array(red), 0.06),
                      _box(np.array(blue), 0.06)], axis=1)
    return recording_from_boxes(["hand", "table", "red", "blue"], boxes, fps=fps,
                                roles={"hand": "hand", "ground": "table"})


def test_coarse_exact_recording_is_exact() -> None:
    """Motion is not jitter: at 2 fps the moving hand's second differences are decimetres,
    but the resting cube shows none, so the recording is exact and keeps the exact rules
    (the robust relations are the thesis' up to the box-gap distance of GC/MA/S and the
    lateral reading of Around)."""
    rec = _readme_like()
    rel = relations_from_recording(rec, ROBUST)
    assert rel.noise is not None and rel.noise.exact and rel.noise.gap == 0.0
    thesis = relations_from_recording(rec, Params(dynamic_distance="gap", around="lateral"))
    assert np.array_equal(rel.touch, thesis.touch)
    assert np.array_equal(rel.static, thesis.static)


def test_one_frozen_box_does_not_make_a_camera_exact() -> None:
    """Five jittering objects and one whose box the tracker repeats exactly: the noise is
    the lower quartile of the objects' medians, not the smallest."""
    rng = np.random.default_rng(5)
    n = 90
    centres = np.array([[0.3 * k, 0, 0.05] for k in range(6)])
    boxes = _box(np.broadcast_to(centres, (n, 6, 3)), 0.1) + rng.normal(0, 0.002, (n, 6, 6))
    boxes[:, 5] = boxes[0, 5]
    _, size, exact, est = noise_per_frame(boxes, np.ones((n, 6), dtype=bool), 30.0, ROBUST)
    assert not est.exact and est.gap > 0.001 and size[-1] > ROBUST.evidence_noise
    assert not exact[-1]


def _grasp_scene(hold: float, leave: float, noise: float, seed: int = 0) -> object:
    """A hand comes from 30 cm to a cup (1 s), holds it still until ``hold`` s, lifts it
    10 cm, puts it back at ``hold`` + 2 s and, from ``leave`` s, draws back (the boxes
    overlap for 0.3 s more: a camera's hand box is larger than the hand)."""
    fps = 30.0
    t = np.arange(0, leave + 2.0, 1 / fps)
    rng = np.random.default_rng(seed)
    cup = np.tile([0.0, 0.0, 0.05], (t.size, 1))
    up_down = np.clip(np.minimum(t - hold, hold + 2.0 - t), 0, 0.5) * 0.2
    cup[:, 2] += up_down
    hand = cup + np.array([0.08, 0.0, 0.0])  # overlaps the cup's box by 2 cm
    hand[:, 0] += np.clip(1.0 - t, 0, None) * 0.3
    hand[:, 0] += np.clip(t - leave, 0, None) * 0.2
    table = np.tile([-1, -1, -0.02, 1, 1, 0.0], (t.size, 1))
    boxes = np.stack([_box(hand, 0.1), table, _box(cup, 0.1)], axis=1)
    boxes[:, [0, 2]] += rng.normal(0, noise, (t.size, 2, 6))
    return recording_from_boxes(["hand", "table", "cup"], boxes, fps=fps,
                                roles={"hand": "hand", "ground": "table"})


def test_a_held_still_object_is_touched_and_released() -> None:
    """Camera-like boxes: the hand that arrived at the cup holds it while both are still
    (no co-motion yet), and lets go when it draws back although the boxes still overlap."""
    rec = _grasp_scene(hold=2.5, leave=5.0, noise=0.003)
    t = np.asarray(rec.times)  # type: ignore[attr-defined]
    touch = relations_from_recording(rec, ROBUST).touch[:, pair_lookup(3)[0, 2]] == Symbol.T
    assert not touch[t < 0.6].any()
    assert touch[(t > 1.6) & (t < 2.5)].all()  # still, before the lift
    assert touch[(t > 2.5) & (t < 4.9)].all()
    assert not touch[t > 5.6].any()
    first = float(t[np.argmax(touch)])
    assert 0.9 <= first <= 1.6


def test_a_held_object_stays_held_when_its_box_detaches() -> None:
    """A whisk held in the hand whose box the camera cuts to its lower part, 6 cm below the
    hand, while the two move together: still held (``hold_slack``)."""
    rng = np.random.default_rng(2)
    fps, n = 30.0, 180
    t = np.arange(n) / fps
    whisk = np.tile([0.0, 0.0, 0.1], (n, 1))
    whisk[:, 0] += np.clip(t - 1.0, 0, None) * 0.1
    hand = whisk + np.array([0.0, 0.0, 0.09])
    hand[:, 2] += np.clip(1.0 - t, 0, None) * 0.3  # arrives from above at 1 s
    cut = t > 3.0
    whisk_boxes = _box(whisk, 0.1)
    whisk_boxes[cut, 5] -= 0.06  # only the lower part is segmented: 6 cm gap to the hand
    whisk_boxes[cut, 2] -= 0.06
    table = np.tile([-1, -1, -0.02, 1, 1, 0.0], (n, 1))
    boxes = np.stack([_box(hand, 0.1), table, whisk_boxes], axis=1)
    boxes[:, [0, 2]] += rng.normal(0, 0.003, (n, 2, 6))
    rec = recording_from_boxes(["hand", "table", "whisk"], boxes, fps=fps,
                               roles={"hand": "hand", "ground": "table"})
    lut = pair_lookup(3)
    touch = relations_from_recording(rec, ROBUST).touch[:, lut[0, 2]] == Symbol.T
    assert touch[(t > 2.0) & (t < 5.9)].all()
    strict = relations_from_recording(
        rec, ROBUST.with_(hold_slack=0.0, reach_comotion=0.0)).touch[:, lut[0, 2]]
    assert not (strict[(t > 3.5)] == Symbol.T).any()


def test_an_object_set_down_beside_another_is_not_touching_it() -> None:
    """Camera boxes: the hand carries a cup 30 cm and sets it down so that its box overlaps
    a bowl's by 1 cm, then leaves. Cup and bowl only rest beside each other (arrival is a
    hand's evidence), while the hand held the cup."""
    rng = np.random.default_rng(4)
    fps, n = 30.0, 180
    t = np.arange(n) / fps
    cup = np.tile([0.39, 0.0, 0.05], (n, 1))
    cup[:, 0] -= np.clip(3.0 - t, 0, 2.0) * 0.15  # carried from 0.09 to 0.39 (1-3 s)
    hand = cup + np.array([0.0, 0.0, 0.09])
    hand[:, 2] += np.clip(t - 3.5, 0, None) * 0.3
    bowl = np.tile([0.5, 0.0, 0.05], (n, 1))
    table = np.tile([-1, -1, -0.02, 1, 1, 0.0], (n, 1))
    boxes = np.stack([_box(hand, 0.1), table, _box(cup, 0.1), _box(bowl, 0.14)], axis=1)
    boxes[:, [0, 2, 3]] += rng.normal(0, 0.003, (n, 3, 6))
    rec = recording_from_boxes(["hand", "table", "cup", "bowl"], boxes, fps=fps,
                               roles={"hand": "hand", "ground": "table"})
    lut = pair_lookup(4)
    rel = relations_from_recording(rec, ROBUST)
    assert (rel.touch[(t > 1.5) & (t < 3.4), lut[0, 2]] == Symbol.T).all()
    assert not (rel.touch[t > 3.2, lut[2, 3]] == Symbol.T).any()


def test_appearing_needs_no_minimum_duration() -> None:
    """A cube that comes into view at frame 30 is present from frame 30, as in the thesis'
    rules: the tracker says so, no minimum duration confirms it (other changes wait)."""
    rec0 = _pick_and_place(30.0)
    vis = np.asarray(rec0.visible).copy()  # type: ignore[attr-defined]
    vis[:30, 2] = False
    boxes = np.asarray(rec0.boxes)  # type: ignore[attr-defined]
    rec = recording_from_boxes(["hand", "table", "cube"], boxes, vis, fps=30.0,
                               roles={"hand": "hand", "ground": "table"})
    col = pair_lookup(3)[1, 2]
    robust = relations_from_recording(rec, ROBUST).touch[:, col]
    thesis = relations_from_recording(rec, Params()).touch[:, col]
    assert (robust[:30] == Symbol.A).all() and (thesis[:30] == Symbol.A).all()
    assert robust[30] == thesis[30] == Symbol.T


def _wandering(n: int, n_frames: int, seed: int) -> object:
    """``n`` boxes of different sizes over 3 m: half drift, half wander, with 2 mm
    jitter and drop-outs, so that pairs come into and leave each other's neighbourhood."""
    rng = np.random.default_rng(seed)
    start = rng.uniform(-1.5, 1.5, (1, n, 3))
    steps = rng.normal(0.0, 0.02, (n_frames, n, 3))
    steps[:, : n // 2] *= 0.1
    centres = start + np.cumsum(steps, axis=0)
    size = rng.uniform(0.03, 0.4, (1, n, 3))
    boxes = np.concatenate([centres - size / 2, centres + size / 2], axis=-1)
    boxes = boxes + rng.normal(0.0, 0.002, boxes.shape)
    vis = rng.random((n_frames, n)) >= 0.05
    return recording_from_boxes([f"o{k}" for k in range(n)], boxes, vis, fps=30.0,
                                roles={"hand": "o0"})


def test_streaming_skips_far_pairs_and_still_equals_batch() -> None:
    """With more than 64 pairs the stream works out only the pairs within reach; a pair
    out of range is N, O, Q, and the result equals the batch path frame by frame."""
    rec = _wandering(16, 300, 4)
    batch = relations_from_recording(rec, ROBUST)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, ROBUST)
    rows = [tracker.push(rec.boxes[f], rec.visible[f])  # type: ignore[attr-defined]
            for f in range(rec.n_frames)]  # type: ignore[attr-defined]
    for name in ("touch", "static", "dynamic"):
        assert np.array_equal(np.array([getattr(r, name) for r in rows]), getattr(batch, name))
    dyn = batch.dynamic
    present = dyn != Symbol.A
    q = (dyn == Symbol.Q) & present
    # Far pairs exist, near pairs exist, and some pair crosses between the two.
    assert q.any() and (present & ~q).any()
    assert (q[1:] & present[:-1] & ~q[:-1]).any() or (~q[1:] & present[1:] & q[:-1]).any()


def _stirring(hand_on_bowl: bool) -> tuple[object, Floats]:
    """A hand circling 5 cm above a whisk's box (the camera never segments the handle) with
    the whisk moving along; with ``hand_on_bowl`` the hand rests on the bowl's rim as well.
    Boxes with 3 mm jitter, and a bowl that moves with the whisk (it is stirred in it)."""
    rng = np.random.default_rng(5)
    fps, n = 30.0, 150
    t = np.arange(n) / fps
    circle = 0.04 * np.stack([np.cos(3 * t), np.sin(3 * t), 0 * t], axis=1)
    moving = (t > 1.0)[:, None]
    whisk = np.array([0.0, 0.0, 0.08]) + np.where(moving, circle, circle[:1])
    hand = whisk + np.array([0.0, 0.0, 0.13])
    bowl = np.tile([0.0, 0.0, 0.05], (n, 1)) + np.where(moving, 0.3 * circle, 0.3 * circle[:1])
    boxes = np.stack([_box(hand, 0.08), np.tile([-1, -1, -0.02, 1, 1, 0.0], (n, 1)),
                      _box(whisk, 0.06), _box(bowl, 0.2)], axis=1)
    if hand_on_bowl:
        boxes[:, 0, 2] = boxes[:, 3, 5] - 0.01  # the hand's box reaches down into the bowl's
    boxes[:, [0, 2, 3]] += rng.normal(0, 0.003, (n, 3, 6))
    rec = recording_from_boxes(["hand", "table", "whisk", "bowl"], boxes, fps=fps,
                               roles={"hand": "hand", "ground": "table"})
    return rec, t


def test_an_object_moving_with_a_free_hand_at_a_distance_is_held() -> None:
    """Co-motion within reach (``reach_comotion``): a whisk whose box stays 5 cm below the
    hand's is held once the two move together; not without the rule; and not by a hand
    that is on the bowl (it moves the bowl, the whisk moves with the bowl)."""
    rec, t = _stirring(hand_on_bowl=False)
    lut = pair_lookup(4)
    touch = relations_from_recording(rec, ROBUST).touch[:, lut[0, 2]] == Symbol.T
    assert not touch[t < 0.9].any()
    assert touch[t > 2.0].all()
    off = relations_from_recording(rec, ROBUST.with_(reach_comotion=0.0)).touch[:, lut[0, 2]]
    assert not (off == Symbol.T).any()
    busy, _ = _stirring(hand_on_bowl=True)
    rel = relations_from_recording(busy, ROBUST)
    assert (rel.touch[:, lut[0, 3]] == Symbol.T)[t > 2.0].any()  # it is on the bowl
    assert not (rel.touch[:, lut[0, 2]] == Symbol.T).any()
    tracker = RelationTracker(busy.objects, busy.fps, busy.up, ROBUST)
    rows = [tracker.push(busy.boxes[f], busy.visible[f])  # type: ignore[attr-defined]
            for f in range(busy.n_frames)]  # type: ignore[attr-defined]
    assert np.array_equal(np.array([r.touch for r in rows]), rel.touch)


def _reach_down(noise: float, seed: int = 0) -> object:
    """Camera-like boxes: a hand comes down from 30 cm above a cup at 0.2 m/s and stops
    at 1.5 s with its box over the cup's upper half (a camera's hand box is larger than
    the hand), still until 3 s. The boxes meet from above from about 1.2 s."""
    fps = 30.0
    t = np.arange(0, 3.0, 1 / fps)
    rng = np.random.default_rng(seed)
    cup = np.tile([0.0, 0.0, 0.05], (t.size, 1))
    hand = np.tile([0.0, 0.0, 0.10], (t.size, 1))
    hand[:, 2] += np.clip(1.5 - t, 0, None) * 0.2
    table = np.tile([-1, -1, -0.02, 1, 1, 0.0], (t.size, 1))
    boxes = np.stack([_box(hand, 0.1), table, _box(cup, 0.1)], axis=1)
    boxes[:, [0, 2]] += rng.normal(0, noise, (t.size, 2, 6))
    return recording_from_boxes(["hand", "table", "cup"], boxes, fps=fps,
                                roles={"hand": "hand", "ground": "table"})


def test_a_hand_reaching_down_touches_once_it_stops() -> None:
    """A hand's box lying on an object's is a touch only once the two rest relative to
    each other (``hand_support="at_rest"``): the hand still coming down is not touching the
    cup although its box lies on the cup's; "at_once" reads the first overlap as a touch."""
    rec = _reach_down(noise=0.003)
    t = np.asarray(rec.times)  # type: ignore[attr-defined]
    q = pair_lookup(3)[0, 2]
    touch = relations_from_recording(rec, ROBUST).touch[:, q] == Symbol.T
    assert ROBUST.hand_support == "at_rest"
    assert not touch[t < 1.45].any()
    assert touch[(t > 1.8)].all()
    at_once = relations_from_recording(rec, ROBUST.with_(hand_support="at_once")).touch[:, q]
    assert (at_once[(t > 1.35) & (t < 1.45)] == Symbol.T).all()


def test_hand_support_names_its_rule() -> None:
    with pytest.raises(ParameterError, match="hand_support"):
        Params(hand_support="sometimes")


def test_a_hold_survives_a_tracker_dropout() -> None:
    """The camera loses the hand for 0.5 s while it lifts the cup: the hold goes on when it
    comes back (only frames that show both can tell a departure or a separation), in the
    stream as in the batch."""
    rec = _grasp_scene(hold=2.5, leave=5.0, noise=0.003)
    t = np.asarray(rec.times)  # type: ignore[attr-defined]
    vis = np.asarray(rec.visible).copy()  # type: ignore[attr-defined]
    lost = (t > 3.0) & (t < 3.5)
    vis[lost, 0] = False
    boxes = np.asarray(rec.boxes)  # type: ignore[attr-defined]
    rec = recording_from_boxes(["hand", "table", "cup"], boxes, vis, fps=rec.fps,  # type: ignore[attr-defined]
                               roles={"hand": "hand", "ground": "table"})
    q = pair_lookup(3)[0, 2]
    batch = relations_from_recording(rec, ROBUST)
    touch = batch.touch[:, q]
    assert (touch[(t > 1.6) & (t < 3.0)] == Symbol.T).all()
    assert (touch[lost & (t > 3.1)] == Symbol.A).all()
    assert (touch[(t > 3.6) & (t < 4.9)] == Symbol.T).all()
    assert not (touch[t > 5.6] == Symbol.T).any()
    # The stream again with twelve far boxes (more than 64 pairs: it skips the pairs out
    # of reach, and the lost hand's pairs with them).
    far = np.tile(_box(np.array([[5.0, 0.0, 0.05]]), 0.1), (t.size, 12, 1))
    far[..., [0, 3]] += np.arange(12)[None, :, None] * 0.5
    far += np.random.default_rng(1).normal(0, 0.003, far.shape)  # the camera's jitter
    boxes = np.concatenate([boxes, far], axis=1)
    vis = np.concatenate([vis, np.ones((t.size, 12), dtype=bool)], axis=1)
    ids = ["hand", "table", "cup", *(f"far{k}" for k in range(12))]
    rec = recording_from_boxes(ids, boxes, vis, fps=rec.fps,  # type: ignore[attr-defined]
                               roles={"hand": "hand", "ground": "table"})
    batch = relations_from_recording(rec, ROBUST)
    assert np.array_equal(batch.touch[:, pair_lookup(15)[0, 2]], touch)
    tracker = RelationTracker(rec.objects, rec.fps, rec.up, ROBUST)
    rows = [tracker.push(boxes[f], vis[f]) for f in range(rec.n_frames)]
    assert np.array_equal(np.array([r.touch for r in rows]), batch.touch)


def test_a_box_within_the_contact_tolerance_of_a_top_lies_on_it_not_in_it() -> None:
    """The robust Inside needs the inner box more than the contact tolerance below the
    outer's top (spec-notes "Inside within the contact tolerance"): a hand that presses
    2 mm into a block's top (a VR hand's squeeze) lies on it, Top; a blade 1 cm down in
    the block is Inside. The thesis' strict rule reads both Inside."""
    n = 20
    block = np.array([0.0, 0.0, 0.0, 0.20, 0.10, 0.08])
    hand = np.array([0.05, 0.02, 0.078, 0.13, 0.08, 0.15])
    knife = np.array([0.15, 0.04, 0.07, 0.16, 0.06, 0.18])
    boxes = np.broadcast_to(np.stack([hand, block, knife]), (n, 3, 6)).copy()
    rec = recording_from_boxes(["hand", "block", "knife"], boxes, fps=30.0)
    lut = pair_lookup(3)
    robust = relations_from_recording(rec, ROBUST).static
    thesis = relations_from_recording(rec, Params()).static
    assert np.all(robust[:, lut[0, 1]] == Symbol.To)
    assert np.all(thesis[:, lut[0, 1]] == Symbol.In)
    # The pair's first object is the block: it surrounds the knife.
    assert np.all(robust[:, lut[1, 2]] == Symbol.Sa)
    assert np.all(thesis[:, lut[1, 2]] == Symbol.Sa)
