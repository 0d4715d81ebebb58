"""Chains from key-frame graphs (the MANIAC release, :mod:`esec.readers.maniac_graph`).

A key-frame graph gives per key frame the centroid of every visible segment and which
pairs touch; no boxes. The chain is built as the thesis builds it (§4.2-4.5), one column
candidate per key frame:

- **Hand.** The segments of class Hand are one hand track (the segmentation renumbers the
  hand): present where any of them is, at their mean centroid, touching what any of them
  touches. Where no segment is labelled Hand, the hand is inferred: the segment whose
  touching changes most and that moves most (:func:`roles_from_graph`, said in ``how``).
  Arm and Body are the hand's side, not manipulated objects: they are left out.
- **Ground.** Inferred among the ``null`` segments: the one the most objects touch
  longest (touching object-frames), reported in ``how``.
- **Fragments.** A segment of class Slice, or a second segment of an object's class,
  that appears in contact with that object (directly or through one object touching
  both) is a fragment of it: the object is Destroyed (X) from then on and the fragment
  takes the next free role, as in the thesis' chop and cut matrices (Fig. 5.19, 5.20).
- **Touch rows** from the edges; **dynamic rows** from centroid motion between
  consecutive key frames (:func:`esec.relations.dynamic_from_centres` with the previous
  key frame as the reference: an approximation, the key frames being irregular and far
  apart); **static rows** cannot be computed from this form: they hold the placeholders
  O (not touching) and ArT (touching), which keep eq. 13, and the chain is of kind
  ``sec+dsr`` (``Chain.static_rows`` false) so that similarity ignores them.

``docs/spec-notes.md``, "Key-frame graphs", records these decisions.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from esec.bounded import read_bytes
from esec.chain import Chain, chain_from_json, esec_from_relations
from esec.errors import DatasetError, RecordingError
from esec.fileio import Progress
from esec.learn.samples import Sample
from esec.params import Params, default_params
from esec.readers.maniac_graph import KeyframeGraph, demonstration_folders, read_keyframe_graph
from esec.recording import ObjectInfo
from esec.relations import destroyed_from_visibility, dynamic_from_centres, mask_from_presence
from esec.roles import RoleAssignment
from esec.symbols import Symbol

__all__ = [
    "CHAIN_SUFFIX",
    "HAND_CLASS",
    "PART_CLASSES",
    "GraphExtraction",
    "GraphRoles",
    "chain_document",
    "extraction_from_graph",
    "is_chain_folder",
    "roles_from_graph",
    "sample_from_chain_file",
    "sample_from_graph",
    "samples_from_chain_folder",
    "samples_from_graph_dataset",
]

HAND_CLASS: Final = "Hand"
#: Classes on the hand's side that are not manipulated objects.
PART_CLASSES: Final = frozenset({"Arm", "Body"})
NULL_CLASS: Final = "null"
SLICE_CLASS: Final = "Slice"
HAND_ID: Final = "hand"

Floats = npt.NDArray[np.float64]
Bools = npt.NDArray[np.bool_]
Codes = npt.NDArray[np.int8]
_I8 = np.int8
_FRAME_WORD: Final = re.compile(r"\bframe (\d+)\b")


@dataclass(frozen=True)
class GraphRoles:
    """Which segments are the hand, the ground, the hand's side and fragments (and how
    each was decided)."""

    hand: tuple[str, ...]
    hand_how: str
    ground: str | None
    ground_how: str
    parts: tuple[str, ...]
    fragments: Mapping[str, str]  # fragment id -> parent id
    warnings: tuple[str, ...] = ()  # an unsure inference


@dataclass(frozen=True, eq=False)
class GraphExtraction:
    """The chain of a key-frame graph (kind ``sec+dsr``; frames are video frames counted
    from the first key frame), the roles and what was decided."""

    chain: Chain
    roles: RoleAssignment
    graph_roles: GraphRoles
    first: int  # frame the hand is first seen (eq. 7)
    last: int  # frame it is last seen
    n_frames: int
    hand_track: Floats  # (n_frames, 3) hand centroid, linear between key frames, NaN unseen
    notes: tuple[str, ...]
    first_keyframe: int = 0  # the video frame number (KeyFrame ID) of chain frame 0
    warnings: tuple[str, ...] = ()  # an unsure inference of the hand


def _durations(frames: Sequence[int]) -> Floats:
    """Video frames each key frame stands for (until the next; the last gets the median
    gap)."""
    f = np.asarray(frames, dtype=np.float64)
    if f.size < 2:
        return np.ones(f.size)
    gaps = np.diff(f)
    return np.concatenate((gaps, [float(np.median(gaps))]))


def _groups_view(g: KeyframeGraph, groups: Sequence[Sequence[int]]
                 ) -> tuple[Bools, Floats, Bools]:
    """The graph with each group of segments as one: present where any member is, at the
    members' mean centroid, touching what any member touches. Returns ``present (K, M)``,
    ``positions (K, M, 3)`` (NaN where unseen) and ``touching (K, M, M)``."""
    k, m = g.n_keyframes, len(groups)
    present = np.zeros((k, m), dtype=np.bool_)
    pos = np.full((k, m, 3), np.nan)
    member = np.zeros((m, g.n_segments), dtype=np.bool_)
    for a, grp in enumerate(groups):
        idx = list(grp)
        member[a, idx] = True
        seen = g.present[:, idx]
        present[:, a] = seen.any(axis=1)
        count = seen.sum(axis=1)
        total = np.where(seen[..., None], g.positions[:, idx], 0.0).sum(axis=1)
        ok = count > 0
        pos[ok, a] = total[ok] / count[ok, None]
    # touching[k, a, b]: a member of a touches a member of b.
    t = g.touching.astype(np.int64)
    mm = member.astype(np.int64)
    touch = np.einsum("ai,kij,bj->kab", mm, t, mm) > 0
    touch[:, np.arange(m), np.arange(m)] = False
    return present, pos, touch


def _touch_changes(present: Bools, touching: Bools) -> npt.NDArray[np.int64]:
    """Per segment, how many times one of its contacts begins or ends between consecutive
    key frames where both segments of the pair are seen."""
    both = present[1:, :, None] & present[1:, None, :] & present[:-1, :, None] \
        & present[:-1, None, :]
    flips = (touching[1:] != touching[:-1]) & both
    out: npt.NDArray[np.int64] = flips.sum(axis=(0, 2)).astype(np.int64)
    return out


def _free_paths(present: Bools, pos: Floats, touching: Bools, others: Bools,
                threshold: float) -> Floats:
    """Per segment, the path it travels between consecutive key frames where it touches
    none of ``others`` (steps longer than ``threshold`` only: centroid jitter is no
    motion). An object moves when something moves it; the hand moves by itself."""
    with np.errstate(invalid="ignore"):
        step = np.linalg.norm(np.diff(pos, axis=0), axis=-1)
    free: Bools = ~np.asarray((touching & others[None, None, :]).any(axis=2), dtype=np.bool_)
    ok = present[1:] & present[:-1] & free[1:] & free[:-1] & (step > threshold)
    out: Floats = np.where(ok, step, 0.0).sum(axis=0)
    return out


def _tracks(g: KeyframeGraph, pool: Sequence[int], join: float) -> list[list[int]]:
    """The segments of ``pool`` grouped into tracks: a null (unlabelled) segment continues
    a track whose last segment shares at most its first key frame with it and was last
    seen within ``join`` metres of where it starts (the segmentation renumbers the hand);
    other segments are tracks of their own."""
    first = np.argmax(g.present, axis=0)
    last = g.n_keyframes - 1 - np.argmax(g.present[::-1], axis=0)
    tracks: list[list[int]] = []
    for s in sorted(pool, key=lambda k: (int(first[k]), k)):
        best: tuple[float, int] | None = None
        if g.classes[s] == NULL_CLASS:
            f = int(first[s])
            for t, members in enumerate(tracks):
                end = members[-1]
                if g.classes[end] != NULL_CLASS or int(last[end]) > f:
                    continue
                d = float(np.linalg.norm(g.positions[int(last[end]), end] - g.positions[f, s]))
                if d <= join and (best is None or d < best[0]):
                    best = (d, t)
        if best is None:
            tracks.append([s])
        else:
            tracks[best[1]].append(s)
    return tracks


def _segments(g: KeyframeGraph, members: Sequence[int]) -> str:
    ids = ", ".join(g.ids[k] for k in members)
    kinds = sorted({g.classes[k] for k in members})
    return (f"segment {ids} ({kinds[0]})" if len(members) == 1 else
            f"segments {ids} ({'/'.join(kinds)}, one track renumbered)")


#: A runner-up scoring at least this share of the hand's score makes the inference unsure.
UNSURE_SHARE: Final = 0.8


def _infer_hand(g: KeyframeGraph, candidates: Sequence[int], params: Params
                ) -> tuple[list[int], str, list[str]]:
    """The hand among ``candidates`` (renumbered tracks joined, :func:`_tracks`): the
    largest (free path / the candidates' longest) + (contact changes / the candidates'
    most); how it was decided, and warnings when it is unsure."""
    tracks = _tracks(g, candidates, params.hand_join_distance)
    part = [k for k in range(g.n_segments) if k not in set(candidates)]
    groups = tracks + [[k] for k in part]
    present, pos, touch = _groups_view(g, groups)
    others = np.zeros(len(groups), dtype=np.bool_)
    others[:len(tracks)] = True
    changes = _touch_changes(present, touch)[:len(tracks)].astype(np.float64)
    free = _free_paths(present, pos, touch, others, params.movement_threshold)[:len(tracks)]
    score = changes / max(1.0, float(changes.max())) + free / max(1e-9, float(free.max()))
    order = np.argsort(-score, kind="stable")
    h = int(order[0])
    how = (f"inferred (no segment of class Hand): {_segments(g, tracks[h])}, which moves "
           f"most touching no object and whose touching changes most ({int(changes[h])} "
           f"contact changes, {free[h]:.2f} m moved untouched)")
    warnings: list[str] = []
    if len(tracks) > 1:
        r = int(order[1])
        share = float(score[r] / score[h]) if score[h] > 0 else 1.0
        how += (f"; next {_segments(g, tracks[r])}, score {score[r]:.2f} against "
                f"{score[h]:.2f}")
        if share >= UNSURE_SHARE:
            warnings.append(
                f"hand: unsure: {_segments(g, tracks[h])} scores {score[h]:.2f}, "
                f"{_segments(g, tracks[r])} {score[r]:.2f}; name the hand's segments "
                "(--hand ID,ID)")
    if changes[h] == 0:
        warnings.append(f"hand: the inferred hand, {_segments(g, tracks[h])}, never begins "
                        "or ends a contact: no hand seems to be visible in this "
                        "demonstration")
    return tracks[h], how, warnings


def _given_segments(g: KeyframeGraph, ids: Sequence[str], what: str) -> list[int]:
    out = []
    for oid in ids:
        if oid in g.ids:
            out.append(g.index(oid))
        elif oid in g.unseen:
            raise RecordingError(g.source, what, f"segment {oid} ({g.unseen[oid]}) is never "
                                 "visible in this demonstration")
        else:
            raise RecordingError(g.source, what, f"no segment {oid!r} in this demonstration "
                                 f"(its segments: {', '.join(g.ids)})")
    return out


def roles_from_graph(g: KeyframeGraph, params: Params | None = None,
                     hand: Sequence[str] | None = None, ground: str | None = None
                     ) -> GraphRoles:
    """Hand segments, ground, the hand's side (Arm, Body) and fragments of a graph;
    ``hand`` (segment ids, merged into one track) and ``ground`` (a segment id) override
    the inference."""
    p = params if params is not None else default_params()
    cls = g.classes
    warnings: list[str] = []
    if hand:
        hands = _given_segments(g, hand, "hand")
        ids = ", ".join(g.ids[k] for k in hands)
        hand_how = (f"given: segments {ids} merged into one track" if len(hands) > 1
                    else f"given: segment {ids} ({cls[hands[0]]})")
    else:
        hands = [k for k, c in enumerate(cls) if c == HAND_CLASS]
        unseen = [o for o, c in g.unseen.items() if c == HAND_CLASS]
        if hands:
            ids = ", ".join(g.ids[k] for k in hands)
            hand_how = (f"segments of class Hand merged into one track: {ids}"
                        if len(hands) > 1 else f"the segment of class Hand: {ids}")
        elif unseen:
            raise RecordingError(
                g.source, "hand", f"never seen: the segments of class Hand "
                f"({', '.join(unseen)}) have no Node in any key frame; name another "
                "segment as the hand (--hand ID)")
        else:
            pool = [k for k, c in enumerate(cls) if c not in PART_CLASSES]
            if not pool:
                raise RecordingError(g.source, "", "no segment that could be the hand")
            hands, hand_how, warnings = _infer_hand(g, pool, p)
    hand_set = set(hands)
    parts = tuple(o for k, (o, c) in enumerate(zip(g.ids, cls, strict=True))
                  if c in PART_CLASSES and k not in hand_set)
    objects = [k for k, c in enumerate(cls)
               if k not in hand_set and (c not in PART_CLASSES)]
    if ground is not None:
        gk = _given_segments(g, [ground], "ground")[0]
        if gk in hand_set:
            raise RecordingError(g.source, "ground", f"segment {ground} is the hand")
        if gk not in objects:
            objects.append(gk)
            parts = tuple(o for o in parts if o != ground)
        gi: int | None = gk
        ground_how = f"given: segment {ground} ({cls[gk]})"
    else:
        gi, ground_how = _infer_ground(g, objects)
    fragments = _fragments(g, hand_set, gi, objects)
    return GraphRoles(tuple(g.ids[k] for k in hands), hand_how,
                      None if gi is None else g.ids[gi], ground_how, parts, fragments,
                      tuple(warnings))


def _infer_ground(g: KeyframeGraph, objects: Sequence[int]) -> tuple[int | None, str]:
    """Among the ``null`` segments that objects touch, the one the most objects touch
    longest: the most touching object-frames (other objects, not the hand), ties by more
    distinct objects, then longer presence. A null segment that no object touches
    supports nothing: with none left, all objects are the candidates."""
    if not objects:
        return None, "no segment that could be the ground"
    w = _durations(g.frames)
    others = np.zeros(g.n_segments, dtype=np.bool_)
    others[list(objects)] = True
    touch = g.touching & others[None, None, :]
    frames_touched = np.einsum("k,kij->i", w, touch.astype(np.float64))
    distinct = touch.any(axis=0).sum(axis=1)
    seen = (g.present * w[:, None]).sum(axis=0)
    nulls = [k for k in objects if g.classes[k] == NULL_CLASS]
    pool = [k for k in nulls if distinct[k] > 0]
    where = "among the null segments"
    if not pool:
        pool = list(objects)
        where = ("among all objects (no null segment touches an object)" if nulls
                 else "among all objects (there is no null segment)")
    best = max(pool, key=lambda k: (frames_touched[k], distinct[k], seen[k], -k))
    return best, (f"inferred {where}: segment {g.ids[best]}, touched by "
                  f"{int(distinct[best])} object(s) for {int(frames_touched[best])} "
                  "object-frames (the most objects, longest)")


def _fragments(
    g: KeyframeGraph, hands: set[int], ground: int | None, objects: Sequence[int]
) -> dict[str, str]:
    """Fragment -> parent: a Slice, or a later segment of an object's class, appearing in
    contact with the object (directly, or through one object touching both). The hand's
    tool (an object the hand touches) is not taken as the parent of a Slice."""
    out: dict[str, str] = {}
    first = np.argmax(g.present, axis=0)
    solid = [k for k in objects if k != ground and g.classes[k] != NULL_CLASS]
    hand_touch = np.zeros_like(g.present)
    if hands:
        hand_touch = np.asarray(g.touching[:, sorted(hands)].any(axis=1), dtype=np.bool_)
    for s in sorted(solid, key=lambda k: (int(first[k]), k)):
        f = int(first[s])
        if f == 0:
            continue
        t = g.touching[f]
        if g.classes[s] == SLICE_CLASS:
            cands = [p for p in solid if g.classes[p] != SLICE_CLASS and first[p] < f
                     and g.present[f, p]]
            # A slice is cut from the object, not from the knife the hand holds.
            cands = [p for p in cands if not hand_touch[f, p]] or cands
        else:
            cands = [p for p in solid if g.classes[p] == g.classes[s] and first[p] < f
                     and g.present[f, p] and g.ids[p] not in out]
        near = [p for p in cands if t[s, p] or bool(np.any(t[s] & t[p]))]
        if near:
            direct = [p for p in near if t[s, p]]
            parent = (direct or near)[0]
            out[g.ids[s]] = g.ids[parent]
    return out


def _codes(g: KeyframeGraph, roles: GraphRoles, params: Params
           ) -> tuple[list[ObjectInfo], Codes, Codes, Codes, Bools, Floats]:
    """Objects (hand first) and per-key-frame touch, placeholder static and dynamic codes
    of every pair ``i < j``, visibility and centroids."""
    idx = {o: k for k, o in enumerate(g.ids)}
    hand = [idx[o] for o in roles.hand]
    others = [k for k in range(g.n_segments)
              if g.ids[k] not in roles.hand and g.ids[k] not in roles.parts]
    n_k = g.n_keyframes
    n = 1 + len(others)
    pos = np.full((n_k, n, 3), np.nan)
    vis = np.zeros((n_k, n), dtype=np.bool_)
    hv, hpos, _ = _groups_view(g, [hand])  # the mean centroid where any is seen
    vis[:, 0] = hv[:, 0]
    pos[:, 0] = hpos[:, 0]
    pos[:, 1:] = g.positions[:, others]
    vis[:, 1:] = g.present[:, others]
    touch = np.zeros((n_k, n, n), dtype=np.bool_)
    touch[:, 1:, 1:] = g.touching[:, others][:, :, others]
    ht = g.touching[:, hand][:, :, others].any(axis=1)
    touch[:, 0, 1:] = ht
    touch[:, 1:, 0] = ht
    objects = [ObjectInfo(HAND_ID, "hand")]
    for k in others:
        oid = g.ids[k]
        objects.append(ObjectInfo(oid, "ground" if oid == roles.ground else None,
                                  roles.fragments.get(oid)))
    ii, jj = np.triu_indices(n, 1)
    t = touch[:, ii, jj]
    ref = pos.copy()
    ref[1:] = np.where(vis[:-1, :, None], pos[:-1], pos[1:])
    dyn = dynamic_from_centres(pos[:, ii], pos[:, jj], ref[:, ii], ref[:, jj], t, params)
    static = np.where(t, _I8(Symbol.ArT), _I8(Symbol.O)).astype(_I8)
    index = {o.id: k for k, o in enumerate(objects)}
    parents = np.array([index[o.parent] if o.parent else -1 for o in objects], dtype=np.intp)
    destroyed = destroyed_from_visibility(vis, parents)
    absent = ~(vis[:, ii] & vis[:, jj])
    gone = destroyed[:, ii] | destroyed[:, jj]
    tc = np.where(t, _I8(Symbol.T), _I8(Symbol.N)).astype(_I8)
    return (objects, mask_from_presence(tc, absent, gone), mask_from_presence(static, absent, gone),
            mask_from_presence(dyn, absent, gone), vis, pos)


def extraction_from_graph(g: KeyframeGraph, params: Params | None = None,
                          hand: Sequence[str] | None = None,
                          ground: str | None = None) -> GraphExtraction:
    """The ``sec+dsr`` chain of a key-frame graph (module docstring for the rules);
    ``hand`` (segment ids, one track) and ``ground`` (a segment id) override the
    inference. The temporal filter and the event window do not apply (key frames are
    already events), and distances are between centroids. Every frame it reports (column
    starts, role starts) is a video frame counted from the first key frame."""
    # No boxes: the GC/MA/S test measures centre distances.
    p = (params if params is not None else default_params()).with_(
        min_hold_frames=1, event_window=0.0, dynamic_settling=0.0, dynamic_distance="centre")
    gr = roles_from_graph(g, p, hand, ground)
    if gr.ground is None:
        raise RecordingError(g.source, "", f"no ground: {gr.ground_how}")
    objects, t, s, d, vis, pos = _codes(g, gr, p)
    chain, assignment = esec_from_relations(
        t, s, d, vis, objects, params=p, name=g.label or "", source=g.source,
    )
    base = g.frames[0]
    video = [f - base for f in g.frames]
    how = {**assignment.how, "hand": gr.hand_how, "ground": gr.ground_how}
    for r in ("1", "2", "3"):  # key-frame indices in the roles' reasons -> video frames
        if r in how:
            how[r] = _FRAME_WORD.sub(lambda m: f"frame {video[int(m.group(1))]}", how[r])
    starts = {r: video[k] for r, k in assignment.starts.items()}
    assignment = replace(assignment, how=how, starts=starts)
    chain = Chain(chain.matrix, tuple(video[k] for k in chain.frames),
                  tuple(video[k] for k in chain.accepted_frames), chain.roles, chain.name,
                  static_rows=False)
    n_frames = g.frames[-1] - base + 1
    seen = np.flatnonzero(vis[:, 0])
    if seen.size == 0:
        raise RecordingError(g.source, "", "the hand is never seen")
    first = video[int(seen[0])]
    last = video[int(seen[-1])]
    kf = np.asarray(video, dtype=np.float64)
    track = np.full((n_frames, 3), np.nan)
    ok = vis[:, 0]
    frames = np.arange(n_frames, dtype=np.float64)
    inside = (frames >= kf[ok][0]) & (frames <= kf[ok][-1])
    for a in range(3):
        track[inside, a] = np.interp(frames[inside], kf[ok], pos[ok, 0, a])
    notes = list(g.notes)
    apart = _hands_apart(g, gr.hand, 2 * p.hand_join_distance)
    if apart:
        notes.append(apart)
    if gr.parts:
        notes.append(f"the hand's side (Arm, Body) left out: {', '.join(gr.parts)}")
    for frag, parent in gr.fragments.items():
        notes.append(f"segment {frag} is a fragment of {parent} (destroyed from then on)")
    return GraphExtraction(chain, assignment, gr, first, max(first, last), n_frames, track,
                           tuple(notes), base, gr.warnings)


def _hands_apart(g: KeyframeGraph, hand: Sequence[str], far: float) -> str | None:
    """A note when two of the hand's segments are seen in one key frame more than ``far``
    apart: two hands, perhaps, merged into one track (the spec explains several Hand ids
    by renumbering only)."""
    idx = [g.index(o) for o in hand]
    for k in range(g.n_keyframes):
        seen = [i for i in idx if g.present[k, i]]
        for a, i in enumerate(seen):
            for j in seen[a + 1:]:
                d = float(np.linalg.norm(g.positions[k, i] - g.positions[k, j]))
                if d > far:
                    return (f"hand segments {g.ids[i]} and {g.ids[j]} are seen {d:.2f} m apart "
                            f"in KeyFrame {g.frames[k]}: two hands? They are merged into "
                            "one track (--hand names the segments of one)")
    return None


def sample_from_graph(g: KeyframeGraph, params: Params | None = None,
                      hand: Sequence[str] | None = None) -> Sample:
    """A labelled :class:`~esec.learn.samples.Sample` of a graph (``fps`` 30: ``ID`` is a
    video frame number of a 30 fps recording); its ``meta`` holds the reader's ``notes``
    and the ``warnings`` of an unsure hand."""
    if g.label is None:
        raise RecordingError(g.source, "", "no label: the folder is not inside an "
                             "<ACTION>_SECs folder")
    ext = extraction_from_graph(g, params, hand)
    return Sample(g.source, g.label, ext.chain, ext.first, ext.last, ext.n_frames, GRAPH_FPS,
                  ext.hand_track, {"notes": ext.notes, "warnings": ext.warnings,
                                   "hand": ext.graph_roles.hand,
                                   "first_keyframe": ext.first_keyframe})


def samples_from_graph_dataset(root: str | Path, params: Params | None = None,
                               hand: Sequence[str] | None = None) -> list[Sample]:
    """Samples of every demonstration below ``root`` (sorted by folder), with progress on
    a terminal; ``hand`` names the hand's segments in every one."""
    folders = demonstration_folders(root)
    bar = Progress(len(folders), f"reading {root}")
    out: list[Sample] = []
    try:
        for f in folders:
            out.append(sample_from_graph(read_keyframe_graph(f), params, hand))
            bar.advance()
    finally:
        bar.close()
    return out


# --------------------------------------------------------------------------- chain files

#: How ``esec convert --from maniac-graph`` names a demonstration's chain file.
CHAIN_SUFFIX: Final = ".chain.json"
#: Frame rate of a key-frame graph's video (the spec: "about 30 fps").
GRAPH_FPS: Final = 30.0


def chain_document(ext: GraphExtraction) -> dict[str, Any]:
    """The ``esec.chain/1`` document of a key-frame chain as ``esec convert`` writes it:
    the chain, how its roles were decided, the reader's notes and what a sample needs
    (``first``/``last`` frame of the hand, ``n_frames``; the ``first_keyframe`` ID and
    the ``hand_segments``), so that the file trains and tests like the demonstration."""
    doc = ext.chain.to_dict()
    doc["how"] = {k: ext.roles.how.get(k) for k in ("hand", "ground", "1", "2", "3")}
    doc["notes"] = list(ext.notes)
    doc.update(first=ext.first, last=ext.last, n_frames=ext.n_frames,
               first_keyframe=ext.first_keyframe, hand_segments=list(ext.graph_roles.hand))
    return doc


def is_chain_folder(folder: str | Path) -> bool:
    """Whether ``folder`` is a data set of chain files (``*.chain.json`` in it or in its
    class sub-folders, as ``esec convert --from maniac-graph`` writes) and of nothing
    else a data set reads."""
    root = Path(folder)
    if not root.is_dir():
        return False
    files = [p for pat in ("*.json", "*.json.gz", "*/*.json", "*/*.json.gz")
             for p in root.glob(pat) if p.is_file()]
    return bool(files) and all(p.name.endswith(CHAIN_SUFFIX) for p in files)


def sample_from_chain_file(path: str | Path, label: str | None = None) -> Sample:
    """A sample of a chain file written by ``esec convert --from maniac-graph``; ``label``
    defaults to the chain's name."""
    p = Path(path)
    raw = read_bytes(p, gzip=False)  # within the limit max_bytes
    chain = chain_from_json(raw, str(p))
    doc = json.loads(raw)
    n = len(chain.frames)
    last_frame = chain.frames[-1] if n else 0
    first = _whole(doc.get("first"), 0)
    last = max(first, _whole(doc.get("last"), last_frame))
    n_frames = max(last + 1, _whole(doc.get("n_frames"), last + 1))
    name = label if label is not None else (chain.name or "unlabelled")
    return Sample(str(p), name, chain, first, last, n_frames, GRAPH_FPS, None,
                  {"hand": tuple(str(h) for h in doc.get("hand_segments") or ())})


def _whole(value: object, default: int) -> int:
    return value if isinstance(value, int) and not isinstance(value, bool) and value >= 0 \
        else default


def samples_from_chain_folder(root: str | Path) -> list[Sample]:
    """Samples of the chain files of a folder (sorted), labelled by their class sub-folder
    (``OUT/<label>/<demo>.chain.json``), else by the chain's name."""
    r = Path(root)
    files = sorted({p for pat in ("*" + CHAIN_SUFFIX, "*/*" + CHAIN_SUFFIX)
                    for p in r.glob(pat) if p.is_file()})
    if not files:
        raise DatasetError(f"{r}: no chain files (*{CHAIN_SUFFIX}) in it or its sub-folders")
    return [sample_from_chain_file(p, p.parent.name if p.parent != r else None)
            for p in files]
