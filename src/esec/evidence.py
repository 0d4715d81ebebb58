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
  one box rests on the other (the contact face is horizontal) or the two have moved
  together (``comotion_ratio``), and then until they separate. Exact boxes, oriented cubes
  and point clouds keep the exact tests;
* a pair's (touch, static, dynamic) triple changes once the new triple has held
  ``min_duration`` seconds (in seconds, so the frame rate does not change the chain).

Movement is measured per object over its own dynamic window (``max(f - K, run start)``),
the distance change per pair over the pair's window as in the thesis path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Final, Protocol

import numpy as np
import numpy.typing as npt
from scipy.signal import lfilter

from esec.geometry import CloudCache, box_gap, canonical_boxes, touch_from_geometry
from esec.params import Params
from esec.symbols import Symbol
from esec.tracker_noise import NoiseEstimate, NoiseMeter, noise_per_frame

__all__ = [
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
# Pair-frames per block of the batch path (bounds the memory of the (frames, pairs, 6)
# gathers, as in esec.relations).
_BLOCK: Final = 1 << 14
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
    event = a | b
    idx = np.arange(a.shape[0]).reshape((-1,) + (1,) * (a.ndim - 1))
    last = np.maximum.accumulate(np.where(event, idx, -1), axis=0)
    took = np.take_along_axis(a, np.maximum(last, 0), axis=0)
    init = np.broadcast_to(np.asarray(initial, dtype=np.bool_), a.shape[1:])
    out: Bools = np.where(last >= 0, took, init)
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
    idx = np.arange(n).reshape((n,) + (1,) * (r.ndim - 1))
    change = np.ones(r.shape, dtype=np.bool_)
    change[1:] = r[1:] != r[:-1]
    run_start = np.maximum.accumulate(np.where(change, idx, 0), axis=0)
    stable = (idx - run_start + 1) >= frames
    if at_once is not None:
        stable |= np.asarray(at_once, dtype=np.bool_)
    stable[0] = True
    last_stable = np.maximum.accumulate(np.where(stable, idx, 0), axis=0)
    out: npt.NDArray[np.int16] = np.take_along_axis(r, last_stable, axis=0)
    return out


def support_from_boxes(a: npt.ArrayLike, b: npt.ArrayLike) -> Bools:
    """Vertical contact of canonical boxes ``(..., 6)``: their footprints overlap and they
    meet across a horizontal face (the overlap along the up axis is the smallest), i.e. one
    rests on the other. Gravity makes such a contact real without further evidence."""
    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    ov = np.minimum(x[..., 3:], y[..., 3:]) - np.maximum(x[..., :3], y[..., :3])
    o0, o1, o2 = ov[..., 0], ov[..., 1], ov[..., 2]
    out: Bools = (o0 > 0) & (o1 > 0) & (o2 <= np.minimum(o0, o1))
    return out


def _norm(d: Floats) -> Floats:
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    out: Floats = np.sqrt(dx * dx + dy * dy + dz * dz)
    return out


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
    dist_on: Floats
    dist_off: Floats
    inside: Floats
    far: Floats
    depart: Floats
    hold: Floats
    evidence: Bools


def _tolerances(sigma: Floats, evidence: Bools, p: Params) -> _Tol:
    ks = p.noise_scale * sigma
    return _Tol(
        enter=p.contact_tolerance + ks,
        leave=p.contact_tolerance + p.contact_release + ks,
        move_on=p.movement_threshold + ks,
        move_off=p.movement_release * p.movement_threshold + ks,
        dist_on=p.distance_threshold + p.distance_noise_scale * sigma,
        dist_off=p.distance_release * p.distance_threshold + p.distance_noise_scale * sigma,
        inside=p.inside_margin + ks,
        far=p.contact_tolerance + p.approach_gap + ks,
        depart=p.departure_distance + ks,
        hold=p.contact_tolerance + p.contact_release + p.hold_slack + ks,
        evidence=evidence,
    )


def _moves_events(disp: Floats, tol: _Tol, visible: Bools) -> tuple[Bools, Bools]:
    n = _norm(disp)
    on = (n > tol.move_on) & visible
    off = ~(n >= tol.move_off) | ~visible  # NaN (just appeared) stops
    return on, off


def _pair_signals(
    now_i: Floats, now_j: Floats, ref_i: Floats, ref_j: Floats, p: Params
) -> tuple[Floats, Floats, Floats, Bools]:
    """Gap now, the distance change over the window, the centre distance now and the
    vertical-contact test, elementwise over leading dimensions."""
    gap = box_gap(now_i, now_j)
    cen = _norm(_centres(now_i) - _centres(now_j))
    if p.dynamic_distance == "gap":
        delta = gap - box_gap(ref_i, ref_j)
    else:
        delta = cen - _norm(_centres(ref_i) - _centres(ref_j))
    return gap, delta, cen, support_from_boxes(now_i, now_j)


def _comove(d_i: Floats, d_j: Floats, mov_i: Bools, mov_j: Bools, ratio: float) -> Bools:
    rel = _norm(d_i - d_j)
    big = np.maximum(_norm(d_i), _norm(d_j))
    out: Bools = mov_i & mov_j & (rel <= ratio * big)
    return out


def _rest_depart(
    rel: Floats, now: Floats, d_i: Floats, d_j: Floats, move_on: Floats, away: Floats,
    both: Bools,
) -> tuple[Bools, Bools]:
    """Over the short window, from the change ``rel`` of the centre offset ``now``: the pair
    at rest relative to each other (``rest``), and one of them moving away from the other
    (the centre distance grows by more than ``away``) while that one rests (``depart``)."""
    r = _norm(rel)
    still = (_norm(d_i) <= move_on) | (_norm(d_j) <= move_on)
    rest: Bools = (r <= move_on) & both
    depart: Bools = (_norm(now) - _norm(now - rel) > away) & still & both
    return rest, depart


def _codes(
    touch: Bools, static: Codes, gc: Bools, ma: Bools, mov_i: Bools, mov_j: Bools,
    cen: Floats, radius: float,
) -> Codes:
    together = np.where(
        mov_i & mov_j, _I8(Symbol.MT), np.where(mov_i | mov_j, _I8(Symbol.FMT), _I8(Symbol.HT))
    )
    apart = np.where(gc, _I8(Symbol.GC), np.where(ma, _I8(Symbol.MA), _I8(Symbol.S)))
    dyn = np.where(touch, together, apart)
    out: Codes = np.where((cen <= radius) | touch, dyn, _I8(Symbol.Q)).astype(_I8)
    return out


def _presence(t: npt.NDArray[np.integer]) -> Bools:
    out: Bools = (t == _I8(Symbol.A)) | (t == _I8(Symbol.X))
    return out


def _presence_changes(t: Codes) -> Bools:
    """Frames where a pair becomes absent or destroyed, or present again: the tracker says
    so, no minimum duration confirms it (a new fragment is not Absent for a while)."""
    pres = _presence(t)
    out = np.zeros(t.shape, dtype=np.bool_)
    out[1:] = pres[1:] != pres[:-1]
    return out


def _pack(t: Codes, s: Codes, d: Codes) -> npt.NDArray[np.int16]:
    return (t.astype(np.int16) * _PACK + s.astype(np.int16)) * _PACK + d.astype(np.int16)


def _unpack(x: npt.NDArray[np.int16]) -> tuple[Codes, Codes, Codes]:
    return (
        (x // (_PACK * _PACK)).astype(_I8),
        ((x // _PACK) % _PACK).astype(_I8),
        (x % _PACK).astype(_I8),
    )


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


def bridge_gaps(canon: Floats, visible: Bools, frames: int) -> tuple[Floats, Bools]:
    """Drop-outs of at most ``frames`` frames bridged causally: an object missing for up to
    ``frames`` frames keeps its last box and stays visible; a longer absence begins
    ``frames`` frames late (the wait for the minimum duration). ``frames`` 0: unchanged."""
    v = np.asarray(visible, dtype=np.bool_)
    if frames <= 0 or v.shape[0] == 0:
        return canon.copy(), v.copy()
    idx = np.arange(v.shape[0])[:, None]
    last = np.maximum.accumulate(np.where(v, idx, -1), axis=0)
    ok = (last >= 0) & (idx - last <= frames)
    src = np.maximum(last, 0)
    out = np.take_along_axis(canon, src[..., None], axis=0)
    out = np.where(ok[..., None], out, np.nan)
    return out, ok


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


@dataclass(frozen=True, eq=False)
class RobustRelations:
    """Codes ``(F, P)`` of the robust rules and the tracker noise they measured."""

    touch: Codes
    static: Codes
    dynamic: Codes
    noise: NoiseEstimate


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
) -> RobustRelations:
    """The robust relations of a whole recording (module docstring for the rules).

    ``boxes (F, N, 6)`` in file coordinates, NaN where invisible; ``starts (F, N)`` the
    first frame of each object's visible run; ``absent_destroyed`` the pair masks.
    """
    from esec.relations import mask_from_presence, static_from_boxes, touch_symbols

    p = params
    raw_vis = np.asarray(visible, dtype=np.bool_)
    n_frames, n = raw_vis.shape
    raw_canon = canonical_boxes(boxes, up)
    exact_geometry = cubes is not None or points is not None
    sigma, size, exact, est = noise_per_frame(
        raw_canon, raw_vis, fps, p, _ground_indices(objects)
    )
    bridge = 0 if exact_geometry else p.duration_frames(fps) - 1
    canon, vis = bridge_gaps(raw_canon, raw_vis, bridge)
    starts = _run_starts(vis)
    i0, j0 = pairs[:, 0], pairs[:, 1]
    absent_destroyed = (~(vis[:, i0] & vis[:, j0]), absent_destroyed[1])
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
    k = p.window_frames(fps)
    kr = p.rest_frames(fps)
    frames = np.arange(n_frames, dtype=np.intp)[:, None]
    ref_obj = np.maximum(np.maximum(frames - k, 0), starts)
    cen = _centres(smooth)
    disp = cen - cen[ref_obj, np.arange(n)[None, :]]
    disp_r = cen - cen[np.maximum(np.maximum(frames - kr, 0), starts), np.arange(n)[None, :]]
    mov_on, mov_off = _moves_events(disp, tol, vis)
    moving = latch(mov_on, mov_off)
    i, j = pairs[:, 0], pairs[:, 1]
    absent, destroyed = absent_destroyed
    n_pairs = pairs.shape[0]
    t = np.empty((n_frames, n_pairs), dtype=_I8)
    s = np.empty_like(t)
    d = np.empty_like(t)
    may_arrive = _may_arrive(objects, pairs)
    # near, held, gc, ma, approach token before the block
    state = np.zeros((5, n_pairs), dtype=np.bool_)
    caches = (None, None) if points is None else (CloudCache(), CloudCache())
    raw = np.where(raw_vis[..., None], boxes, np.nan)
    step = max(1, _BLOCK // max(1, n_pairs))
    for first in range(0, n_frames, step):
        sl = slice(first, min(n_frames, first + step))
        fr = frames[sl]
        ref = np.maximum(np.maximum(fr - k, 0), np.maximum(starts[sl, i], starts[sl, j]))
        now_i, now_j = smooth[sl, i], smooth[sl, j]
        ref_i, ref_j = smooth[ref, i[None, :]], smooth[ref, j[None, :]]
        gap, delta, dist, support = _pair_signals(now_i, now_j, ref_i, ref_j, p)
        both = vis[sl, i] & vis[sl, j]
        ev = tol.evidence[sl]
        if exact_geometry:
            bp = None if points is None else {q: seq[sl] for q, seq in points.items()}
            bc = None if cubes is None else cubes[sl]
            enter = touch_from_geometry(raw[sl], pairs, p.contact_tolerance, bc, bp,
                                        cache=caches[0], first_frame=first)
            keep = touch_from_geometry(raw[sl], pairs, p.contact_tolerance + p.contact_release,
                                       bc, bp, cache=caches[1], first_frame=first)
        else:
            enter = gap <= tol.enter[sl]
            keep = gap <= tol.leave[sl]
        near = latch(enter & both, ~keep | ~both, state[0])
        mi, mj = moving[sl, i], moving[sl, j]
        together = _comove(disp[sl, i], disp[sl, j], mi, mj, p.comotion_ratio)
        ref_r = np.maximum(np.maximum(fr - kr, 0), np.maximum(starts[sl, i], starts[sl, j]))
        off_now = cen[sl, i] - cen[sl, j]
        rel = off_now - (cen[ref_r, i[None, :]] - cen[ref_r, j[None, :]])
        rest, depart = _rest_depart(rel, off_now, disp_r[sl, i], disp_r[sl, j], tol.move_on[sl],
                                    tol.depart[sl], both)
        token = latch(both & (gap > tol.far[sl]), ~both | (near & rest), state[4])
        token_before = np.concatenate((state[4][None], token[:-1]))
        gone = ~both | depart | ~(gap <= tol.hold[sl])
        arrive = near & rest & token_before & may_arrive
        held = latch((near & together) | arrive, gone, state[1])
        touch = np.where(ev, (near & support) | held, near)
        static = static_from_boxes(now_i, now_j, touch, p, tol.inside[sl])
        don, doff = tol.dist_on[sl], tol.dist_off[sl]
        gc = latch((delta < -don) & both, ~(delta <= -doff) | ~both, state[2])
        ma = latch((delta > don) & both, ~(delta >= doff) | ~both, state[3])
        state = np.stack((near[-1], held[-1], gc[-1], ma[-1], token[-1]))
        dynamic = _codes(touch, static, gc, ma, mi, mj, dist, p.neighbour_radius)
        t[sl] = mask_from_presence(touch_symbols(touch), absent[sl], destroyed[sl])
        s[sl] = mask_from_presence(static, absent[sl], destroyed[sl])
        d[sl] = mask_from_presence(dynamic, absent[sl], destroyed[sl])
    t, s, d = _unpack(dwell(_pack(t, s, d), p.duration_frames(fps), _presence_changes(t)))
    return RobustRelations(t, s, d, est)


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

    def push(self, boxes: Floats, visible: Bools, alpha: float) -> Floats:
        out = np.where(visible[:, None], boxes, np.nan)
        cont = visible & self.active
        if alpha < 1.0 and cont.any():
            y, _ = lfilter(
                [alpha], [1.0, alpha - 1.0], boxes[cont][None], axis=0,
                zi=((1.0 - alpha) * self.state[cont])[None],
            )
            out[cont] = y[0]
        self.state = np.where(visible[:, None], out, self.state)
        self.active = visible.copy()
        return out


class RobustTracker:
    """Streaming form of :func:`robust_relations`: ``push`` one frame's boxes (file
    coordinates, NaN rows invisible) returns its ``(touch, static, dynamic)`` codes."""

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
        self.alpha = ema_alpha(p.smoothing_time, fps)
        self.meter = NoiseMeter(fps, p, _ground_indices(objects))
        self.smoother = _Smoother(n)
        self._ring = np.full((self.window + 1, n, 6), np.nan)
        self._starts = np.full(n, -1, dtype=np.intp)
        self._was = np.zeros(n, dtype=np.bool_)
        n_pairs = pairs.shape[0]
        self._moving = np.zeros(n, dtype=np.bool_)
        self._near = np.zeros(n_pairs, dtype=np.bool_)
        self._held = np.zeros(n_pairs, dtype=np.bool_)
        self._token = np.zeros(n_pairs, dtype=np.bool_)
        self._may_arrive = _may_arrive(objects, pairs)
        self._gc = np.zeros(n_pairs, dtype=np.bool_)
        self._ma = np.zeros(n_pairs, dtype=np.bool_)
        self._dwell_frames = p.duration_frames(fps)
        self._last: npt.NDArray[np.int16] | None = None
        self._run = np.zeros(n_pairs, dtype=np.int64)
        self._out = np.zeros(n_pairs, dtype=np.int16)
        self._clouds = (CloudCache(), CloudCache())
        self._since = np.full(n, 1 << 30, dtype=np.int64)
        self._held_box = np.full((n, 6), np.nan)
        self.frame = 0

    @property
    def noise(self) -> NoiseEstimate:
        return self.meter.estimate

    def push(
        self,
        boxes: Floats,
        visible: Bools,
        absent: Bools,
        destroyed: Bools,
        cubes: Floats | None = None,
        points: Mapping[int, Floats | None] | None = None,
    ) -> tuple[Codes, Codes, Codes]:
        from esec.relations import mask_from_presence, static_from_boxes, touch_symbols

        p = self.p
        f = self.frame
        self.frame += 1
        raw_v = np.asarray(visible, dtype=np.bool_)
        raw_canon = canonical_boxes(np.where(raw_v[:, None], boxes, np.nan), self.up)
        est = self.meter.push(raw_canon, raw_v)
        exact_geometry = cubes is not None or points is not None
        bridge = 0 if exact_geometry else self._dwell_frames - 1
        self._since = np.where(raw_v, 0, self._since + 1)
        self._held_box = np.where(raw_v[:, None], raw_canon, self._held_box)
        v = self._since <= bridge
        canon = np.where(v[:, None], self._held_box, np.nan)
        i0, j0 = self.pairs[:, 0], self.pairs[:, 1]
        absent = ~(v[i0] & v[j0])
        sig, exact = (est.gap, est.exact) if p.noise_scale > 0 else (0.0, True)
        size = est.size if p.noise_scale > 0 else 0.0
        noisy = (not exact) and not exact_geometry
        alpha = self.alpha if noisy else 1.0
        smooth = self.smoother.push(canon, v, alpha)
        eff = sig * smoothing_gain(alpha) if noisy else 0.0
        tol = _tolerances(
            np.float64(eff),  # type: ignore[arg-type]
            _needs_evidence(
                noisy, size, f < _UNMEASURED and p.noise_scale > 0 and not exact_geometry, p
            ),
            p,
        )
        self._starts = np.where(v & ~self._was, f, self._starts)
        self._was = v.copy()
        w = self.window + 1
        self._ring[f % w] = smooth
        ref_obj = np.maximum(np.maximum(f - self.window, 0), self._starts)
        cen = _centres(smooth)
        disp = cen - _centres(self._ring[ref_obj % w, np.arange(self.n)])
        mov_on, mov_off = _moves_events(disp, tol, v)
        self._moving = np.where(mov_on, True, np.where(mov_off, False, self._moving))
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        ref = np.maximum(np.maximum(f - self.window, 0), np.maximum(self._starts[i],
                                                                    self._starts[j]))
        now_i, now_j = smooth[i], smooth[j]
        ref_i, ref_j = self._ring[ref % w, i], self._ring[ref % w, j]
        gap, delta, dist, support = _pair_signals(now_i, now_j, ref_i, ref_j, p)
        both = v[i] & v[j]
        if exact_geometry:
            raw = np.where(raw_v[:, None], boxes, np.nan)[None]
            cseq = None if cubes is None else cubes[None]
            pseq = None if points is None else {k: [c] for k, c in points.items()}
            enter = touch_from_geometry(raw, self.pairs, p.contact_tolerance, cseq, pseq,
                                        cache=self._clouds[0], first_frame=f)[0]
            keep = touch_from_geometry(raw, self.pairs, p.contact_tolerance + p.contact_release,
                                       cseq, pseq, cache=self._clouds[1], first_frame=f)[0]
        else:
            enter = gap <= tol.enter
            keep = gap <= tol.leave
        on, off = enter & both, ~keep | ~both
        self._near = np.where(on, True, np.where(off, False, self._near))
        near = self._near
        mi, mj = self._moving[i], self._moving[j]
        together = _comove(disp[i], disp[j], mi, mj, p.comotion_ratio)
        ref_o = np.maximum(np.maximum(f - self.rest, 0), self._starts)
        disp_r = cen - _centres(self._ring[ref_o % w, np.arange(self.n)])
        ref_r = np.maximum(np.maximum(f - self.rest, 0), np.maximum(self._starts[i],
                                                                   self._starts[j]))
        off_now = cen[i] - cen[j]
        rel = off_now - (_centres(self._ring[ref_r % w, i]) - _centres(self._ring[ref_r % w, j]))
        rest, depart = _rest_depart(rel, off_now, disp_r[i], disp_r[j], tol.move_on, tol.depart,
                                    both)
        token_before = self._token
        self._token = np.where(both & (gap > tol.far), True,
                               np.where(~both | (near & rest), False, self._token))
        gone = ~both | depart | ~(gap <= tol.hold)
        arrive = near & rest & token_before & self._may_arrive
        self._held = np.where((near & together) | arrive, True,
                              np.where(gone, False, self._held))
        touch = np.where(tol.evidence, (near & support) | self._held, near)
        static = static_from_boxes(now_i, now_j, touch, p, tol.inside)
        gc_on, gc_off = (delta < -tol.dist_on) & both, ~(delta <= -tol.dist_off) | ~both
        ma_on, ma_off = (delta > tol.dist_on) & both, ~(delta >= tol.dist_off) | ~both
        self._gc = np.where(gc_on, True, np.where(gc_off, False, self._gc))
        self._ma = np.where(ma_on, True, np.where(ma_off, False, self._ma))
        dynamic = _codes(touch, static, self._gc, self._ma, mi, mj, dist, p.neighbour_radius)
        packed = _pack(
            mask_from_presence(touch_symbols(touch), absent, destroyed),
            mask_from_presence(static, absent, destroyed),
            mask_from_presence(dynamic, absent, destroyed),
        )
        if self._last is None or self._dwell_frames <= 1:
            self._run = np.ones(packed.shape, dtype=np.int64)
            self._out = packed.copy()
        else:
            self._run = np.where(packed == self._last, self._run + 1, 1)
            now = _presence(packed // (_PACK * _PACK))
            at_once = now != _presence(self._last // (_PACK * _PACK))
            self._out = np.where((self._run >= self._dwell_frames) | at_once, packed, self._out)
        self._last = packed
        return _unpack(self._out.astype(np.int16))
