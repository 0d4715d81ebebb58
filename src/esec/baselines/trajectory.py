"""Hand trajectories and their discrete features for the HMM baseline (thesis App. B).

The baseline is object-free: its only input is the hand's trajectory, the centre of the
hand's box per frame, in the canonical frame (axis 2 up), with NaN rows where the hand is
not visible. Preprocessing (thesis App. B, after [46]) has two levels:

1. Douglas–Peucker simplification removes tremor (``keypoints_from_points``);
2. the simplified polyline is resampled at a fixed arc-length spacing
   (``path_from_trajectory``), so a slow and a fast execution of the same motion give the
   same number of observations; each resampled point keeps its (interpolated) time, so the
   velocity feature survives. DTW aligns executions of different speed to common HMM
   states at training time (``esec.baselines.hmm``).

Three symbols per path step (thesis App. B, [41, 52, 53]): orientation (18 directions),
velocity (quantile bins) and location relative to the path's centroid (quantile bins of
horizontal distance and height). Every feature is computed from the trajectory up to the
current frame only, so a prefix of a recording is processed exactly like a whole one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from esec.errors import DatasetError
from esec.geometry import canonical_boxes
from esec.params import Params
from esec.recording import Recording
from esec.recording.validate import positive_fps

__all__ = [
    "N_ORIENTATIONS",
    "ORIENTATION_CODEBOOK",
    "HandPath",
    "HandTrajectory",
    "edges_from_values",
    "heading_from_points",
    "keypoints_from_points",
    "local_from_path",
    "location_from_path",
    "orientation_from_path",
    "path_from_trajectory",
    "quantised_from_values",
    "trajectory_from_boxes",
    "trajectory_from_points",
    "trajectory_from_recording",
    "velocity_from_path",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def _codebook() -> FloatArray:
    # The 18 directions of a cube's faces and edges (the 3x3x3 neighbourhood without the
    # centre and the 8 corners): 3-D counterpart of the thesis' 18 orientation bins.
    axes = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    diagonals = []
    for a, b in ((0, 1), (0, 2), (1, 2)):
        for sa in (1, -1):
            for sb in (1, -1):
                v = [0.0, 0.0, 0.0]
                v[a], v[b] = sa / math.sqrt(2), sb / math.sqrt(2)
                diagonals.append(tuple(v))
    book = np.array(axes + diagonals, dtype=np.float64)
    book.setflags(write=False)
    return book


#: Unit directions of the orientation symbols in the heading frame (forward, left, up):
#: 0 +f, 1 −f, 2 +l, 3 −l, 4 up, 5 down, then the 12 diagonals (f±l, f±u, l±u).
ORIENTATION_CODEBOOK: FloatArray = _codebook()
N_ORIENTATIONS: int = len(ORIENTATION_CODEBOOK)


@dataclass(frozen=True, slots=True, eq=False)
class HandTrajectory:
    """One sample of the baseline: the hand's box centre per frame ``points (F, 3)``
    (canonical frame, axis 2 up; NaN rows where the hand is not visible) and ``fps``.
    ``source`` names the file it came from, for error messages. Build it with
    :func:`trajectory_from_points`, which validates."""

    points: FloatArray
    fps: float
    source: str = "<array>"
    first: int = field(default=0, compare=False)
    last: int = field(default=-1, compare=False)

    @property
    def n_frames(self) -> int:
        """N, the frames from the hand's first to its last appearance (thesis §4.10: the
        action lasts from the frame the hand appears to the frame it leaves)."""
        return 0 if self.last < self.first else self.last - self.first + 1


def trajectory_from_points(
    points: npt.ArrayLike, fps: float, source: str = "<array>"
) -> HandTrajectory:
    """A validated :class:`HandTrajectory`; errors name ``source`` and the frame."""
    try:
        p = np.array(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise DatasetError(
            f"{source}: hand trajectory: expected an (F, 3) array of numbers"
        ) from None
    if p.ndim != 2 or p.shape[1] != 3:
        raise DatasetError(
            f"{source}: hand trajectory: expected an (F, 3) array, got shape {p.shape}"
        )
    positive_fps(fps, source)
    nan = np.isnan(p)
    partial = np.flatnonzero(nan.any(axis=1) & ~nan.all(axis=1))
    if partial.size:
        raise DatasetError(
            f"{source}: hand trajectory: frame {partial[0]}: a point is either all NaN "
            f"(hand not visible) or three numbers, got {p[partial[0]].tolist()}"
        )
    infinite = np.flatnonzero(np.isinf(p).any(axis=1))
    if infinite.size:
        raise DatasetError(
            f"{source}: hand trajectory: frame {infinite[0]}: expected finite coordinates, "
            f"got {p[infinite[0]].tolist()}"
        )
    visible = np.flatnonzero(~nan[:, 0])
    first, last = (int(visible[0]), int(visible[-1])) if visible.size else (0, -1)
    p.setflags(write=False)
    return HandTrajectory(p, float(fps), source, first, last)


def trajectory_from_boxes(
    boxes: npt.ArrayLike, fps: float, source: str = "<array>"
) -> HandTrajectory:
    """The trajectory of a hand's boxes ``(F, 6)`` ``[xmin, ymin, zmin, xmax, ymax, zmax]``
    in the canonical frame (NaN boxes where not visible): the centre of each box."""
    b = np.asarray(boxes, dtype=np.float64)
    if b.ndim != 2 or b.shape[1] != 6:
        raise DatasetError(f"{source}: hand boxes: expected an (F, 6) array, got shape {b.shape}")
    return trajectory_from_points(0.5 * (b[:, :3] + b[:, 3:]), fps, source)


def trajectory_from_recording(recording: Recording, hand: int | None = None) -> HandTrajectory:
    """The hand's trajectory in a recording: the centre of its box per frame in the
    canonical frame (axis 2 up; thesis App. B: "hand segments in each video frame").
    ``hand`` is the object index; by default the object declared ``role: hand``."""
    index = recording.hand_index if hand is None else hand
    n = len(recording.objects)
    if index is None:
        raise DatasetError(
            f'{recording.source}: objects: no object has role "hand"; the HMM baseline '
            "needs the hand (declare it, or pass the inferred index)"
        )
    if not 0 <= index < n:
        raise DatasetError(f"{recording.source}: hand index {index}: expected 0 <= index < {n}")
    boxes = np.array(canonical_boxes(recording.boxes[:, index], recording.up))
    boxes[~recording.visible[:, index]] = np.nan
    return trajectory_from_boxes(boxes, recording.fps, recording.source)


def keypoints_from_points(points: npt.ArrayLike, epsilon: float) -> IntArray:
    """Indices of the Douglas–Peucker simplification of a 3-D polyline ``(n, 3)``: the
    points kept when every dropped point lies within ``epsilon`` of the segment between
    its kept neighbours (thesis App. B, noise removal). The ``simplification`` package
    only accepts 2-D coordinates, so this is a numpy version with the same rule, the last
    farthest point winning an exact tie as there (the tests check both agree on planar
    input)."""
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    if n <= 2:
        return np.arange(n, dtype=np.int64)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    idx = np.arange(n)
    # Level by level: every open segment is split at its farthest point in one vectorised
    # pass (the same splits as the recursive algorithm, which treats segments independently).
    while True:
        kidx = np.flatnonzero(keep)
        seg = np.minimum(np.searchsorted(kidx, idx, side="right") - 1, len(kidx) - 2)
        a = p[kidx[seg]]
        ab = p[kidx[seg + 1]] - a
        q = p - a
        denom = np.einsum("ij,ij->i", ab, ab)
        # Distance to the segment (clamped projection), as the 2-D library computes it.
        t = np.clip(np.einsum("ij,ij->i", q, ab) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
        d = np.linalg.norm(q - t[:, None] * ab, axis=1)
        d[kidx] = -1.0
        seg_max = np.maximum.reduceat(d, kidx[:-1])
        cand = np.flatnonzero((d > epsilon) & (d == seg_max[seg]))
        if cand.size == 0:
            break
        # The last farthest point of each segment on ties, as the 2-D library picks it.
        rev = cand[::-1]
        _, last = np.unique(seg[rev], return_index=True)
        keep[rev[last]] = True
    return np.flatnonzero(keep).astype(np.int64)


@dataclass(frozen=True, slots=True, eq=False)
class HandPath:
    """The preprocessed hand path: ``points (K, 3)`` at equal arc-length spacing ``step``
    from the start point, and the time ``times (K,)`` (seconds since the hand appeared) at
    which the simplified trajectory reached each. ``K - 1`` steps give ``K - 1``
    observations."""

    points: FloatArray
    times: FloatArray
    step: float

    @property
    def n_steps(self) -> int:
        return max(0, len(self.points) - 1)


def path_from_trajectory(
    trajectory: HandTrajectory, params: Params, end: int | None = None
) -> HandPath:
    """Douglas–Peucker then arc-length resampling of the visible part of the trajectory,
    using only frames ``first .. first + end - 1`` when ``end`` (a frame count from the
    hand's first appearance) is given (the causal prefix used for prediction)."""
    first, last = trajectory.first, trajectory.last
    stop = last + 1 if end is None else min(last + 1, first + max(0, end))
    seg = trajectory.points[first:stop]
    frames = np.flatnonzero(~np.isnan(seg[:, 0]))
    step = params.hmm_resample_step
    if frames.size == 0:
        return HandPath(np.zeros((0, 3)), np.zeros(0), step)
    pts = seg[frames]
    t_frames = frames / trajectory.fps
    if len(pts) == 1:
        return HandPath(pts.copy(), t_frames.copy(), step)
    key = keypoints_from_points(pts, params.hmm_dp_epsilon)
    kp = pts[key]
    seglen = np.linalg.norm(np.diff(kp, axis=0), axis=1)
    arc = np.concatenate(([0.0], np.cumsum(seglen)))
    # Time along the simplified path comes from every original frame, projected on the DP
    # segment it belongs to, not from the keypoints alone: a straight line keeps only its
    # ends, and its speed changes would be lost.
    j = np.clip(np.searchsorted(key, np.arange(len(pts)), side="right") - 1, 0, len(key) - 2)
    ab = kp[j + 1] - kp[j]
    denom = np.einsum("ij,ij->i", ab, ab)
    proj = np.einsum("ij,ij->i", pts - kp[j], ab) / np.where(denom > 0, denom, 1.0)
    frame_arc = np.maximum.accumulate(arc[j] + np.clip(proj, 0.0, 1.0) * seglen[j])
    # np.interp needs strictly increasing abscissae; a rest at one place keeps its last
    # time, so the step leaving it is slow (the pause shows in the velocity feature).
    last_of_run = np.append(frame_arc[1:] > frame_arc[:-1], True)
    frame_arc, t_frames = frame_arc[last_of_run], t_frames[last_of_run]
    distinct = np.append(arc[1:] > arc[:-1], True)
    arc, kp = arc[distinct], kp[distinct]
    if len(arc) == 1:
        return HandPath(kp[:1].copy(), t_frames[-1:].copy(), step)
    # The relative tolerance keeps a path of exactly k steps from losing its last point.
    n = int(arc[-1] / step * (1 + 1e-9)) + 1
    a = step * np.arange(n)
    pos = np.stack([np.interp(a, arc, kp[:, d]) for d in range(3)], axis=1)
    times = np.interp(a, frame_arc, t_frames)
    return HandPath(pos, times, step)


def heading_from_points(points: FloatArray, min_distance: float) -> FloatArray:
    """The hand's horizontal heading ``(2,)``: the unit direction from the start point to
    the first point at least ``min_distance`` away horizontally; ``(1, 0)`` if none.

    Expressing motion in the heading frame makes the features invariant to rotations of
    the scene about the up axis (the thesis' cameras had a fixed view; recordings here
    do not)."""
    rel = points[:, :2] - points[:1, :2]
    dist = np.linalg.norm(rel, axis=1)
    far = np.flatnonzero(dist >= min_distance)
    if far.size == 0:
        return np.array([1.0, 0.0])
    v = rel[far[0]]
    return np.asarray(v / dist[far[0]], dtype=np.float64)


def local_from_path(path: HandPath) -> FloatArray:
    """Path points ``(K, 3)`` relative to the start point, in the heading frame (forward,
    left, up)."""
    p = path.points
    if len(p) == 0:
        return np.zeros((0, 3))
    h = heading_from_points(p, 0.5 * path.step)
    rel = p - p[0]
    f = rel[:, 0] * h[0] + rel[:, 1] * h[1]
    lft = -rel[:, 0] * h[1] + rel[:, 1] * h[0]
    return np.stack([f, lft, rel[:, 2]], axis=1)


def orientation_from_path(path: HandPath) -> IntArray:
    """Orientation symbol ``(K-1,)`` of each step: the nearest of the 18
    :data:`ORIENTATION_CODEBOOK` directions to the step's direction in the heading frame
    (thesis App. B: "quantization of hand orientation into 18 bins", [52])."""
    d = np.diff(local_from_path(path), axis=0)
    if len(d) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.asarray(np.argmax(d @ ORIENTATION_CODEBOOK.T, axis=1), dtype=np.int64)


def velocity_from_path(path: HandPath) -> FloatArray:
    """Speed ``(K-1,)`` in m/s of each step (arc length over the time taken)."""
    dt = np.diff(path.times)
    if len(dt) == 0:
        return np.zeros(0)
    # Times strictly increase between distinct keypoints; the floor only guards round-off.
    return np.asarray(path.step / np.maximum(dt, 1e-9), dtype=np.float64)


def location_from_path(path: HandPath) -> FloatArray:
    """Location ``(K-1, 2)`` of each step's end point relative to the centroid of the path:
    horizontal distance and height (positive up) from it. The centroid, as in the location
    feature of the gesture literature the thesis cites (Yoon et al. 2001 measure location
    from the gesture's centroid), not the scene: the baseline is object-free. A prefix's
    centroid is that of the prefix (prediction treats a prefix as a whole)."""
    loc = local_from_path(path)
    if len(loc) < 2:
        return np.zeros((0, 2))
    rel = loc[1:] - loc.mean(axis=0)
    return np.stack([np.hypot(rel[:, 0], rel[:, 1]), rel[:, 2]], axis=1)


def edges_from_values(values: npt.ArrayLike, n_bins: int) -> FloatArray:
    """``n_bins - 1`` inner bin edges at the quantiles of ``values`` (equally filled bins
    on the training data; unit-free, so millimetre and metre data quantise alike)."""
    v = np.asarray(values, dtype=np.float64).ravel()
    if n_bins <= 1 or v.size == 0:
        return np.zeros(0)
    return np.asarray(np.quantile(v, np.arange(1, n_bins) / n_bins), dtype=np.float64)


def quantised_from_values(values: npt.ArrayLike, edges: npt.ArrayLike) -> IntArray:
    """Bin index of each value: ``i`` when ``edges[i-1] <= value < edges[i]``."""
    return np.searchsorted(np.asarray(edges), np.asarray(values), side="right").astype(np.int64)
