"""Boxes, oriented cubes and point clouds: bounding boxes, the canonical frame and contact.

A box is ``[xmin, ymin, zmin, xmax, ymax, zmax]``; arrays of boxes have shape ``(..., 6)``.
An oriented cube is ``center (3), size (3, full edge lengths), quat (4, w x y z)``; packed it
is a ``(..., 10)`` row as in ``Recording.cubes``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Final, Literal

import numpy as np
import numpy.typing as npt

from esec.errors import ParameterError

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

__all__ = [
    "UP_AXES",
    "CloudCache",
    "Up",
    "aabb_from_cube",
    "aabb_from_points",
    "box_gap",
    "canonical_boxes",
    "canonical_points",
    "canonical_transform",
    "cloud_gap",
    "obb_gap",
    "points_cube_gap",
    "rotation_from_quat",
    "touch_from_geometry",
    "touch_levels_from_geometry",
]

FloatArray = npt.NDArray[np.float64]


def rotation_from_quat(quat: npt.ArrayLike) -> FloatArray:
    """Rotation matrices ``(..., 3, 3)`` of quaternions ``(..., 4)`` in w x y z order.

    The quaternions are normalised here; a zero quaternion gives NaN (readers reject it).
    """
    q = np.asarray(quat, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r = np.empty((*q.shape[:-1], 3, 3), dtype=np.float64)
    r[..., 0, 0] = 1 - 2 * (y * y + z * z)
    r[..., 0, 1] = 2 * (x * y - w * z)
    r[..., 0, 2] = 2 * (x * z + w * y)
    r[..., 1, 0] = 2 * (x * y + w * z)
    r[..., 1, 1] = 1 - 2 * (x * x + z * z)
    r[..., 1, 2] = 2 * (y * z - w * x)
    r[..., 2, 0] = 2 * (x * z - w * y)
    r[..., 2, 1] = 2 * (y * z + w * x)
    r[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def aabb_from_points(points: npt.ArrayLike) -> FloatArray:
    """The axis-aligned box ``(6,)`` around a point cloud ``(M, 3)`` (M ≥ 1)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0:
        raise ValueError(f"expected a non-empty (M, 3) point cloud, got shape {p.shape}")
    return _aabb_from_columns(np.ascontiguousarray(p.T))


def _aabb_from_columns(cols: FloatArray) -> FloatArray:
    # Reductions along contiguous coordinate rows (3, M): numpy's axis-0 reduction of an
    # (M, 3) array runs a 3-wide inner loop and is about ten times slower (same result).
    return np.concatenate((cols.min(axis=1), cols.max(axis=1)))


def _crop(p: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """The points of ``p (M, 3)`` inside the closed box ``[lo, hi]``, in their order
    (per-coordinate masks: several times faster than ``np.all(..., axis=1)``)."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    keep = (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1])
    out: FloatArray = p[keep & (z >= lo[2]) & (z <= hi[2])]
    return out


def _crop_columns(
    cols: FloatArray, box: FloatArray, lo: FloatArray, hi: FloatArray
) -> FloatArray:
    """:func:`_crop` of a cloud held as contiguous coordinate rows ``cols (3, M)`` with
    its AABB ``box``: the coordinate whose range keeps the smallest share of the box is
    tested on all points, the other two only on the survivors; returns ``(K, 3)``."""
    with np.errstate(invalid="ignore", divide="ignore"):
        share = (np.minimum(hi, box[3:]) - np.maximum(lo, box[:3])) / (box[3:] - box[:3])
    k = int(np.argmin(np.nan_to_num(share, nan=1.0)))
    row = cols[k]
    idx = np.flatnonzero((row >= lo[k]) & (row <= hi[k]))
    a, b = [d for d in range(3) if d != k]
    u, v = cols[a, idx], cols[b, idx]
    idx = idx[(u >= lo[a]) & (u <= hi[a]) & (v >= lo[b]) & (v <= hi[b])]
    out: FloatArray = cols[:, idx].T
    return out


def _tree(points: FloatArray, kept: bool = False) -> cKDTree:
    """A kd-tree for one nearest-neighbour pass: unbalanced and without node shrinking,
    about twice as fast to build; its answers are exact all the same. ``kept``: a tree
    queried again and again, worth balancing."""
    from scipy.spatial import cKDTree  # imported here: scipy.spatial slows every start-up

    if kept:
        return cKDTree(points)
    return cKDTree(points, balanced_tree=False, compact_nodes=False)


def aabb_from_cube(center: npt.ArrayLike, size: npt.ArrayLike, quat: npt.ArrayLike) -> FloatArray:
    """The axis-aligned box ``(..., 6)`` around the eight corners of oriented cubes.

    ``center (..., 3)``, ``size (..., 3)`` full edge lengths, ``quat (..., 4)`` w x y z
    (normalised here). The half-extent along world axis a is ``sum_k |R[a, k]| size_k / 2``,
    which is exactly the largest corner coordinate (recording format, "cube").
    """
    c = np.asarray(center, dtype=np.float64)
    half = 0.5 * np.asarray(size, dtype=np.float64)
    r = rotation_from_quat(quat)
    extent = np.einsum("...ak,...k->...a", np.abs(r), half)
    return np.concatenate((c - extent, c + extent), axis=-1)


# Canonical frame: a proper rotation (det +1, so handedness is kept) that takes the
# recording's up axis to +axis 2. Each entry: (source axis, sign) for canonical axes 0, 1, 2.
# For "-y" (the thesis' camera frame, thesis §4.4: x right, y down, z depth) canonical is
# (x, z, -y): x stays "right", the camera's depth becomes axis 1.
_CANONICAL: Final[dict[str, tuple[tuple[int, int], tuple[int, int], tuple[int, int]]]] = {
    "+x": ((1, 1), (2, 1), (0, 1)),
    "+y": ((2, 1), (0, 1), (1, 1)),
    "+z": ((0, 1), (1, 1), (2, 1)),
    "-x": ((2, 1), (1, 1), (0, -1)),
    "-y": ((0, 1), (2, 1), (1, -1)),
    "-z": ((1, 1), (0, 1), (2, -1)),
}
#: The up axis of a recording's coordinates.
Up = Literal["+x", "-x", "+y", "-y", "+z", "-z"]
#: The six spellings of ``up`` (the recording format's ``up`` field).
UP_AXES: Final[tuple[Up, ...]] = ("+x", "-x", "+y", "-y", "+z", "-z")


def canonical_transform(up: str) -> FloatArray:
    """The rotation matrix ``C (3, 3)`` with ``canonical = C @ original`` for ``up``."""
    try:
        spec = _CANONICAL[up]
    except KeyError:
        raise ParameterError(f"up axis {up!r}: expected one of {' '.join(UP_AXES)}") from None
    c = np.zeros((3, 3))
    for k, (axis, sign) in enumerate(spec):
        c[k, axis] = sign
    return c


def canonical_points(points: npt.ArrayLike, up: str) -> FloatArray:
    """Points ``(..., 3)`` expressed in the canonical frame (axis 2 up) of ``up``."""
    p = np.asarray(points, dtype=np.float64)
    c = canonical_transform(up)
    # Permute and negate instead of a matrix product: exact, and NaN stays NaN.
    out = np.empty_like(p)
    for k in range(3):
        axis = int(np.flatnonzero(c[k])[0])
        out[..., k] = p[..., axis] * c[k, axis]
    return out


@cache
def _canonical_gather(up: str) -> tuple[npt.NDArray[np.intp], FloatArray]:
    """Column indices and signs ``(6,)`` with ``canonical = boxes[..., idx] * sign``."""
    c = canonical_transform(up)
    idx = np.empty(6, dtype=np.intp)
    sign = np.empty(6, dtype=np.float64)
    for k in range(3):
        axis = int(np.flatnonzero(c[k])[0])
        if c[k, axis] > 0:
            idx[k], idx[k + 3], sign[k], sign[k + 3] = axis, axis + 3, 1.0, 1.0
        else:
            idx[k], idx[k + 3], sign[k], sign[k + 3] = axis + 3, axis, -1.0, -1.0
    idx.setflags(write=False)
    sign.setflags(write=False)
    return idx, sign


def canonical_boxes(boxes: npt.ArrayLike, up: str) -> FloatArray:
    """Boxes ``(..., 6)`` in the canonical frame of ``up``: axis 2 points up.

    A negated axis swaps min and max (for ``-y``: canonical zmin = -ymax). One gather and
    one product by ±1 (exact; NaN stays NaN).
    """
    b = np.asarray(boxes, dtype=np.float64)
    idx, sign = _canonical_gather(up)
    if up == "+z":
        return b.copy()
    out: FloatArray = b[..., idx] * sign
    return out


def box_gap(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """Euclidean distance between axis-aligned boxes ``(..., 6)`` (0 when they overlap).

    Broadcasts over leading dimensions; NaN boxes give NaN.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    # Per axis: positive separation or zero; written out so that batch and streaming paths
    # round identically (no reduction whose order depends on the memory layout).
    g = np.maximum(np.maximum(a[..., :3] - b[..., 3:], b[..., :3] - a[..., 3:]), 0.0)
    gx, gy, gz = g[..., 0], g[..., 1], g[..., 2]
    out: FloatArray = np.sqrt(gx * gx + gy * gy + gz * gz)
    return out


def _unpack_cube(cube: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    q = np.asarray(cube, dtype=np.float64)
    return q[..., 0:3], 0.5 * q[..., 3:6], rotation_from_quat(q[..., 6:10])


def obb_gap(cube_a: npt.ArrayLike, cube_b: npt.ArrayLike) -> FloatArray:
    """Separating-axis gap between oriented cubes ``(..., 10)`` (centre, size, quat wxyz).

    The largest separation of the two projections over the 15 candidate axes (3 face
    normals of each cube and the 9 edge cross products; parallel edges give no axis). It
    is > 0 exactly when the cubes are disjoint and <= 0 when they intersect; when positive
    it is a lower bound of their Euclidean distance (equal to it when the closest features
    are a face and a vertex/edge/face; smaller for some edge-edge configurations). Touching
    means ``obb_gap <= contact_tolerance`` (thesis §4.5 only says "collision").
    """
    ca, ha, ra = _unpack_cube(cube_a)
    cb, hb, rb = _unpack_cube(cube_b)
    # Columns of R are the cube's local axes in world coordinates.
    lead = np.broadcast_shapes(ca.shape[:-1], cb.shape[:-1])
    ca, ha = np.broadcast_to(ca, (*lead, 3)), np.broadcast_to(ha, (*lead, 3))
    cb, hb = np.broadcast_to(cb, (*lead, 3)), np.broadcast_to(hb, (*lead, 3))
    axes_a = np.broadcast_to(np.swapaxes(ra, -1, -2), (*lead, 3, 3))  # (..., axis, coord)
    axes_b = np.broadcast_to(np.swapaxes(rb, -1, -2), (*lead, 3, 3))
    cross = np.cross(axes_a[..., :, None, :], axes_b[..., None, :, :]).reshape((*lead, 9, 3))
    axes = np.concatenate((axes_a, axes_b, cross), axis=-2)
    norm = np.linalg.norm(axes, axis=-1, keepdims=True)
    usable = norm[..., 0] > 1e-9
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(usable[..., None], axes / np.where(norm > 0, norm, 1.0), 0.0)
    t = (cb - ca)[..., None, :]
    dist = np.abs(np.sum(unit * t, axis=-1))
    rad_a = np.sum(np.abs(np.einsum("...lc,...kc->...lk", unit, axes_a)) * ha[..., None, :], -1)
    rad_b = np.sum(np.abs(np.einsum("...lc,...kc->...lk", unit, axes_b)) * hb[..., None, :], -1)
    sep = np.where(usable, dist - rad_a - rad_b, -np.inf)
    out: FloatArray = np.max(sep, axis=-1)
    return out


def points_cube_gap(points: npt.ArrayLike, cube: npt.ArrayLike) -> float:
    """Euclidean distance from a cloud ``(M, 3)`` to a solid oriented cube ``(10,)``
    (0 when a point is inside it)."""
    p = np.asarray(points, dtype=np.float64)
    if p.shape[0] == 0:
        return float("inf")
    c, h, r = _unpack_cube(cube)
    local = (p - c) @ r  # coordinates along the cube's own axes
    excess = np.maximum(np.abs(local) - h, 0.0)
    return float(np.sqrt(np.min(np.sum(excess * excess, axis=-1))))


def cloud_gap(pa: npt.ArrayLike, pb: npt.ArrayLike, tol: float) -> float:
    """Nearest distance between two point clouds, exact when it is at most ``tol``.

    Thesis §4.5: touching is a collision of the point clouds found with kd-trees. A box
    prefilter returns the AABB gap when it exceeds ``tol`` (a lower bound, so no contact);
    otherwise both clouds are cropped to the overlap of their AABBs expanded by ``tol``
    (any point pair within ``tol`` lies there) and the smaller cropped cloud queries a
    ``cKDTree`` of the larger with ``distance_upper_bound``. A result above ``tol`` only says
    "more than tol": it is the box gap or ``inf``.
    """
    a = np.asarray(pa, dtype=np.float64).reshape(-1, 3)
    b = np.asarray(pb, dtype=np.float64).reshape(-1, 3)
    if a.shape[0] == 0 or b.shape[0] == 0:
        return float("inf")
    box_a, box_b = aabb_from_points(a), aabb_from_points(b)
    gap = float(box_gap(box_a, box_b))
    if gap > tol:
        return gap
    lo = np.maximum(box_a[:3], box_b[:3]) - tol
    hi = np.minimum(box_a[3:], box_b[3:]) + tol
    a = _crop(a, lo, hi)
    b = _crop(b, lo, hi)
    if a.shape[0] == 0 or b.shape[0] == 0:
        return float("inf")
    small, large = (a, b) if a.shape[0] <= b.shape[0] else (b, a)
    bound = float(np.nextafter(tol, np.inf))  # the query bound is strict; tol itself counts
    d, _ = _tree(large).query(small, k=1, distance_upper_bound=bound)
    return float(np.min(d))


@dataclass
class _CloudEntry:
    """What stays valid while an object's cloud does not change."""

    frame: int
    version: int  # changes whenever the cloud does
    rows: FloatArray  # (M, 3) private copy: the caller may reuse its buffer
    cols: FloatArray  # the same points by coordinate (3, M), contiguous
    box: FloatArray
    repeats: int = 0  # sightings of this same cloud after the first
    tree: cKDTree | None = None


def _same_cloud(held: FloatArray, cloud: FloatArray) -> bool:
    """Equal content; a sparse sample first, since a changed cloud usually differs
    everywhere and an unchanged one must be compared in full anyway."""
    if held.shape != cloud.shape:
        return False
    step = max(1, held.shape[0] // 64)
    return bool(np.array_equal(held[::step], cloud[::step]) and np.array_equal(held, cloud))


_PairAnswer = tuple[int, int, tuple[float, ...], tuple[bool, ...]]


class CloudCache:
    """Per-object point-cloud state across frames, for :func:`touch_from_geometry`.

    Keeps each object's last cloud with its AABB (computed once per frame, not once per
    pair); once the same cloud has been seen in two frames (a static object whose tracker
    reports an unchanged cloud) a kd-tree of the whole cloud, queried instead of building a
    tree of its cropped part again; and the answer for a pair of unchanged clouds.
    Equality is checked by content, so a caller that refills one buffer stays correct.
    """

    def __init__(self) -> None:
        self._entries: dict[int, _CloudEntry] = {}
        # (i, j) -> versions of both clouds, the tolerances and the answers.
        self._pairs: dict[tuple[int, int], _PairAnswer] = {}
        self._versions = 0

    def entry(self, obj: int, frame: int, cloud: FloatArray) -> _CloudEntry:
        e = self._entries.get(obj)
        if e is not None and e.frame == frame:
            return e
        if e is not None and _same_cloud(e.rows, cloud):
            e.frame = frame
            e.repeats += 1
            return e
        self._versions += 1
        cols = np.ascontiguousarray(cloud.T)
        e = _CloudEntry(frame, self._versions, cloud.copy(), cols, _aabb_from_columns(cols))
        self._entries[obj] = e
        return e

    def touch(self, i: int, j: int, frame: int, ci: FloatArray, cj: FloatArray,
              tol: float) -> bool:
        """Whether the clouds of objects ``i`` and ``j`` in ``frame`` come within ``tol``
        (``cloud_gap(ci, cj, tol) <= tol``); a pair of unchanged clouds is not tested again."""
        return self.touch_levels(i, j, frame, ci, cj, (tol,))[0]

    def touch_levels(self, i: int, j: int, frame: int, ci: FloatArray, cj: FloatArray,
                     tols: tuple[float, ...]) -> tuple[bool, ...]:
        """:meth:`touch` for several tolerances at once (one crop and one kd-tree pass at
        the largest: the answer for each is exact all the same)."""
        ei, ej = self.entry(i, frame, ci), self.entry(j, frame, cj)
        known = self._pairs.get((i, j))
        if (known is not None and known[0] == ei.version and known[1] == ej.version
                and known[2] == tols):
            return known[3]
        hits = self._touch(ei, ej, tols)
        self._pairs[(i, j)] = (ei.version, ej.version, tols, hits)
        return hits

    @staticmethod
    def _touch(ei: _CloudEntry, ej: _CloudEntry, tols: tuple[float, ...]) -> tuple[bool, ...]:
        # cloud_gap's steps (box prefilter, crop to the overlap grown by tol), with the
        # boxes cached, a static side's whole-cloud tree, and a stop at the first contact.
        tol = max(tols)
        none = tuple(False for _ in tols)
        if float(box_gap(ei.box, ej.box)) > tol:
            return none
        lo = np.maximum(ei.box[:3], ej.box[:3]) - tol
        hi = np.minimum(ei.box[3:], ej.box[3:]) + tol
        a = _crop_columns(ei.cols, ei.box, lo, hi)
        b = _crop_columns(ej.cols, ej.box, lo, hi)
        if a.shape[0] == 0 or b.shape[0] == 0:
            return none
        (small, _), (large, held) = sorted(((a, ei), (b, ej)), key=lambda t: t[0].shape[0])
        bound = float(np.nextafter(tol, np.inf))  # the query bound is strict; tol counts
        if held.repeats > 0:
            # Any point within tol of a cropped point lies in the crop region, so the
            # whole-cloud tree gives the same nearest distances as a tree of the crop.
            if held.tree is None:
                held.tree = _tree(held.cols.T, kept=True)
            d, _ = held.tree.query(small, k=1, distance_upper_bound=bound)
            return tuple(bool(np.any(d <= t)) for t in tols)
        # A tree of the small crop (cheap to build), queried with the large crop in
        # chunks: resting contacts are found in the first chunk; no contact needs all.
        tree = _tree(small)
        found = list(none)
        for start in range(0, large.shape[0], _CHUNK):
            d, _ = tree.query(large[start : start + _CHUNK], k=1, distance_upper_bound=bound)
            near = float(np.min(d))
            found = [h or near <= t for h, t in zip(found, tols, strict=True)]
            if all(found):
                break
        return tuple(found)


#: Query points per kd-tree call when looking for a first contact.
_CHUNK: Final = 512


_IDENTITY_QUAT: Final = np.array([1.0, 0.0, 0.0, 0.0])


def _solid(box: FloatArray, cube: FloatArray | None) -> FloatArray:
    """An object's solid as a packed cube: its oriented cube, or its box unrotated."""
    if cube is not None and not np.isnan(cube[0]):
        return cube
    return np.concatenate(((box[:3] + box[3:]) / 2, box[3:] - box[:3], _IDENTITY_QUAT))


def touch_from_geometry(
    boxes: npt.ArrayLike,
    pairs: npt.ArrayLike,
    tol: float,
    cubes: npt.ArrayLike | None = None,
    points: Mapping[int, Sequence[npt.NDArray[np.float64] | None]] | None = None,
    *,
    cache: CloudCache | None = None,
    first_frame: int = 0,
) -> npt.NDArray[np.bool_]:
    """Touch (contact) of every pair in every frame: ``(F, P)`` bools.

    ``boxes (F, N, 6)`` AABBs (NaN when invisible), ``pairs (P, 2)``, ``cubes (F, N, 10)``
    oriented cubes (NaN rows where the frame gave a box), ``points`` object index → per-frame
    clouds. First the vectorised box gap <= ``tol``; the pairs that pass are refined by the
    most detailed geometry both have: two clouds → :func:`cloud_gap`; one cloud → its
    distance to the other's solid; an oriented cube on either side → :func:`obb_gap` (a box
    is a cube without rotation). Thesis §4.5 (collision of point clouds via kd-tree).
    With a :class:`CloudCache` (frames numbered from ``first_frame``), clouds' boxes and the
    kd-trees of unchanged clouds are kept across calls; the result is the same.
    """
    return touch_levels_from_geometry(
        boxes, pairs, (tol,), cubes, points, cache=cache, first_frame=first_frame
    )[0]


def touch_levels_from_geometry(
    boxes: npt.ArrayLike,
    pairs: npt.ArrayLike,
    tols: Sequence[float],
    cubes: npt.ArrayLike | None = None,
    points: Mapping[int, Sequence[npt.NDArray[np.float64] | None]] | None = None,
    *,
    cache: CloudCache | None = None,
    first_frame: int = 0,
) -> list[npt.NDArray[np.bool_]]:
    """:func:`touch_from_geometry` at several tolerances (e.g. a contact's enter and leave
    thresholds): each result is the one of its own tolerance, but the box gaps, oriented-cube
    gaps and cloud crops and kd-tree passes are computed once, at the largest."""
    levels = tuple(float(t) for t in tols)
    top = max(levels)
    b = np.asarray(boxes, dtype=np.float64)
    pr = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    gap = box_gap(b[:, pr[:, 0]], b[:, pr[:, 1]])
    touch = [gap <= t for t in levels]
    reach = gap <= top
    if cubes is not None:
        cu = np.asarray(cubes, dtype=np.float64)
        has = ~np.isnan(cu[..., 0])
        refine = reach & (has[:, pr[:, 0]] | has[:, pr[:, 1]])
        if points is not None:
            cloud = _cloud_mask(points, b.shape[0], b.shape[1])
            refine &= ~(cloud[:, pr[:, 0]] | cloud[:, pr[:, 1]])
        f, p = np.nonzero(refine)
        if f.size:
            i, j = pr[p, 0], pr[p, 1]
            solid_i = _solids(b[f, i], cu[f, i])
            solid_j = _solids(b[f, j], cu[f, j])
            g = obb_gap(solid_i, solid_j)
            for t, out in zip(levels, touch, strict=True):
                out[f, p] &= g <= t
    if points is not None:
        cloud = _cloud_mask(points, b.shape[0], b.shape[1])
        refine = reach & (cloud[:, pr[:, 0]] | cloud[:, pr[:, 1]])
        cu_all = None if cubes is None else np.asarray(cubes, dtype=np.float64)
        for f, p in zip(*np.nonzero(refine), strict=True):
            i, j = int(pr[p, 0]), int(pr[p, 1])
            ci = _cloud(points, i, int(f))
            cj = _cloud(points, j, int(f))
            if ci is not None and cj is not None and cache is not None:
                hits = cache.touch_levels(i, j, first_frame + int(f), ci, cj, levels)
            else:
                if ci is not None and cj is not None:
                    d = cloud_gap(ci, cj, top)  # exact when <= top, else above every level
                elif ci is not None:
                    d = points_cube_gap(
                        ci, _solid(b[f, j], None if cu_all is None else cu_all[f, j]))
                else:
                    assert cj is not None
                    d = points_cube_gap(
                        cj, _solid(b[f, i], None if cu_all is None else cu_all[f, i]))
                hits = tuple(d <= t for t in levels)
            for hit, out in zip(hits, touch, strict=True):
                out[f, p] &= hit
    return touch


def _solids(box: FloatArray, cube: FloatArray) -> FloatArray:
    """Vectorised :func:`_solid` over rows ``(K, 6)``, ``(K, 10)``."""
    plain = np.concatenate(
        (
            (box[:, :3] + box[:, 3:]) / 2,
            box[:, 3:] - box[:, :3],
            np.broadcast_to(_IDENTITY_QUAT, (box.shape[0], 4)),
        ),
        axis=1,
    )
    return np.where(np.isnan(cube[:, :1]), plain, cube)


def _cloud(
    points: Mapping[int, Sequence[npt.NDArray[np.float64] | None]], n: int, f: int
) -> npt.NDArray[np.float64] | None:
    seq = points.get(n)
    if seq is None or f >= len(seq):
        return None
    cloud = seq[f]
    if cloud is None or len(cloud) == 0:
        return None
    return np.asarray(cloud, dtype=np.float64)


def _cloud_mask(
    points: Mapping[int, Sequence[npt.NDArray[np.float64] | None]], frames: int, n: int
) -> npt.NDArray[np.bool_]:
    mask = np.zeros((frames, n), dtype=bool)
    for k, seq in points.items():
        if 0 <= k < n:
            for f in range(min(frames, len(seq))):
                cloud = seq[f]
                mask[f, k] = cloud is not None and len(cloud) > 0
    return mask
