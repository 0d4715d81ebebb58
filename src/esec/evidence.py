"""Relations that hold on any tracker: smoothing, hysteresis, minimum durations and contact
from evidence (the robust form of thesis §4.5; spec-notes "Robust relations").

Every rule is causal, and the batch path (:func:`robust_relations`) and the streaming path
(:class:`RobustTracker`) compute the same elementwise expressions on the same numbers:

* the measured tracker noise σ (:mod:`esec.tracker_noise`) widens the contact tolerance,
  the movement threshold and the distance-change threshold by ``noise_scale · σ``;
* on noisy box recordings the boxes are smoothed by a causal exponential filter of time
  constant ``smoothing_time`` (restarted whenever an object reappears);
* contact, "moves" and Getting close / Moving apart have separate enter and leave
  thresholds (hysteresis): a touch begins at ``contact_tolerance`` and ends beyond
  ``contact_tolerance + contact_release``; moving and GC/MA end below ``movement_release``
  and ``distance_release`` times their thresholds;
* on noisy box recordings a pair within the contact tolerance touches only with evidence:
  one box rests on the other (the contact face is horizontal; a hand's only while the two
  rest relative to each other, ``hand_support``) or the two have moved together
  (``comotion_ratio``), and then until they separate (seen separating: a drop-out of the
  tracker does not end it). Exact boxes, oriented cubes
  and point clouds keep the exact tests;
* a pair's (touch, static, dynamic) triple changes once the new triple has held
  ``min_duration`` seconds (in seconds, so the frame rate does not change the chain).

Movement is measured per object over its own dynamic window (``max(f - K, run start)``),
the distance change per pair over the pair's window as in the thesis path.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, Final, Protocol, cast

import numpy as np
import numpy.typing as npt

from esec.geometry import CloudCache, canonical_boxes, touch_levels_from_geometry
from esec.params import Params
from esec.shaking import SlidingShaking, shaking
from esec.symbols import Symbol
from esec.tracker_noise import NoiseEstimate, NoiseMeter, noise_per_frame

__all__ = [
    "EVIDENCE_NEAR",
    "EVIDENCE_REST",
    "EVIDENCE_SLIDE",
    "EVIDENCE_TOGETHER",
    "EVIDENCE_TOUCH",
    "RobustTracker",
    "bridge_gaps",
    "dwell",
    "ema_alpha",
    "latch",
    "robust_relations",
    "smoothing_gain",
    "support_from_boxes",
]

Codes = npt.NDArray[np.int8]
Bools = npt.NDArray[np.bool_]
Floats = npt.NDArray[np.float64]
Ints = npt.NDArray[np.intp]

_I8: Final = np.int8
_PACK: Final = 32
# Pair-frames per block of the batch path: bounds the memory of the (frames, pairs, 6)
# gathers (a few MB), with calls large enough that their count matters little
# (benchmarks/bench_batch.py: 2^15 about 6 % faster than 2^14).
_BLOCK: Final = 1 << 15
#: Frames before the first second difference: the noise is not measured yet.
_UNMEASURED: Final = 2


class _Obj(Protocol):
    @property
    def id(self) -> str: ...


def ema_alpha(smoothing_time: float, fps: float) -> float:
    """Gain of the exponential smoother ``y += α (x - y)`` with time constant
    ``smoothing_time`` at ``fps`` (1 = no smoothing); the same response at every rate."""
    if smoothing_time <= 0:
        return 1.0
    return 1.0 - math.exp(-1.0 / (smoothing_time * fps))


def smoothing_gain(alpha: float) -> float:
    """How much the smoother lowers white noise: ``sqrt(α / (2 - α))``."""
    return math.sqrt(alpha / (2.0 - alpha))


def latch(on: npt.ArrayLike, off: npt.ArrayLike, initial: npt.ArrayLike | bool = False
          ) -> Bools:
    """Hysteresis over frames (axis 0): the state becomes True where ``on``, False where
    ``off`` (``on`` wins), and otherwise keeps its value; ``initial`` before frame 0."""
    a = np.asarray(on, dtype=np.bool_)
    b = np.asarray(off, dtype=np.bool_)
    if a.shape[0] == 0:
        return a.copy()
    # Each event as 2·frame + on: the running maximum is the last event, its low bit its
    # value (one pass, no gather).
    idx = np.arange(0, 2 * a.shape[0], 2, dtype=np.int32).reshape((-1,) + (1,) * (a.ndim - 1))
    last = np.maximum.accumulate(np.where(a | b, idx + a, np.int32(-1)), axis=0)
    init = np.broadcast_to(np.asarray(initial, dtype=np.bool_), a.shape[1:])
    out: Bools = np.where(last >= 0, (last & 1).astype(np.bool_), init)
    return out


def dwell(codes: npt.ArrayLike, frames: int, at_once: npt.ArrayLike | None = None
          ) -> npt.NDArray[np.int16]:
    """Minimum duration over frames (axis 0): a value is accepted once it has held
    ``frames`` consecutive frames; frame 0 is taken as it is (causal), and so is every
    frame where ``at_once`` is True (a change that needs no confirmation)."""
    r = np.asarray(codes)
    if frames <= 1 or r.shape[0] == 0:
        return r.copy()
    n = r.shape[0]
    # Stable: the last ``frames`` values are equal (a run of at least ``frames``), found
    # with ``frames - 2`` passes over booleans instead of run starts.
    eq = r[1:] == r[:-1]
    run = eq.copy()
    for s in range(1, min(frames - 1, n)):  # passes beyond the rows change nothing
        run[s:] &= eq[:-s]
    stable = np.zeros(r.shape, dtype=np.bool_)
    stable[frames - 1:] = run[frames - 2:]
    if at_once is not None:
        stable |= np.asarray(at_once, dtype=np.bool_)
    stable[0] = True
    if r.dtype == np.int16:
        # Frame in the high bits, the code in the low 16: the running maximum carries the
        # last stable frame's code (one pass, no gather).
        wide: type[np.signedinteger[Any]] = np.int32 if n < (1 << 15) else np.int64
        frame: npt.NDArray[np.signedinteger[Any]] = np.arange(n, dtype=wide)
        low: npt.NDArray[np.signedinteger[Any]] = r.astype(wide)
        key = (frame.reshape((n,) + (1,) * (r.ndim - 1)) << 16) | (low & 0xFFFF)
        last = np.maximum.accumulate(np.where(stable, key, wide(-1)), axis=0)
        out: npt.NDArray[np.int16] = (last & 0xFFFF).astype(np.uint16).view(np.int16)
        return out
    idx = np.arange(n).reshape((n,) + (1,) * (r.ndim - 1))
    last_stable = np.maximum.accumulate(np.where(stable, idx, 0), axis=0)
    out = np.take_along_axis(r, last_stable, axis=0)
    return out


def support_from_boxes(a: npt.ArrayLike, b: npt.ArrayLike) -> Bools:
    """Vertical contact of canonical boxes ``(..., 6)``: their footprints overlap and they
    meet across a horizontal face (the overlap along the up axis is the smallest), i.e. one
    rests on the other. Gravity makes such a contact real without further evidence."""
    a, b = np.broadcast_arrays(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
    return _support(_overlap(np.moveaxis(a, -1, 0), np.moveaxis(b, -1, 0)))


# Boxes in the hot paths are planes ``(6, ...)``: each bound one contiguous array.


def _overlap(a: Floats, b: Floats) -> Floats:
    """Per-axis overlap ``(3, ...)`` of box planes ``(6, ...)`` (negative: their
    separation)."""
    out: Floats = np.minimum(a[3:], b[3:])
    out -= np.maximum(a[:3], b[:3])
    return out


def _support(ov: Floats) -> Bools:
    o0, o1, o2 = ov[0], ov[1], ov[2]
    out: Bools = (o0 > 0) & (o1 > 0) & (o2 <= np.minimum(o0, o1))
    return out


def _rests_in(a: Floats, b: Floats, ov: Floats, margin: Floats) -> Bools:
    """Box planes ``a``, ``b`` (``(6, ...)``, ``ov`` their overlap): one has entered the
    other from above, its bottom inside the other's height by more than ``margin`` and
    its top above the other's top, over overlapping footprints (a blade in what it cuts,
    a spoon in a bowl). Two boxes resting side by side share their bottoms and are not."""
    foot = (ov[0] > 0) & (ov[1] > 0)
    a_in = (a[2] - b[2] > margin) & (a[2] < b[5]) & (a[5] > b[5])
    b_in = (b[2] - a[2] > margin) & (b[2] < a[5]) & (b[5] > a[5])
    out: Bools = foot & (a_in | b_in)
    return out


def _supports(a: Floats, b: Floats, ov: Floats, tol: _Tol, may_arrive: Bools) -> Bools:
    """Support as contact from evidence reads it (``_contact``): one box rests on the
    other or, for pairs without a hand, has entered it from above. The second test is
    made only where contact comes from evidence, the only place support counts."""
    out = _support(ov)
    if np.count_nonzero(tol.evidence):  # (count_nonzero: no reduction's overhead)
        out |= _rests_in(a, b, ov, tol.enter) & ~may_arrive
    return out


def _gap(ov: Floats) -> Floats:
    """:func:`esec.geometry.box_gap` from the overlap: per axis the separation is
    ``max(lo) - min(hi)`` where positive, the larger of box_gap's two cross differences
    (the same floating-point number: rounding is monotone)."""
    sq = np.maximum(-ov, 0.0)
    sq *= sq  # gx * gx, gy * gy, gz * gz in one call (the same products)
    out: Floats = np.sqrt(sq[0] + sq[1] + sq[2])
    return out


def _norm(d: Floats, planes: bool = False) -> Floats:
    """Euclidean norm over the components on the last axis (``planes``: the first)."""
    sq = d * d  # dx * dx, dy * dy, dz * dz in one call (the same products)
    out: Floats = np.sqrt(sq[0] + sq[1] + sq[2] if planes
                          else sq[..., 0] + sq[..., 1] + sq[..., 2])
    return out


def _ranges(cen: Floats, starts: Ints, lags: Sequence[int]) -> list[Floats]:
    """Per frame and object, for each of ``lags``, the largest distance between the centre
    and its centres of the last ``lag`` frames of its visible run (``cen (F, N, 3)``,
    ``starts (F, N)``); NaN where the object is invisible."""
    frames = np.arange(cen.shape[0], dtype=np.intp)[:, None]
    objs = np.arange(cen.shape[1])[None, :]
    out = np.zeros(cen.shape[:2])
    got: dict[int, Floats] = {}
    # A lag beyond the recording reaches no older frame than its first: the ranges stop
    # growing there (and a window of seconds at an absurd fps costs no more than that).
    top = min(max(lags), cen.shape[0])
    # Every run starts at frame 0 (or never): a lag's reference is frame max(f - lag, 0),
    # the centres' planes shifted by the lag (the same differences, without a gather).
    shifted = not np.count_nonzero(starts > 0)
    planes = np.ascontiguousarray(np.moveaxis(cen, -1, 0)) if shifted else cen
    diff = np.empty_like(planes) if shifted else planes
    for lag in range(1, top + 1):
        if shifted:
            np.subtract(planes[:, lag:], planes[:, :-lag], out=diff[:, lag:])
            np.subtract(planes[:, :lag], planes[:, :1], out=diff[:, :lag])
            np.fmax(out, _norm(diff, planes=True), out=out)
        else:
            ref = np.maximum(np.maximum(frames - lag, 0), starts)
            np.fmax(out, _norm(cen - cen[ref, objs]), out=out)
        if lag in lags or lag == top:
            snap = out.copy()
            snap[np.isnan(cen[..., 0])] = np.nan
            got[lag] = snap
    return [got[min(lag, top)] for lag in lags]


def _centres(b: Floats) -> Floats:
    out: Floats = (b[..., :3] + b[..., 3:]) * 0.5
    return out


@dataclass(frozen=True)
class _Tol:
    """Thresholds of one frame (scalars or ``(F, 1)`` columns broadcasting over pairs)."""

    enter: Floats
    leave: Floats
    move_on: Floats
    move_off: Floats
    move_stop: Floats
    noise: Floats
    dist_on: Floats
    dist_off: Floats
    inside: Floats
    far: Floats
    depart: Floats
    hold: Floats
    comove: Floats
    trend: Floats
    reversal: Floats
    reversal_keep: Floats
    oscillation: Floats
    evidence: Bools

    def rows(self, sl: slice) -> _Tol:
        return _Tol(*(getattr(self, f.name)[sl] for f in fields(self)))


def _tolerances(sigma: Floats, evidence: Bools, p: Params) -> _Tol:
    ks = p.noise_scale * sigma
    ds = p.distance_noise_scale * sigma
    # Under the trend rule the window's change is a rate test, widened by the noise as
    # the movement test is; the window rule's ξ is the thesis' (its own noise scale).
    on, off = ((p.trend_rate + ks, p.distance_release * p.trend_rate + ks)
               if p.dynamic_rule == "trend" else
               (p.distance_threshold + ds, p.distance_release * p.distance_threshold + ds))
    return _Tol(
        enter=p.contact_tolerance + ks,
        leave=p.contact_tolerance + p.contact_release + ks,
        move_on=p.movement_threshold + ks,
        move_off=p.movement_release * p.movement_threshold + ks,
        noise=ks,
        move_stop=(p.movement_release * p.movement_threshold * p.stop_window / p.dynamic_window
                   + ks),
        dist_on=on,
        dist_off=off,
        inside=p.inside_margin + ks,
        far=p.contact_tolerance + p.approach_gap + ks,
        depart=p.departure_distance + ks,
        hold=p.contact_tolerance + p.contact_release + p.hold_slack + ks,
        comove=(p.contact_tolerance + p.contact_release + p.reach_comotion + ks
                if p.reach_comotion > 0 else ks * 0.0 - np.inf),
        trend=p.trend_distance + ks,
        reversal=p.trend_reversal + ks,
        reversal_keep=p.trend_reversal / p.distance_release + ks,
        oscillation=p.trend_oscillation + p.oscillation_noise * ks,
        evidence=evidence,
    )


def _extremes(seen: Floats, frames: int, rows: int) -> tuple[Floats, Floats]:
    """Per column, the least and the greatest value of each of the last ``rows`` rows and
    the ``frames - 1`` rows before it (NaN rows, frames a pair was no candidate, do not
    count; a column of NaN only gives +inf and -inf)."""
    from scipy.ndimage import maximum_filter1d, minimum_filter1d

    nan = np.isnan(seen)
    # With mode "nearest" a window longer than the rows sees only repeats of the first:
    # the same extremes as a window of all the rows.
    frames = max(1, min(frames, seen.shape[0]))
    origin = (frames - 1) // 2  # a trailing window: rows f - frames + 1 .. f
    lo = minimum_filter1d(np.where(nan, np.inf, seen), frames, axis=0, origin=origin,
                          mode="nearest")
    hi = maximum_filter1d(np.where(nan, -np.inf, seen), frames, axis=0, origin=origin,
                          mode="nearest")
    return lo[lo.shape[0] - rows:], hi[hi.shape[0] - rows:]


def _trend(cur: Floats, lo: Floats, hi: Floats, tol: _Tol) -> tuple[Bools, Bools]:
    """Whether the distance has risen (fallen) by more than the trend distance since its
    extreme of the trend window."""
    return cur - lo > tol.trend, hi - cur > tol.trend


def _trend_where(seen: Floats, cur: Floats, gc_on: Bools, ma_on: Bools, frames: int,
                 tol: _Tol) -> None:
    """``gc_on &= fall``, ``ma_on &= rise`` (:func:`_trend` over the extremes of the last
    ``frames`` rows of ``seen``, :func:`_extremes`), in place. The extremes matter only
    where a rate test passes: the window filters run over the pairs (columns) that pass
    one somewhere in the rows, each column on its own (the same numbers), as the stream
    reads them only there."""
    hot = np.flatnonzero(np.count_nonzero(gc_on | ma_on, axis=0))
    if hot.size:
        lo, hi = _extremes(seen[:, hot], frames, cur.shape[0])
        rise, fall = _trend(cur[:, hot], lo, hi, tol)
        gc_on[:, hot] &= fall
        ma_on[:, hot] &= rise


def _one_way(delta: Floats, lo: Floats, hi: Floats, tol: _Tol) -> tuple[Bools, Bools]:
    """Whether the distance went one way over the dynamic window, to start a trend and to
    keep one: its range there (``hi - lo``) exceeds its net change ``delta`` by at most
    the reversal tolerance, and to keep it by at most that over ``distance_release`` (the
    hysteresis of the rest of Getting close / Moving apart). A shake or a saw stroke goes
    back and forth within the window and is no trend."""
    back = (hi - lo) - np.abs(delta)
    return back <= tol.reversal, back <= tol.reversal_keep


def _shaking(seen: Floats, step: int, samples: int, rows: int, tol: _Tol,
             need: Bools | None = None) -> Bools:
    """Whether the distance is shaking (:mod:`esec.shaking`), for the last ``rows`` rows of
    ``seen`` (NaN where the pair was no candidate): its samples ``step`` frames apart
    reaching ``samples`` steps back, oldest first. One turn is a strike and back, or a
    lift and a set-down; a shake turns again and again, each leg as long as the last; a
    hand that hesitates and then reaches on leaves the zigzag's legs behind. Samples a
    fixed time apart, so the test is the same at any frame rate. ``need (rows, pairs)``:
    where the answer is read (elsewhere False; default everywhere)."""
    n_pairs = seen.shape[1]
    r, q = np.nonzero(np.ones((rows, n_pairs), dtype=np.bool_) if need is None else need)
    back = (np.arange(samples, -1, -1) * step)[:, None]  # oldest sample first
    k = (seen.shape[0] - rows + r)[None, :] - back
    x = np.where(k >= 0, seen[np.maximum(k, 0), q], np.nan)
    h = np.broadcast_to(tol.oscillation, (rows, n_pairs))[r, q]
    out = np.zeros((rows, n_pairs), dtype=np.bool_)
    # A leg needs the samples to spread by more than h: most pairs do not (at rest, far).
    spread = np.fmax.reduce(x, axis=0) - np.fmin.reduce(x, axis=0)
    wide = np.flatnonzero(spread > h)
    out[r[wide], q[wide]] = shaking(x[:, wide], h[wide])
    return out


def _moves_events(norm: Floats, tol: _Tol, visible: Bools | None, stop: Floats | None = None
                  ) -> tuple[Bools, Bools]:
    """Start and stop of "moves" from how far an object's centre went over its window
    (``norm``) and, with a stop window, over that shorter window (``stop``); ``visible``
    ``None``: every object seen (the stream's common frame: two passes fewer)."""
    on = norm > tol.move_on
    off = ~(norm >= tol.move_off)  # NaN (just appeared) stops
    if visible is not None:
        on &= visible
        off |= ~visible
    if stop is not None:
        # Still over the stop window: stopped, whatever the longer window still holds.
        stopped = stop <= tol.move_stop
        on &= ~stopped
        off |= stopped
    return on, off


class _Frames:
    """The batch form of the state updates: hysteresis over the frames of a block."""

    @staticmethod
    def latch(on: Bools, off: Bools, initial: Bools) -> Bools:
        return latch(on, off, initial)

    @staticmethod
    def before(x: Bools, initial: Bools) -> Bools:
        """Each frame's value of the frame before (``initial`` before the block)."""
        return np.concatenate((initial[None], x[:-1]))


class _Step:
    """The streaming form: one frame, the state of the frame before."""

    @staticmethod
    def latch(on: Bools, off: Bools, initial: Bools) -> Bools:
        out: Bools = on | (initial & ~off)
        return out

    @staticmethod
    def before(x: Bools, initial: Bools) -> Bools:
        return initial


@dataclass(frozen=True)
class _Held:
    """Per-pair states carried from frame to frame: within the contact tolerance (with
    hysteresis), held (contact from evidence), and the arrival token (the pair was apart
    since it last came to rest together)."""

    near: Bools
    held: Bools
    token: Bools


def _free(i: Ints, j: Ints, n: int) -> Callable[[Bools], Bools]:
    """``free(near)`` of :func:`_contact` for pairs ``(i, j)`` of ``n`` objects: per pair
    (the last axis of ``near``, ``(pairs,)`` in the stream, ``(frames, pairs)`` in the
    batch), whether one of its two objects is near no pair's partner at all."""
    def free(near: Bools) -> Bools:
        busy = np.zeros((*near.shape[:-1], n), dtype=np.bool_)
        *lead, k = np.nonzero(near)
        busy[(*lead, i[k])] = True
        busy[(*lead, j[k])] = True
        out: Bools = ~busy[..., i] | ~busy[..., j]
        return out
    return free


def _contact(
    how: type[_Frames] | type[_Step], before: _Held, tol: _Tol, enter: Bools, keep: Bools,
    gap: Floats, support: Bools, dist: Floats, dist_r: Floats, rel: Floats, together: Bools,
    still: Bools, both: Bools, may_arrive: Bools, free: Callable[[Bools], Bools] | None,
    support_at_rest: Bools,
) -> tuple[Bools, _Held]:
    """Touch of a block of pairs (module docstring), the same expressions for every frame
    of the batch (``how`` = :class:`_Frames`) and for one streamed frame (:class:`_Step`;
    the stream reads :func:`_contact_rules` from its table, :class:`_PairCoder`).

    ``rel`` is the norm of the change of the centre offset over the short (rest) window,
    ``dist``/``dist_r`` the centre distance now and at the start of that window; ``still``:
    one of the two has not moved over it; ``free(near)``: one of the two is near nothing
    else (``None``: no contact from co-motion at a distance); ``support_at_rest``: pairs
    whose support counts only while they rest relative to each other (a hand's).

    A hold ends by a departure or a separation, which only frames that show both objects
    can tell: a tracker that loses the hand (or the object) for a while does not end it."""
    near = how.latch(enter & both, ~keep | ~both, before.near)
    reach = None if free is None else (gap <= tol.comove) & free(near)
    return _contact_rules(how, before, near, rel <= tol.move_on, dist - dist_r > tol.depart,
                          gap > tol.far, gap <= tol.hold, reach, support, together, still,
                          both, may_arrive, support_at_rest, tol.evidence)


def _contact_rules(
    how: type[_Frames] | type[_Step], before: _Held, near: Bools, at_rest: Bools,
    departs: Bools, apart: Bools, in_hold: Bools, reach: Bools | None, support: Bools,
    together: Bools, still: Bools, both: Bools, may_arrive: Bools, support_at_rest: Bools,
    evidence: Bools,
) -> tuple[Bools, _Held]:
    """The rules of :func:`_contact` once the pairs are near (with hysteresis) or not and
    its thresholds are tested: ``at_rest`` the offset changed by at most the movement
    threshold over the rest window, ``departs`` the distance grew by more than the
    departure distance, ``apart`` the gap beyond ``far``, ``in_hold`` within the hold,
    ``reach`` within the co-motion reach and one of the two near nothing else (``None``:
    no contact from co-motion at a distance); ``before.near`` is not read."""
    rest = at_rest & both
    depart = departs & still & both
    token = how.latch(both & apart, ~both | (near & rest), before.token)
    had_token = how.before(token, before.token)
    gone = both & (depart | ~in_hold)
    arrive = near & rest & had_token & may_arrive
    start = (near & together) | arrive
    if reach is not None:
        start = start | (together & reach & both)
    held = how.latch(start, gone, before.held)
    supported = near & support & (rest | ~support_at_rest)
    touch: Bools = np.where(evidence, supported | held, near)
    return touch, _Held(near, held, token)


def _comove(dd: Floats, n_i: Floats, n_j: Floats, mov_i: Bools, mov_j: Bools, ratio: float
            ) -> Bools:
    """Both move, and their displacements ``d_i, d_j`` (norms ``n_i, n_j``; ``dd`` the norm
    of ``d_i - d_j``) differ by at most ``ratio`` of the larger: they move together."""
    out: Bools = mov_i & mov_j & (dd <= ratio * np.maximum(n_i, n_j))
    return out


_T_PACKED: Final = np.int16(int(Symbol.T) * _PACK * _PACK)
_N_PACKED: Final = np.int16(int(Symbol.N) * _PACK * _PACK)


def _codes(
    touch: Bools, gc: Bools, ma: Bools, mov_i: Bools, mov_j: Bools, neighbours: Bools,
) -> Codes:
    """Dynamic codes; Q for pairs that are not ``neighbours`` (centres within the
    neighbour radius, or touching)."""
    together = np.where(
        mov_i & mov_j, _I8(Symbol.MT), np.where(mov_i | mov_j, _I8(Symbol.FMT), _I8(Symbol.HT))
    )
    apart = np.where(gc, _I8(Symbol.GC), np.where(ma, _I8(Symbol.MA), _I8(Symbol.S)))
    dyn = np.where(touch, together, apart)
    out: Codes = np.where(neighbours, dyn, _I8(Symbol.Q)).astype(_I8)
    return out


def _packed_codes(
    touch: Bools, static: Codes, dynamic: Codes, absent: Bools, destroyed: Bools
) -> npt.NDArray[np.int16]:
    """The (touch, static, dynamic) triple in one int16 (for the minimum duration), X where
    destroyed, else A where absent (as :func:`esec.relations.mask_from_presence`)."""
    t = np.where(touch, _T_PACKED, _N_PACKED)
    packed = t + static.astype(np.int16) * np.int16(_PACK) + dynamic
    out: npt.NDArray[np.int16] = np.where(
        destroyed, _X_PACKED, np.where(absent, _A_PACKED, packed)
    ).astype(np.int16)
    return out


def _pack(t: Codes, s: Codes, d: Codes) -> npt.NDArray[np.int16]:
    return (t.astype(np.int16) * _PACK + s.astype(np.int16)) * _PACK + d.astype(np.int16)


_CODE: Final = np.arange(_PACK * _PACK * _PACK, dtype=np.int32)
#: Lookup tables from a packed triple to its touch, static and dynamic codes.
_UNPACK: Final = tuple(
    (x % _PACK).astype(_I8) for x in (_CODE // (_PACK * _PACK), _CODE // _PACK, _CODE)
)


#: The three tables side by side: one lookup unpacks a frame's triples.
_UNPACK_ROWS: Final = np.stack(_UNPACK)


def _unpack_step(x: npt.NDArray[np.intp]) -> tuple[Codes, Codes, Codes]:
    """:func:`_unpack` of one streamed frame by one lookup (three rows of one array)."""
    t, s, d = _UNPACK_ROWS.take(x, axis=1)
    return t, s, d


def _unpack(x: npt.NDArray[np.int16]) -> tuple[Codes, Codes, Codes]:
    idx = x.astype(np.intp)  # converted once, not by each of the three lookups
    return _UNPACK[0].take(idx), _UNPACK[1].take(idx), _UNPACK[2].take(idx)


_X_PACKED: Final = np.int16(((int(Symbol.X) * _PACK) + int(Symbol.X)) * _PACK + int(Symbol.X))
_A_PACKED: Final = np.int16(((int(Symbol.A) * _PACK) + int(Symbol.A)) * _PACK + int(Symbol.A))


def _needs_evidence(
    noisy: npt.ArrayLike, size: npt.ArrayLike, unknown: npt.ArrayLike, p: Params
) -> Bools:
    """Contact needs evidence where the measured box-size spread σ_s exceeds
    ``Params.evidence_noise`` (boxes fitted to segments, which grow over a neighbour: there
    an overlap says nothing by itself; rigid trackers keep their box sizes) and in the
    first frames, before the noise has been measured."""
    out: Bools = (p.comotion_ratio > 0) & (
        (np.asarray(noisy, dtype=np.bool_)
         & (np.asarray(size, dtype=np.float64) > p.evidence_noise))
        | np.asarray(unknown, dtype=np.bool_)
    )
    return out


def _run_starts(visible: Bools) -> Ints:
    v = np.asarray(visible, dtype=bool)
    frames = np.arange(v.shape[0], dtype=np.intp)[:, None]
    started = v.copy()
    started[1:] &= ~v[:-1]
    out: Ints = np.maximum.accumulate(np.where(started, frames, -1), axis=0)
    return out


def held_frames(visible: Bools, frames: int) -> tuple[Ints, Bools]:
    """Per frame and object, the frame whose geometry it keeps under :func:`bridge_gaps`
    (its last visible frame) and whether it counts as visible (seen at most ``frames``
    frames ago)."""
    v = np.asarray(visible, dtype=np.bool_)
    idx = np.arange(v.shape[0])[:, None]
    last = np.maximum.accumulate(np.where(v, idx, -1), axis=0)
    ok = (last >= 0) & (idx - last <= max(frames, 0))
    return np.maximum(last, 0), ok


def bridge_gaps(canon: Floats, visible: Bools, frames: int) -> tuple[Floats, Bools]:
    """Drop-outs of at most ``frames`` frames bridged causally: an object missing for up to
    ``frames`` frames keeps its last box and stays visible; a longer absence begins
    ``frames`` frames late (the wait for the minimum duration). ``frames`` 0: unchanged."""
    v = np.asarray(visible, dtype=np.bool_)
    if frames <= 0 or v.shape[0] == 0:
        return canon.copy(), v.copy()
    src, ok = held_frames(v, frames)
    out = np.take_along_axis(canon, src[..., None], axis=0)
    out = np.where(ok[..., None], out, np.nan)
    return out, ok


def _held_geometry(
    boxes: Floats, visible: Bools, frames: int, cubes: Floats | None,
    points: Mapping[int, Sequence[Floats | None]] | None,
) -> tuple[Floats, Floats | None, Mapping[int, Sequence[Floats | None]] | None]:
    """The file boxes (NaN where unseen), oriented cubes and clouds that the exact contact
    tests read, with every bridged drop-out (:func:`bridge_gaps`) keeping the object's
    last seen geometry, as its box does."""
    v = np.asarray(visible, dtype=np.bool_)
    raw = np.where(v[..., None], boxes, np.nan)
    if frames <= 0 or v.shape[0] == 0 or bool(np.all(v)):
        return raw, cubes, points
    src, ok = held_frames(v, frames)
    bridged = ok & ~v
    held = np.take_along_axis(np.asarray(boxes, dtype=np.float64), src[..., None], axis=0)
    raw = np.where(bridged[..., None], held, raw)
    if cubes is not None:
        cu = np.asarray(cubes, dtype=np.float64)
        cubes = np.where(bridged[..., None], np.take_along_axis(cu, src[..., None], axis=0), cu)
    if points is not None:
        held_points: dict[int, Sequence[Floats | None]] = {}
        for q, seq in points.items():
            if 0 <= q < v.shape[1] and bool(np.any(bridged[:len(seq), q])):
                held_points[q] = [seq[int(src[f, q])] if f < v.shape[0] and bridged[f, q]
                                  else c for f, c in enumerate(seq)]
            else:
                held_points[q] = seq
        points = held_points
    return raw, cubes, points


def _ground_indices(objects: Sequence[_Obj]) -> list[int]:
    return [k for k, o in enumerate(objects) if getattr(o, "role", None) == "ground"]


def _may_arrive(objects: Sequence[_Obj], pairs: Ints) -> Bools:
    """Pairs whose contact may begin by arrival: those with a declared hand, or every pair
    when the recording declares none (a camera take whose hands are known by name only).
    An object set down beside another and left there is not touching it."""
    hands = np.array([getattr(o, "role", None) == "hand" for o in objects], dtype=np.bool_)
    if not hands.any():
        return np.ones(pairs.shape[0], dtype=np.bool_)
    out: Bools = hands[pairs[:, 0]] | hands[pairs[:, 1]]
    return out


#: Bits of :attr:`RobustRelations.evidence`, per pair and frame, before the minimum
#: duration: within the contact tolerance (with hysteresis), at rest relative to each other
#: over the rest window, moved relative to each other by more than the departure distance
#: over it while one of the two rested (a slide: no hold), moving together (co-motion
#: over the dynamic window), touching.
EVIDENCE_NEAR: Final = 1
EVIDENCE_REST: Final = 2
EVIDENCE_SLIDE: Final = 4
EVIDENCE_TOGETHER: Final = 8
EVIDENCE_TOUCH: Final = 16


@dataclass(frozen=True, eq=False)
class RobustRelations:
    """Codes ``(F, P)`` of the robust rules and the tracker noise they measured; with
    ``evidence=True``, the contact evidence of every pair-frame (``EVIDENCE_*`` bits, int8),
    which tells when a contact's evidence began (the episodes date contacts by it)."""

    touch: Codes
    static: Codes
    dynamic: Codes
    noise: NoiseEstimate
    evidence: Codes | None = None


def robust_relations(
    objects: Sequence[_Obj],
    boxes: Floats,
    visible: Bools,
    fps: float,
    up: str,
    pairs: Ints,
    starts: Ints,
    absent_destroyed: tuple[Bools, Bools],
    params: Params,
    cubes: Floats | None = None,
    points: Mapping[int, Sequence[Floats | None]] | None = None,
    *,
    evidence: bool = False,
) -> RobustRelations:
    """The robust relations of a whole recording (module docstring for the rules).

    ``boxes (F, N, 6)`` in file coordinates, NaN where invisible; ``starts (F, N)`` the
    first frame of each object's visible run; ``absent_destroyed`` the pair masks.

    Per object and frame the smoothed boxes, centres, window displacements and "moves"
    are computed once; per pair the gap, the centre offset and distance of every frame
    are computed once, in blocks of frames, and the values at a window's reference frame
    are looked up (the last rows of the block before are carried over).
    """
    from esec.relations import static_from_planes

    p = params
    raw_vis = np.asarray(visible, dtype=np.bool_)
    n_frames, n = raw_vis.shape
    raw_canon = canonical_boxes(boxes, up)
    exact_geometry = cubes is not None or points is not None
    sigma, size, exact, est = noise_per_frame(
        raw_canon, raw_vis, fps, p, _ground_indices(objects)
    )
    # Every geometry: a drop-out shorter than the minimum duration can become no event, and
    # unbridged it would restart the object's motion windows (spec-notes "Drop-outs").
    bridge = p.duration_frames(fps) - 1
    canon, vis = bridge_gaps(raw_canon, raw_vis, bridge)
    starts = _run_starts(vis)
    i, j = pairs[:, 0], pairs[:, 1]
    n_pairs = pairs.shape[0]
    destroyed = absent_destroyed[1]
    if p.noise_scale <= 0:
        sigma = np.zeros(n_frames)
        size = np.zeros(n_frames)
        exact = np.ones(n_frames, dtype=np.bool_)
    noisy = ~exact & (not exact_geometry)
    alpha = ema_alpha(p.smoothing_time, fps)
    smooth = _smooth_batch(canon, vis, np.where(noisy, alpha, 1.0))
    eff = np.where(noisy, sigma * smoothing_gain(alpha), 0.0)
    unknown = (np.arange(n_frames) < _UNMEASURED) & (p.noise_scale > 0) & (not exact_geometry)
    tol = _tolerances(eff[:, None], _needs_evidence(noisy, size, unknown, p)[:, None], p)
    # Exact geometry keeps its exact contact tests, but a tracker's jitter on its cubes or
    # clouds still moves their centres: "moves" widens by the measured noise.
    tol_m = (tol if not exact_geometry else
             _tolerances(np.where(exact, 0.0, sigma)[:, None], tol.evidence, p))
    k = p.window_frames(fps)
    kr = p.rest_frames(fps)
    frames = np.arange(n_frames, dtype=np.intp)[:, None]
    objs = np.arange(n)[None, :]
    cen = _centres(smooth)
    disp = cen - cen[np.maximum(np.maximum(frames - k, 0), starts), objs]
    # Planes (components first) of what the pairs gather: contiguous gathers and sums.
    planes = np.ascontiguousarray(np.moveaxis(smooth, -1, 0))
    cen_p = np.ascontiguousarray(np.moveaxis(cen, -1, 0))
    disp_p = np.ascontiguousarray(np.moveaxis(disp, -1, 0))
    norm_w = _norm(disp)
    k_stop = p.stop_frames(fps)
    norm_s: Floats | None = None
    fine = p.movement_measure == "range" or k_stop > 0
    if p.movement_measure == "range":
        got = _ranges(cen, starts, [k, k_stop] if k_stop else [k])
        # A maximum over the window's frames: its noise floor is above one displacement's.
        extra = p.range_noise * tol_m.noise
        norm_m = got[0] - extra
        if k_stop:
            norm_s = got[1] - extra
    else:
        norm_m = norm_w
        if k_stop:
            norm_s = _norm(cen - cen[np.maximum(np.maximum(frames - k_stop, 0), starts), objs])
    norm_r = _norm(cen - cen[np.maximum(np.maximum(frames - kr, 0), starts), objs])
    mov_on, mov_off = _moves_events(norm_m, tol_m, vis, norm_s)
    moving = latch(mov_on, mov_off)
    # Contact from evidence keeps the window's displacement: the range and the stop
    # window read the motion codes (MT / HT / FMT); on camera boxes their finer view of
    # motion would make jitter and pauses change who holds what.
    moving_c = latch(*_moves_events(norm_w, tol, vis)) if fine else moving
    still = norm_r <= tol.move_on
    packed = np.empty((n_frames, n_pairs), dtype=np.int16)
    flags = np.zeros((n_frames, n_pairs), dtype=_I8) if evidence else None
    may_arrive = _may_arrive(objects, pairs)
    # Before the noise is measured every pair needs evidence (it may be a camera), but a
    # hand's rest is not asked for yet: at 2 fps the frame that shows the hand arriving
    # cannot show it at rest.
    support_at_rest = may_arrive[None] & (p.hand_support == "at_rest") & ~unknown[:, None]
    state = _Held(*(np.zeros(n_pairs, dtype=np.bool_) for _ in range(3)))
    gc = ma = np.zeros((1, n_pairs), dtype=np.bool_)
    cache = None if points is None else CloudCache()
    raw, cubes, points = (_held_geometry(boxes, raw_vis, bridge, cubes, points)
                          if exact_geometry else (np.where(raw_vis[..., None], boxes, np.nan),
                                                  cubes, points))
    cols = np.arange(n_pairs)[None, :]
    carry = max(k, kr)
    reach = np.maximum(np.maximum(np.maximum(tol.leave, tol.hold), tol.far), tol.comove)
    free = None if p.reach_comotion <= 0 else _free(i, j, n)
    # The rows of the frames before the block that a window may reach back to.
    back_gap, back_dist = np.zeros((0, n_pairs)), np.zeros((0, n_pairs))
    back_off = np.zeros((3, 0, n_pairs))
    trend_w = p.trend_frames(fps) if p.dynamic_rule == "trend" else 0
    reversal = bool(trend_w) and p.trend_reversal > 0
    # Rows of each pair's distance kept from block to block: the trend window's, and the
    # dynamic window's (its reference frame included) for the back-and-forth test.
    seen_w = max(trend_w, k + 1) if reversal else trend_w
    osc = bool(trend_w) and p.trend_oscillation > 0
    osc_step, osc_n = p.oscillation_samples(fps)
    if osc:
        seen_w = max(seen_w, osc_step * osc_n + 1)
    back_seen = np.zeros((0, n_pairs))
    step = max(1, _BLOCK // max(1, n_pairs))
    for first in range(0, n_frames, step):
        sl = slice(first, min(n_frames, first + step))
        fr = frames[sl]
        bt = tol.rows(sl)
        block = planes[:, sl]
        now_i, now_j = block[:, :, i], block[:, :, j]
        ov = _overlap(now_i, now_j)
        gap = _gap(ov)
        c_blk = cen_p[:, sl]
        off = c_blk[:, :, i] - c_blk[:, :, j]
        dist = _norm(off, planes=True)
        ext_gap = np.concatenate((back_gap, gap))
        ext_dist = np.concatenate((back_dist, dist))
        ext_off = np.concatenate((back_off, off), axis=1)
        base = first - back_gap.shape[0]
        s_ij = np.maximum(starts[sl, i], starts[sl, j])
        at_w = _reference(np.maximum(fr - k, 0), s_ij, base, cols)
        at_r = _reference(np.maximum(fr - kr, 0), s_ij, base, cols)
        back_gap, back_dist = ext_gap[-carry:], ext_dist[-carry:]
        back_off = ext_off[:, -carry:]
        both = vis[sl, i] & vis[sl, j]
        if exact_geometry:
            bp = None if points is None else {q: seq[sl] for q, seq in points.items()}
            bc = None if cubes is None else cubes[sl]
            enter, keep = touch_levels_from_geometry(
                raw[sl], pairs, (p.contact_tolerance, p.contact_tolerance + p.contact_release),
                bc, bp, cache=cache, first_frame=first)
        else:
            enter = gap <= bt.enter
            keep = gap <= bt.leave
        mi, mj = moving[sl, i], moving[sl, j]
        nw = norm_w[sl]
        d_blk = disp_p[:, sl]
        dd = _norm(d_blk[:, :, i] - d_blk[:, :, j], planes=True)
        together = _comove(dd, nw[:, i], nw[:, j], moving_c[sl, i], moving_c[sl, j],
                           p.comotion_ratio)
        rel = _norm(off - ext_off[(slice(None), *at_r)], planes=True)
        touch, state = _contact(
            _Frames, state, bt, enter, keep, gap, _supports(now_i, now_j, ov, bt, may_arrive),
            dist, ext_dist[at_r], rel, together, still[sl, i] | still[sl, j], both,
            may_arrive, free, support_at_rest[sl],
        )
        if flags is not None:
            rest = (rel <= bt.move_on) & both
            slide = (rel > bt.depart) & (still[sl, i] | still[sl, j]) & both
            flags[sl] = (state.near * EVIDENCE_NEAR + rest * EVIDENCE_REST
                         + slide * EVIDENCE_SLIDE + together * EVIDENCE_TOGETHER
                         + touch * EVIDENCE_TOUCH)
        within = dist <= p.neighbour_radius
        neighbours = within | touch
        static = static_from_planes(now_i, now_j, touch, p, bt.inside, overlap=ov,
                                    near=neighbours)
        ref_value = ext_gap if p.dynamic_distance == "gap" else ext_dist
        cur = gap if p.dynamic_distance == "gap" else dist
        delta = cur - ref_value[at_w]
        # Beyond the neighbour radius and every contact threshold a pair is Q and keeps
        # no Getting close / Moving apart state (the stream skips such pairs).
        cand = both & (within | (gap <= reach[sl]))
        gc_off, ma_off = ~(delta <= -bt.dist_off) | ~cand, ~(delta >= bt.dist_off) | ~cand
        if trend_w:
            ext_seen = np.concatenate((back_seen, np.where(cand, cur, np.nan)))
            back_seen = ext_seen[max(0, ext_seen.shape[0] - (seen_w - 1)):]
            gc_on, ma_on = (delta < -bt.dist_on) & cand, (delta > bt.dist_on) & cand
            _trend_where(ext_seen, cur, gc_on, ma_on, trend_w, bt)
            if reversal:
                lo_k, hi_k = _extremes(ext_seen, k + 1, cur.shape[0])
                may_start, may_go_on = _one_way(delta, lo_k, hi_k, bt)
                gc_on &= may_start
                ma_on &= may_start
                gc_off |= ~may_go_on
                ma_off |= ~may_go_on
            if osc:
                # Read only where it changes something: where a trend may start or go on.
                need = gc_on | ma_on | ~gc_off | ~ma_off
                shaking = _shaking(ext_seen, osc_step, osc_n, cur.shape[0], bt, need)
                gc_on &= ~shaking
                ma_on &= ~shaking
                gc_off |= shaking
                ma_off |= shaking
        else:
            gc_on, ma_on = (delta < -bt.dist_on) & cand, (delta > bt.dist_on) & cand
        gc = latch(gc_on, gc_off, gc[-1])
        ma = latch(ma_on, ma_off, ma[-1])
        state = _Held(state.near[-1], state.held[-1], state.token[-1])
        dynamic = _codes(touch, gc, ma, mi, mj, neighbours)
        packed[sl] = _packed_codes(touch, static, dynamic, ~both, destroyed[sl])
    # Present, absent or destroyed: a change between them is taken at once (absent to
    # destroyed too: a fragment's pair with its parent is X from the cut, as the parent's
    # other pairs are; X wins over A).
    presence = np.where(destroyed, np.int8(2), (~vis[:, i] | ~vis[:, j]).astype(np.int8))
    changes = np.zeros(presence.shape, dtype=np.bool_)
    changes[1:] = presence[1:] != presence[:-1]
    t, s, d = _unpack(dwell(packed, p.duration_frames(fps), changes))
    return RobustRelations(t, s, d, est, flags)


def _reference(ref: Ints, s_ij: Ints, base: int, cols: Ints
               ) -> tuple[Ints, Ints] | tuple[Ints]:
    """The index of each pair's window reference ``max(ref, s_ij)`` (``ref (F, 1)`` the
    frame a window reaches back to, ``s_ij (F, P)`` the pair's visible-run start) into
    arrays whose first row is frame ``base``: rows only (a cheap gather) when no run
    started inside a window, else row and column per pair."""
    if not np.any(s_ij > ref):
        return (ref[:, 0] - base,)
    return np.maximum(ref, s_ij) - base, cols


def _smooth_batch(canon: Floats, visible: Bools, alphas: Floats) -> Floats:
    """The causal smoother over all frames (restarted at every visible-run start): per run,
    scipy's ``lfilter`` where the gain is constant; frame by frame where it changes (the
    noise window), exactly as :class:`_Smoother` does."""
    out = np.full_like(canon, np.nan)
    sm = _Smoother(canon.shape[1])
    n_frames = canon.shape[0]
    f = 0
    # Frames at the start while the gain may change: one at a time.
    changing = np.flatnonzero(alphas != alphas[-1]) if n_frames else np.zeros(0, np.intp)
    head = int(changing[-1]) + 1 if changing.size else 0
    while f < min(head, n_frames):
        out[f] = sm.push(canon[f], visible[f], float(alphas[f]))
        f += 1
    if f >= n_frames:
        return out
    a = float(alphas[-1])
    if a >= 1.0:
        out[f:] = np.where(visible[f:, :, None], canon[f:], np.nan)
        return out
    # Imported here: scipy.signal costs every command a second at start-up.
    from scipy.signal import lfilter

    # The rest with one gain: lfilter per object and visible run, seeded with the state.
    for o in range(canon.shape[1]):
        v = visible[f:, o]
        if not v.any():
            continue
        pad = np.concatenate(([False], v, [False])).astype(np.int8)
        d = np.diff(pad)
        run_a = np.flatnonzero(d == 1)
        run_b = np.flatnonzero(d == -1)
        for r0, r1 in zip(run_a, run_b, strict=True):
            g0, g1 = f + int(r0), f + int(r1)
            x = canon[g0:g1, o]
            if r0 == 0 and sm.active[o]:
                y0 = sm.state[o]
                seg, _ = lfilter([a], [1.0, a - 1.0], x, axis=0, zi=((1.0 - a) * y0)[None])
            else:
                seg = x.copy()
                if x.shape[0] > 1:
                    rest, _ = lfilter(
                        [a], [1.0, a - 1.0], x[1:], axis=0, zi=((1.0 - a) * x[0])[None]
                    )
                    seg[1:] = rest
            out[g0:g1, o] = seg
    return out


class _Smoother:
    """Streaming exponential smoother of ``(N, 6)`` boxes, restarted when an object
    reappears. ``y_f = α x_f + (1 - α) y_{f-1}``, written as scipy's direct form."""

    def __init__(self, n: int) -> None:
        self.state = np.zeros((n, 6))
        self.active = np.zeros(n, dtype=np.bool_)
        self._all_active = n == 0  # every object seen in the frame before

    def push(self, boxes: Floats, visible: Bools, alpha: float, all_visible: bool | None = None
             ) -> Floats:
        """``all_visible``: whether ``visible`` is all True, if the caller knows."""
        if all_visible is None:
            all_visible = bool(visible.all())
        if all_visible and self._all_active:
            # Every object seen now and before: the masks below select y (or the boxes).
            out = (alpha * boxes + (1.0 - alpha) * self.state) if alpha < 1.0 else boxes.copy()
            self.state = out
            return out
        out = np.where(visible[:, None], boxes, np.nan)
        if alpha < 1.0:
            # One step of lfilter([α], [1, α - 1]) with the state as its initial
            # condition: α x + (1 - α) y, the very products and sum it forms.
            y = alpha * boxes + (1.0 - alpha) * self.state
            out = np.where((visible & self.active)[:, None], y, out)
        self.state = np.where(visible[:, None], out, self.state)
        self.active = visible.copy()
        self._all_active = all_visible
        return out


def _free_step(i: Ints, j: Ints, n: int) -> Callable[[Bools], Bools]:
    """:func:`_free` of one streamed frame (``near (pairs,)``): the same booleans with
    fewer and cheaper gathers (per-call cost dominates at a frame's few pairs)."""
    def free(near: Bools) -> Bools:
        busy = np.zeros(n, dtype=np.bool_)
        k = near.nonzero()[0]
        busy[i.take(k)] = True
        busy[j.take(k)] = True
        out: Bools = ~(busy.take(i) & busy.take(j))
        return out
    return free


_TN_PACKED: Final = np.array([_N_PACKED, _T_PACKED], dtype=np.int16)


def _packed_step(touch: Bools, static: Codes, dynamic: Codes) -> npt.NDArray[np.int16]:
    """:func:`_packed_codes` of present pairs (no A, no X) in fewer passes: the same
    integers (``t + s·32 + d``, exact in int16)."""
    out = static.astype(np.int16)
    out *= np.int16(_PACK)
    out += dynamic
    out += _TN_PACKED.take(touch.view(np.uint8))
    return out


#: Rows of :class:`_PairCoder`'s buffer after the static conditions: the motion codes'
#: (within the neighbour radius, Getting close, Moving apart, "moves" of each of the two
#: objects), then :func:`_contact_rules`' (near, at rest, departs, apart, within the hold,
#: within the co-motion reach, near nothing else, support, moving together, one still, both
#: seen, may arrive, support only at rest, token and hold of the frame before).
_MOTION_BITS: Final = 5
_CONTACT_BITS: Final = 15


_CoderTables = tuple[npt.NDArray[np.int32], tuple[npt.NDArray[np.int32], ...], Bools, Bools,
                     npt.NDArray[np.int16], npt.NDArray[np.int32]]
_CODER_TABLES: dict[str, _CoderTables] = {}


def _coder_tables(around: str) -> _CoderTables:
    """:class:`_PairCoder`'s weights and tables under ``Params.around`` (built once)."""
    got = _CODER_TABLES.get(around)
    if got is not None:
        return got
    from esec.relations import STATIC_BITS, static_category_table, static_of_category

    m0, c0 = STATIC_BITS, STATIC_BITS + _MOTION_BITS
    weights = np.zeros((3, c0 + _CONTACT_BITS), dtype=np.int32)
    weights[0, :m0] = 1 << np.arange(STATIC_BITS)
    # The contact code (touch, held, token: 3 bits) is added to the motion index.
    weights[1, m0:c0] = 8 << np.arange(_MOTION_BITS)
    weights[2, c0:] = 1 << np.arange(_CONTACT_BITS)
    k = np.arange(1 << _CONTACT_BITS)
    (near, at_rest, departs, apart, in_hold, in_reach, free, support, together, still,
     both, may_arrive, at_rest_only, token0, held0) = (
        (k >> b) & 1 == 1 for b in range(_CONTACT_BITS))
    # Per evidence (one per frame), the contact code of every combination.
    contact = []
    for evidence in (False, True):
        touch, after = _contact_rules(
            _Step, _Held(near, held0, token0), near, at_rest, departs, apart, in_hold,
            in_reach & free, support, together, still, both, may_arrive, at_rest_only,
            np.array(evidence))
        contact.append(touch * np.int32(1) + after.held * np.int32(2)
                       + after.token * np.int32(4))
    code = np.arange(8)
    held, token = (code >> 1) & 1 == 1, (code >> 2) & 1 == 1
    # Per static category, motion index and contact code, the packed triple.
    combos = 8 << _MOTION_BITS
    cat, k = np.divmod(np.arange(6 * combos), combos)
    touch = k & 1 == 1
    within, gc, ma, mi, mj = ((k >> (3 + b)) & 1 == 1 for b in range(_MOTION_BITS))
    nb = within | touch
    static = static_of_category(cat, nb, touch, around)
    triples = _packed_step(touch, static, _codes(touch, gc, ma, mi, mj, nb))
    category = static_category_table().astype(np.int32) * np.int32(combos)
    tables = (weights, tuple(contact), held, token, triples, category)
    for x in (weights, *contact, held, token, triples, category):
        x.setflags(write=False)
    _CODER_TABLES[around] = tables
    return tables


class _PairCoder:
    """The end of a streamed frame for its pairs: contact (:func:`_contact_rules`) and the
    packed (touch, static, dynamic) triple (the integers of :func:`_packed_step` of
    :func:`esec.relations.static_from_planes` and :func:`_codes`), from their conditions
    written as rows of one boolean buffer. One product with the rows' powers of two gives
    three indices per pair (the static conditions', :func:`esec.relations.static_bits`,
    the motion's and the contact rules'), lookups the rest: tables computed once by the
    very functions of the expressions on every combination. About forty numpy calls
    instead of the expressions' hundred and twenty, which a frame's few pairs pay per
    call, not per pair."""

    def __init__(self, around: str) -> None:
        from esec.relations import STATIC_BITS

        self._n_static = STATIC_BITS
        self._rows = STATIC_BITS + _MOTION_BITS + _CONTACT_BITS
        (self._weights, self._contact, self._held, self._token, self._triples,
         self._category) = _coder_tables(around)
        self._buffers: dict[int, Bools] = {}

    def buffer(self, n: int) -> Bools:
        """The buffer of ``n`` pairs (reused from frame to frame): rows ``(rows, n)``."""
        buf = self._buffers.get(n)
        if buf is None:
            buf = self._buffers[n] = np.empty((self._rows, n), dtype=np.bool_)
        return buf

    def __call__(
        self, ab: Floats, ov: Floats, tol: _Tol, within: Bools, gc: Bools, ma: Bools,
        moving: Bools, ic: Ints, jc: Ints, near: Bools, rel: Floats, grown: Floats,
        gap: Floats, free: Bools | None, support: Bools, together: Bools, still: Bools,
        both: Bools, may_arrive: Bools, at_rest_only: Bools, before: _Held,
    ) -> tuple[npt.NDArray[np.int16], _Held]:
        """The packed triples and the pairs' states. Planes ``ab (6, 2, P)`` of the pairs'
        two boxes, ``ov`` their overlap, ``tol`` the frame's thresholds; per pair within the
        neighbour radius, GC, MA; per object ``moving``, gathered at the pairs' objects
        ``ic``, ``jc``; the arguments of :func:`_contact_rules` before their thresholds:
        ``rel`` (the offset's change over the rest window), ``grown`` (the distance's),
        ``gap``, and ``free`` (near nothing else; ``None``: no contact from co-motion)."""
        from esec.relations import static_bits

        buf = self.buffer(near.shape[0])
        static_bits(ab, ov, tol.inside, buf)
        k = self._n_static
        buf[k] = within
        buf[k + 1] = gc
        buf[k + 2] = ma
        moving.take(ic, out=buf[k + 3])
        moving.take(jc, out=buf[k + 4])
        k += _MOTION_BITS
        buf[k] = near
        np.less_equal(rel, tol.move_on, out=buf[k + 1])
        np.greater(grown, tol.depart, out=buf[k + 2])
        np.greater(gap, tol.far, out=buf[k + 3])
        np.less_equal(gap, tol.hold, out=buf[k + 4])
        np.less_equal(gap, tol.comove, out=buf[k + 5])
        buf[k + 6] = False if free is None else free
        buf[k + 7] = support
        buf[k + 8] = together
        buf[k + 9] = still
        buf[k + 10] = both
        buf[k + 11] = may_arrive
        buf[k + 12] = at_rest_only
        buf[k + 13] = before.token
        buf[k + 14] = before.held
        idx = self._weights @ buf
        code = self._contact[int(tol.evidence)].take(idx[2])
        key = self._category.take(idx[0])
        key += idx[1]
        key += code
        out: npt.NDArray[np.int16] = self._triples.take(key)
        return out, _Held(near, self._held.take(code), self._token.take(code))


@dataclass(eq=False)
class _Quiet:
    """The states of the computed pairs ``pairs`` in quiet frames (see
    :meth:`RobustTracker.push`): held, GC/MA, the minimum duration's run, last triple and
    accepted triple. Only they change there, so they are kept apart from the arrays of
    every pair (no gather and scatter per frame) until the quiet frames end."""

    pairs: Ints
    held: _Held
    gc: Bools
    ma: Bools
    run: npt.NDArray[np.int64]
    last: npt.NDArray[np.int16]
    out: npt.NDArray[np.intp]


def _read_only(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
    a.setflags(write=False)
    return a


class RobustTracker:
    """Streaming form of :func:`robust_relations`: ``push`` one frame's boxes (file
    coordinates, NaN rows invisible) returns its ``(touch, static, dynamic)`` codes.

    Per object, ring buffers keep the smoothed boxes and centres of the dynamic window;
    per pair, rings keep the gap, centre offset and distance of the same frames, so that a
    window's reference values are read, not recomputed (the very numbers: the same
    expressions on the same boxes, computed at that frame). Pairs whose outcome is fixed
    (centres beyond the neighbour radius and gap beyond every contact threshold: N, O, Q,
    not near, not held, no GC/MA state) are found with one centre-distance bound and skip
    all other work, so that the cost follows the pairs that are neighbours; when most pairs
    are, all are computed at once (the same numbers). At a frame's few pairs the cost is
    the number of numpy calls, not their size: while every object is seen and no run
    started inside a window, the masks and per-pair reference rows are skipped (they would
    select everything).
    """

    def __init__(
        self, objects: Sequence[_Obj], fps: float, up: str, pairs: Ints, params: Params,
    ) -> None:
        p = params
        self.p = p
        self.up = up
        self.pairs = pairs
        n = len(objects)
        self.n = n
        self.window = p.window_frames(fps)
        self.rest = p.rest_frames(fps)
        self._range = p.movement_measure == "range"
        self.stop = p.stop_frames(fps)
        self.alpha = ema_alpha(p.smoothing_time, fps)
        self.meter = NoiseMeter(fps, p, _ground_indices(objects))
        self.smoother = _Smoother(n)
        n_pairs = pairs.shape[0]
        w = self.window + 1
        self._i, self._j = pairs[:, 0].copy(), pairs[:, 1].copy()
        self._objs = np.arange(n)
        self._box_ring = np.full((w, n, 6), np.nan)
        self._centre_ring = np.full((w, n, 3), np.nan)
        # Per pair and frame of the window: gap, centre offset, centre distance, and which
        # pairs that frame computed (None: none yet).
        self._gap_ring = np.full((w, n_pairs), np.nan)
        self._off_ring = np.full((w, 3, n_pairs), np.nan)  # planes: components first
        self._dist_ring = np.full((w, n_pairs), np.nan)
        self._ring_pairs: list[slice | Ints | None] = [None] * w
        self._refs = np.zeros((2, n), dtype=np.intp)
        self._starts = np.full(n, -1, dtype=np.intp)
        self._pair_starts: Ints | None = None  # max of the two run starts, per pair
        self._latest_start = -1
        self._was = np.zeros(n, dtype=np.bool_)
        self._was_all = n == 0
        self._since_zero = False
        self._seen_all = _read_only(np.ones(n, dtype=np.bool_))
        self._both_all = _read_only(np.ones(n_pairs, dtype=np.bool_))
        self._no_pairs = _read_only(np.zeros(n_pairs, dtype=np.bool_))
        self._moving = np.zeros(n, dtype=np.bool_)
        self._moving_c = self._moving
        self._fine = self._range or self.stop > 0
        # Per ring row (this frame's): how many frames back each row is, and the rows of
        # the stop window.
        self._ages = [((r - np.arange(w)) % w)[:, None] for r in range(w)]
        self._stop_rows = [np.flatnonzero(a[:, 0] <= self.stop) for a in self._ages]
        self._state = _Held(*(np.zeros(n_pairs, dtype=np.bool_) for _ in range(3)))
        self._may_arrive = _may_arrive(objects, pairs)
        self._support_at_rest = self._may_arrive & (p.hand_support == "at_rest")
        self._gc = np.zeros(n_pairs, dtype=np.bool_)
        self._ma = np.zeros(n_pairs, dtype=np.bool_)
        # The trend rule's last frames of each pair's distance (NaN where the pair was no
        # candidate), as the batch path's ``seen``.
        self._trend_w = p.trend_frames(fps) if p.dynamic_rule == "trend" else 0
        self._reversal = bool(self._trend_w) and p.trend_reversal > 0
        # Rows kept: the trend window's and, for the back-and-forth test, the dynamic
        # window's with its reference frame (as the batch path's ``seen_w``).
        self._seen_w = max(self._trend_w, self.window + 1) if self._reversal else self._trend_w
        # And the shaking test's samples (as the batch path's).
        self._osc = bool(self._trend_w) and p.trend_oscillation > 0
        self._osc_step, self._osc_n = p.oscillation_samples(fps)
        # The shaking test's zigzags, carried from frame to frame (the ring's rows are
        # read only where the tolerance changed within the window: the noise window).
        self._shaking = (SlidingShaking(self._osc_step, self._osc_n, n_pairs)
                         if self._osc else None)
        if self._osc:
            self._seen_w = max(self._seen_w, self._osc_step * self._osc_n + 1)
        self._seen_ring = np.full((self._seen_w, n_pairs), np.nan)
        # Per ring row (this frame's): the rows of the trend window, when the ring is longer.
        self._trend_rows = None if self._seen_w == self._trend_w else [
            ((r - np.arange(self._trend_w)) % self._seen_w)[:, None] for r in range(self._seen_w)]
        # Codes of a pair beyond every threshold: N, O, Q.
        self._far_codes = np.full(n_pairs, _N_PACKED + np.int16(
            int(Symbol.O) * _PACK + int(Symbol.Q)), dtype=np.int16)
        self._all = n_pairs <= 64  # few pairs: bounding them costs more than it saves
        # The pairs computed in the frame before (None: all) and their per-pair constants.
        self._prev_c: Ints | None = None
        # The bound's inputs and answers of the frame before (see _candidates).
        self._bound_boxes: Floats | None = None
        self._bound_reach = 0.0
        self._bound_hit = np.zeros(n_pairs, dtype=np.bool_)
        self._half = np.zeros(n)  # per object, half its box diagonal (of _bound_boxes)
        # Per object the centre of _bound_boxes, how far it went since its pairs were last
        # bounded and how far it may go before they must be (see _allow), and the answer.
        self._bound_cen = np.zeros((n, 3))
        self._travel = np.zeros(n)
        self._allowed = np.full(n, -np.inf)
        self._bound_c: slice | Ints = slice(None)
        self._pairs_of = [np.flatnonzero((self._i == o) | (self._j == o)) for o in range(n)]
        # Per object, the other object of each of its pairs (the order of _pairs_of).
        self._partners = [np.where(self._i.take(k) == o, self._j.take(k), self._i.take(k))
                          for o, k in enumerate(self._pairs_of)]
        self._per_c: tuple[Ints, Ints, Ints, Ints, Bools, Bools] | None = None
        self._calm_since = 0
        self._dwell_frames = p.duration_frames(fps)
        self._last: npt.NDArray[np.int16] | None = None
        self._last_presence = np.zeros(n_pairs, dtype=np.bool_)
        self._run = np.zeros(n_pairs, dtype=np.int64)
        # The accepted packed triples (intp: the index type of the lookups that unpack them).
        self._out = np.zeros(n_pairs, dtype=np.intp)
        self._clouds = CloudCache()
        self._since = np.full(n, 1 << 30, dtype=np.int64)
        self._held_box = np.full((n, 6), np.nan)
        # The exact contact tests' geometry of each object's last visible frame (drop-outs).
        self._held_raw = np.full((n, 6), np.nan)
        self._held_cube = np.full((n, 10), np.nan)
        self._held_cloud: dict[int, Floats | None] = {}
        self._tols: dict[tuple[float, bool], tuple[_Tol, float]] = {}
        self._coder = _PairCoder(p.around)
        self._quiet: _Quiet | None = None
        self.frame = 0

    @property
    def noise(self) -> NoiseEstimate:
        return self.meter.estimate

    def _tolerance(self, eff: float, evidence: bool) -> tuple[_Tol, float]:
        """The frame's thresholds and the largest gap at which a pair can be near or held
        (cached: after the noise window they no longer change)."""
        key = (eff, evidence)
        got = self._tols.get(key)
        if got is None:
            tol = _tolerances(np.float64(eff), np.bool_(evidence), self.p)  # type: ignore[arg-type]
            got = (tol, max(float(tol.leave), float(tol.hold), float(tol.far),
                            float(tol.comove)))
            self._tols[key] = got
        return got

    def _spread_max(self, spread: Floats, f: int, row: int, frames: int, rows: Ints | None,
                    extra: Floats, v: Bools, v_all: bool) -> Floats:
        """Per object the largest of ``spread (ring rows, N)`` over the last ``frames``
        frames of its visible run (``rows``: those ring rows, ``None`` all), less
        ``extra``; NaN where not seen. While every run reaches back over the window the
        rows are taken whole (this frame's row gives the 0), else masked by age."""
        if self._latest_start <= f - frames:
            out = (spread if rows is None else spread.take(rows, axis=0)).max(axis=0) - extra
        else:
            run = (f - self._starts)[None, :]
            out = np.where(self._ages[row] <= np.minimum(frames, run), spread, 0.0
                           ).max(axis=0) - extra
        return out if v_all else np.where(v, out, np.nan)

    def _ring_has(self, row: int, c: slice | Ints) -> bool:
        """Whether the pair rings' ``row`` holds every pair of ``c`` (that frame computed
        them)."""
        had = self._ring_pairs[row]
        if had is None:
            return False
        if isinstance(had, slice):
            return True
        if isinstance(c, slice):
            return False
        return had is c or (had.size == c.size and had.tobytes() == c.tobytes())

    def _candidates(self, smooth: Floats, cen: Floats, reach: float) -> slice | Ints:
        """The pairs that may be neighbours or near (``slice(None)``: most pairs, all).

        The bound of a pair whose two boxes are the very ones of the frame before gives
        the answer it gave then: only the pairs of objects that moved are bounded again
        (all pairs when many moved or the reach changed). Nor need they be while each
        moved by less than its allowance (:meth:`_allow`): the bound's two sides are then
        too far apart for the motion to swap them, and the answer is the one before."""
        i, j = self._i, self._j
        before = self._bound_boxes
        k: Ints | None = None
        moved: Ints | None = None
        if before is not None and reach == self._bound_reach:
            moved = (smooth != before).any(axis=1).nonzero()[0]  # NaN rows count as moved
            # The bound reads a box's centre and half diagonal only: their changes since
            # the frame before add up, per object, to how far it may have gone.
            travel, allowed = self._travel, self._allowed
            unsafe: list[int] = []
            if moved.size <= 2:  # (a hand and what it pushes: fewer calls one by one)
                for o in moved.tolist():
                    lx, ly, lz, hx, hy, hz = smooth[o].tolist()
                    ex, ey, ez = hx - lx, hy - ly, hz - lz
                    half_o = 0.5 * math.sqrt(ex * ex + ey * ey + ez * ez)
                    cx, cy, cz = cen[o].tolist()
                    px, py, pz = self._bound_cen[o].tolist()
                    dx, dy, dz = cx - px, cy - py, cz - pz
                    travel[o] += (math.sqrt(dx * dx + dy * dy + dz * dz)
                                  + abs(half_o - self._half[o]))
                    self._half[o] = half_o
                    if not travel[o] < allowed[o]:  # (NaN: not seen, never within)
                        unsafe.append(o)
            else:  # the same numbers for many (a tracker's jitter moves every box)
                box = smooth.take(moved, axis=0)
                half_m = 0.5 * _norm(box[:, 3:] - box[:, :3])
                step = _norm(cen.take(moved, axis=0) - self._bound_cen.take(moved, axis=0))
                step += np.abs(half_m - self._half.take(moved))
                self._half[moved] = half_m
                travel[moved] += step
                unsafe = moved[~(travel.take(moved) < allowed.take(moved))].tolist()
            self._bound_boxes, self._bound_cen = smooth, cen
            if not unsafe:
                return self._bound_c
            moved = np.array(unsafe, dtype=np.intp)
            if moved.size == 1:
                k = self._pairs_of[int(moved[0])]
            elif moved.size * 4 < self.n:
                k = np.concatenate([self._pairs_of[o] for o in unsafe])
            else:
                moved = None
        self._bound_boxes, self._bound_reach, self._bound_cen = smooth, reach, cen
        radius = self.p.neighbour_radius
        if moved is not None and moved.size == 1:
            # One object moved (a hand among resting objects): its half diagonal (set
            # above), the others' kept, and its pairs' bounds from its partners' rows (the
            # same numbers: the centre offset's sign does not change its square).
            o = int(moved[0])
            q = self._partners[o]
            d = cen.take(q, axis=0) - cen[o]
            bound = self._half.take(q)
            bound += self._half[o]
        else:
            ik, jk = (i, j) if k is None else (i.take(k), j.take(k))
            # Centres further apart than the radius and than the two half diagonals plus
            # the reach cannot be neighbours nor near (|c_i - c_j| <= h_i + gap + h_j).
            half = self._half = 0.5 * _norm(smooth[:, 3:] - smooth[:, :3])
            d = cen.take(ik, axis=0) - cen.take(jk, axis=0)
            bound = half.take(ik) + half.take(jk)
        bound += reach
        np.maximum(bound, radius, out=bound)
        sq = d * d
        bound *= 1 + 1e-9
        sq_sum = sq[:, 0] + sq[:, 1] + sq[:, 2]
        hit = sq_sum <= bound * bound
        if k is None:
            self._bound_hit = hit
        else:
            self._bound_hit[k] = hit
        self._allow(moved, k, sq_sum, bound)
        c = self._bound_hit.nonzero()[0]
        out: slice | Ints = slice(None) if c.size * 5 >= 4 * i.size else c
        self._bound_c = out
        return out

    def _allow(self, moved: Ints | None, k: Ints | None, sq_sum: Floats, bound: Floats
               ) -> None:
        """The objects' allowances after bounding their pairs (``moved``: those objects,
        ``None`` all; ``k`` the pairs bounded, ``None`` all): a pair's answer cannot
        change while its two objects have gone, together, less than half the distance
        between the bound's two sides (the centre distance and the bound each change by
        at most the centres' and half diagonals' changes), less a millionth of the bound
        for the rounding. Each object gets a quarter of it from every pair bounded, its
        travel counted from 0 when its own pairs are (NaN boxes: no allowance)."""
        allowance = np.abs(np.sqrt(sq_sum) - bound)
        allowance -= 1e-6 * bound
        allowance *= 0.25
        allowance[np.isnan(allowance)] = -np.inf
        travel, allowed = self._travel, self._allowed
        if moved is None:
            travel[:] = 0.0
            allowed[:] = np.inf
            np.minimum.at(allowed, self._i, allowance)
            np.minimum.at(allowed, self._j, allowance)
        elif moved.size == 1:
            o = int(moved[0])
            q = self._partners[o]
            travel[o] = 0.0
            allowed[o] = allowance.min()
            allowed[q] = np.minimum(allowed.take(q), travel.take(q) + allowance)
        else:
            assert k is not None
            travel[moved] = 0.0
            allowed[moved] = np.inf
            np.minimum.at(allowed, self._i.take(k), travel.take(self._i.take(k)) + allowance)
            np.minimum.at(allowed, self._j.take(k), travel.take(self._j.take(k)) + allowance)

    def _hold_geometry(
        self, seen: Bools, boxes: Floats, cubes: Floats | None,
        points: Mapping[int, Floats | None] | None, bridged: Bools | None = None,
    ) -> tuple[Floats, Floats | None, Mapping[int, Floats | None] | None]:
        """Keep the seen objects' file boxes, cubes and clouds; where ``bridged`` (a drop-out
        :func:`bridge_gaps` bridges), give back the kept ones instead (batch:
        :func:`_held_geometry`)."""
        b = np.asarray(boxes, dtype=np.float64)
        self._held_raw = np.where(seen[:, None], b, self._held_raw)
        if cubes is not None:
            cu = np.asarray(cubes, dtype=np.float64)
            self._held_cube = np.where(seen[:, None], cu, self._held_cube)
        if points is not None:
            for q in np.flatnonzero(seen):
                if int(q) in points:
                    self._held_cloud[int(q)] = points[int(q)]
        if bridged is None or not bridged.any():
            return b, cubes, points
        b = np.where(bridged[:, None], self._held_raw, b)
        if cubes is not None:
            cubes = np.where(bridged[:, None], self._held_cube, np.asarray(cubes))
        if points is not None:
            points = {**points, **{int(q): self._held_cloud.get(int(q))
                                   for q in np.flatnonzero(bridged)}}
        return b, cubes, points

    def push(
        self,
        boxes: Floats,
        visible: Bools,
        absent: Bools | None,
        destroyed: Bools,
        cubes: Floats | None = None,
        points: Mapping[int, Floats | None] | None = None,
        canonical: Floats | None = None,
    ) -> tuple[Codes, Codes, Codes]:
        """One frame. ``absent`` is not read (a pair is absent where one of its objects is
        not ``visible``; kept for the callers); ``canonical``: the frame's canonical boxes
        with NaN rows where not visible, if the caller has them."""
        p = self.p
        f = self.frame
        self.frame += 1
        raw_v = np.asarray(visible, dtype=np.bool_)
        raw_canon = (canonical_boxes(np.where(raw_v[:, None], boxes, np.nan), self.up)
                     if canonical is None else canonical)
        est = self.meter.push(raw_canon, raw_v)
        exact_geometry = cubes is not None or points is not None
        bridge = self._dwell_frames - 1  # every geometry, as in batch
        if np.count_nonzero(raw_v) == raw_v.size:
            # Every object seen: no drop-out to bridge (the masks would keep every row).
            if not self._since_zero:
                self._since = np.zeros(self.n, dtype=np.int64)
                self._since_zero = True
            self._held_box = raw_canon
            v, v_all, canon = self._seen_all, True, raw_canon
            if exact_geometry:
                self._hold_geometry(raw_v, boxes, cubes, points)
        else:
            self._since = np.where(raw_v, 0, self._since + 1)
            self._since_zero = False
            self._held_box = np.where(raw_v[:, None], raw_canon, self._held_box)
            v = self._since <= bridge
            v_all = np.count_nonzero(v) == v.size
            canon = np.where(v[:, None], self._held_box, np.nan)
            if exact_geometry:
                boxes, cubes, points = self._hold_geometry(raw_v, boxes, cubes, points,
                                                           v & ~raw_v)
                raw_v = v
        sig, exact = (est.gap, est.exact) if p.noise_scale > 0 else (0.0, True)
        size = est.size if p.noise_scale > 0 else 0.0
        noisy = (not exact) and not exact_geometry
        alpha = self.alpha if noisy else 1.0
        smooth = self.smoother.push(canon, v, alpha, v_all)
        eff = sig * smoothing_gain(alpha) if noisy else 0.0
        unknown = f < _UNMEASURED and p.noise_scale > 0 and not exact_geometry
        evidence = p.comotion_ratio > 0 and (
            (noisy and size > p.evidence_noise) or unknown)
        tol, reach = self._tolerance(float(eff), evidence)
        # As the batch path: "moves" on exact geometry widens by the measured noise.
        tol_m = tol if not exact_geometry or exact else self._tolerance(float(sig), evidence)[0]
        i, j = self._i, self._j
        if not (v_all and self._was_all):
            self._starts = np.where(v & ~self._was, f, self._starts)
            self._pair_starts = None
        if self._pair_starts is None:
            self._pair_starts = np.maximum(self._starts.take(i), self._starts.take(j))
            self._latest_start = int(self._starts.max()) if self.n else -1
        self._was = v
        self._was_all = v_all
        w = self.window + 1
        row = f % w
        # Per object: centre, displacement over its dynamic and rest windows, "moves".
        cen = _centres(smooth)
        self._box_ring[row] = smooth
        self._centre_ring[row] = cen
        first_w, first_r = max(f - self.window, 0), max(f - self.rest, 0)
        # No visible run started inside the windows: each reaches back to one row (the rest
        # window is the shorter).
        one_row = self._latest_start <= first_w
        if one_row:
            disp = cen - self._centre_ring[[first_w % w, first_r % w]]
        else:
            refs = self._refs
            np.maximum(first_w, self._starts, out=refs[0])
            np.maximum(first_r, self._starts, out=refs[1])
            np.remainder(refs, w, out=refs)
            disp = cen - self._centre_ring[refs, self._objs]
        norms = _norm(disp)
        stop: Floats | None = None
        if self._range:
            spread = _norm(cen[None] - self._centre_ring)
            # As the batch path: the largest over the valid rows (at least 0), less the
            # range's extra noise term.
            extra = p.range_noise * tol_m.noise
            moved = self._spread_max(spread, f, row, self.window, None, extra, v, v_all)
            if self.stop:
                stop = self._spread_max(spread, f, row, self.stop, self._stop_rows[row],
                                        extra, v, v_all)
        else:
            moved = norms[0]
            if self.stop:
                back = np.maximum(max(f - self.stop, 0), self._starts) % w
                stop = _norm(cen - self._centre_ring[back, self._objs])
        mov_on, mov_off = _moves_events(moved, tol_m, None if v_all else v, stop)
        self._moving = mov_on | (self._moving & ~mov_off)
        if self._fine:
            c_on, c_off = _moves_events(norms[0], tol, None if v_all else v)
            self._moving_c = c_on | (self._moving_c & ~c_off)
        else:
            self._moving_c = self._moving
        still_o = norms[1] <= tol.move_on
        both_all = self._both_all if v_all else v.take(i) & v.take(j)
        c: slice | Ints = slice(None) if self._all else self._candidates(smooth, cen, reach)
        full = isinstance(c, slice)
        cs = cast(Ints, c)  # read only where not full
        destroyed = np.asarray(destroyed, dtype=np.bool_)
        any_destroyed = np.count_nonzero(destroyed) > 0
        if full:
            ic, jc, pc = i, j, self.pairs
            may_arrive, support_at_rest = self._may_arrive, self._support_at_rest
            self._prev_c = None
            self._calm_since = f
        else:
            prev = self._prev_c
            if prev is not None and prev.size == cs.size and prev.tobytes() == cs.tobytes():
                c = cs = prev  # the same pairs as the frame before
            else:
                self._per_c = (cs, i.take(cs), j.take(cs), self.pairs.take(cs, axis=0),
                               self._may_arrive.take(cs), self._support_at_rest.take(cs))
            assert self._per_c is not None
            _, ic, jc, pc, may_arrive, support_at_rest = self._per_c
            if not (c is prev and v_all and not any_destroyed):
                self._calm_since = f
            self._prev_c = cs
        # Calm for longer than the minimum duration and the trend window: the same pairs
        # computed in every frame, every object seen, none destroyed. Then every other pair
        # has held N, O, Q long enough, and only the computed pairs' entries can change.
        quiet = (not full and f - self._calm_since > max(self._dwell_frames, self._seen_w)
                 and self._last_presence is self._no_pairs)
        if self._quiet is not None and not (quiet and self._quiet.pairs is cs):
            self._end_quiet()
        # Per object its box, centre and window displacement side by side, as planes
        # (components first: each row of the pairs' values contiguous): one gather for
        # both ends of the pairs, one difference for the centre offset and the
        # displacements'.
        table = np.concatenate((smooth.T, cen.T, disp[0].T))
        ends = table.take(pc.T, axis=1)  # (12, 2, pairs)
        ab = ends[:6]  # the planes (6, 2, pairs) of the two boxes
        now_i, now_j = ab[:, 0], ab[:, 1]
        ov = _overlap(now_i, now_j)
        gap = _gap(ov)
        diff = ends[6:, 0] - ends[6:, 1]
        off, dd = diff[:3], diff[3:]
        row_w, row_r = first_w % w, first_r % w
        if one_row and self._ring_has(row_r, c):
            off_r = self._off_ring[row_r] if full else self._off_ring[row_r].take(cs, axis=1)
            pair_norms = _norm(np.concatenate((off, off - off_r, dd), axis=1),
                               planes=True).reshape(3, -1)
            dist, rel = pair_norms[0], pair_norms[1]
            dist_r = self._dist_ring[row_r] if full else self._dist_ring[row_r].take(cs)
            dd_norm = pair_norms[2]
        else:
            if one_row:
                ring_r = self._centre_ring[row_r]
                off_r = (ring_r.take(ic, axis=0) - ring_r.take(jc, axis=0)).T
            else:
                s_ij = self._pair_starts if full else self._pair_starts.take(cs)
                ref_r = np.maximum(first_r, s_ij) % w
                off_r = (self._centre_ring[ref_r, ic] - self._centre_ring[ref_r, jc]).T
            pair_norms = _norm(np.concatenate((off, off_r, off - off_r, dd), axis=1),
                               planes=True).reshape(4, -1)
            dist, dist_r, rel, dd_norm = pair_norms
        both = both_all if full else (self._both_all[: cs.size] if v_all else both_all.take(cs))
        gap_distance = p.dynamic_distance == "gap"
        if one_row and self._ring_has(row_w, c):
            ring = self._gap_ring if gap_distance else self._dist_ring
            at_w = ring[row_w] if full else ring[row_w].take(cs)
            delta = (gap if gap_distance else dist) - at_w
        else:
            if one_row:
                ref: int | Ints = row_w
            else:
                s_ij = self._pair_starts if full else self._pair_starts.take(cs)
                ref = np.maximum(first_w, s_ij) % w
            if gap_distance:
                delta = gap - _gap(_overlap(self._box_ring[ref, ic].T, self._box_ring[ref, jc].T))
            else:
                delta = dist - _norm(self._centre_ring[ref, ic] - self._centre_ring[ref, jc])
        # This frame's pair values, for the windows of the frames to come.
        if full:
            self._gap_ring[row] = gap
            self._off_ring[row] = off
            self._dist_ring[row] = dist
        else:
            self._gap_ring[row, c] = gap
            self._off_ring[row][:, c] = off
            self._dist_ring[row, c] = dist
        self._ring_pairs[row] = c
        within = dist <= p.neighbour_radius
        cand = both & (within | (gap <= reach))
        gc_on, ma_on = (delta < -tol.dist_on) & cand, (delta > tol.dist_on) & cand
        if self._trend_w:
            cur = gap if gap_distance else dist
            row_t = f % self._seen_w
            cur_seen = np.where(cand, cur, np.nan)
            if full:
                self._seen_ring[row_t] = cur_seen
            else:
                if not quiet:  # (quiet: the other pairs' entries are NaN already)
                    self._seen_ring[row_t] = np.nan
                self._seen_ring[row_t, c] = cur_seen
            if self._shaking is not None:
                self._shaking.push(f, cur_seen, c, float(tol.oscillation))
            # The extremes matter only where the rate test already passes (few pairs, each
            # a candidate now: fmin / fmax skip the NaN of the other frames).
            need = (gc_on | ma_on).nonzero()[0]
            if need.size:
                cols = need if full else cs.take(need)
                seen = (self._seen_ring.take(cols, axis=1) if self._trend_rows is None else
                        self._seen_ring[self._trend_rows[row_t], cols])
                rise, fall = _trend(cur.take(need), np.fmin.reduce(seen, axis=0),
                                    np.fmax.reduce(seen, axis=0), tol)
                gc_on[need] &= fall
                ma_on[need] &= rise
        if quiet:
            # The computed pairs' states, kept apart while the frames stay quiet.
            if self._quiet is None:
                self._quiet = self._start_quiet(cs)
            gc_before, ma_before = self._quiet.gc, self._quiet.ma
        else:
            gc_before = self._gc if full else self._gc.take(cs)
            ma_before = self._ma if full else self._ma.take(cs)
        gc_keep = gc_before & (delta <= -tol.dist_off) & cand
        ma_keep = ma_before & (delta >= tol.dist_off) & cand
        if self._reversal:
            # The back-and-forth test where a trend starts or goes on (few pairs).
            need = (gc_on | ma_on | gc_keep | ma_keep).nonzero()[0]
            if need.size:
                cols = need if full else cs.take(need)
                rows = (f - np.arange(self.window + 1)) % self._seen_w
                seen = self._seen_ring[rows[:, None], cols[None, :]]
                may_start, may_go_on = _one_way(delta.take(need), np.fmin.reduce(seen, axis=0),
                                                np.fmax.reduce(seen, axis=0), tol)
                gc_on[need] &= may_start
                ma_on[need] &= may_start
                gc_keep[need] &= may_go_on
                ma_keep[need] &= may_go_on
        gc = gc_on | gc_keep
        ma = ma_on | ma_keep
        if self._shaking is not None:
            # Shaking: no trend. The zigzags carried from frame to frame give every computed
            # pair's answer (where no trend may start or go on, it changes nothing).
            if self._shaking.ready():
                steady = ~self._shaking.answer()
            else:
                # The tolerance changed within the window (the noise window): recomputed
                # where a trend may start or go on, from the samples' rows, oldest first;
                # frames before the first are no candidates (NaN), as in the batch path.
                steady = np.ones(gc.size, dtype=np.bool_)
                need = (gc | ma).nonzero()[0]
                cols = need if full else cs.take(need)
                back = np.arange(self._osc_n, -1, -1) * self._osc_step
                rows = np.where(f - back >= 0, (f - back) % self._seen_w, -1)
                seen = np.where((rows >= 0)[:, None],
                                self._seen_ring[np.maximum(rows, 0)[:, None], cols[None, :]],
                                np.nan)
                steady[need] = ~_shaking(seen, 1, self._osc_n, 1, tol)[0]
            gc &= steady
            ma &= steady
        if exact_geometry:
            raw = np.where(raw_v[:, None], boxes, np.nan)[None]
            cseq = None if cubes is None else cubes[None]
            pseq = None if points is None else {k: [q] for k, q in points.items()}
            sub = self.pairs[c]
            enter, keep = (x[0] for x in touch_levels_from_geometry(
                raw, sub, (p.contact_tolerance, p.contact_tolerance + p.contact_release),
                cseq, pseq, cache=self._clouds, first_frame=f))
        else:
            enter, keep = gap <= tol.enter, gap <= tol.leave
        nw = norms[0]
        together = _comove(dd_norm, nw.take(ic), nw.take(jc), self._moving_c.take(ic),
                           self._moving_c.take(jc), p.comotion_ratio)
        state = self._state
        before = (state if full else self._quiet.held if self._quiet is not None else
                  _Held(state.near.take(cs), state.held.take(cs), state.token.take(cs)))
        near = _Step.latch(enter & both, ~keep | ~both, before.near)
        triples, held = self._coder(
            ab, ov, tol, within, gc, ma, self._moving, ic, jc, near, rel, dist - dist_r, gap,
            None if p.reach_comotion <= 0 else _free_step(ic, jc, self.n)(near),
            _supports(now_i, now_j, ov, tol, may_arrive), together,
            still_o.take(ic) | still_o.take(jc), both, may_arrive,
            self._no_pairs[: ic.size] if unknown else support_at_rest, before)
        if quiet:
            return self._quiet_codes(held, gc, ma, triples)
        if full:
            self._state, self._gc, self._ma = held, gc, ma
            packed = triples
        else:
            # The others: apart beyond every threshold (the arrival token set), N, O, Q.
            near = np.zeros(i.size, dtype=np.bool_)
            near[c] = held.near
            # A pair skipped because one of the two is not seen keeps its hold (as above).
            kept = np.zeros(i.size, dtype=np.bool_) if v_all else state.held & ~both_all
            kept[c] = held.held
            token = both_all.copy()
            token[c] = held.token
            self._state = _Held(near, kept, token)
            self._gc = np.zeros(i.size, dtype=np.bool_)
            self._gc[c] = gc
            self._ma = np.zeros(i.size, dtype=np.bool_)
            self._ma[c] = ma
            packed = self._far_codes.copy()
            packed[c] = triples
        if not v_all:
            np.putmask(packed, ~both_all, _A_PACKED)
        if any_destroyed:
            np.putmask(packed, destroyed, _X_PACKED)
        # As the batch path: present, absent or destroyed (X wins over A).
        presence = (np.where(destroyed, np.int8(2), (~both_all).astype(np.int8))
                    if (any_destroyed or not v_all) else self._no_pairs)
        if self._last is None or self._dwell_frames <= 1:
            self._run = np.ones(packed.shape, dtype=np.int64)
            self._out = packed.astype(np.intp)
        else:
            # run + 1 where the triple is the one of the frame before, else 1.
            run = self._run
            np.multiply(run, packed == self._last, out=run)
            run += 1
            accept = run >= self._dwell_frames
            if presence is not self._no_pairs or self._last_presence is not self._no_pairs:
                accept |= presence != self._last_presence
            np.copyto(self._out, packed, where=accept)
        self._last = packed
        self._last_presence = presence
        out = self._out
        return _unpack_step(out)

    def _start_quiet(self, c: Ints) -> _Quiet:
        """The states of the pairs ``c`` at the start of quiet frames."""
        assert self._last is not None
        st = self._state
        return _Quiet(c, _Held(st.near.take(c), st.held.take(c), st.token.take(c)),
                      self._gc.take(c), self._ma.take(c), self._run.take(c),
                      self._last.take(c), self._out.take(c))

    def _end_quiet(self) -> None:
        """The quiet frames' states written back into the states of every pair."""
        q = self._quiet
        assert q is not None and self._last is not None
        c, st = q.pairs, self._state
        st.near[c] = q.held.near
        st.held[c] = q.held.held
        st.token[c] = q.held.token
        self._gc[c] = q.gc
        self._ma[c] = q.ma
        self._run[c] = q.run
        self._last[c] = q.last
        self._out[c] = q.out
        self._quiet = None

    def _quiet_codes(self, held: _Held, gc: Bools, ma: Bools, packed: npt.NDArray[np.int16]
                     ) -> tuple[Codes, Codes, Codes]:
        """The end of :meth:`push` in a quiet frame: the computed pairs update their states,
        minimum durations and codes, kept apart (:class:`_Quiet`, written back when the
        quiet frames end); every other pair's entries would be written as they are."""
        q = self._quiet
        assert q is not None
        q.held, q.gc, q.ma = held, gc, ma
        if self._dwell_frames <= 1:
            q.out = packed.astype(np.intp)
        else:
            run = q.run
            run *= packed == q.last
            run += 1
            np.copyto(q.out, packed, where=run >= self._dwell_frames)
        q.last = packed
        acc = self._out
        acc[q.pairs] = q.out
        return _unpack_step(acc)
