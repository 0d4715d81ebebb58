"""Per-hand episode segmentation and bimanual analysis on the synthetic KIT take."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from camera_takes import cup_take
from esec.episodes import (
    LIBRARY_TO_KIT,
    analyse_episodes,
    contact_from_recording,
    episode_recording,
    episodes_from_contact,
    episodes_from_take,
    evaluation_from_results,
    kit_label_from_library,
    truth_recordings,
)
from esec.learn.registry import chain_method
from esec.learn.samples import library_samples, sample_from_recording
from esec.library import load_library
from esec.params import Params
from esec.readers.kit import TruthSegment, read_kit_ground_truth, read_kit_take
from esec.readers.take import Take
from test_kit_synth import entries, write_take, write_truth

Truth = dict[str, tuple[TruthSegment, ...]]


@pytest.fixture(scope="module")
def take(tmp_path_factory: pytest.TempPathFactory) -> Take:
    return read_kit_take(write_take(tmp_path_factory.mktemp("ep") / "take_0"))


@pytest.fixture(scope="module")
def truth(tmp_path_factory: pytest.TempPathFactory) -> Truth:
    return read_kit_ground_truth(write_truth(tmp_path_factory.mktemp("gt") / "take_0.json"))


def test_the_split_of_the_synthetic_take(take: Take) -> None:
    eps = episodes_from_take(take, Params())
    got = [(e.hand, e.touch, e.release, e.objects) for e in eps]
    # touch/release where the generator puts them (box gap <= 5 mm)
    assert got[0][:2] == ("right_hand", 30) and 100 <= got[0][2] <= 102
    assert got[0][3] == ("bottle_1",)
    assert got[1][:2] == ("right_hand", 140) and got[1][3] == ("sponge_1",)
    assert got[2][:3] == ("left_hand", 45, 90) and got[2][3] == ("bowl_1",)
    pad = round(Params().episode_padding * 30)
    assert eps[0].start == 30 - pad and eps[2].start == 45 - pad
    # padding stops half-way between neighbouring episodes of one hand
    assert eps[0].end < eps[1].start


def test_the_split_of_the_synthetic_take_with_the_default_profile(take: Take) -> None:
    """The default (robust) profile merges contact gaps up to 1.5 s, but not from the pour
    to the sponge: the hand touches another object after 1.3 s in which it retreated and
    came back (more than the padding of two episodes)."""
    eps = episodes_from_take(take)
    got = [(e.hand, e.touch, e.release, e.objects) for e in eps]
    assert len(got) == 3
    # A release is accepted once the new (touch, static, dynamic) triple has held the
    # minimum duration: up to 0.1 s after the hand lets go (frames 100 and 90).
    assert got[0][:2] == ("right_hand", 30) and 100 <= got[0][2] <= 103
    assert got[0][3] == ("bottle_1",)
    assert got[1][:2] == ("right_hand", 140) and got[1][3] == ("sponge_1",)
    assert got[2][:2] == ("left_hand", 45) and 90 <= got[2][2] <= 93
    assert got[2][3] == ("bowl_1",)


def test_a_short_gap_joins_contacts_with_another_object_only_without_room_for_idle() -> None:
    """fps 10, merge gap 1.5 s (15 frames), padding 0.5 s: the same object again after 12
    frames is one episode (a re-grasp); another object after 12 frames (more than the
    two paddings, 10 frames) is a new episode, after 8 frames the same one."""
    p = Params(episode_merge_gap=1.5, episode_min_contact=0.2, episode_padding=0.5)

    def split(first: tuple[int, int, int], second: tuple[int, int, int]) -> list[tuple[int, int]]:
        m = np.zeros((80, 2), dtype=bool)
        for k, a, b in (first, second):
            m[a : b + 1, k] = True
        return [(e.touch, e.release) for e in episodes_from_contact(m, ["a", "b"], "h", 10.0, p)]

    assert split((0, 10, 20), (0, 33, 40)) == [(10, 40)]
    assert split((0, 10, 20), (1, 33, 40)) == [(10, 20), (33, 40)]
    assert split((0, 10, 20), (1, 29, 40)) == [(10, 40)]
    # Merging never bridges more than the merge gap, whatever the objects.
    assert split((0, 10, 20), (0, 37, 40)) == [(10, 20), (37, 40)]


def test_an_episode_needs_the_object_to_move_with_the_hand() -> None:
    """With co-motion given (camera boxes), a contact in which the hand never moves an
    object for ``episode_min_contact`` is not an episode; one that does is."""
    p = Params(episode_merge_gap=0.5, episode_min_contact=0.2, episode_padding=0.1)
    contact = _mask([(10, 30), (50, 70)])
    moving = np.zeros_like(contact)
    moving[12:13, 0] = True  # one frame: a coincidence of jitter
    moving[55:60, 0] = True  # half a second at 10 fps: the hand moves it
    eps = episodes_from_contact(contact, ["a", "b"], "h", 10.0, p, moving)
    assert [(e.touch, e.release) for e in eps] == [(50, 70)]
    assert len(episodes_from_contact(contact, ["a", "b"], "h", 10.0, p)) == 2


def _camera_take(lift: bool) -> Take:
    """Camera-like boxes (3 mm jitter): a hand comes to a cup, holds it still for 2 s and,
    with ``lift``, lifts it 10 cm and puts it back, then leaves."""
    fps = 30.0
    t = np.arange(0, 6.0, 1 / fps)
    rng = np.random.default_rng(3)
    cup = np.tile([0.0, 0.0, 0.05], (t.size, 1))
    if lift:
        cup[:, 2] += np.clip(np.minimum(t - 2.5, 4.5 - t), 0, 0.5) * 0.2
    hand = cup + np.array([0.08, 0.0, 0.0])
    hand[:, 0] += np.clip(1.0 - t, 0, None) * 0.3 + np.clip(t - 5.0, 0, None) * 0.3
    return cup_take(hand, cup, fps, rng)


def test_a_camera_hand_holding_still_is_idle_one_that_lifts_acts() -> None:
    """On camera boxes the default profile keeps an episode only where the cup moves with
    the hand: the same approach and hold without the lift is idle."""
    lifted = episodes_from_take(_camera_take(lift=True))
    assert [e.objects for e in lifted] == [("cup",)]
    assert 0.8 * 30 <= lifted[0].touch <= 1.7 * 30 and lifted[0].release >= 4.5 * 30
    assert episodes_from_take(_camera_take(lift=False)) == []


def test_the_other_hand_is_no_contact_and_the_ground_is_none(take: Take) -> None:
    rec = take.recording
    c = contact_from_recording(rec, "right_hand", ["left_hand"])
    assert not c[:, rec.index("left_hand")].any()
    assert not c[:, rec.index("inferred_table")].any()
    assert not c[:, rec.index("right_hand")].any()
    assert c[50, rec.index("bottle_1")]


def _mask(runs: list[tuple[int, int]], n: int = 100) -> np.ndarray:
    m = np.zeros((n, 2), dtype=bool)
    for a, b in runs:
        m[a : b + 1, 0] = True
    return m


def test_merge_gap_and_brushes() -> None:
    p = Params(episode_merge_gap=0.5, episode_min_contact=0.2, episode_padding=0.1)
    # fps 10: gap of 3 frames (< 5) merges, gap of 10 splits, a 1-frame touch is a brush
    eps = episodes_from_contact(_mask([(10, 20), (24, 30), (41, 50), (70, 70)]),
                                ["a", "b"], "h", 10.0, p)
    assert [(e.touch, e.release) for e in eps] == [(10, 30), (41, 50)]
    assert [(e.start, e.end) for e in eps] == [(9, 31), (40, 51)]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.booleans(), min_size=1, max_size=120), st.sampled_from([10.0, 30.0, 120.0]))
def test_episodes_are_ordered_disjoint_and_hold_their_touch(flags: list[bool], fps: float
                                                            ) -> None:
    contact = np.array(flags)[:, None]
    eps = episodes_from_contact(contact, ["o"], "h", fps)
    for e in eps:
        assert e.start <= e.touch <= e.release <= e.end
        assert contact[e.touch, 0] and contact[e.release, 0]
    for a, b in pairwise(eps):
        assert a.end < b.start and a.release < b.touch
    # every contact run at least as long as the shortest episode lies inside one episode
    shortest = max(1, round(Params().episode_min_contact * fps))
    f = 0
    while f < len(flags):
        if not flags[f]:
            f += 1
            continue
        g = f
        while g + 1 < len(flags) and flags[g + 1]:
            g += 1
        if g - f + 1 >= shortest:
            assert any(e.touch <= f and g <= e.release for e in eps)
        f = g + 1


def test_episode_recording_declares_the_hand_and_drops_the_other(take: Take) -> None:
    sub = episode_recording(take.recording, "left_hand", 30, 105, drop=["right_hand"])
    assert sub.n_frames == 76 and "right_hand" not in sub.ids
    assert sub.objects[sub.index("left_hand")].role == "hand"
    assert sub.objects[sub.index("inferred_table")].role == "ground"
    kept = episode_recording(take.recording, "left_hand", 30, 105)
    assert kept.objects[kept.index("right_hand")].role is None


def test_true_labels_and_trained_episodes(take: Take, truth: Truth) -> None:
    recs = truth_recordings(take, truth)
    assert [(s, r.label) for s, _, r in recs] == [
        ("left", "hold"), ("right", "pour"), ("right", "pick_and_place")]
    model = chain_method("esec", rule="thesis").fit(
        [sample_from_recording(r, Params()) for _, _, r in recs])
    results = analyse_episodes(take, model, truth=truth, params=Params())
    assert [r.true_label for r in results] == ["pour", "pick_and_place", "hold"]
    # trained on this take's own episodes: each detected episode finds its own class
    assert [r.label for r in results] == ["pour", "pick_and_place", "hold"]
    ev = evaluation_from_results(results)
    assert ev.episodes == 3 and ev.correct == 3 and ev.unmatched == 0
    doc = results[0].to_dict()
    assert list(doc)[:7] == ["hand", "start_frame", "end_frame", "label", "true_label",
                             "decision_frame", "prediction_power"]
    assert doc["start_frame"] <= doc["decision_frame"] <= doc["end_frame"]
    assert 0.0 <= doc["prediction_power"] <= 100.0


def test_library_classification_is_mapped_to_the_data_set(take: Take) -> None:
    model = chain_method("esec", rule="thesis").fit(library_samples())
    results = analyse_episodes(take, model)
    assert all(r.true_label is None for r in results)
    assert all(r.label == kit_label_from_library(r.raw_label) for r in results)
    assert set(LIBRARY_TO_KIT) <= set(load_library())


def test_excluding_the_other_hand_changes_only_the_objects(take: Take) -> None:
    model = chain_method("esec", rule="thesis").fit(library_samples())
    a = analyse_episodes(take, model, exclude_other_hand=True)
    b = analyse_episodes(take, model)
    assert [(r.hand, r.start_frame, r.end_frame) for r in a] == [
        (r.hand, r.start_frame, r.end_frame) for r in b]


def test_millimetre_take_gives_the_same_episodes(tmp_path: Path, take: Take) -> None:
    mm = read_kit_take(write_take(tmp_path / "mm", entries(scale=1000.0)))
    assert episodes_from_take(mm) == episodes_from_take(take)


def test_missing_frames_keep_data_set_frame_numbers(tmp_path: Path) -> None:
    t = read_kit_take(write_take(tmp_path / "gap", skip=tuple(range(0, 10))))
    model = chain_method("esec", rule="thesis").fit(library_samples())
    r = analyse_episodes(t, model)
    assert r[0].touch_frame == 30  # data-set numbering, not the recording's frame index


def test_episodes_scale_with_the_frame_rate(tmp_path: Path, take: Take) -> None:
    # the same take at 120 fps: every frame four times (the tracker's rate, not the motion)
    frames = [f for f in entries() for _ in range(4)]
    fast = read_kit_take(write_take(tmp_path / "fast", frames), fps=120.0)
    slow = episodes_from_take(take)
    eps = episodes_from_take(fast)
    assert [(e.hand, e.touch, e.release) for e in eps] == [
        (e.hand, 4 * e.touch, 4 * e.release + 3) for e in slow]


def test_segmentation_survives_tracker_noise(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    frames = entries()
    for frame in frames:
        for o in frame:
            for k in o["bounding_box"]:
                o["bounding_box"][k] += float(rng.normal(0.0, 0.004))  # 4 mm per coordinate
    noisy = read_kit_take(write_take(tmp_path / "noisy", frames))
    eps = episodes_from_take(noisy, Params())
    assert [e.hand for e in eps] == ["right_hand", "right_hand", "left_hand"]
    for e, (touch, release) in zip(eps, [(30, 101), (140, 163), (45, 90)], strict=True):
        assert abs(e.touch - touch) <= 3 and abs(e.release - release) <= 3
