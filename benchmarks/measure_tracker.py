"""Measure what a real RGB-D box tracker does, for the ``rgbd`` tracker model of the
simulator (``esec.sim.trackers``).

Reads takes in the KIT bimanual layout (ZED camera boxes: one JSON list of objects per
frame, ``bounding_box`` x0..z1 in metres in camera axes, z the depth; ground truth per
hand as ``[frame, [action, object, target], frame, ...]``) and prints:

- per-face jitter of resting objects: the normal-equivalent spread of a face,
  ``1.4826 MAD(frame-to-frame change) / sqrt(2)``, per object and face, the median over
  objects, and its value scaled to 1 m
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


def measure(root: Path) -> dict[str, float]:
    """The statistics listed in the module docstring, of the takes under ``root``."""
    takes = sorted(root.glob("zed_derived_data/subject_*/*/take_*"))
    if not takes:
        raise FileNotFoundError(f"{root}: no takes under zed_derived_data/subject_*/*/take_*")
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
        rel = take.relative_to(root / "zed_derived_data")
        gt_path = root / "zed_data_ground_truth" / rel.parent / f"{rel.name}.json"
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
    # Per resting object and face, then the median over objects.
    per_object = np.array([[_robust_sd(d[:, k]) for k in range(6)] for d in jit]) / np.sqrt(2.0)
    face = np.median(per_object, axis=0)
    z = float(np.median(depth))
    sp = np.nanmedian(np.array(spread), axis=0)
    out = {
        "takes": float(len(takes)),
        "frames": float(n_frames),
        "resting_objects": float(len(jit)),
        "median_depth_m": z,
        "face_jitter_mm": 1000 * float(face.mean()),
        "face_jitter_mm_at_1m": 1000 * float(face.mean()) / z**2,
        "dropout_share": missing / max(present + missing, 1),
        "dropout_run_frames": missing / max(runs, 1),
        "jump_share": jumps / max(moves, 1),
        "jump_back_frames": float(np.median(jump_runs)) if jump_runs else float("nan"),
        "acting_frames": float(act_frames),
        "acting_overlap_share": act_overlap / max(act_frames, 1),
        "acting_inside_share": float(np.median(inside)) if inside else float("nan"),
        "acting_gap_median_mm": 1000 * float(np.median(apart)) if apart else float("nan"),
        "acting_gap_p90_mm": 1000 * float(np.percentile(apart, 90)) if apart else float("nan"),
        "idle_overlap_share": idle_overlap / max(idle_frames, 1),
    }
    for k, a in enumerate(("x0", "y0", "z0", "x1", "y1", "z1")):
        out[f"face_jitter_mm_{a}"] = 1000 * float(face[k])
    for k, a in enumerate("xyz"):
        out[f"size_spread_{a}"] = float(sp[k])
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("root", type=Path, help="folder with zed_derived_data/, zed_data_ground_truth/")
    args = ap.parse_args()
    try:
        m = measure(args.root)
    except FileNotFoundError as exc:
        print(exc, file=sys.stderr)
        return 2
    for key, value in m.items():
        print(f"{key:24s} {value:.5g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
