"""Tracker models: what a VR engine, a motion-capture system and an RGB-D camera make of
a scene. Each is a named profile; its parameters are here and nowhere else, each with the
statistic it follows.

- ``vr``: exact boxes (a game engine knows its objects).
- ``mocap``: rigid markers: the whole box shifts by millimetre jitter; the system now and
  then repeats the previous sample (duplicated frames at a dropped packet).
- ``rgbd``: boxes fitted to camera segments: faces jitter with a spread that grows with
  the square of the depth, a depth bias that grows with the distance, boxes inflated by the
  segmentation, dropouts in runs, identity switches between two objects, and the hand's
  box merging with the object it holds.

The ``rgbd`` figures are measured on real ZED takes of the KIT bimanual layout with
``benchmarks/measure_tracker.py ZED_ROOT`` (see ``RGBD_MEASURED``); the figures that a box
tracker without ground truth cannot show (the depth bias) are taken from the camera's
published accuracy and say so.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Final

import numpy as np
import numpy.typing as npt

from esec.errors import ParameterError

__all__ = [
    "RGBD_MEASURED",
    "TRACKERS",
    "TrackerModel",
    "TrackerName",
    "apply_tracker",
    "tracker_named",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.intp]


class TrackerName(StrEnum):
    """The names of ``esec simulate --tracker``."""

    VR = "vr"
    MOCAP = "mocap"
    RGBD = "rgbd"


@dataclass(frozen=True)
class TrackerModel:
    """Parameters of a tracker model (lengths in metres, depths from the camera).

    ``rigid_jitter``: standard deviation of a whole-box shift per frame (markers);
    ``face_jitter``: standard deviation of each box face at 1 m depth, growing with the
    square of the depth; ``depth_bias``: systematic error along the viewing ray at 1 m,
    growing with the square of the depth; ``inflate``: range of the margin a segmentation
    adds on every side of a box (drawn per object); ``drop``: probability that a dropout
    run starts in a frame, ``drop_run``: mean run length in frames; ``duplicate``:
    probability that a frame repeats the previous sample; ``switch``: rate per object
    and frame at which two objects' identities swap for 1-5 frames; ``merge``: probability per
    frame of a grip that the hand's box takes in the held object's box; ``grip_gap``:
    probability per grip that the hand's box stays apart from the held object's (the hand
    segment and the object segment are fitted separately), by a gap drawn from
    ``grip_gap_range``.
    """

    name: str
    rigid_jitter: float = 0.0
    face_jitter: float = 0.0
    depth_bias: float = 0.0
    inflate: tuple[float, float] = (0.0, 0.0)
    drop: float = 0.0
    drop_run: float = 1.0
    duplicate: float = 0.0
    switch: float = 0.0
    merge: float = 0.0
    grip_gap: float = 0.0
    grip_gap_range: tuple[float, float] = (0.0, 0.0)

    @property
    def is_exact(self) -> bool:
        return self == TrackerModel(self.name)


#: Statistics measured on the ZED takes (``benchmarks/measure_tracker.py``; subjects 2
#: and 3, task 1 "cooking", all takes). Per-face jitter is the median absolute
#: frame-to-frame change of a face of a resting object divided by sqrt(2) and 0.6745 (the
#: normal-equivalent spread of one face), the median over objects, scaled to 1 m depth.
RGBD_MEASURED: Final[dict[str, float]] = {
    "takes": 20,
    "frames": 11821,
    "face_jitter_mm_at_1m": 1.75,  # mean over faces; the far face (z1) 4.8 mm, others 0.5-1.7
    "median_depth_m": 1.02,
    "size_spread_x": 0.113,  # sd / median of the box edge of a resting object
    "size_spread_y": 0.070,
    "size_spread_z": 0.229,
    "dropout_share": 0.00016,  # of object-frames
    "dropout_run_frames": 1.4,
    "jump_share": 0.00462,  # object-frames whose box moves > 15 cm in one frame
    "jump_back_frames": 3.0,  # median frames until the box is back
    "acting_overlap_share": 0.386,  # hand acting on an object: boxes overlap
    "acting_inside_share": 0.036,  # median share of the object's box inside the hand's
    "acting_gap_median_mm": 45.6,  # boxes apart while acting: the gap
    "acting_gap_p90_mm": 88.0,
    "idle_overlap_share": 0.045,  # idle hand's box overlaps an object's
}

TRACKERS: Final[dict[TrackerName, TrackerModel]] = {
    TrackerName.VR: TrackerModel("vr"),
    # OptiTrack-class systems: sub-millimetre to millimetre marker noise; samples repeated
    # at dropped packets (the real KIT motion-capture takes list frames twice in about 6 %
    # of frames).
    TrackerName.MOCAP: TrackerModel("mocap", rigid_jitter=0.001, duplicate=0.06),
    TrackerName.RGBD: TrackerModel(
        "rgbd",
        # The measured 1.75 mm at 1 m, rounded up: the far face jitters 2.7 times as much.
        face_jitter=0.002,
        # Not observable without ground-truth positions: the ZED's published depth
        # accuracy (under 1 % at 1 m), growing with the square of the depth.
        depth_bias=0.01,
        # Segments bleed by a few millimetres to 2 cm per side: the measured size spread
        # (7-23 % of 5-20 cm edges) drawn as a per-object margin.
        inflate=(0.002, 0.02),
        drop=0.000155 / 1.4,
        drop_run=1.4,
        # 0.46 % of object-frames jump; a jump out and back is one switch (3 frames).
        switch=0.00462 / 2,
        merge=0.036,
        grip_gap=1.0 - 0.386,
        grip_gap_range=(0.01, 0.088),
    ),
}


def tracker_named(name: str | TrackerName | TrackerModel) -> TrackerModel:
    """The model of a tracker name (``vr``, ``mocap``, ``rgbd``) or a model itself."""
    if isinstance(name, TrackerModel):
        return name
    try:
        return TRACKERS[TrackerName(name)]
    except ValueError:
        raise ParameterError(
            f"unknown tracker {name!r}; expected one of {', '.join(t.value for t in TrackerName)}"
        ) from None


def apply_tracker(
    boxes: FloatArray,
    visible: BoolArray,
    held: BoolArray,
    model: TrackerModel,
    rng: np.random.Generator,
    camera: FloatArray,
    hand: int,
    ground: int,
) -> tuple[FloatArray, BoolArray, IntArray]:
    """What ``model`` reports for exact boxes ``(F, N, 6)`` (NaN where not visible);
    ``held (F, N)`` says which object the hand holds. Returns boxes, visibility and, per
    reported frame and object, the frame and object ``(F, N, 2)`` whose measurement it is
    (a repeated sample is the frame before's, a switched identity the other object's: a
    point cloud goes with it); the Ground (a support plane) is never dropped, switched or
    jittered."""
    out = boxes.copy()
    vis = visible.copy()
    n_frames, n = vis.shape
    source: IntArray = np.stack(
        np.meshgrid(np.arange(n_frames), np.arange(n), indexing="ij"), axis=-1
    ).astype(np.intp)
    movable = np.ones(n, dtype=bool)
    movable[ground] = False
    if model.inflate[1] > 0:
        margin = rng.uniform(model.inflate[0], model.inflate[1], size=n) * movable
        out[..., :3] -= margin[None, :, None]
        out[..., 3:] += margin[None, :, None]
    if model.grip_gap > 0:
        # The hand's box held back from the object it acts on, per grip, along the line
        # between their centres.
        for i in range(n):
            if i == hand:
                continue
            on = held[:, i] & vis[:, i] & vis[:, hand]
            if not on.any():
                continue
            starts = np.flatnonzero(on & ~np.concatenate(([False], on[:-1])))
            ends = np.flatnonzero(on & ~np.concatenate((on[1:], [False]))) + 1
            for f0, f1 in zip(starts, ends, strict=True):
                if rng.random() >= model.grip_gap:
                    continue
                g = rng.uniform(*model.grip_gap_range)
                hb, ob = out[f0:f1, hand], out[f0:f1, i]
                d = 0.5 * (hb[:, :3] + hb[:, 3:]) - 0.5 * (ob[:, :3] + ob[:, 3:])
                axis = np.argmax(np.abs(d), axis=1)
                rows = np.arange(f1 - f0)
                sign = np.sign(d[rows, axis])
                # Shift so that the boxes' gap along that axis becomes ``g``.
                sep = np.where(
                    sign > 0,
                    hb[rows, axis] - ob[rows, 3 + axis],
                    ob[rows, axis] - hb[rows, 3 + axis],
                )
                step = np.zeros((f1 - f0, 3))
                step[rows, axis] = sign * (g - sep)
                out[f0:f1, hand, :3] += step
                out[f0:f1, hand, 3:] += step
    if model.merge > 0:
        # The hand's segment swallows the held object's (one colour blob, one box).
        for i in range(n):
            if i == hand:
                continue
            sel = held[:, i] & vis[:, i] & vis[:, hand] & (rng.random(n_frames) < model.merge)
            out[sel, hand, :3] = np.minimum(out[sel, hand, :3], out[sel, i, :3])
            out[sel, hand, 3:] = np.maximum(out[sel, hand, 3:], out[sel, i, 3:])
    centre = 0.5 * (out[..., :3] + out[..., 3:])
    if model.depth_bias > 0 or model.face_jitter > 0:
        ray = centre - camera
        depth = np.linalg.norm(ray, axis=-1, keepdims=True)
        unit = ray / np.maximum(depth, 1e-9)
        scale = (depth * depth) * movable[None, :, None]
        if model.depth_bias > 0:
            shift = unit * (model.depth_bias * scale)
            out[..., :3] += shift
            out[..., 3:] += shift
        if model.face_jitter > 0:
            face = rng.normal(0.0, model.face_jitter, size=out.shape) * scale
            lo = out[..., :3] + face[..., :3]
            hi = out[..., 3:] + face[..., 3:]
            mid = 0.5 * (lo + hi)
            out = np.concatenate((np.minimum(lo, mid), np.maximum(hi, mid)), axis=-1)
    if model.rigid_jitter > 0:
        shift = rng.normal(0.0, model.rigid_jitter, size=(n_frames, n, 3)) * movable[None, :, None]
        out[..., :3] += shift
        out[..., 3:] += shift
    if model.duplicate > 0:
        rep: BoolArray = np.asarray(rng.random(n_frames) < model.duplicate)
        rep[0] = False
        for f in np.flatnonzero(rep):
            out[f] = out[f - 1]
            vis[f] = vis[f - 1]
            source[f] = source[f - 1]
    cand = [i for i in range(n) if i not in (hand, ground)]
    if model.switch > 0 and len(cand) >= 2:
        # Each switch swaps two objects' boxes for 1-5 frames.
        for _ in range(int(rng.poisson(model.switch * n_frames * len(cand)))):
            a, b = rng.choice(cand, size=2, replace=False)
            s0 = int(rng.integers(0, n_frames))
            s1 = min(n_frames, s0 + int(rng.integers(1, 6)))
            out[s0:s1, [a, b]] = out[s0:s1, [b, a]]
            vis[s0:s1, [a, b]] = vis[s0:s1, [b, a]]
            source[s0:s1, [a, b]] = source[s0:s1, [b, a]]
    if model.drop > 0:
        drop_at = rng.random(size=(n_frames, n)) < model.drop
        drop_at[:, ground] = False
        runs = rng.geometric(1.0 / max(model.drop_run, 1.0), size=(n_frames, n))
        miss = np.zeros(vis.shape, dtype=bool)
        for f, i in zip(*np.nonzero(drop_at), strict=True):
            miss[f : f + runs[f, i], i] = True
        vis &= ~miss
    out[~vis] = np.nan
    return out, vis, source
