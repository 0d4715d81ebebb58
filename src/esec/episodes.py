"""Episodes of long bimanual takes: per hand, one manipulation after another.

The thesis analyses one hand, or two where one only supports an object; two working hands
are its stated future work (thesis ch. 6 §6.0.2). Here each hand in turn is the Hand of its
own chains, the other hand being an ordinary object (or left out). A hand's stream is cut
into *episodes*: from the first touch of an object after idle to the release, padded by the
approach and the retreat (``Params.episode_padding``); contact gaps shorter than
``Params.episode_merge_gap`` do not end an episode when the hand touches again an object
it touched before the gap (a contact with other objects only is a new one), and contacts
shorter than
``Params.episode_min_contact`` are brushes. Each episode has its own chain (thesis §4.2-4.5
on the episode's frames), classified against a library (thesis §4.9) and predicted online
(§4.10, eq. 7 over the episode). Not in the thesis: spec-notes "Real data".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from esec.chain import Chain, extraction_from_recording
from esec.errors import DatasetError, ParameterError
from esec.geometry import touch_from_geometry
from esec.learn.chain_method import ChainMethod
from esec.learn.registry import chain_method
from esec.learn.samples import Sample, hand_span_from_chain, sample_from_recording
from esec.params import Params, default_params
from esec.readers.kit import TruthSegment, main_action_from_segments, truth_episodes
from esec.readers.take import Take
from esec.recording import ObjectInfo, Recording
from esec.symbols import Symbol

__all__ = [
    "LIBRARY_TO_KIT",
    "Episode",
    "EpisodeEvaluation",
    "EpisodeResult",
    "analyse_episodes",
    "contact_from_recording",
    "dated_contact",
    "episode_recording",
    "episodes_from_contact",
    "episodes_from_take",
    "evaluation_from_results",
    "hands_of_take",
    "kit_label_from_library",
    "results_from_takes",
    "truth_recordings",
]

Bools = npt.NDArray[np.bool_]

#: A theoretical action's name → the data set's class it stands for. Pours are pours,
#: cut/chop are cut, a hit is a hammer stroke; placing actions are pick-and-place. Names not
#: listed stay as they are (and count as wrong against the data set's classes).
LIBRARY_TO_KIT: Final[Mapping[str, str]] = {
    "pour_to_ground_v1": "pour", "pour_to_ground_v2": "pour",
    "pour_to_cup_v1": "pour", "pour_to_cup_v2": "pour",
    "cut": "cut", "chop": "cut", "stir": "stir", "hit": "hammer",
    "pick_and_place": "pick_and_place", "put_on_top": "pick_and_place",
    "put_inside": "pick_and_place", "take_down": "pick_and_place", "lay": "pick_and_place",
    "take_and_invert": "pick_and_place", "shake": "pick_and_place",
}


def kit_label_from_library(label: str) -> str:
    """The data set's class of a library label (:data:`LIBRARY_TO_KIT`), else ``label``."""
    return LIBRARY_TO_KIT.get(label, label)


@dataclass(frozen=True)
class Episode:
    """One manipulation of ``hand`` (an object id): recording frames ``start``..``end``
    (inclusive), first touch ``touch`` and release ``release``, objects it touched."""

    hand: str
    start: int
    end: int
    touch: int
    release: int
    objects: tuple[str, ...]


def contact_from_recording(
    rec: Recording, hand: str, ignore: Sequence[str] = (), params: Params | None = None
) -> Bools:
    """``(F, N)``: the hand touches object ``n`` in frame ``f``, by the very touch test of
    the relations (:func:`esec.geometry.touch_from_geometry`: box gap at most
    ``contact_tolerance``, refined by oriented cubes and point clouds where the recording
    has them; thesis §4.5). The hand itself, the Ground and the ``ignore`` ids are always
    False."""
    return _contact_and_comotion(rec, hand, ignore, params)[0]


def _contact_and_comotion(
    rec: Recording, hand: str, ignore: Sequence[str] = (), params: Params | None = None
) -> tuple[Bools, Bools | None]:
    """:func:`contact_from_recording` and, where contact is inferred from camera boxes
    (evidence), the frames in which the hand and each object move together (MT); else
    ``None``."""
    p = params if params is not None else default_params()
    h = rec.index(hand)
    n = rec.n_objects
    comoving: Bools | None = None
    off = [h, *(rec.index(i) for i in ignore)]
    if rec.ground_index is not None:
        off.append(rec.ground_index)
    if p.robust:
        touch, comoving = _robust_contact(rec, h, p, off)
    else:
        pairs = np.stack([np.full(n, h), np.arange(n)], axis=1)
        boxes = np.where(rec.visible[..., None], np.asarray(rec.boxes, dtype=np.float64), np.nan)
        touch = touch_from_geometry(boxes, pairs, p.contact_tolerance, rec.cubes, rec.points)
    touch[:, off] = False
    if comoving is not None:
        comoving[:, off] = False
    return touch, comoving


def _robust_contact(rec: Recording, h: int, p: Params, off: Sequence[int]
                    ) -> tuple[Bools, Bools | None]:
    """The hand's row of the robust touch relation (``esec.evidence``): on noisy box
    trackers a touch needs support or co-motion, so a hand resting beside a bowl is idle.
    With it, on recordings whose contact needs evidence, the hand's MT frames; there the
    contacts are dated by their evidence (:func:`dated_contact`; ``off``: the hand, the
    Ground and the ignored ids, whose contacts do not keep the hand busy)."""
    from esec.relations import relations_from_recording
    from esec.roles import pair_lookup

    rel = relations_from_recording(rec, p, evidence=True)
    lut = pair_lookup(rec.n_objects)
    out = np.zeros((rec.n_frames, rec.n_objects), dtype=np.bool_)
    mt = np.zeros((rec.n_frames, rec.n_objects), dtype=np.bool_)
    for k in range(rec.n_objects):
        if k != h:
            out[:, k] = rel.touch[:, lut[h, k]] == Symbol.T
            mt[:, k] = rel.dynamic[:, lut[h, k]] == Symbol.MT
    est = rel.noise
    evidence = (
        est is not None and not est.exact and rec.cubes is None and rec.points is None
        and p.comotion_ratio > 0 and est.size > p.evidence_noise
    )
    # The minimum duration delays the decision, not the event: an accepted change began
    # duration - 1 frames before it was accepted (the episode is cut after the fact).
    lag = min(p.duration_frames(rec.fps) - 1, max(0, rec.n_frames - 1))
    if evidence and rel.evidence is not None:
        dated = np.zeros_like(out)
        counted = np.ones(rec.n_objects, dtype=np.bool_)
        counted[list(off)] = False
        n_touched = out[:, counted].sum(axis=1)
        # Frames that follow a contact by less than the merge gap: the same episode.
        merge = max(1, round(p.episode_merge_gap * rec.fps))
        frames = np.arange(rec.n_frames)
        last = np.maximum.accumulate(np.where(n_touched > 0, frames, -1))
        resumed = np.zeros(rec.n_frames, dtype=np.bool_)
        resumed[1:] = (last[:-1] >= 0) & (frames[1:] - last[:-1] <= merge)
        for k in range(rec.n_objects):
            if k != h:
                busy = n_touched - (out[:, k] & counted[k]) > 0
                dated[:, k] = dated_contact(
                    out[:, k], rel.evidence[:, lut[h, k]], lag, busy, resumed,
                    comotion_window=p.window_frames(rec.fps))
        out = dated
    else:
        out = _earlier(out, lag)
    return out, (_earlier(mt, lag) if evidence else None)


def _earlier(rows: Bools, lag: int) -> Bools:
    """``rows (F, n)`` moved ``lag`` frames earlier, the last row repeated at the end."""
    if lag <= 0:
        return rows
    out: Bools = np.concatenate((rows[lag:], np.repeat(rows[-1:], lag, axis=0)))
    return out


def dated_contact(accepted: Bools, evidence: npt.NDArray[np.int8], lag: int,
                  busy: Bools | None = None, resumed: Bools | None = None, *,
                  comotion_window: int = 0) -> Bools:
    """One pair's contact ``(F,)`` dated by its evidence (``esec.evidence.EVIDENCE_*`` bits
    per frame): each accepted run of ``accepted`` (the touch row after the minimum duration,
    ``lag`` = duration - 1 frames) begins where the hand began to act on the object:

    * where its touch began before the minimum duration (at least ``lag`` frames back: the
      whole triple must hold, so a touch can be accepted later than that);
    * a hand that came to rest at the object, then moved relative to it while one of the
      two rested (a slide: it did not hold it) and came to rest again before the two first
      moved together acts from the last such rest on (the grasp; the rest before was a
      hand resting beside the object) — unless the hand is at work: ``busy`` (it touches
      another object) in that span, or ``resumed`` where the run begins (it touched an
      object less than the merge gap before: the same episode). A hand at work is not
      reaching for this object from idle;
    * a run that begins by co-motion (the two moving together, which the dynamic window of
      ``comotion_window`` frames must show before it is seen) continues the touch the
      evidence showed before it when the two stayed within the contact tolerance between
      and that lapse is at most ``comotion_window`` frames: the rest that made the earlier
      touch (a hand resting on the object, or arrived at it) ends as the two start to move,
      before their common motion fills the window. The earlier touch must have lasted the
      minimum duration (``lag`` + 1 frames), or be an accepted run (the two join).
      ``comotion_window`` 0: off.

    Runs end ``lag`` frames before their accepted end (the release keeps the minimum
    duration's dating). Offline: the episodes are cut after the fact; relations and chains
    are not changed."""
    from esec.evidence import (
        EVIDENCE_NEAR,
        EVIDENCE_REST,
        EVIDENCE_SLIDE,
        EVIDENCE_TOGETHER,
        EVIDENCE_TOUCH,
    )

    acc = np.asarray(accepted, dtype=np.bool_)
    ev = np.asarray(evidence)
    n = acc.size
    touch, near = (ev & EVIDENCE_TOUCH) != 0, (ev & EVIDENCE_NEAR) != 0
    slide = (ev & EVIDENCE_SLIDE) != 0
    together = ((ev & EVIDENCE_TOGETHER) != 0) & near
    settled = near & ((ev & EVIDENCE_REST) != 0)
    out = np.zeros(n, dtype=np.bool_)
    free = 0  # the first frame no earlier run holds
    for a, b in _runs(acc):
        end = n - 1 if b == n - 1 else b - lag
        o = max(free, a - lag)
        gaps = np.flatnonzero(~touch[free:a + 1])
        if touch[a]:
            o = max(free, min(o, free + int(gaps[-1]) + 1 if gaps.size else free))
        if comotion_window > 0:
            o = _continued(o, touch, near, together, out, free, lag, comotion_window)
        moved = np.flatnonzero(together[o:b + 1])
        first_moved = o + int(moved[0]) if moved.size else -1
        at_work = (resumed is not None and bool(resumed[o])) or (
            busy is not None and bool(busy[o:first_moved + 1].any()))
        if moved.size and not at_work:
            rests = o + np.flatnonzero(settled[o:first_moved + 1])
            for g in o + np.flatnonzero(slide[o:first_moved + 1])[::-1]:
                later = rests[rests > g]
                if later.size:
                    o = int(later[0])
                    break
        if o <= end:
            out[o:end + 1] = True
        free = max(free, end + 1)
    return out


def _continued(o: int, touch: Bools, near: Bools, together: Bools, out: Bools, free: int,
               lag: int, window: int) -> int:
    """The onset of a contact that begins by co-motion at ``o``, moved back to the touch
    it continues (:func:`dated_contact`): across a lapse of at most ``window`` frames in
    which the pair is near without touching, to the first frame of the touch before it (at
    least ``lag`` + 1 frames long, from ``free`` on), or to the frame after an earlier
    output run ``out`` (the runs join). Repeated while the new onset is co-motion too."""
    while together[o]:
        j = o - 1
        while j >= 0 and near[j] and not touch[j]:
            j -= 1
        if j < 0 or not touch[j] or o - j - 1 > window:
            return o  # separated, never touched before, or a lapse too long
        if j < free:
            return j + 1 if out[j] else o
        start = j
        while start > free and touch[start - 1]:
            start -= 1
        if j - start + 1 < lag + 1:
            return o
        o = start
    return o


def _runs(mask: Bools) -> list[tuple[int, int]]:
    """``(first, last)`` of every run of True in a 1-D mask."""
    m = np.concatenate(([False], mask, [False])).astype(np.int8)
    d = np.diff(m)
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def episodes_from_contact(
    contact: Bools, ids: Sequence[str], hand: str, fps: float, params: Params | None = None,
    comoving: Bools | None = None,
) -> list[Episode]:
    """Cut one hand's contact ``(F, N)`` into episodes (module docstring for the rules).
    Neighbouring episodes share no frame: padding stops half-way between them. With
    ``comoving`` ``(F, N)`` (the hand and the object move together), an episode needs that
    for ``episode_min_contact`` with an object it touches: on camera boxes holding still
    and resting beside look alike, and a hand that never moves an object is idle."""
    p = params if params is not None else default_params()
    c = np.asarray(contact, dtype=np.bool_)
    n_frames = c.shape[0]
    any_touch: Bools = np.any(c, axis=1)
    merge = round(p.episode_merge_gap * fps)
    shortest = max(1, round(p.episode_min_contact * fps))
    pad = max(1, round(p.episode_padding * fps))
    merged: list[tuple[int, int, set[int]]] = []
    for a, b in _runs(any_touch):
        objs = {int(k) for k in np.flatnonzero(c[a : b + 1].any(axis=0))}
        # A short gap is a re-grasp or a drop-out of the same object. A contact with other
        # objects only joins when the gap leaves no room for a retreat and an approach (one
        # padding each), i.e. for the hand to go idle between two manipulations.
        gap = a - merged[-1][1] - 1 if merged else 0
        if merged and gap < (merge if objs & merged[-1][2] else min(merge, 2 * pad)):
            merged[-1] = (merged[-1][0], b, merged[-1][2] | objs)
        else:
            merged.append((a, b, objs))
    runs = [(a, b) for a, b, _ in merged if b - a + 1 >= shortest]
    if comoving is not None:
        moved = np.asarray(comoving, dtype=np.bool_) & c
        runs = [(a, b) for a, b in runs if moved[a : b + 1].sum(axis=0).max() >= shortest]
    out: list[Episode] = []
    for k, (a, b) in enumerate(runs):
        lo = 0 if k == 0 else (runs[k - 1][1] + a) // 2 + 1
        hi = n_frames - 1 if k == len(runs) - 1 else (b + runs[k + 1][0]) // 2
        touched = np.flatnonzero(c[a : b + 1].any(axis=0))
        out.append(Episode(
            hand, max(lo, a - pad), min(hi, b + pad), a, b, tuple(ids[int(i)] for i in touched)
        ))
    return out


def hands_of_take(take: Take, params: Params | None = None) -> dict[str, str]:
    """The take's hands by side; a take whose reader recognised none (MANIAC segments have
    no names) gets the hand inferred from its whole chain (thesis Table 1), side "hand"."""
    if take.hands:
        return dict(take.hands)
    ex = extraction_from_recording(take.recording, params)
    h = ex.roles.index("hand")
    if h is None:
        raise DatasetError(f"{take.source}: no hand recognised or inferred")
    return {"hand": take.recording.ids[h]}


def episode_recording(
    rec: Recording,
    hand: str,
    start: int,
    end: int,
    *,
    drop: Sequence[str] = (),
    label: str | None = None,
) -> Recording:
    """Frames ``start``..``end`` (inclusive) of ``rec`` with ``hand`` as the declared Hand;
    ``drop`` ids are left out (e.g. the other hand); the Ground keeps its role."""
    keep = [k for k, o in enumerate(rec.objects) if o.id not in set(drop)]
    sl = slice(start, end + 1)
    objects = tuple(
        ObjectInfo(o.id, "hand" if o.id == hand else (o.role if o.role == "ground" else None),
                   o.parent if o.parent in {rec.objects[j].id for j in keep} else None, o.color)
        for o in (rec.objects[k] for k in keep)
    )
    points = None
    if rec.points is not None:
        points = {keep.index(k): seq[sl] for k, seq in rec.points.items() if k in keep}
    return Recording(
        objects=objects,
        times=rec.times[sl],
        boxes=rec.boxes[sl][:, keep],
        visible=rec.visible[sl][:, keep],
        cubes=None if rec.cubes is None else rec.cubes[sl][:, keep],
        points=points,
        fps=rec.fps,
        units=rec.units,
        up=rec.up,
        label=label,
        source=f"{rec.source}[{hand} frames {start}-{end}]",
    )


def hand_of_take(take: Take, hand: str | None = None, params: Params | None = None) -> str:
    """The object id of ``hand`` in ``take``: a side ("right", "left"; the take's named
    hands, or the ones inferred) or an object id; by default the right hand (the first
    hand found where none is named right), as every command that reads a take. A named
    side or an object id is taken as it is: only the default infers a hand."""
    if hand is not None and hand in take.hands:
        return take.hands[hand]
    if hand is not None and hand in take.recording.ids:
        return hand
    hands = hands_of_take(take, params)  # an extraction where the reader named no hand
    if hand is None:
        return hands.get("right", next(iter(hands.values())))
    if hand in hands:
        return hands[hand]
    raise ParameterError(
        f"hand {hand!r}: expected {', '.join(hands)} or an object id of {take.source} "
        f"({', '.join(take.recording.ids)})"
    )


def recording_of_take(take: Take, hand: str | None = None, *,
                      exclude_other_hand: bool = False,
                      params: Params | None = None) -> Recording:
    """The whole ``take`` as one recording whose declared Hand is ``hand``
    (:func:`hand_of_take`: default the right hand); the other hand is an ordinary object,
    or left out with ``exclude_other_hand``; the inferred Ground keeps its role. What
    ``esec extract TAKE --from ...`` extracts."""
    hid = hand_of_take(take, hand, params)
    drop = [h for h in take.hands.values() if h != hid] if exclude_other_hand else []
    rec = take.recording
    return replace(episode_recording(rec, hid, 0, rec.n_frames - 1, drop=drop),
                   source=rec.source)


def episodes_from_take(
    take: Take, params: Params | None = None, hands: Mapping[str, str] | None = None
) -> list[Episode]:
    """Every hand's episodes, in order of hand, then time; the other hands are not
    objects of contact (a hand-over touch does not start an episode)."""
    rec = take.recording
    hs = dict(hands) if hands is not None else hands_of_take(take, params)
    out: list[Episode] = []
    for hid in hs.values():
        others = [h for h in hs.values() if h != hid]
        contact, comoving = _contact_and_comotion(rec, hid, others, params)
        out.extend(episodes_from_contact(contact, rec.ids, hid, rec.fps, params, comoving))
    return out


@dataclass(frozen=True)
class EpisodeResult:
    """An analysed episode; frames are the data set's frame numbers; ``take`` is where the
    take was read from."""

    take: str
    hand: str
    start_frame: int
    end_frame: int
    touch_frame: int
    release_frame: int
    objects: tuple[str, ...]
    label: str
    raw_label: str  # the model's own label (a library action's name), before mapping
    similarity: float
    true_label: str | None
    predicted_label: str  # the online prediction's label (mapped like ``label``)
    decision_frame: int
    prediction_power: float
    chain: Chain

    def to_dict(self) -> dict[str, Any]:
        """The documented keys first, then the extras."""
        return {
            "hand": self.hand,
            "start_frame": self.start_frame,
            "end_frame": self.end_frame,
            "label": self.label,
            "true_label": self.true_label,
            "decision_frame": self.decision_frame,
            "prediction_power": round(self.prediction_power, 4),
            "touch_frame": self.touch_frame,
            "release_frame": self.release_frame,
            "objects": list(self.objects),
            "predicted_label": self.predicted_label,
            "model_label": self.raw_label,
            "similarity": round(self.similarity, 4),
            "columns": self.chain.n_columns,
            "take": self.take,
        }

    def to_test_dict(self) -> dict[str, Any]:
        """The episode as one entry of ``evaluate --json``'s ``recordings``: the keys of a
        test recording there (``recording`` is the take), then the episode's own."""
        d = self.to_dict()
        return {
            "recording": self.take, "true_label": self.true_label, "label": self.label,
            "predicted": self.predicted_label, "decision_frame": self.decision_frame,
            "prediction_power": d["prediction_power"],
            **{k: v for k, v in d.items() if k not in (
                "take", "true_label", "label", "predicted_label", "decision_frame",
                "prediction_power")},
        }


def _side_of(hands: Mapping[str, str], hid: str) -> str:
    for side, h in hands.items():
        if h == hid:
            return side
    return hid


def analyse_episodes(
    take: Take,
    model: ChainMethod,
    *,
    truth: Mapping[str, Sequence[TruthSegment]] | None = None,
    params: Params | None = None,
    exclude_other_hand: bool = False,
    hands: Mapping[str, str] | None = None,
) -> list[EpisodeResult]:
    """Segment, extract, classify and predict every episode of ``take`` with the fitted
    ``model``; ``truth`` (per side, :func:`esec.readers.kit.read_kit_ground_truth`) gives
    each episode's true class, the main action of the ground truth over its touch span."""
    p = params if params is not None else default_params()
    hs = dict(hands) if hands is not None else hands_of_take(take, p)
    rec = take.recording
    results: list[EpisodeResult] = []
    for ep in episodes_from_take(take, p, hs):
        drop = [h for h in hs.values() if h != ep.hand] if exclude_other_hand else []
        sub = episode_recording(rec, ep.hand, ep.start, ep.end, drop=drop)
        ex = extraction_from_recording(sub, p)
        first, last = hand_span_from_chain(ex.chain, sub.n_frames)
        sample = Sample(sub.source, "?", ex.chain, first, last, sub.n_frames, sub.fps)
        cls = model.classification(sample)
        pred = model.predict_early(sample)
        side = _side_of(hs, ep.hand)
        true: str | None = None
        if truth is not None and side in truth:
            true = main_action_from_segments(
                truth[side], take.frame_number(ep.touch), take.frame_number(ep.release) + 1
            )
        decided = min(sub.n_frames - 1, max(0, pred.decision_frame)) + ep.start
        results.append(EpisodeResult(
            take=str(take.source),
            hand=ep.hand,
            start_frame=take.frame_number(ep.start),
            end_frame=take.frame_number(ep.end),
            touch_frame=take.frame_number(ep.touch),
            release_frame=take.frame_number(ep.release),
            objects=ep.objects,
            label=kit_label_from_library(cls.label),
            raw_label=cls.label,
            similarity=cls.similarity,
            true_label=true,
            predicted_label=kit_label_from_library(pred.label),
            decision_frame=take.frame_number(decided),
            prediction_power=pred.prediction_power,
            chain=ex.chain,
        ))
    return results


def truth_recordings(
    take: Take,
    truth: Mapping[str, Sequence[TruthSegment]],
    *,
    exclude_other_hand: bool = False,
    params: Params | None = None,
) -> list[tuple[str, int, Recording]]:
    """One labelled recording per ground-truth episode (:func:`esec.readers.kit.truth_episodes`):
    ``(side, k, recording)`` with the side's hand as the declared Hand, the episode's frames
    padded by the approach and retreat where the ground truth leaves idle frames."""
    p = params if params is not None else default_params()
    rec = take.recording
    numbers = np.asarray(take.frame_numbers)
    pad = max(1, round(p.episode_padding * rec.fps))
    out: list[tuple[str, int, Recording]] = []
    for side, segs in sorted(truth.items()):
        if side not in take.hands:
            continue
        hid = take.hands[side]
        drop = [h for h in take.hands.values() if h != hid] if exclude_other_hand else []
        for k, (s, e, label) in enumerate(truth_episodes(segs)):
            # Recording frames whose data set number lies in [s, e).
            inside = np.flatnonzero((numbers >= s) & (numbers < e))
            if inside.size < 2:
                continue
            lo = max(0, int(inside[0]) - pad)
            hi = min(rec.n_frames - 1, int(inside[-1]) + pad)
            sub = episode_recording(rec, hid, lo, hi, drop=drop, label=label)
            out.append((side, k, replace(sub, source=f"{rec.source}:{side}:{k}")))
    return out


@dataclass(frozen=True)
class EpisodeEvaluation:
    """Episode accuracy and prediction power per true class (over episodes with a true
    class; ``unmatched`` counts detected episodes the ground truth calls idle)."""

    per_class: Mapping[str, Mapping[str, Any]]
    episodes: int
    correct: int
    predicted: int
    unmatched: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "episodes": self.episodes,
            "accuracy": self.correct / self.episodes if self.episodes else None,
            "predicted_correctly": self.predicted / self.episodes if self.episodes else None,
            "unmatched_episodes": self.unmatched,
            "per_class": {k: dict(v) for k, v in self.per_class.items()},
        }

    def to_text(self) -> str:
        acc = f"{100 * self.correct / self.episodes:.1f}%" if self.episodes else "-"
        pred = f"{100 * self.predicted / self.episodes:.1f}%" if self.episodes else "-"
        lines = [
            f"episodes with a true class: {self.episodes}, accuracy {acc}, predicted "
            f"correctly {pred}, detected episodes the ground truth calls idle: "
            f"{self.unmatched}",
            f"{'class':<16} {'episodes':>8} {'accuracy':>9} {'predicted':>9} {'P_F mean':>9}",
        ]
        for c, row in self.per_class.items():
            a = "-" if row["accuracy"] is None else f"{100 * row['accuracy']:.1f}%"
            pc = row["predicted_correctly"]
            pf = row["prediction_power_mean"]
            lines.append(f"{c:<16} {row['episodes']:>8} {a:>9} "
                         f"{'-' if pc is None else f'{100 * pc:.1f}%':>9} "
                         f"{'-' if pf is None else f'{pf:.1f}%':>9}")
        return "\n".join(lines)


def evaluation_from_results(results: Sequence[EpisodeResult]) -> EpisodeEvaluation:
    """Accuracy of the whole-episode label and P_F (eq. 7) of the correct online
    predictions, per true class."""
    scored = [r for r in results if r.true_label is not None]
    classes = sorted({r.true_label for r in scored if r.true_label is not None})
    per: dict[str, dict[str, Any]] = {}
    for c in classes:
        rs = [r for r in scored if r.true_label == c]
        ok = [r for r in rs if r.label == c]
        pok = [r for r in rs if r.predicted_label == c]
        per[c] = {
            "episodes": len(rs),
            "accuracy": len(ok) / len(rs),
            "predicted_correctly": len(pok) / len(rs),
            "prediction_power_mean": float(np.mean([r.prediction_power for r in pok]))
            if pok else None,
            "labels": {
                lab: sum(r.label == lab for r in rs) for lab in sorted({r.label for r in rs})
            },
        }
    correct = sum(r.label == r.true_label for r in scored)
    predicted = sum(r.predicted_label == r.true_label for r in scored)
    return EpisodeEvaluation(per, len(scored), correct, predicted,
                             sum(r.true_label is None for r in results))


Truth = Mapping[str, Sequence[TruthSegment]]


def results_from_takes(
    takes: Sequence[tuple[Take, Truth]],
    model: ChainMethod | None = None,
    *,
    params: Params | None = None,
    exclude_other_hand: bool = False,
    sec: bool = False,
    rule: str = "calibrated",
    alignment: str = "dtw",
    target_precision: float = 0.95,
) -> list[EpisodeResult]:
    """The analysed episodes of every take against its ground truth. With ``model`` every
    take is classified by it; without, leave-one-take-out: each take by a model trained on
    the ground-truth episodes (:func:`truth_recordings`) of all the other takes, with the
    prediction ``rule``, the column ``alignment`` and the calibrated rule's
    ``target_precision`` (the defaults of every other evaluation)."""
    p = params if params is not None else default_params()
    if model is not None:
        out: list[EpisodeResult] = []
        for take, truth in takes:
            out.extend(analyse_episodes(
                take, model, truth=truth, params=p, exclude_other_hand=exclude_other_hand
            ))
        return out
    if len(takes) < 2:
        raise DatasetError(
            "leave-one-take-out needs at least two takes; give more takes, --train DIR or "
            "--library"
        )
    samples = [
        [sample_from_recording(r, p) for _, _, r in
         truth_recordings(take, truth, exclude_other_hand=exclude_other_hand, params=p)]
        for take, truth in takes
    ]
    out = []
    for k, (take, truth) in enumerate(takes):
        train = [s for j, group in enumerate(samples) if j != k for s in group]
        if not train:
            raise DatasetError(f"{take.source}: the other takes have no ground-truth episodes")
        fold = chain_method("sec" if sec else "esec", rule=rule, alignment=alignment,
                            target_precision=target_precision).fit(train)
        out.extend(analyse_episodes(
            take, fold, truth=truth, params=p, exclude_other_hand=exclude_other_hand
        ))
    return out
