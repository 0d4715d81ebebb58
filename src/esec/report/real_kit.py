"""Episodes, contact timing and stir/pour recognition on real takes in the KIT bimanual
layout, against their ground truth; writes ``docs/experiments/real-kit.md``.

Usage: ``python -m esec.report.real_kit TAKES_ROOT GROUND_TRUTH_ROOT [--out FILE]
[--profile NAME]`` (for the ZED takes: ``.../zed_derived_data .../zed_data_ground_truth``).

* **Episodes**: every ground-truth manipulation of a hand (``truth_episodes``: a run of
  non-idle segments) against the detected episode of that hand overlapping it most; the
  intersection over union of their frame spans (detected: first touch to release).
* **Contact onset / release**: for every ground-truth ``approach`` followed by ``lift``, the
  first frame of the hand's touch of that object nearest to it (seconds from the boundary;
  the episodes' contact, dated by its evidence); for every ``place`` followed by
  ``retreat``, the last frame of that touch. Every onset further than 0.3 s from its
  boundary is listed with how far the hand's and the object's centres moved between the
  two (an onset early while both rest is one no box signal can move).
* **Recognition**: stir and pour episodes classified leave-one-take-out (each take by a
  model trained on the ground-truth episodes of all other takes).
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from esec.episodes import (
    EpisodeResult,
    contact_from_recording,
    episodes_from_take,
    results_from_takes,
)
from esec.errors import EsecError
from esec.fileio import atomic_write_text
from esec.geometry import box_gap, canonical_boxes
from esec.params import DEFAULT_PROFILE, PROFILES, Params
from esec.readers.kit import (
    TruthSegment,
    kit_ground_truth_file,
    kit_take_folders,
    read_kit_ground_truth,
    read_kit_take,
    truth_episodes,
)
from esec.readers.take import Take, repairs_over_takes
from esec.recording import Recording
from esec.relations import centres_from_boxes

__all__ = ["main", "real_kit_report"]


def _object_of(take: Take, name: str | None) -> str | None:
    if name is None:
        return None
    ids = take.recording.ids
    if name in ids:
        return name
    cls = take.classes
    base = name.rsplit("_", 1)[0]
    for oid in ids:
        c = cls.get(oid)
        if c is not None and c.replace(" ", "") == base.replace(" ", ""):
            return oid
    return None


def _iou(a: tuple[int, int], b: tuple[int, int]) -> float:
    inter = min(a[1], b[1]) - max(a[0], b[0])
    union = max(a[1], b[1]) - min(a[0], b[0])
    return max(0.0, inter) / union if union > 0 else 0.0


def real_kit_report(root: str | Path, gt_root: str | Path, params: Params, profile: str,
                    rule: str = "calibrated") -> str:
    """The report's markdown; the episodes are predicted by ``rule`` (the calibrated rule
    needs 2+ ground-truth episodes per class in the other takes)."""
    folders = kit_take_folders(root)
    takes: list[tuple[Take, dict[str, tuple[TruthSegment, ...]]]] = []
    for folder in folders:
        take = read_kit_take(folder, params=params)
        takes.append((take, read_kit_ground_truth(kit_ground_truth_file(gt_root, folder))))
    notes = repairs_over_takes([t for t, _ in takes])
    ious: dict[str, list[float]] = {}
    onsets: list[float] = []
    releases: list[float] = []
    misses: list[tuple[str, str, str, float, float, float]] = []
    rises: list[float] = []
    parts: list[float] = []
    for take, truth in takes:
        rec = take.recording
        fps = rec.fps
        numbers = np.asarray(take.frame_numbers)
        eps = episodes_from_take(take, params, dict(take.hands))
        for side, segs in truth.items():
            if side not in take.hands:
                continue
            hid = take.hands[side]
            mine = [(int(numbers[e.touch]), int(numbers[e.release]) + 1)
                    for e in eps if e.hand == hid]
            for s, e, label in truth_episodes(segs):
                best = max((_iou((s, e), m) for m in mine), default=0.0)
                ious.setdefault(label, []).append(best)
            others = [h for h in take.hands.values() if h != hid]
            contact = contact_from_recording(rec, hid, others, params)
            for a, b in itertools.pairwise(segs):
                oid = _object_of(take, a.object_name)
                if oid is None:
                    continue
                col = contact[:, rec.index(oid)]
                on = np.flatnonzero(col[1:] & ~col[:-1]) + 1
                off = np.flatnonzero(col[:-1] & ~col[1:])
                if a.action == "approach" and b.action == "lift":
                    onsets.append(_nearest(numbers, on, b.start, fps))
                    rises.append(_rise(rec, oid, numbers, a.start, b.start, b.end))
                    if abs(onsets[-1]) > _OK:
                        misses.append((_take_name(take), side, oid, onsets[-1],
                                       *_moved(rec, hid, oid, numbers, b.start, onsets[-1])))
                if a.action == "place" and b.action == "retreat":
                    releases.append(_nearest(numbers, off, b.start, fps))
                    parts.append(_parted(rec, hid, oid, numbers, a.start, b.start, b.end))
    results = results_from_takes(takes, params=params, rule=rule)
    return _markdown(root, gt_root, profile, len(takes), notes, ious, onsets, releases,
                     results, misses, rises, parts, rule)


#: The onset target's tolerance (seconds).
_OK = 0.3


def _take_name(take: Take) -> str:
    """The take's data-set name, e.g. ``subject_2/take_0`` (its folder's and the subject's
    names, not this machine's path)."""
    parts = Path(str(take.source)).parts
    subject = [q for q in parts if q.startswith("subject_")]
    return "/".join([*subject[-1:], parts[-1]]) if parts else str(take.source)


#: How far above its height at the approach's start the bottom of an object's box must
#: rise to count as lifted (metres; camera boxes jitter by millimetres).
_LIFTED = 0.02


def _rise(rec: Recording, obj: str, numbers: np.ndarray, approach: int, lift: int,
          end: int) -> float:
    """Seconds from the approach→lift boundary ``lift`` to the first frame, after the
    approach's start and before the end of the lift segment ``end``, at which the bottom
    of the object's box is ``_LIFTED`` above its height at the approach's start (NaN when
    it never is): where the object itself starts to go up."""
    k = rec.index(obj)
    f0, f1 = (int(np.searchsorted(numbers, x)) for x in (approach, end))
    bottom = canonical_boxes(np.asarray(rec.boxes[f0:f1, k], dtype=np.float64), rec.up)[:, 2]
    seen = np.asarray(rec.visible[f0:f1, k], dtype=np.bool_)
    if not seen.any():
        return math.nan
    up = np.flatnonzero(seen & (bottom > bottom[np.argmax(seen)] + _LIFTED))
    return float((numbers[f0 + up[0]] - lift) / rec.fps) if up.size else math.nan


def _parted(rec: Recording, hand: str, obj: str, numbers: np.ndarray, place: int,
            retreat: int, end: int) -> float:
    """Seconds from the place→retreat boundary ``retreat`` to the frame after the last one,
    from the place's start to the retreat's end ``end``, in which the hand's and the
    object's boxes overlap (NaN when they never do): where the boxes part."""
    h, k = rec.index(hand), rec.index(obj)
    f0, f1 = (int(np.searchsorted(numbers, x)) for x in (place, end))
    box = np.asarray(rec.boxes[f0:f1], dtype=np.float64)
    seen = np.asarray(rec.visible[f0:f1], dtype=np.bool_)
    over = np.flatnonzero((box_gap(box[:, h], box[:, k]) <= 0.0) & seen[:, h] & seen[:, k])
    if not over.size or f0 + over[-1] + 1 >= len(numbers):
        return math.nan
    return float((numbers[f0 + over[-1] + 1] - retreat) / rec.fps)


def _moved(rec: Recording, hand: str, obj: str, numbers: np.ndarray, boundary: int,
           offset: float) -> tuple[float, float]:
    """Metres the hand's and the object's box centres moved at most, between the onset
    ``offset`` seconds from ``boundary`` and the boundary (from their centres at the first
    of the two; frames where one is not seen are left out)."""
    f0 = int(np.searchsorted(numbers, boundary))
    f1 = int(np.searchsorted(numbers, boundary + round(offset * rec.fps)))
    lo, hi = sorted((min(f0, rec.n_frames - 1), min(f1, rec.n_frames - 1)))
    out = []
    for oid in (hand, obj):
        k = rec.index(oid)
        box = np.asarray(rec.boxes[lo:hi + 1, k], dtype=np.float64)
        seen = np.asarray(rec.visible[lo:hi + 1, k], dtype=np.bool_)
        c = centres_from_boxes(box[seen])
        out.append(float(np.max(np.linalg.norm(c - c[0], axis=1))) if len(c) else math.nan)
    return out[0], out[1]


def _nearest(numbers: np.ndarray, frames: np.ndarray, boundary: int, fps: float) -> float:
    """Seconds from ``boundary`` (a data-set frame number) to the nearest of ``frames``
    (recording frames); inf when there is none."""
    if frames.size == 0:
        return float("inf")
    d = (numbers[frames] - boundary) / fps
    return float(d[np.argmin(np.abs(d))])


def _tail(path: str | Path) -> str:
    """The last two parts of a path (the data set's own folder names, not this machine's)."""
    return "/".join(Path(path).resolve().parts[-2:])


def _share(xs: Sequence[float], ok: float) -> str:
    if not xs:
        return "-"
    return f"{100 * np.mean([abs(x) <= ok for x in xs]):.0f}% of {len(xs)}"


def _markdown(root: str | Path, gt_root: str | Path, profile: str, n_takes: int,
              notes: dict[str, int], ious: dict[str, list[float]], onsets: list[float],
              releases: list[float], results: Sequence[EpisodeResult],
              misses: Sequence[tuple[str, str, str, float, float, float]],
              rises: Sequence[float], parts: Sequence[float], rule: str) -> str:
    lines = [
        "# Real takes in the KIT bimanual layout",
        "",
        "Generated by `python -m esec.report.real_kit "
        f"CHECKOUT/{_tail(root)} CHECKOUT/{_tail(gt_root)}` (profile `{profile}`) on "
        f"{n_takes} takes under `{Path(root).name}` with the ground truth under "
        f"`{Path(gt_root).name}` (CHECKOUT: a checkout of the public ZED takes of "
        "Elaine9010/bimacs_zed_data, not part of this repository).",
        "",
        "## What the reader repaired",
        "",
    ]
    lines += [f"- {k} ({v} take(s))" for k, v in sorted(notes.items())] or ["- nothing"]
    lines += ["", "## Episodes against the ground truth (IoU of frame spans)", "",
              "| class | episodes | IoU >= 0.5 | median IoU |", "|---|---|---|---|"]
    for label, xs in sorted(ious.items()):
        lines.append(f"| {label} | {len(xs)} | {100 * np.mean([x >= 0.5 for x in xs]):.0f}% "
                     f"| {np.median(xs):.2f} |")
    fin_on = [x for x in onsets if np.isfinite(x)]
    fin_off = [x for x in releases if np.isfinite(x)]
    lines += [
        "", "## Contact timing (seconds from the ground-truth boundary)", "",
        "| boundary | cases | found | within 0.3 s | within 0.5 s | median signed |",
        "|---|---|---|---|---|---|",
        f"| onset vs approach→lift | {len(onsets)} | {len(fin_on)} | {_share(onsets, 0.3)} "
        f"| {_share(onsets, 0.5)} | {np.median(fin_on) if fin_on else float('nan'):+.2f} |",
        f"| release vs place→retreat | {len(releases)} | {len(fin_off)} | "
        f"{_share(releases, 0.3)} | {_share(releases, 0.5)} | "
        f"{np.median(fin_off) if fin_off else float('nan'):+.2f} |",
    ]
    up = [x for x in rises if np.isfinite(x)]
    if up:
        lines += ["", f"Where the ground truth's lift begins: the bottom of the object's box "
                  f"first rises {100 * _LIFTED:.0f} cm above its height at the approach's start "
                  f"{np.median(up):+.2f} s after the approach→lift boundary (median of "
                  f"{len(up)}; {min(up):+.2f} to {max(up):+.2f} s; {sum(x > _OK for x in up)} "
                  f"more than {_OK} s after it)" + (
                      ": in every case the object rises only after the boundary, so the lift "
                      "segment begins with the grasp, before the object moves."
                      if min(up) > 0 else ".")]
    apart = [x for x in parts if np.isfinite(x)]
    if apart:
        lines += ["", "Where the boxes part: the hand's and the object's boxes stop overlapping "
                  f"{np.median(apart):+.2f} s after the place→retreat boundary "
                  f"(median of {len(apart)}; {min(apart):+.2f} to {max(apart):+.2f} s)."]
    lines += ["", f"Onsets further than {_OK} s from the boundary, with how far the box "
              "centres moved between onset and boundary:", "",
              "| take | hand | object | onset − boundary (s) | hand moved (cm) "
              "| object moved (cm) |", "|---|---|---|---|---|---|"]
    lines += [f"| {t} | {h} | {o} | {d:+.2f} | {100 * mh:.1f} | {100 * mo:.1f} |"
              for t, h, o, d, mh, mo in misses] or ["| - | - | - | - | - | - |"]
    lines += ["", "## Recognition, leave-one-take-out", "",
              "Named: the whole episode's nearest chain; predicted: the online decision "
              f"(the {rule} rule" + (", the default of every command" if rule ==
                                     "calibrated" else "") + "; chains compared by the dtw "
              "alignment), with its mean prediction power P_F (eq. 7) over the right "
              "decisions.", "",
              "| true class | detected episodes | named right | predicted right | P_F mean |",
              "|---|---|---|---|---|"]
    by: dict[str, list[tuple[bool, bool, float]]] = {}
    unmatched = 0
    for r in results:
        true = r.true_label
        if true is None:
            unmatched += 1
            continue
        by.setdefault(true, []).append((r.label == true, r.predicted_label == true,
                                        r.prediction_power))
    for c, rows in sorted(by.items()):
        named = np.mean([n for n, _, _ in rows])
        right = [pf for _, ok, pf in rows if ok]
        pf_mean = f"{np.mean(right):.1f}%" if right else "-"
        lines.append(f"| {c} | {len(rows)} | {100 * named:.0f}% | "
                     f"{100 * len(right) / len(rows):.0f}% | {pf_mean} |")
    lines += ["", f"Detected episodes the ground truth calls idle: {unmatched}.", ""]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("takes")
    ap.add_argument("ground_truth")
    ap.add_argument("--out", default="docs/experiments/real-kit.md")
    ap.add_argument("--profile", default=DEFAULT_PROFILE, choices=sorted(PROFILES))
    ap.add_argument("--rule", default="calibrated", choices=["calibrated", "thesis"],
                    help="the episodes' prediction rule (calibrated: 2+ episodes per class "
                    "in the other takes)")
    args = ap.parse_args(argv)
    try:
        text = real_kit_report(args.takes, args.ground_truth, PROFILES[args.profile],
                               args.profile, args.rule)
    except EsecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    atomic_write_text(args.out, text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
