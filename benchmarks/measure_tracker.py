"""Measure what a real RGB-D box tracker does, for the ``rgbd`` tracker model of the
simulator (``esec.sim.trackers``).

Reads takes in the KIT bimanual layout (ZED camera boxes: one JSON list of objects per
frame, ``bounding_box`` x0..z1 in metres in camera axes, z the depth; ground truth per
hand as ``[frame, [action, object, target], frame, ...]``) and prints:

- per-face jitter of resting objects: the normal-equivalent spread of a face,
  ``1.4826 MAD(frame-to-frame change) / sqrt(2)``, per axis, and its value scaled to 1 m
  depth assuming growth with the square of the depth (the stereo error model);
- box size spread of resting objects (standard deviation of each edge over a still
  stretch, relative to its median);
- dropouts: share of object-frames missing in takes where the object is tracked, and the
  mean length of a run of missing frames;
- jumps: share of object-frames whose centre moves more than 15 cm in one frame (a box
  that lands on another object: identity switches of the segmentation);
- hand-object merging: share of frames in which the ground truth says a hand acts on an
  object (lift, hold, pour, stir, place) and the hand's box overlaps the object's box, and
  the median share of the object's box inside the hand's box then; and the share of idle
  frames in which a hand's box overlaps an object's.

An object is resting in a frame when no hand's ground-truth segment names it. Usage:
``python benchmarks/measure_tracker.py ZED_ROOT`` (ZED_ROOT holds ``zed_derived_data`` and
``zed_data_ground_truth``).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: KIT bimanual action ids in which the hand acts on its object (lift, place, hold, pour,
#: stir; approach 1 and retreat 2 are not contact).
_ACTING = {3, 4, 5, 6, 10}
_HANDS = {"right hand": "right_hand", "left hand": "left_hand"}


def _frames(take: Path) -> list[list[dict[str, object]]]:
    files = sorted(
        (take / "3d_objects").glob("frame_*.json"),
        key=lambda p: int(re.sub(r"\D", "", p.stem) or 0),
    )
    return [json.loads(p.read_text()) for p in files]


def _boxes(frames: list[list[dict[str, object]]]) -> tuple[list[str], FloatArray]:
    """Object names and boxes ``(F, N, 6)`` (NaN where missing)."""
    names = sorted({str(o["instance_name"]) for fr in frames for o in fr})
    out = np.full((len(frames), len(names), 6), np.nan)
    for f, fr in enumerate(frames):
        for o in fr:
            bb = o["bounding_box"]
            assert isinstance(bb, dict)
            i = names.index(str(o["instance_name"]))
            out[f, i] = [bb["x0"], bb["y0"], bb["z0"], bb["x1"], bb["y1"], bb["z1"]]
    return names, out


def _segments(gt: dict[str, list[object]], hand: str, n: int) -> list[tuple[int, str | None]]:
    """Per frame: (action id, object name) of ``hand``."""
    seq = gt.get(hand, [])
    out: list[tuple[int, str | None]] = [(0, None)] * n
    for k in range(0, len(seq) - 1, 2):
        start, (act, _, obj) = int(seq[k]), seq[k + 1]  # type: ignore[call-overload, misc]
        end = int(seq[k + 2]) if k + 2 < len(seq) else n  # type: ignore[call-overload]
        for f in range(start, min(end, n)):
            out[f] = (int(act), None if obj is None else str(obj))
    return out


def _robust_sd(x: FloatArray) -> float:
    x = x[np.isfinite(x)]
    return float(1.4826 * np.median(np.abs(x - np.median(x)))) if x.size else float("nan")


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument(
        "root", type=Path, help="folder with zed_derived_data/ and zed_data_ground_truth/"
    )
    args = ap.parse_args()
    takes = sorted(args.root.glob("zed_derived_data/subject_*/*/take_*"))
    if not takes:
        print(f"{args.root}: no takes under zed_derived_data/subject_*/*/take_*", file=sys.stderr)
        return 2
    jit: list[FloatArray] = []
    depth: list[float] = []
    spread: list[FloatArray] = []
    missing = present = runs = 0
    jumps = moves = 0
    act_frames = act_overlap = idle_frames = idle_overlap = 0
    inside: list[float] = []
    apart: list[float] = []
    jump_runs: list[int] = []
    n_frames = 0
    for take in takes:
        frames = _frames(take)
        names, boxes = _boxes(frames)
        n = len(frames)
        n_frames += n
        rel = take.relative_to(args.root / "zed_derived_data")
        gt_path = args.root / "zed_data_ground_truth" / rel.parent / f"{rel.name}.json"
        gt = json.loads(gt_path.read_text()) if gt_path.is_file() else {}
        seg = {h: _segments(gt, h, n) for h in _HANDS.values()}
        hands = {i for i, nm in enumerate(names) if nm.rsplit("_", 1)[0] in _HANDS}
        centre = 0.5 * (boxes[..., :3] + boxes[..., 3:])
        size = boxes[..., 3:] - boxes[..., :3]
        for i, nm in enumerate(names):
            seen = np.isfinite(boxes[:, i, 0])
            present += int(seen.sum())
            missing += int((~seen).sum())
            runs += int(np.count_nonzero(np.diff(seen.astype(int)) == -1))
            step = np.linalg.norm(np.diff(centre[:, i], axis=0), axis=1)
            ok = np.isfinite(step)
            moves += int(ok.sum())
            out_at = np.flatnonzero(ok & (step > 0.15))
            jumps += int(out_at.size)
            for f in out_at:
                # Frames until the box is back within 5 cm of where it was before the jump.
                back = np.linalg.norm(centre[f + 1 :, i] - centre[f, i], axis=1) < 0.05
                if back.any():
                    jump_runs.append(int(np.argmax(back)) + 1)
            if i in hands:
                continue
            base = nm.rsplit("_", 1)[0]
            used = np.array(
                [
                    any(
                        s[f][1] is not None
                        and s[f][1].rsplit("_", 1)[0] == base.replace("bottel", "bottle")
                        for s in seg.values()
                    )
                    for f in range(n)
                ]
            )
            rest = ~used & seen
            both = rest[1:] & rest[:-1]
            d = np.diff(boxes[:, i], axis=0)[both]
            if d.shape[0] > 10:
                jit.append(d)
                depth.append(float(np.nanmedian(centre[rest, i, 2])))
                sz = size[rest, i]
                spread.append(np.nanstd(sz, axis=0) / np.nanmedian(sz, axis=0))
        for hname, key in _HANDS.items():
            hi = [i for i, nm in enumerate(names) if nm.rsplit("_", 1)[0] == hname]
            if not hi:
                continue
            h = hi[0]
            for f in range(n):
                act, obj = seg[key][f]
                hb = boxes[f, h]
                if not np.isfinite(hb[0]):
                    continue
                others = [i for i in range(len(names)) if i not in hands]
                ov = [
                    float(
                        np.prod(
                            np.clip(
                                np.minimum(hb[3:], boxes[f, i, 3:])
                                - np.maximum(hb[:3], boxes[f, i, :3]),
                                0,
                                None,
                            )
                        )
                    )
                    for i in others
                ]
                if act in _ACTING and obj is not None:
                    target = [
                        i
                        for i in others
                        if names[i].rsplit("_", 1)[0].replace("bottel", "bottle")
                        == obj.rsplit("_", 1)[0]
                    ]
                    if not target or not np.isfinite(boxes[f, target[0], 0]):
                        continue
                    t = target[0]
                    act_frames += 1
                    v = ov[others.index(t)]
                    if v > 0:
                        act_overlap += 1
                        inside.append(v / float(np.prod(size[f, t])))
                    else:
                        sep = np.maximum(
                            np.maximum(hb[:3] - boxes[f, t, 3:], boxes[f, t, :3] - hb[3:]), 0.0
                        )
                        apart.append(float(np.linalg.norm(sep)))
                elif act == 0:
                    idle_frames += 1
                    idle_overlap += int(any(v > 0 for v in ov))
    d_all = np.concatenate(jit)
    face = np.array([_robust_sd(d_all[:, k]) for k in range(6)]) / np.sqrt(2.0)
    z = float(np.median(depth))
    axes = ["x0", "y0", "z0", "x1", "y1", "z1"]
    print(f"takes {len(takes)}, frames {n_frames}, resting objects {len(jit)}")
    print(
        "face jitter (mm): "
        + ", ".join(f"{a} {1000 * s:.2f}" for a, s in zip(axes, face, strict=True))
    )
    print(
        f"median depth of resting objects {z:.2f} m; mean face jitter {1000 * face.mean():.2f} mm, "
        f"at 1 m (depth squared) {1000 * face.mean() / z**2:.2f} mm"
    )
    sp = np.nanmedian(np.array(spread), axis=0)
    print(
        "box size spread (sd / median): "
        + ", ".join(f"{a} {100 * s:.1f}%" for a, s in zip("xyz", sp, strict=True))
    )
    print(
        f"dropouts: {100 * missing / max(present + missing, 1):.3f}% of object-frames, "
        f"mean run {missing / max(runs, 1):.1f} frames"
    )
    print(
        f"jumps > 15 cm in one frame: {100 * jumps / max(moves, 1):.3f}% of object-frames, "
        f"median frames until back {float(np.median(jump_runs)) if jump_runs else float('nan'):.0f}"
    )
    print(
        f"hand acting on an object: boxes overlap in {100 * act_overlap / max(act_frames, 1):.1f}% "
        f"of {act_frames} frames, median share of the object inside the hand's box "
        f"{100 * float(np.median(inside)) if inside else float('nan'):.1f}%"
    )
    print(
        f"hand acting, boxes apart: median gap {1000 * float(np.median(apart)):.1f} mm, "
        f"90th percentile {1000 * float(np.percentile(apart, 90)):.1f} mm"
    )
    print(
        f"idle hand: its box overlaps an object's in "
        f"{100 * idle_overlap / max(idle_frames, 1):.1f}% of {idle_frames} frames"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
