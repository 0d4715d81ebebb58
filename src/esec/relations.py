"""Touch, static and dynamic relations of object pairs, frame by frame (thesis §4.5).

All rules are written in the canonical frame (axis 2 up, :func:`esec.geometry.canonical_boxes`)
and are pure numpy functions that broadcast over leading dimensions (frames, pairs). The batch
path (:func:`relations_from_recording`) and the streaming path (:class:`RelationTracker`) call
the same functions on the same numbers, so they agree exactly.

Pairs are the combinations ``i < j`` of object indices; a pair's static symbol is read from the
first object's point of view ("i is Above j"). Every decision where the thesis is ambiguous or
wrong is recorded in ``docs/spec-notes.md``, section "Relations".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Final, Protocol

import numpy as np
import numpy.typing as npt

from esec.errors import ParameterError, RecordingError
from esec.evidence import RobustTracker, robust_relations
from esec.geometry import (
    CloudCache,
    box_gap,
    canonical_boxes,
    canonical_transform,
    touch_from_geometry,
)
from esec.limits import current_limits, raise_hint
from esec.params import Params, default_params
from esec.recording.objects import ObjectLike
from esec.symbols import Symbol
from esec.tracker_noise import NoiseEstimate

__all__ = [
    "DEFAULT_PARAMS",
    "STATIC_BITS",
    "THESIS_PARAMS",
    "FrameRelations",
    "RecordingLike",
    "RelationTracker",
    "Relations",
    "between_from_boxes",
    "centres_from_boxes",
    "converse",
    "destroyed_from_visibility",
    "dynamic_from_boxes",
    "dynamic_from_centres",
    "mask_from_presence",
    "pair_indices",
    "parents_from_objects",
    "reference_frames",
    "relations_from_recording",
    "run_starts_from_visibility",
    "static_bits",
    "static_category_table",
    "static_from_boxes",
    "static_from_planes",
    "static_of_category",
    "touch_from_boxes",
    "touch_symbols",
]

Codes = npt.NDArray[np.int8]
Bools = npt.NDArray[np.bool_]
Floats = npt.NDArray[np.float64]
Ints = npt.NDArray[np.intp]

_I8: Final = np.int8
#: The default profile's parameters, used by the recording-level functions and the stream
#: (module-level: Params is frozen, so sharing is safe).
DEFAULT_PARAMS: Final = default_params()
#: The printed thresholds, the default of the elementary per-frame formulas
#: (:func:`static_from_boxes`, :func:`dynamic_from_centres`, :func:`dynamic_from_boxes`), which
#: are the thesis' equations as written.
THESIS_PARAMS: Final = Params()
# Pair-frames per block of the batch path: bounds the memory of the (frames, pairs, 6)
# gathers while keeping every numpy call large enough to be fast.
_BLOCK: Final = 1 << 14



class RecordingLike(Protocol):
    """The fields of ``recording.Recording`` that relations read (docs/architecture.md)."""

    @property
    def objects(self) -> Sequence[ObjectLike]: ...

    @property
    def boxes(self) -> Floats: ...

    @property
    def visible(self) -> Bools: ...

    @property
    def cubes(self) -> Floats | None: ...

    @property
    def points(self) -> Mapping[int, Sequence[Floats | None]] | None: ...

    @property
    def fps(self) -> float: ...

    @property
    def up(self) -> str: ...


def pair_indices(n: int) -> Ints:
    """The pairs ``(P, 2)`` of object indices ``i < j`` in lexicographic order."""
    i, j = np.triu_indices(n, k=1)
    return np.stack((i, j), axis=1).astype(np.intp)


# ---------------------------------------------------------------------------------------
# Touch


def touch_from_boxes(a: npt.ArrayLike, b: npt.ArrayLike, tol: float) -> Bools:
    """Touch of boxes ``(..., 6)``: their Euclidean gap is at most ``tol`` (the
    thesis tests a collision of point clouds, §4.5). NaN boxes never touch."""
    out: Bools = box_gap(a, b) <= tol
    return out


def touch_symbols(touch: npt.ArrayLike) -> Codes:
    """T where ``touch`` else N (int8 codes)."""
    return np.where(np.asarray(touch, dtype=bool), _I8(Symbol.T), _I8(Symbol.N)).astype(_I8)


# ---------------------------------------------------------------------------------------
# Static spatial relations


def centres_from_boxes(boxes: npt.ArrayLike) -> Floats:
    """Centres ``(..., 3)`` of boxes ``(..., 6)`` (the thesis' O_i, ch. 2 §III-C)."""
    b = np.asarray(boxes, dtype=np.float64)
    out: Floats = (b[..., :3] + b[..., 3:]) * 0.5
    return out


def _distance(a: Floats, b: Floats) -> Floats:
    # Written out (no reduction) so that every array layout rounds identically.
    d = a - b
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    out: Floats = np.sqrt(dx * dx + dy * dy + dz * dz)
    return out


_CAT_O, _CAT_AB, _CAT_BE, _CAT_AR, _CAT_IN, _CAT_SA = range(6)
# Row: category; column: touching. Ab+T = To, Be+T = Bo, Ar+T = ArT (thesis §4.5).
_STATIC_TABLE: Final = np.array(
    [
        [Symbol.O, Symbol.O],
        [Symbol.Ab, Symbol.To],
        [Symbol.Be, Symbol.Bo],
        [Symbol.Ar, Symbol.ArT],
        [Symbol.In, Symbol.In],
        [Symbol.Sa, Symbol.Sa],
    ],
    dtype=_I8,
).ravel()


def static_from_boxes(
    a: npt.ArrayLike,
    b: npt.ArrayLike,
    touch: npt.ArrayLike,
    params: Params = THESIS_PARAMS,
    inside_margin: npt.ArrayLike | None = None,
) -> Codes:
    """The main static spatial relation of ``a`` with respect to ``b`` (int8 codes).

    ``a``, ``b`` are boxes ``(..., 6)`` in the canonical frame (axis 2 up); ``touch`` their
    touch state. Thesis §4.5 and ch. 2 §III-C, with the repairs of spec-notes "Relations":

    * directional along axis d: a is shifted to +d of b (``max_a > max_b`` and
      ``min_a > min_b``) or to -d, and the boxes overlap (closed intervals) on the two other
      axes (the exception conditions). +2 is Above, -2 Below, axes 0 and 1 are Around;
    * Inside: a's lateral extents within b's and ``min2_b <= min2_a < max2_b - inside_margin``;
      Surround is Inside with the roles swapped; both take precedence over directions;
      when both hold the box with the lower top is inside, equal boxes give O;
    * several directions: the largest shadow (overlap area of the faces facing each other)
      wins, ties go to Above/Below; touching turns Ab→To, Be→Bo, Ar→ArT;
    * O when not neighbours (centre distance above ``neighbour_radius`` and not touching)
      or when nothing holds; with ``params.around == "lateral"`` a neighbour in no other
      relation is Around (the prose of §4.5), so O means "not neighbours".
      Absent/destroyed are set by :func:`mask_from_presence`.

    ``inside_margin`` (broadcasting) replaces ``params.inside_margin``: the robust rules
    widen it by the measured noise, so that a jittering box resting on another does not
    sink "inside" it.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    a, b = np.broadcast_arrays(a, b)  # the boxes' broadcasting, before the bounds lead
    return static_from_planes(np.moveaxis(a, -1, 0), np.moveaxis(b, -1, 0), touch, params,
                              inside_margin)


def static_from_planes(
    a: npt.ArrayLike,
    b: npt.ArrayLike,
    touch: npt.ArrayLike,
    params: Params = THESIS_PARAMS,
    inside_margin: npt.ArrayLike | None = None,
    *,
    overlap: Floats | None = None,
    near: Bools | None = None,
) -> Codes:
    """:func:`static_from_boxes` of boxes given as planes ``(6, ...)`` (the six bounds on
    the first axis): the hot path's layout, where every bound is one contiguous array.

    ``overlap`` (``(3, ...)``: ``min(max_a, max_b) - max(min_a, min_b)`` per axis) and
    ``near`` (the neighbour test: centre distance within ``neighbour_radius`` or
    touching) may be passed when the caller has them already; they must be those numbers.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    t = np.asarray(touch, dtype=bool)
    lo_a, hi_a, lo_b, hi_b = a[:3], a[3:], b[:3], b[3:]
    if overlap is None:
        overlap = np.minimum(hi_a, hi_b)
        overlap -= np.maximum(lo_a, lo_b)
    ov = overlap >= 0  # no exception condition on this axis (strict ">")
    # Each comparison of the two boxes' bounds once, all six at a time (rows 0-2 the
    # minima, 3-5 the maxima).
    gt, lt, ge, le = a > b, a < b, a >= b, a <= b
    shifted = gt[3:] & gt[:3]
    shifted |= lt[3:] & lt[:3]
    l0, l1, l2 = np.maximum(overlap, 0.0)
    vertical = ov[0] & ov[1]
    vertical &= shifted[2]
    lat0 = ov[1] & ov[2]
    lat0 &= shifted[0]
    lat1 = ov[0] & ov[2]
    lat1 &= shifted[1]
    lateral_shadow = np.maximum(np.where(lat0, l1 * l2, -1.0), np.where(lat1, l0 * l2, -1.0))
    take_vertical = vertical & (l0 * l1 >= lateral_shadow)
    margin = params.inside_margin if inside_margin is None else np.asarray(inside_margin)
    # Inside(a, b) in the canonical frame (thesis §4.5, translated from y-down): a's extents
    # within b's laterally and min2_b <= min2_a < max2_b - margin; Surround = Inside(b, a).
    # (ge[:3]: min_b <= min_a, le[3:]: max_a <= max_b; le[:3] and ge[3:] the converse.)
    inside = ge[0] & ge[1]
    inside &= ge[2]
    inside &= le[3]
    inside &= le[4]
    inside &= a[2] < b[5] - margin
    surround = le[0] & le[1]
    surround &= le[2]
    surround &= ge[3]
    surround &= ge[4]
    surround &= b[2] < a[5] - margin
    both = inside & surround
    if both.any():
        top_a, top_b = a[5], b[5]
        inside = np.where(both, top_a < top_b, inside)
        surround = np.where(both, top_a > top_b, surround)
    if near is None:
        # Centre distance written out per component, as _distance does.
        dx, dy, dz = (a[:3] + a[3:]) * 0.5 - (b[:3] + b[3:]) * 0.5
        near = (np.sqrt(dx * dx + dy * dy + dz * dz) <= params.neighbour_radius) | t
    return _static_codes(take_vertical, a[5] > b[5], lat0 | lat1, inside, surround,
                         np.asarray(near, dtype=bool), t, params.around)


_STATIC_LUTS: dict[str, Codes] = {}


def _category(
    take_vertical: Bools, above: Bools, lateral: Bools, inside: Bools, surround: Bools
) -> Codes:
    """The category (``_CAT_*``) of the geometric conditions of :func:`static_from_planes`
    (broadcasting; one shape out)."""
    cat = np.where(
        take_vertical,
        np.where(above, _I8(_CAT_AB), _I8(_CAT_BE)),
        np.where(lateral, _I8(_CAT_AR), _I8(_CAT_O)),
    )
    shape = cat.shape
    if not (inside.shape == shape and surround.shape == shape):
        shape = np.broadcast_shapes(cat.shape, inside.shape, surround.shape)
    if cat.shape != shape:
        cat = np.broadcast_to(cat, shape).copy()
    np.putmask(cat, inside, _I8(_CAT_IN))
    np.putmask(cat, surround & ~inside, _I8(_CAT_SA))
    out: Codes = cat
    return out


def _static_of_category(cat: Codes, near: Bools, t: Bools, around: str) -> Codes:
    """The static code of a category (:func:`_category`; ``cat`` is overwritten), the
    neighbour test and the touch state (broadcasting)."""
    shape = cat.shape
    if not (near.shape == shape and t.shape == shape):  # (the stream's case: one shape)
        shape = np.broadcast_shapes(cat.shape, near.shape, t.shape)
    if cat.shape != shape:
        cat = np.broadcast_to(cat, shape).copy()
    if around == "lateral":
        # The prose of §4.5: the lateral space within the radius is Around, whatever the
        # boxes' overlap on the other axes (a hand gone up and away from a block's side).
        np.putmask(cat, cat == _CAT_O, _I8(_CAT_AR))
    np.putmask(cat, ~near, _I8(_CAT_O))
    idx = cat.astype(np.intp)
    idx *= 2
    idx += t
    out: Codes = _STATIC_TABLE[idx]
    return out


def _static_decision(
    take_vertical: Bools, above: Bools, lateral: Bools, inside: Bools, surround: Bools,
    near: Bools, t: Bools, around: str,
) -> Codes:
    """The static code from the conditions of :func:`static_from_planes` (broadcasting)."""
    # Category, then one table lookup with the touch state (fewer passes than masks).
    return _static_of_category(_category(take_vertical, above, lateral, inside, surround),
                               near, t, around)


def _static_codes(
    take_vertical: Bools, above: Bools, lateral: Bools, inside: Bools, surround: Bools,
    near: Bools, t: Bools, around: str,
) -> Codes:
    """:func:`_static_decision`; for conditions of one shape by a lookup in its own table
    of the 128 combinations of the seven conditions (the same codes): fewer calls at a
    frame's few pairs, and passes over bytes instead of the masks' wider ones on blocks."""
    conds = (take_vertical, above, lateral, inside, surround, near, t)
    shape = take_vertical.shape
    if any(c.shape != shape for c in conds[1:]):
        return _static_decision(*conds, around)
    lut = _STATIC_LUTS.get(around)
    if lut is None:
        bits = (np.arange(128)[:, None] >> np.arange(6, -1, -1)) & 1 == 1
        lut = _static_decision(*bits.T, around)  # type: ignore[call-arg]
        _STATIC_LUTS[around] = lut
    idx = take_vertical.astype(np.uint8)
    for c in conds[1:]:
        idx <<= 1
        idx |= c
    out: Codes = lut.take(idx)
    return out


#: Rows of :func:`static_bits`: per bound ``a > b`` (0-5) and ``a < b`` (6-11), per axis
#: ``overlap >= 0`` (12-14), the vertical shadow against the two lateral ones (15, 16) and
#: the two Inside margins (17, 18).
STATIC_BITS: Final = 19
_STATIC_CATEGORIES: list[Codes] = []


def static_bits(ab: Floats, overlap: Floats, margin: Floats | float, out: Bools) -> None:
    """The conditions :func:`static_from_planes` decides on, written into the rows of
    ``out (STATIC_BITS, ...)``; :func:`static_category_table` turns them into the
    category that, with the neighbour test and the touch state, gives the static code
    (:func:`static_of_category`). ``ab (6, 2, ...)``: the planes of the two boxes, ``a =
    ab[:, 0]`` and ``b = ab[:, 1]``, each box finite or all NaN (a NaN box meets no
    condition either way); ``overlap`` as there, ``margin`` the Inside margin
    (broadcasting). Nine numpy calls whatever the conditions: the stream's few pairs pay
    per call, not per pair."""
    a, b = ab[:, 0], ab[:, 1]
    np.greater(a, b, out=out[0:6])
    np.less(a, b, out=out[6:12])
    np.greater_equal(overlap, 0, out=out[12:15])
    # The faces' overlap areas (l0 l1 the vertical shadow, l1 l2 and l2 l0 the lateral
    # ones; a product's factors commute exactly), as static_from_planes forms them.
    lengths = np.maximum(np.concatenate((overlap, overlap[:1])), 0.0)  # l0, l1, l2, l0
    shadows = lengths[:3] * lengths[1:]
    np.greater_equal(shadows[0], shadows[1:], out=out[15:17])
    # Inside: min2_a < max2_b - margin; Surround: min2_b < max2_a - margin.
    np.less(ab[2], ab[5, ::-1] - margin, out=out[17:19])


def static_category_table() -> Codes:
    """The category of every combination of :func:`static_bits` (bit k of the index: row
    k), by the expressions of :func:`static_from_planes` (built once, 512 KiB)."""
    if _STATIC_CATEGORIES:
        return _STATIC_CATEGORIES[0]
    # Bit k varies along axis STATIC_BITS - 1 - k of a (2, ..., 2) array: every
    # combination once, raveled in the order of the index; each condition spans only the
    # axes of its bits.
    r = [np.arange(2, dtype=np.bool_).reshape((2,) + (1,) * k) for k in range(STATIC_BITS)]
    gt, lt, ov = r[0:6], r[6:12], r[12:15]
    shifted = [(gt[3 + d] & gt[d]) | (lt[3 + d] & lt[d]) for d in range(3)]
    vertical = ov[0] & ov[1] & shifted[2]
    lat0 = ov[1] & ov[2] & shifted[0]
    lat1 = ov[0] & ov[2] & shifted[1]
    # l0 l1 >= max(l1 l2 where lat0 else -1, l0 l2 where lat1 else -1), the areas >= 0.
    take_vertical = vertical & (~lat0 | r[15]) & (~lat1 | r[16])
    # ge = not lt and le = not gt on finite bounds; a NaN box clears the margins' rows.
    ge, le = [~x for x in lt], [~x for x in gt]
    inside = ge[0] & ge[1] & ge[2] & le[3] & le[4] & r[17]
    surround = le[0] & le[1] & le[2] & ge[3] & ge[4] & r[18]
    both = inside & surround  # the box with the lower top is inside (equal: neither)
    inside = np.where(both, lt[5], inside)
    surround = np.where(both, gt[5], surround)
    full = (2,) * STATIC_BITS
    cat = _category(*(np.broadcast_to(x, full) for x in (take_vertical, gt[5], lat0 | lat1,
                                                         inside, surround)))
    table = cat.reshape(-1)
    table.setflags(write=False)
    _STATIC_CATEGORIES.append(table)
    return _STATIC_CATEGORIES[0]


def static_of_category(cat: npt.ArrayLike, near: npt.ArrayLike, touch: npt.ArrayLike,
                       around: str) -> Codes:
    """The static code of categories of :func:`static_category_table`, the neighbour
    test and the touch state (broadcasting), under ``Params.around``."""
    return _static_of_category(np.array(cat, dtype=_I8), np.asarray(near, dtype=bool),
                               np.asarray(touch, dtype=bool), around)


def between_from_boxes(a: npt.ArrayLike, b: npt.ArrayLike, k: npt.ArrayLike) -> Bools:
    """Between: box ``k`` lies in the "between space" of ``a`` and ``b`` (thesis §4.5).

    For some axis d, k's extent along d lies in the gap between a and b
    (``min_k >= min(max_a, max_b)`` and ``max_k <= max(min_a, min_b)``, which needs a and b
    disjoint along d) and, on the two other axes, within the intersection of a's and b's
    extents. Boxes ``(..., 6)`` broadcast; the axes are those of the input frame (the rule
    is symmetric in the axes). The thesis prints ``x_min(α_j)`` for ``y_min(α_j)`` etc.
    (OCR); this is a ternary relation with no ESEC row (spec-notes "Relations").
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    k = np.asarray(k, dtype=np.float64)
    lo_a, hi_a, lo_b, hi_b, lo_k, hi_k = (
        a[..., :3],
        a[..., 3:],
        b[..., :3],
        b[..., 3:],
        k[..., :3],
        k[..., 3:],
    )
    in_gap = (lo_k >= np.minimum(hi_a, hi_b)) & (hi_k <= np.maximum(lo_a, lo_b))
    within = (lo_k >= np.maximum(lo_a, lo_b)) & (hi_k <= np.minimum(hi_a, hi_b))
    out: Bools = (
        (in_gap[..., 0] & within[..., 1] & within[..., 2])
        | (in_gap[..., 1] & within[..., 0] & within[..., 2])
        | (in_gap[..., 2] & within[..., 0] & within[..., 1])
    )
    return out


_CONVERSE: Final = np.arange(len(Symbol), dtype=_I8)
for _x, _y in ((Symbol.Ab, Symbol.Be), (Symbol.To, Symbol.Bo), (Symbol.In, Symbol.Sa)):
    _CONVERSE[_x], _CONVERSE[_y] = _y, _x


def converse(codes: npt.ArrayLike) -> Codes:
    """The relations seen from the other object: Ab↔Be, To↔Bo, In↔Sa; the rest unchanged."""
    c = np.asarray(codes)
    try:
        out: Codes = _CONVERSE[c.astype(np.intp)]
    except IndexError:
        raise ParameterError(f"converse: not a symbol code in {c.ravel().tolist()}") from None
    return out


# ---------------------------------------------------------------------------------------
# Dynamic spatial relations


def dynamic_from_centres(
    ci: npt.ArrayLike,
    cj: npt.ArrayLike,
    ri: npt.ArrayLike,
    rj: npt.ArrayLike,
    touch: npt.ArrayLike,
    params: Params = THESIS_PARAMS,
    gaps: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
) -> Codes:
    """Dynamic spatial relation from box centres now (``ci``, ``cj``) and at the reference
    frame of the window (``ri``, ``rj``), all ``(..., 3)`` (thesis §4.5 eq. 1-2).

    With ``params.dynamic_distance == "gap"`` the GC/MA/S test measures the change of the
    box gap distance instead (``gaps`` = gap now, gap at the reference frame; thesis ch. 2
    §III-C prose, spec-notes "Simulator"); movement and the neighbour test use centres.

    Touching now: MT if both objects moved more than ``movement_threshold`` over the
    window, FMT if exactly one did, HT if neither. Not touching: with Δ the change of the
    centre distance over the window, GC if Δ < -ξ, MA if Δ > ξ, S otherwise
    (ξ = ``distance_threshold``; the printed "GC if Δ < ξ" has its sign wrong). Q when not
    neighbours (centre distance above ``neighbour_radius`` and not touching).
    """
    ci, cj, ri, rj = (np.asarray(x, dtype=np.float64) for x in (ci, cj, ri, rj))
    t = np.asarray(touch, dtype=bool)
    now = _distance(ci, cj)
    if params.dynamic_distance == "gap":
        if gaps is None:
            raise ParameterError("dynamic_distance 'gap': the box gaps now and then are needed")
        delta = np.asarray(gaps[0], dtype=np.float64) - np.asarray(gaps[1], dtype=np.float64)
    else:
        delta = now - _distance(ri, rj)
    move_i = _distance(ci, ri) > params.movement_threshold
    move_j = _distance(cj, rj) > params.movement_threshold
    xi = params.distance_threshold
    together = np.where(
        move_i & move_j,
        _I8(Symbol.MT),
        np.where(move_i | move_j, _I8(Symbol.FMT), _I8(Symbol.HT)),
    )
    apart = np.where(
        delta < -xi, _I8(Symbol.GC), np.where(delta > xi, _I8(Symbol.MA), _I8(Symbol.S))
    )
    out = np.where(t, together, apart)
    neighbour = (now <= params.neighbour_radius) | t
    result: Codes = np.where(neighbour, out, _I8(Symbol.Q)).astype(_I8)
    return result


def dynamic_from_boxes(
    a: npt.ArrayLike,
    b: npt.ArrayLike,
    a_ref: npt.ArrayLike,
    b_ref: npt.ArrayLike,
    touch: npt.ArrayLike,
    params: Params = THESIS_PARAMS,
) -> Codes:
    """:func:`dynamic_from_centres` of the centres of boxes ``(..., 6)`` now and at the
    reference frame (and of their gaps, for ``dynamic_distance == "gap"``)."""
    gaps = None
    if params.dynamic_distance == "gap":
        gaps = (box_gap(a, b), box_gap(a_ref, b_ref))
    return dynamic_from_centres(
        centres_from_boxes(a),
        centres_from_boxes(b),
        centres_from_boxes(a_ref),
        centres_from_boxes(b_ref),
        touch,
        params,
        gaps,
    )


def run_starts_from_visibility(visible: npt.ArrayLike) -> Ints:
    """For every frame and object ``(F, N)``: the first frame of the object's current run of
    visible frames (meaningless where it is not visible)."""
    v = np.asarray(visible, dtype=bool)
    frames = np.arange(v.shape[0], dtype=np.intp)[:, None]
    started = v.copy()
    started[1:] &= ~v[:-1]
    out: Ints = np.maximum.accumulate(np.where(started, frames, -1), axis=0)
    return out


def reference_frames(
    frame: npt.ArrayLike, window: int, start_i: npt.ArrayLike, start_j: npt.ArrayLike
) -> Ints:
    """The reference frame of the dynamic window: ``max(f - K, s_i, s_j, 0)``, where s is the
    first frame of an object's current visible run. The window is shorter at the start of
    the recording and just after either object (re)appears; at ``f == s`` it is empty (no
    movement, no distance change). Thesis §4.5 compares f with f + θ; we compare f - K with
    f so that the relation is causal (spec-notes "Relations", dynamic window)."""
    f = np.asarray(frame, dtype=np.intp)
    out: Ints = np.maximum(
        np.maximum(f - window, 0), np.maximum(np.asarray(start_i), np.asarray(start_j))
    ).astype(np.intp)
    return out


# ---------------------------------------------------------------------------------------
# Absent and destroyed


def parents_from_objects(objects: Sequence[ObjectLike]) -> Ints:
    """Index of each object's parent ``(N,)``, -1 for none; an unknown parent id is an error."""
    index = {o.id: n for n, o in enumerate(objects)}
    parents = np.full(len(objects), -1, dtype=np.intp)
    for n, o in enumerate(objects):
        if o.parent is not None:
            if o.parent not in index:
                raise ParameterError(
                    f"object {o.id!r}: parent {o.parent!r} is not an object of the recording"
                ) from None
            parents[n] = index[o.parent]
    return parents


def destroyed_from_visibility(visible: npt.ArrayLike, parents: npt.ArrayLike) -> Bools:
    """``(F, N)``: an object is destroyed from the first frame at which any of its fragments
    (objects whose parent it is) is visible, and stays destroyed (thesis §4.5, X)."""
    v = np.asarray(visible, dtype=bool)
    par = np.asarray(parents, dtype=np.intp)
    seen = np.zeros_like(v)
    for child in np.flatnonzero(par >= 0):
        seen[:, par[child]] |= v[:, child]
    out: Bools = np.logical_or.accumulate(seen, axis=0)
    return out


def mask_from_presence(
    codes: npt.ArrayLike, absent: npt.ArrayLike, destroyed: npt.ArrayLike
) -> Codes:
    """X where a pair is destroyed, else A where it is absent, else ``codes`` (X wins)."""
    c = np.asarray(codes, dtype=_I8)
    out: Codes = np.where(
        np.asarray(destroyed, dtype=bool),
        _I8(Symbol.X),
        np.where(np.asarray(absent, dtype=bool), _I8(Symbol.A), c),
    ).astype(_I8)
    return out


# ---------------------------------------------------------------------------------------
# Batch and streaming


@dataclass(frozen=True, eq=False)
class Relations:
    """Relations of every pair in every frame: int8 :class:`Symbol` codes ``(F, P)``."""

    pairs: Ints
    touch: Codes
    static: Codes
    dynamic: Codes
    #: The tracker noise measured by the robust rules (``None`` under the thesis' rules).
    noise: NoiseEstimate | None = None
    #: The robust rules' contact evidence per pair-frame when asked for
    #: (:attr:`esec.evidence.RobustRelations.evidence`), else ``None``.
    evidence: Codes | None = None


@dataclass(frozen=True, eq=False)
class FrameRelations:
    """Relations of every pair in one frame: int8 codes ``(P,)``."""

    touch: Codes
    static: Codes
    dynamic: Codes


def _block_relations(
    boxes: Floats,
    canon: Floats,
    centres: Floats,
    pairs: Ints,
    first: int,
    refs: Ints,
    cubes: Floats | None,
    points: Mapping[int, Sequence[Floats | None]] | None,
    absent: Bools,
    destroyed: Bools,
    params: Params,
    cache: CloudCache | None = None,
    canon_all: Floats | None = None,
) -> tuple[Codes, Codes, Codes]:
    """Relations of the frames ``first .. first + len(boxes) - 1``; ``centres`` covers all
    frames so that the window can reach back before the block."""
    i, j = pairs[:, 0], pairs[:, 1]
    touch = touch_from_geometry(
        boxes, pairs, params.contact_tolerance, cubes, points, cache=cache, first_frame=first
    )
    static = static_from_boxes(canon[:, i], canon[:, j], touch, params)
    now = centres[first : first + boxes.shape[0]]
    gaps = None
    if params.dynamic_distance == "gap" and canon_all is not None:
        gaps = (
            box_gap(canon[:, i], canon[:, j]),
            box_gap(canon_all[refs, i[None, :]], canon_all[refs, j[None, :]]),
        )
    dynamic = dynamic_from_centres(
        now[:, i],
        now[:, j],
        centres[refs, i[None, :]],
        centres[refs, j[None, :]],
        touch,
        params,
        gaps,
    )
    return (
        mask_from_presence(touch_symbols(touch), absent, destroyed),
        mask_from_presence(static, absent, destroyed),
        mask_from_presence(dynamic, absent, destroyed),
    )


def relations_from_recording(
    rec: RecordingLike, params: Params = DEFAULT_PARAMS, *, evidence: bool = False
) -> Relations:
    """Touch, static and dynamic relations of all pairs in all frames (thesis §4.5).

    Vectorised over frames and pairs (in blocks of frames to bound memory). Contact uses the
    most detailed geometry of the recording (boxes, oriented cubes, point clouds); static
    and dynamic relations use the boxes in the canonical frame of ``rec.up``. With
    ``evidence`` the robust rules also return their contact evidence (``Relations.evidence``).
    """
    visible = np.asarray(rec.visible, dtype=bool)
    boxes = np.where(visible[..., None], np.asarray(rec.boxes, dtype=np.float64), np.nan)
    n_frames, n = visible.shape
    pairs = pair_indices(n)
    if params.robust:
        return _robust_from_recording(rec, boxes, visible, pairs, params, evidence)
    canon = canonical_boxes(boxes, rec.up)
    centres = centres_from_boxes(canon)
    window = params.window_frames(rec.fps)
    starts = run_starts_from_visibility(visible)
    destroyed = destroyed_from_visibility(visible, parents_from_objects(rec.objects))
    cubes = None if rec.cubes is None else np.asarray(rec.cubes, dtype=np.float64)
    shape = (n_frames, pairs.shape[0])
    touch, static, dynamic = (np.empty(shape, dtype=_I8) for _ in range(3))
    step = max(1, _BLOCK // max(1, pairs.shape[0]))
    cache = None if rec.points is None else CloudCache()
    i, j = pairs[:, 0], pairs[:, 1]
    for first in range(0, n_frames, step):
        sl = slice(first, min(n_frames, first + step))
        frames = np.arange(sl.start, sl.stop, dtype=np.intp)[:, None]
        refs = reference_frames(frames, window, starts[sl, i], starts[sl, j])
        block_points = None
        if rec.points is not None:
            block_points = {k: seq[sl] for k, seq in rec.points.items()}
        touch[sl], static[sl], dynamic[sl] = _block_relations(
            boxes[sl],
            canon[sl],
            centres,
            pairs,
            first,
            refs,
            None if cubes is None else cubes[sl],
            block_points,
            ~(visible[sl, i] & visible[sl, j]),
            destroyed[sl, i] | destroyed[sl, j],
            params,
            cache,
            canon,
        )
    return Relations(pairs=pairs, touch=touch, static=static, dynamic=dynamic)


def _robust_from_recording(
    rec: RecordingLike, boxes: Floats, visible: Bools, pairs: Ints, params: Params,
    evidence: bool = False,
) -> Relations:
    """:func:`esec.evidence.robust_relations` of a recording (``params.robust``)."""
    i, j = pairs[:, 0], pairs[:, 1]
    destroyed = destroyed_from_visibility(visible, parents_from_objects(rec.objects))
    cubes = None if rec.cubes is None else np.asarray(rec.cubes, dtype=np.float64)
    out = robust_relations(
        rec.objects, boxes, visible, rec.fps, rec.up, pairs,
        run_starts_from_visibility(visible),
        (~(visible[:, i] & visible[:, j]), destroyed[:, i] | destroyed[:, j]),
        params, cubes, rec.points, evidence=evidence,
    )
    return Relations(pairs, out.touch, out.static, out.dynamic, out.noise, out.evidence)


class RelationTracker:
    """Streaming relations: one frame at a time, exactly the rows of
    :func:`relations_from_recording`.

    Keeps a ring buffer of the canonical box centres of the last K + 1 frames (K the dynamic
    window), each object's current visible-run start and its destroyed state.
    """

    def __init__(
        self,
        objects: Sequence[ObjectLike],
        fps: float,
        up: str = "+z",
        params: Params = DEFAULT_PARAMS,
    ) -> None:
        if not fps > 0:
            raise ParameterError(f"fps: expected a positive number, got {fps!r}")
        lim = current_limits()
        if fps > lim.max_fps:
            # The stream's buffers are as long as its windows in frames (docs/spec-notes.md,
            # "Why these values").
            raise ParameterError(f"fps: {fps:g} is beyond the {raise_hint('max_fps', lim)}")
        canonical_transform(up)  # rejects an unknown up axis now, not at the first frame
        self.objects = tuple(objects)
        self.up = up
        self.params = params
        self.pairs = pair_indices(len(self.objects))
        self.window = params.window_frames(fps)
        self._parents = parents_from_objects(self.objects)
        self._children = np.flatnonzero(self._parents >= 0)
        # Per-object point-cloud state (AABB, kd-tree of an unchanged cloud) across frames.
        self._clouds = CloudCache()
        #: Canonical boxes (axis 2 up, NaN where invisible) of the last pushed frame.
        self.canonical: Floats = np.zeros((0, 6))
        n = len(self.objects)
        self._ring = np.full((self.window + 1, n, 3), np.nan)
        # Canonical boxes of the same frames, for dynamic_distance "gap" only.
        self._ring_boxes = np.full(
            (self.window + 1 if params.dynamic_distance == "gap" else 0, n, 6), np.nan
        )
        self._starts = np.full(n, -1, dtype=np.intp)
        self._was_visible = np.zeros(n, dtype=bool)
        self._was_all = n == 0
        self._destroyed = np.zeros(n, dtype=bool)
        self._none_destroyed = np.zeros(self.pairs.shape[0], dtype=bool)
        self._none_destroyed.setflags(write=False)
        self.frame = 0  # index of the next frame to be pushed
        self._robust = (
            RobustTracker(self.objects, fps, up, self.pairs, params) if params.robust else None
        )

    @property
    def noise(self) -> NoiseEstimate | None:
        """The tracker noise measured so far by the robust rules (else ``None``)."""
        return None if self._robust is None else self._robust.noise

    def push(
        self,
        boxes: npt.ArrayLike,
        visible: npt.ArrayLike,
        cubes: npt.ArrayLike | None = None,
        points: Mapping[int, Floats | None] | None = None,
    ) -> FrameRelations:
        """Relations of the next frame: ``boxes (N, 6)``, ``visible (N,)``, optional
        ``cubes (N, 10)`` (NaN rows for box-only objects) and point clouds by object index."""
        n = len(self.objects)
        where = f"frame {self.frame}"
        try:
            b = np.asarray(boxes, dtype=np.float64)
            v = np.asarray(visible, dtype=bool)
            c = None if cubes is None else np.asarray(cubes, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise RecordingError("<stream>", where, f"not numeric arrays ({exc})") from None
        if b.shape != (n, 6) or v.shape != (n,) or (c is not None and c.shape != (n, 10)):
            raise RecordingError(
                "<stream>",
                where,
                f"expected boxes ({n}, 6), visible ({n},), cubes ({n}, 10); got "
                f"{b.shape}, {v.shape}, {None if c is None else c.shape}",
            )
        finite = np.isfinite(b)
        # (count_nonzero: the test without a reduction's overhead, per frame)
        if np.count_nonzero(finite) != finite.size and not finite[v].all():
            bad = int(np.flatnonzero(v & ~np.all(finite, axis=1))[0])
            raise RecordingError(
                "<stream>", f"{where}.{self.objects[bad].id}", "visible box is not finite"
            )
        if points is not None:
            unknown = [k for k in points if not (isinstance(k, int) and 0 <= k < n)]
            if unknown:
                raise RecordingError(
                    "<stream>", f"{where}.points", f"unknown object index {unknown[0]!r}"
                )
        f = self.frame
        seen_all = np.count_nonzero(v) == v.size
        if not seen_all:
            b = np.where(v[:, None], b, np.nan)
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        if not (seen_all and self._was_all):  # else no run starts
            self._starts = np.where(v & ~self._was_visible, f, self._starts)
        self._was_visible = v
        self._was_all = seen_all
        children = self._children
        if children.size:
            self._destroyed[self._parents[children[v[children]]]] = True
        canon = canonical_boxes(b, self.up)
        self.canonical = canon
        if self._robust is not None:
            self.frame += 1
            destroyed = (self._destroyed.take(i) | self._destroyed.take(j)
                         if np.count_nonzero(self._destroyed) else self._none_destroyed)
            t, s, d = self._robust.push(b, v, None, destroyed, c, points, canonical=canon)
            return FrameRelations(touch=t, static=s, dynamic=d)
        centres = centres_from_boxes(canon)
        self._ring[f % (self.window + 1)] = centres
        if self._ring_boxes.shape[0]:
            self._ring_boxes[f % (self.window + 1)] = canon
        # Neighbour prefilter: a pair whose boxes are further apart than the contact
        # tolerance cannot touch, and one whose centres are also beyond the neighbour radius
        # is N / O / Q by definition (thesis ch. 2 §III-C); only the others (the candidate
        # pairs) get the full touch, static and dynamic work, so the cost follows the
        # neighbouring pairs. The tests are the very ones of touch_from_geometry,
        # static_from_boxes and dynamic_from_centres, so the result is unchanged.
        gap = box_gap(b[i], b[j])
        cen_i, cen_j = centres[i], centres[j]
        near = _distance(cen_i, cen_j) <= self.params.neighbour_radius
        maybe_touch = gap <= self.params.contact_tolerance
        cand = np.flatnonzero(maybe_touch | near)
        # When nearly all pairs are candidates, gathering and scattering the subset costs
        # more than it saves; the full computation gives N / O / Q for the others anyway.
        full = cand.size * 5 >= i.size * 4
        if not full:
            i, j, cen_i, cen_j, maybe_touch = (
                i[cand], j[cand], cen_i[cand], cen_j[cand], maybe_touch[cand]
            )
        refs = reference_frames(np.intp(f), self.window, self._starts[i], self._starts[j])
        ring_rows = refs % (self.window + 1)
        if c is None and points is None:
            cand_touch = maybe_touch  # boxes alone: touch is exactly the box-gap test
        else:
            cloud_seq = None if points is None else {k: [p] for k, p in points.items()}
            cand_touch = touch_from_geometry(
                b[None],
                self.pairs if full else self.pairs[cand],
                self.params.contact_tolerance,
                None if c is None else c[None],
                cloud_seq,
                cache=self._clouds,
                first_frame=f,
            )[0]
        cand_static = static_from_boxes(canon[i], canon[j], cand_touch, self.params)
        gaps = None
        if self._ring_boxes.shape[0]:
            gaps = (
                box_gap(canon[i], canon[j]),
                box_gap(self._ring_boxes[ring_rows, i], self._ring_boxes[ring_rows, j]),
            )
        cand_dynamic = dynamic_from_centres(
            cen_i,
            cen_j,
            self._ring[ring_rows, i],
            self._ring[ring_rows, j],
            cand_touch,
            self.params,
            gaps,
        )
        n_pairs = self.pairs.shape[0]
        if full:
            pair_touch, static, dynamic = cand_touch, cand_static, cand_dynamic
        else:
            pair_touch = np.zeros(n_pairs, dtype=bool)
            pair_touch[cand] = cand_touch
            static = np.full(n_pairs, Symbol.O, dtype=_I8)
            static[cand] = cand_static
            dynamic = np.full(n_pairs, Symbol.Q, dtype=_I8)
            dynamic[cand] = cand_dynamic
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        absent = ~(v[i] & v[j])
        destroyed = self._destroyed[i] | self._destroyed[j]
        self.frame += 1
        return FrameRelations(
            touch=mask_from_presence(touch_symbols(pair_touch), absent, destroyed),
            static=mask_from_presence(static, absent, destroyed),
            dynamic=mask_from_presence(dynamic, absent, destroyed),
        )
