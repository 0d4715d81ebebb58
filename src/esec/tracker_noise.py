"""How noisy is this tracker? Measured from what the recording shows.

Two statistics of the boxes, both robust to the objects that really move:

* **position jitter** σ_p: per object, the median norm of the second difference of its box
  centre, ``|c_f - 2 c_{f-1} + c_{f-2}|``. A resting object's second difference is pure
  noise; smooth motion adds ``a·dt²`` (1 mm at 1 m/s² and 30 fps, but 25 cm for a
  hand-written recording at 2 fps whose hand jumps 40 cm a frame). The tracker's noise is
  what its stillest objects show: the lower quartile of the objects' medians (the smallest
  of up to four objects, the second smallest of five to eight, ...), so that objects that
  move in most frames do not count and one frozen box among jittering ones does not make a
  camera exact. For white noise of standard deviation σ per axis the norm follows σ·√6·χ₃,
  whose median is σ·√6·1.538, hence ``σ_p = median / 3.77``.
* **box-size spread** σ_s: the same over the absolute frame-to-frame changes of each box's
  edge lengths (segmentation that grows and shrinks a box); for white noise of deviation σ
  per edge the change is N(0, 2σ²), whose median absolute value is 0.954σ.

The noise of a gap between two boxes along one axis is then
``σ_g = sqrt(2 σ_p² + σ_s² / 2)`` (each face moves with its centre and half its size).
Tolerances grow by ``Params.noise_scale · σ_g`` (after smoothing, which lowers it).

The estimate is causal: at frame f it uses the frames up to f, and it is frozen after
``Params.noise_window`` seconds, so that the streaming tracker (:class:`NoiseMeter`) and the
batch path (:func:`noise_per_frame`) use the same number at every frame. Objects with
``role: ground`` are left out (an inferred table is exact by construction). Not in the
thesis: spec-notes "Robust relations".
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np
import numpy.typing as npt

from esec.params import Params

if TYPE_CHECKING:
    from esec.recording import Recording

__all__ = [
    "NoiseEstimate",
    "NoiseMeter",
    "gap_noise",
    "noise_from_recording",
    "noise_per_frame",
    "noise_samples",
    "stillest_median",
    "window_frames_of_noise",
]

Floats = npt.NDArray[np.float64]
Bools = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.intp]

#: median of sqrt(6)·chi_3 (second difference of white noise, 3 axes).
_D2_MEDIAN: Final = 3.7672
#: median of |N(0, 2)| (first difference of white noise, one axis).
_D1_MEDIAN: Final = 0.9539


@dataclass(frozen=True)
class NoiseEstimate:
    """The tracker noise of a recording (metres): ``position`` σ_p, ``size`` σ_s, the gap
    noise ``gap`` σ_g, the number of ``frames`` it was measured on and whether the recording
    counts as ``exact`` (σ_g at most ``Params.noise_floor``)."""

    position: float
    size: float
    gap: float
    frames: int
    exact: bool

    def to_dict(self) -> dict[str, float | int | bool]:
        return {
            "position_m": round(self.position, 6),
            "size_m": round(self.size, 6),
            "gap_m": round(self.gap, 6),
            "frames": self.frames,
            "exact": self.exact,
        }

    def describe(self) -> str:
        kind = "exact (no jitter measured)" if self.exact else "noisy box tracker"
        return (
            f"tracker noise: position {1000 * self.position:.2f} mm, box size "
            f"{1000 * self.size:.2f} mm, gap {1000 * self.gap:.2f} mm over the first "
            f"{self.frames} frames: {kind}"
        )


def gap_noise(position: float, size: float) -> float:
    """σ_g of a gap between two boxes from σ_p and σ_s (module docstring)."""
    return float(np.sqrt(2.0 * position * position + 0.5 * size * size))


def window_frames_of_noise(params: Params, fps: float) -> int:
    """Frames over which the noise is measured before it is frozen (at least 3)."""
    return max(3, round(params.noise_window * fps))


def noise_samples(boxes: npt.ArrayLike, visible: npt.ArrayLike, frame: int
                  ) -> tuple[Floats, Ints, Floats, Ints]:
    """The samples frame ``frame`` adds and the object index of each: second-difference
    norms of the centres of objects visible in the last three frames of ``boxes (3, N, 6)``
    and absolute edge changes of those visible in the last two (``boxes[-1]`` is frame
    ``frame``)."""
    b = np.asarray(boxes, dtype=np.float64)
    v = np.asarray(visible, dtype=np.bool_)
    d2, d2_obj = np.zeros(0), np.zeros(0, dtype=np.intp)
    ds, ds_obj = np.zeros(0), np.zeros(0, dtype=np.intp)
    if frame >= 1 and b.shape[0] >= 2:
        both = v[-1] & v[-2]
        size_now = b[-1, both, 3:] - b[-1, both, :3]
        size_then = b[-2, both, 3:] - b[-2, both, :3]
        ds = np.abs(size_now - size_then).ravel()
        ds_obj = np.repeat(np.flatnonzero(both), 3)
    if frame >= 2 and b.shape[0] >= 3:
        three = v[-1] & v[-2] & v[-3]
        c = 0.5 * (b[-3:, three, :3] + b[-3:, three, 3:])
        d = c[2] - 2.0 * c[1] + c[0]
        dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
        d2 = np.sqrt(dx * dx + dy * dy + dz * dz)
        d2_obj = np.flatnonzero(three)
    return d2, d2_obj, ds, ds_obj


def stillest_median(samples: Floats, objects: Ints) -> float:
    """The lower quartile (``method="lower"``: an observed value) of the per-object medians
    of ``samples``; 0 without samples."""
    if samples.size == 0:
        return 0.0
    order = np.argsort(objects, kind="stable")
    obj, x = objects[order], samples[order]
    cuts = np.flatnonzero(np.diff(obj)) + 1
    medians = np.array([np.median(g) for g in np.split(x, cuts)])
    return float(np.quantile(medians, 0.25, method="lower"))


class _Medians:
    """Per-object sorted samples, so that each frame's per-object medians cost a lookup
    (the batch path pushes every frame of the noise window through the same code)."""

    def __init__(self) -> None:
        self._sorted: dict[int, list[float]] = {}

    def add(self, samples: Floats, objects: Ints) -> None:
        for x, o in zip(samples.tolist(), objects.tolist(), strict=True):
            bisect.insort(self._sorted.setdefault(o, []), x)

    def stillest(self) -> float:
        """:func:`stillest_median` of every sample added so far."""
        if not self._sorted:
            return 0.0
        meds = []
        for xs in self._sorted.values():
            m = len(xs) // 2
            meds.append(xs[m] if len(xs) % 2 else 0.5 * (xs[m - 1] + xs[m]))
        meds.sort()
        return meds[int(0.25 * (len(meds) - 1))]


class NoiseMeter:
    """Streaming noise estimate: ``push(boxes, visible)`` per frame returns the estimate to
    use at that frame (frozen after the noise window)."""

    def __init__(self, fps: float, params: Params, ignore: Sequence[int] = ()) -> None:
        self.window = window_frames_of_noise(params, fps)
        self.floor = params.noise_floor
        self._ignore = np.asarray(list(ignore), dtype=np.intp)
        self._d2 = _Medians()
        self._ds = _Medians()
        self._last: list[tuple[Floats, Bools]] = []
        self._frame = 0
        self.estimate = NoiseEstimate(0.0, 0.0, 0.0, 0, True)

    def push(self, boxes: npt.ArrayLike, visible: npt.ArrayLike) -> NoiseEstimate:
        f = self._frame
        self._frame += 1
        if f >= self.window:
            return self.estimate
        b = np.asarray(boxes, dtype=np.float64)
        v = np.asarray(visible, dtype=np.bool_).copy()
        v[self._ignore] = False
        self._last = [*self._last[-2:], (b, v)]
        d2, d2_obj, ds, ds_obj = noise_samples(
            np.stack([x for x, _ in self._last]), np.stack([y for _, y in self._last]), f
        )
        self._d2.add(d2, d2_obj)
        self._ds.add(ds, ds_obj)
        pos = self._d2.stillest() / _D2_MEDIAN
        size = self._ds.stillest() / _D1_MEDIAN
        gap = gap_noise(pos, size)
        self.estimate = NoiseEstimate(pos, size, gap, f + 1, gap <= self.floor)
        return self.estimate


def noise_per_frame(
    boxes: npt.ArrayLike,
    visible: npt.ArrayLike,
    fps: float,
    params: Params,
    ignore: Sequence[int] = (),
) -> tuple[Floats, Floats, Bools, NoiseEstimate]:
    """Batch form of :class:`NoiseMeter`: the gap noise σ_g ``(F,)``, the box-size spread
    σ_s ``(F,)`` and the exact flag ``(F,)`` used at every frame of ``boxes (F, N, 6)``, and
    the final (frozen) estimate."""
    b = np.asarray(boxes, dtype=np.float64)
    n_frames = b.shape[0]
    meter = NoiseMeter(fps, params, ignore)
    sigma = np.zeros(n_frames)
    size = np.zeros(n_frames)
    exact = np.ones(n_frames, dtype=np.bool_)
    v = np.asarray(visible, dtype=np.bool_)
    for f in range(min(n_frames, meter.window)):
        est = meter.push(b[f], v[f])
        sigma[f], size[f], exact[f] = est.gap, est.size, est.exact
    if n_frames > meter.window:
        sigma[meter.window:] = meter.estimate.gap
        size[meter.window:] = meter.estimate.size
        exact[meter.window:] = meter.estimate.exact
    return sigma, size, exact, meter.estimate


def noise_from_recording(rec: Recording, params: Params) -> NoiseEstimate:
    """The estimate the robust relations use for a recording (its frozen value): boxes,
    visibility, frame rate and objects as in ``esec.recording.Recording``; objects with
    ``role: ground`` left out."""
    boxes = np.asarray(rec.boxes, dtype=np.float64)
    visible = np.asarray(rec.visible, dtype=np.bool_)
    ignore = [k for k, o in enumerate(rec.objects)
              if getattr(o, "role", None) == "ground"]
    *_, est = noise_per_frame(boxes, visible, float(rec.fps), params, ignore)
    return est
