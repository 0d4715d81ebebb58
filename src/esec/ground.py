"""A Ground for recordings that have none: the support plane where objects rest.

Real trackers (KIT Bimanual Actions, most RGB-D pipelines) do not track the table, yet the
ESEC needs a Ground (thesis §4.3, Table 1: "the object which supports all other objects
except the hand"). :func:`ground_from_boxes` infers the plane from the data: every
non-hand object's *resting height* (the median bottom of its box over the frames in which
no hand touches it) is computed, the heights that agree within
``Params.ground_cluster_tolerance`` form a plane, and the plane with the most objects (then
the lowest) is the table. Its top face is a low percentile (``Params.ground_top_percentile``)
of those objects' free-frame bottoms, so that resting boxes seldom sink into it (Inside)
and those up to ``contact_tolerance`` above touch it. :func:`recording_with_ground` adds it
as a thin slab object with ``role: ground``; its ``how`` says that it was inferred. Not in
the thesis: spec-notes "Real data".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final, cast

import numpy as np
import numpy.typing as npt

from esec.errors import RecordingError
from esec.geometry import box_gap, canonical_boxes, canonical_transform
from esec.params import Params, default_params
from esec.recording import UP_AXES, ObjectInfo, Recording, Up

__all__ = [
    "Ground",
    "file_boxes_from_canonical",
    "ground_from_boxes",
    "ground_from_recording",
    "recording_with_ground",
    "up_from_boxes",
]

Floats = npt.NDArray[np.float64]
Bools = npt.NDArray[np.bool_]

#: The slab's thickness below the plane (metres): thin, so that its box centre stays near
#: the table top and the neighbour radius (1 m between centres) behaves as for a table.
_THICKNESS: Final = 0.02
#: The slab reaches this far beyond every box seen in the take (metres), so that objects
#: moved to the scene's edge are still above it.
_FOOTPRINT_MARGIN: Final = 0.1


@dataclass(frozen=True)
class Ground:
    """An inferred support plane: ``height`` (canonical, axis 2 up, metres), the slab
    ``box`` in canonical coordinates, the ``objects`` that rest on it and ``how``."""

    height: float
    box: tuple[float, float, float, float, float, float]
    objects: tuple[str, ...]
    how: str


def _resting_heights(canon: Floats, visible: Bools, free: Bools) -> Floats:
    """Median bottom per object over its visible frames in which no hand touches it (all
    visible frames when it is always held); NaN for objects never seen."""
    bottom = np.where(visible & free, canon[..., 2], np.nan)
    any_free = np.any(visible & free, axis=0)
    all_vis = np.where(visible, canon[..., 2], np.nan)
    seen = np.any(visible, axis=0)
    out = np.full(canon.shape[1], np.nan)
    if np.any(any_free):
        out[any_free] = np.nanmedian(bottom[:, any_free], axis=0)
    fallback = seen & ~any_free
    if np.any(fallback):
        out[fallback] = np.nanmedian(all_vis[:, fallback], axis=0)
    return out


def ground_from_boxes(
    boxes: npt.ArrayLike,
    visible: npt.ArrayLike,
    up: str,
    ids: Sequence[str],
    hands: Sequence[int] = (),
    params: Params | None = None,
    source: str = "<boxes>",
) -> Ground:
    """The support plane of boxes ``(F, N, 6)`` in file coordinates with up axis ``up``.

    ``hands`` are object indices excluded from the plane (they are never at rest); frames
    in which an object touches a hand do not count towards its resting height. Raises
    :class:`RecordingError` when no other object is ever visible.
    """
    p = params if params is not None else default_params()
    canon = canonical_boxes(np.asarray(boxes, dtype=np.float64), up)
    vis = np.asarray(visible, dtype=np.bool_)
    n = canon.shape[1]
    is_hand = np.zeros(n, dtype=np.bool_)
    is_hand[list(hands)] = True
    free = np.ones(vis.shape, dtype=np.bool_)
    for hi in hands:
        # gap <= tolerance is the touch rule of relations; NaN boxes never touch.
        gap = box_gap(canon[:, hi : hi + 1, :], canon)
        free &= ~(gap <= p.contact_tolerance)
    rest = _resting_heights(canon, vis, free)
    cand = np.flatnonzero(~is_hand & np.isfinite(rest))
    if cand.size == 0:
        raise RecordingError(
            source, "", "cannot infer a ground: no object other than the hands is ever visible"
        )
    heights = rest[cand]
    # support[j]: how many objects rest within the tolerance of object j's height.
    close = np.abs(heights[:, None] - heights[None, :]) <= p.ground_cluster_tolerance
    support = close.sum(axis=1)
    order = np.lexsort((heights, -support))
    j = int(order[0])
    members = cand[close[j]]
    member_bottoms = canon[..., 2][:, members][(vis & free)[:, members]]
    if member_bottoms.size == 0:  # always held: fall back to every visible frame
        member_bottoms = canon[..., 2][:, members][vis[:, members]]
    top = float(np.percentile(member_bottoms, p.ground_top_percentile))
    seen_boxes = canon[vis]
    lo = np.min(seen_boxes[:, :2], axis=0) - _FOOTPRINT_MARGIN
    hi = np.max(seen_boxes[:, 3:5], axis=0) + _FOOTPRINT_MARGIN
    box = (float(lo[0]), float(lo[1]), top - _THICKNESS, float(hi[0]), float(hi[1]), top)
    names = tuple(ids[int(k)] for k in members)
    how = (
        f"inferred: support plane at height {float(np.median(rest[members])):.3f} m "
        f"(up {up}) where {len(names)} of {cand.size} object(s) rest: {', '.join(names)}"
    )
    return Ground(float(np.median(rest[members])), box, names, how)


def file_boxes_from_canonical(boxes: npt.ArrayLike, up: str) -> Floats:
    """The inverse of :func:`esec.geometry.canonical_boxes`: canonical boxes back in the
    file's coordinates of ``up``."""
    b = np.asarray(boxes, dtype=np.float64)
    c = canonical_transform(up)
    out = np.empty_like(b)
    for k in range(3):
        axis = int(np.flatnonzero(c[k])[0])
        if c[k, axis] > 0:
            out[..., axis] = b[..., k]
            out[..., axis + 3] = b[..., k + 3]
        else:
            out[..., axis] = -b[..., k + 3]
            out[..., axis + 3] = -b[..., k]
    return out


def ground_from_recording(
    rec: Recording, hands: Sequence[str] = (), params: Params | None = None
) -> Ground:
    """:func:`ground_from_boxes` of a recording; ``hands`` are object ids."""
    idx = [rec.index(h) for h in hands]
    return ground_from_boxes(rec.boxes, rec.visible, rec.up, rec.ids, idx, params, rec.source)


def recording_with_ground(
    rec: Recording, ground: Ground, id: str = "inferred_table"
) -> Recording:
    """``rec`` with the inferred Ground added as the last object (``role: ground``, visible
    in every frame). An id already taken gets a numeric suffix; a recording that already
    declares a ground is an error (two grounds)."""
    if rec.ground_index is not None:
        raise RecordingError(
            rec.source, "objects", "the recording already declares a ground; not adding another"
        )
    gid, k = id, 1
    while gid in rec.ids:
        k += 1
        gid = f"{id}_{k}"
    file_box = file_boxes_from_canonical(np.asarray(ground.box), rec.up)
    n_frames = rec.n_frames
    boxes = np.concatenate(
        [np.asarray(rec.boxes), np.broadcast_to(file_box, (n_frames, 1, 6))], axis=1
    )
    visible = np.concatenate([np.asarray(rec.visible), np.ones((n_frames, 1), bool)], axis=1)
    cubes = None
    if rec.cubes is not None:
        cubes = np.concatenate([rec.cubes, np.full((n_frames, 1, 10), np.nan)], axis=1)
    points = None
    if rec.points is not None:
        # The slab has no cloud: geometry falls back to its box for the pairs with it.
        points = dict(rec.points)
    return Recording(
        objects=(*rec.objects, ObjectInfo(gid, "ground")),
        times=rec.times,
        boxes=boxes,
        visible=visible,
        cubes=cubes,
        points=points,
        fps=rec.fps,
        units=rec.units,
        up=rec.up,
        label=rec.label,
        source=rec.source,
    )


def up_from_boxes(
    boxes: npt.ArrayLike, visible: npt.ArrayLike, hands: Sequence[int] = ()
) -> tuple[Up, str]:
    """Guess the up axis: the direction in which the resting bottoms of the objects agree
    best (they all stand on one table), measured by the spread (interquartile range) of
    their median bottom faces. Needs three objects besides the hands; otherwise returns
    ``-y`` (the camera convention of the thesis and of KIT) and says so."""
    b = np.asarray(boxes, dtype=np.float64)
    vis = np.asarray(visible, dtype=np.bool_)
    keep = np.ones(b.shape[1], dtype=np.bool_)
    keep[list(hands)] = False
    keep &= np.any(vis, axis=0)
    if int(keep.sum()) < 3:
        return "-y", "default -y (camera convention): fewer than 3 objects to detect it"
    spreads: list[tuple[float, str]] = []
    for up in UP_AXES:
        canon = canonical_boxes(b[:, keep], up)
        bottoms = np.nanmedian(np.where(vis[:, keep], canon[..., 2], np.nan), axis=0)
        q75, q25 = np.percentile(bottoms, [75, 25])
        spreads.append((float(q75 - q25), up))
    spreads.sort()
    best = cast(Up, spreads[0][1])
    return best, (
        f"detected {best}: object bottoms agree within {spreads[0][0]:.3g} "
        f"(next {spreads[1][1]}: {spreads[1][0]:.3g})"
    )
