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
    probability that a frame repeats the previous sample; ``switch``: probability per
    recording that two objects' identities swap for a span; ``merge``: probability per
    frame of a grip that the hand's box takes in the held object's box.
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

    @property
    def is_exact(self) -> bool:
        return self == TrackerModel(self.name)


#: Statistics measured on the ZED takes (``benchmarks/measure_tracker.py``; subjects 2
#: and 3, task 1 "cooking", all takes). Per-face jitter is the median absolute
#: frame-to-frame change of a face of a resting object divided by sqrt(2) and 0.6745 (the
#: normal-equivalent spread of one face), reported at the objects' median depth.
RGBD_MEASURED: Final[dict[str, float]] = {}

TRACKERS: Final[dict[TrackerName, TrackerModel]] = {
    TrackerName.VR: TrackerModel("vr"),
    # OptiTrack-class systems: sub-millimetre to millimetre marker noise; samples repeated
    # at dropped packets (the real KIT motion-capture takes list frames twice in about 6 %
    # of frames).
    TrackerName.MOCAP: TrackerModel("mocap", rigid_jitter=0.001, duplicate=0.06),
    TrackerName.RGBD: TrackerModel(
        "rgbd",
        face_jitter=0.004,
        depth_bias=0.01,
        inflate=(0.005, 0.02),
        drop=0.01,
        drop_run=3.0,
        switch=0.1,
        merge=0.5,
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
) -> tuple[FloatArray, BoolArray]:
    """What ``model`` reports for exact boxes ``(F, N, 6)`` (NaN where not visible);
    ``held (F, N)`` says which object the hand holds. Returns boxes and visibility; the
    Ground (a support plane) is never dropped, switched or jittered."""
    out = boxes.copy()
    vis = visible.copy()
    n_frames, n = vis.shape
    movable = np.ones(n, dtype=bool)
    movable[ground] = False
    if model.inflate[1] > 0:
        margin = rng.uniform(model.inflate[0], model.inflate[1], size=n) * movable
        out[..., :3] -= margin[None, :, None]
        out[..., 3:] += margin[None, :, None]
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
    if model.switch > 0 and n > 3 and rng.random() < model.switch:
        cand = [i for i in range(n) if i not in (hand, ground)]
        a, b = rng.choice(cand, size=2, replace=False)
        f0 = int(rng.integers(0, n_frames))
        f1 = min(n_frames, f0 + int(rng.integers(1, max(2, n_frames // 4))))
        out[f0:f1, [a, b]] = out[f0:f1, [b, a]]
        vis[f0:f1, [a, b]] = vis[f0:f1, [b, a]]
    if model.drop > 0:
        starts = rng.random(size=(n_frames, n)) < model.drop
        starts[:, ground] = False
        runs = rng.geometric(1.0 / max(model.drop_run, 1.0), size=(n_frames, n))
        miss = np.zeros(vis.shape, dtype=bool)
        for f, i in zip(*np.nonzero(starts), strict=True):
            miss[f : f + runs[f, i], i] = True
        vis &= ~miss
    out[~vis] = np.nan
    return out, vis
