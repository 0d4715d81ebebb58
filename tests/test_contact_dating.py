"""Episodes date a camera contact by its evidence: where the touch began before the minimum
duration, and from the grasp when the hand first rested beside the object and slid along
it (spec-notes "Real data", "Dating a contact by its evidence")."""

from __future__ import annotations

import numpy as np
import pytest

from camera_takes import cup_take
from esec.episodes import contact_from_recording, dated_contact, episodes_from_take
from esec.evidence import (
    EVIDENCE_NEAR,
    EVIDENCE_REST,
    EVIDENCE_SLIDE,
    EVIDENCE_TOGETHER,
    EVIDENCE_TOUCH,
)
from esec.params import default_params
from esec.readers.take import Take
from esec.relations import relations_from_recording

FPS = 30.0
LAG = 2


def _camera_take(slide: bool, seed: int) -> Take:
    """Camera-like boxes (3 mm jitter): a hand comes from afar and rests beside a cup from
    1 s (boxes 1 mm apart); with ``slide`` it moves 6 cm along the cup at 2.5-2.8 s (the
    cup stays) and rests again; it lifts the cup 3.8-5.3 s and leaves at 6 s."""
    t = np.arange(0, 7.0, 1 / FPS)
    rng = np.random.default_rng(seed)
    cup = np.tile([0.0, 0.0, 0.05], (t.size, 1))
    cup[:, 2] += np.clip(np.minimum(t - 3.8, 5.3 - t), 0, 0.5) * 0.2
    hand = cup + np.array([0.0, 0.099, 0.0])
    hand[:, 0] += np.clip(1.0 - t, 0, None) * 0.3 + np.clip(t - 6.0, 0, None) * 0.3
    if slide:
        hand[:, 0] += np.clip(np.minimum(t - 2.5, 0.3), 0, None) * 0.2
    return cup_take(hand, cup, FPS, rng)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_hand_that_slid_along_the_object_acts_from_its_last_rest(seed: int) -> None:
    """Resting beside the cup is not the grasp once the hand slides along it while the cup
    stays: the episode begins where it comes to rest again (2.8-3.3 s), not at 1 s; the
    same take without the slide begins where the hand first rests (before 1.7 s)."""
    (slid,) = episodes_from_take(_camera_take(slide=True, seed=seed))
    assert 2.8 * FPS <= slid.touch <= 3.3 * FPS
    (rested,) = episodes_from_take(_camera_take(slide=False, seed=seed))
    assert 0.9 * FPS <= rested.touch <= 1.7 * FPS
    # The release is dated as before: both end where the hand leaves (6-6.5 s).
    assert 6.0 * FPS <= slid.release <= 6.5 * FPS
    assert 6.0 * FPS <= rested.release <= 6.5 * FPS


def test_the_evidence_is_an_extra_output_and_changes_no_relation() -> None:
    rec = _camera_take(slide=True, seed=0).recording
    p = default_params()
    plain = relations_from_recording(rec, p)
    asked = relations_from_recording(rec, p, evidence=True)
    assert plain.evidence is None and asked.evidence is not None
    assert asked.evidence.shape == plain.touch.shape
    for a, b in ((plain.touch, asked.touch), (plain.static, asked.static),
                 (plain.dynamic, asked.dynamic)):
        assert np.array_equal(a, b)
    # Some frame of the hand-cup pair shows each kind of evidence (pair 1 = (0, 2)).
    ev = asked.evidence[:, 1]
    for bit in (EVIDENCE_NEAR, EVIDENCE_REST, EVIDENCE_SLIDE, EVIDENCE_TOGETHER,
                EVIDENCE_TOUCH):
        assert np.any(ev & bit)


NEAR_REST = EVIDENCE_NEAR | EVIDENCE_REST | EVIDENCE_TOUCH


def _evidence(n: int = 100) -> np.ndarray:
    return np.zeros(n, dtype=np.int8)


def test_a_touch_accepted_late_is_dated_where_it_began() -> None:
    """The minimum duration of the whole triple can accept a touch later than its
    duration: the run starts where the touch itself began, and ends ``LAG`` early."""
    acc = np.zeros(100, dtype=bool)
    acc[20:41] = True
    ev = _evidence()
    ev[14:39] = EVIDENCE_NEAR | EVIDENCE_TOUCH
    out = dated_contact(acc, ev, LAG)
    assert np.flatnonzero(out).tolist() == list(range(14, 39))
    # Without evidence of an earlier touch: the minimum duration's own dating.
    out = dated_contact(acc, _evidence(), LAG)
    assert np.flatnonzero(out).tolist() == list(range(18, 39))


def _slid() -> tuple[np.ndarray, np.ndarray]:
    """At rest beside the object from 10, a slide at 30-34, at rest again from 40, moving
    together from 60; accepted 12-80."""
    acc = np.zeros(100, dtype=bool)
    acc[12:81] = True
    ev = _evidence()
    ev[10:79] = NEAR_REST
    ev[30:35] = EVIDENCE_NEAR | EVIDENCE_SLIDE | EVIDENCE_TOUCH
    ev[35:40] = EVIDENCE_NEAR | EVIDENCE_TOUCH
    ev[60:79] |= EVIDENCE_TOGETHER
    return acc, ev


def test_the_last_rest_after_a_slide_before_co_motion_is_the_grasp() -> None:
    acc, ev = _slid()
    assert np.flatnonzero(dated_contact(acc, ev, LAG))[0] == 40
    # A slide after the two moved together is not a re-grasp.
    late = ev.copy()
    late[30:40] = NEAR_REST
    late[62:65] = EVIDENCE_NEAR | EVIDENCE_SLIDE | EVIDENCE_TOUCH | EVIDENCE_TOGETHER
    assert np.flatnonzero(dated_contact(acc, late, LAG))[0] == 10
    # Never moved together: nothing tells a grasp, the touch keeps its start.
    still = ev & ~np.int8(EVIDENCE_TOGETHER)
    assert np.flatnonzero(dated_contact(acc, still, LAG))[0] == 10


def test_a_hand_at_work_is_not_re_dated() -> None:
    """A hand that touches another object meanwhile, or touched one less than the merge
    gap before, is already at work: the contact keeps its first rest."""
    acc, ev = _slid()
    busy = np.zeros(100, dtype=bool)
    busy[45:50] = True
    assert np.flatnonzero(dated_contact(acc, ev, LAG, busy))[0] == 10
    resumed = np.zeros(100, dtype=bool)
    resumed[10] = True
    assert np.flatnonzero(dated_contact(acc, ev, LAG, None, resumed))[0] == 10
    # Busy only after the two moved together: re-dated.
    busy[:] = False
    busy[70:75] = True
    assert np.flatnonzero(dated_contact(acc, ev, LAG, busy))[0] == 40


def _lifted_from_rest(seed: int) -> Take:
    """Camera-like boxes (3 mm jitter): a hand 2 cm above a cup from the start (never
    further: no arrival) comes down on it at 1-1.5 s (1 cm overlap from above, support)
    and rests there; from 3 s it lifts the cup, accelerating at 0.6 m/s², while the cup's
    box runs 4 cm ahead of it over the first 0.3 s (a camera segment changing its shape
    as the object starts to move: the two no longer rest relative to each other, and
    their common motion fills the dynamic window only later)."""
    t = np.arange(0, 5.0, 1 / FPS)
    rng = np.random.default_rng(seed)
    lift = np.minimum(0.3 * np.clip(t - 3.0, 0, None) ** 2, 0.12)
    cup = np.tile([0.0, 0.0, 0.05], (t.size, 1))
    cup[:, 2] += lift + 0.04 * np.clip((t - 3.0) / 0.3, 0, 1)
    hand = np.tile([0.0, 0.0, 0.17], (t.size, 1))
    hand[:, 2] += lift - np.clip(t - 1.0, 0, 0.5) * 0.06
    return cup_take(hand, cup, FPS, rng)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_hold_confirmed_by_co_motion_continues_the_rest_on_the_object(seed: int) -> None:
    """The hand resting on the cup touches it (its support at rest); as the lift begins
    the rest ends before the common motion is seen, and the hold that co-motion confirms
    is the same contact: no gap between the rest on the cup and the lift (before the
    rule the contact lapsed for 0.2-0.3 s at about 3.2 s and began again there)."""
    take = _lifted_from_rest(seed)
    rec = take.recording
    contact = contact_from_recording(rec, "right_hand", (), default_params())
    row = contact[:, rec.index("cup")]
    onset = int(np.flatnonzero(row)[0])
    assert 1.0 * FPS <= onset <= 1.6 * FPS
    assert row[onset:].all()
    (episode,) = episodes_from_take(take)
    assert episode.touch == onset


def _lapsed() -> tuple[np.ndarray, np.ndarray]:
    """Near from 10 on; a touch at rest 20-27; near without a touch 28-37; moving together
    and touching from 38 (accepted from 40 = 38 + ``LAG``)."""
    acc = np.zeros(100, dtype=bool)
    acc[40:81] = True
    ev = _evidence()
    ev[10:79] = EVIDENCE_NEAR
    ev[20:28] = NEAR_REST
    ev[38:79] |= EVIDENCE_TOGETHER | EVIDENCE_TOUCH
    return acc, ev


def _first(ev: np.ndarray, window: int = 15) -> int:
    acc, _ = _lapsed()
    return int(np.flatnonzero(dated_contact(acc, ev, LAG, comotion_window=window))[0])


def test_a_co_motion_onset_continues_the_touch_before_a_short_lapse() -> None:
    _, ev = _lapsed()
    first = _first
    assert first(ev) == 20
    assert first(ev, 0) == 38  # off
    assert first(ev, 9) == 38  # the lapse (10 frames) is longer than the window
    parted = ev.copy()
    parted[32] = 0  # the two were apart meanwhile
    assert first(parted) == 38
    brief = ev.copy()
    brief[20:26] = EVIDENCE_NEAR  # the touch before lasted LAG frames only
    assert first(brief) == 38
    arrived = ev & ~np.int8(EVIDENCE_TOGETHER)
    arrived[38:79] |= EVIDENCE_REST  # the run begins by a rest, not by co-motion
    assert first(arrived) == 38


def test_a_co_motion_onset_joins_the_accepted_touch_before_a_short_lapse() -> None:
    acc, ev = _lapsed()
    acc[22:30] = True  # the touch at rest was accepted: it ends at 27 (LAG early)
    out = dated_contact(acc, ev, LAG, comotion_window=15)
    assert np.flatnonzero(out).tolist() == list(range(20, 79))
    out = dated_contact(acc, ev, LAG)
    assert np.flatnonzero(out).tolist() == [*range(20, 28), *range(38, 79)]
