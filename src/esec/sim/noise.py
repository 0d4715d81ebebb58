"""Tracker-like noise for simulated scenes, each model with a level.

The thesis' recordings come from RGB-D segmentation and tracking (thesis §4.4-4.6) and its
grammar exists to repair what such noise does to a chain (§4.6, Table 2). The models here
imitate the usual faults: box faces that jitter from frame to frame, objects that are
missed in single frames, and a contact that flickers on and off while a hand closes on
or opens from an object. Point clouds with depth-dependent noise are in
:mod:`esec.sim.points`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Final

import numpy as np
import numpy.typing as npt

from esec.errors import ParameterError

__all__ = [
    "FLICKER_SHIFT",
    "NOISE_LEVELS",
    "NoiseLevel",
    "NoiseModel",
    "noise_model",
    "noisy_boxes",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


class NoiseLevel(StrEnum):
    """The named levels of ``esec simulate --noise``."""

    NONE = "none"
    LOW = "low"
    HIGH = "high"


@dataclass(frozen=True)
class NoiseModel:
    """Noise parameters (lengths in metres).

    ``jitter``: standard deviation of each box face (and of an oriented cube's centre);
    ``drop``: probability that an object (not the Ground) is missing in a frame;
    ``flicker``: probability per frame, within ``flicker_frames`` of the beginning or end of
    a hand contact, that the contact reads the other way; ``depth_noise``: standard deviation
    of a point at 1 m depth (it grows with depth squared, as for structured-light and
    time-of-flight cameras), see :mod:`esec.sim.points`.
    """

    jitter: float = 0.0
    drop: float = 0.0
    flicker: float = 0.0
    flicker_frames: int = 0
    depth_noise: float = 0.0

    def __post_init__(self) -> None:
        for name in ("jitter", "depth_noise"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ParameterError(f"noise {name}: expected a length >= 0, got {v!r}")
        for name in ("drop", "flicker"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 <= v <= 1):
                raise ParameterError(f"noise {name}: expected a probability in [0, 1], got {v!r}")
        if not isinstance(self.flicker_frames, int) or self.flicker_frames < 0:
            raise ParameterError(
                f"noise flicker_frames: expected a whole number >= 0, got {self.flicker_frames!r}"
            )

    @property
    def is_clean(self) -> bool:
        return self.jitter == 0 and self.drop == 0 and self.flicker == 0 and self.depth_noise == 0


#: How far a flickering hand box jumps near a contact: a tracker's centimetre error at the
#: moment two segments merge or separate.
FLICKER_SHIFT: Final = 0.007

NOISE_LEVELS: Final[dict[NoiseLevel, NoiseModel]] = {
    NoiseLevel.NONE: NoiseModel(),
    NoiseLevel.LOW: NoiseModel(
        jitter=0.0015, drop=0.005, flicker=0.25, flicker_frames=3, depth_noise=0.0015
    ),
    NoiseLevel.HIGH: NoiseModel(
        jitter=0.004, drop=0.02, flicker=0.5, flicker_frames=6, depth_noise=0.004
    ),
}


def noise_model(level: str | NoiseLevel | NoiseModel) -> NoiseModel:
    """The model of a level name (``none``, ``low``, ``high``) or a model itself."""
    if isinstance(level, NoiseModel):
        return level
    try:
        return NOISE_LEVELS[NoiseLevel(level)]
    except ValueError:
        raise ParameterError(
            f"unknown noise level {level!r}; expected one of "
            f"{', '.join(v.value for v in NoiseLevel)}"
        ) from None


def noisy_boxes(
    boxes: FloatArray,
    visible: BoolArray,
    centres: FloatArray,
    changes: tuple[tuple[int, int, bool], ...],
    model: NoiseModel,
    rng: np.random.Generator,
    hand: int = 0,
    ground: int = 1,
) -> tuple[FloatArray, BoolArray, FloatArray]:
    """Apply ``model`` to boxes ``(F, N, 6)``; returns new boxes, visibility and centres
    (centres move with the jitter, for objects written as oriented cubes).

    Flicker moves the whole hand box by ``FLICKER_SHIFT``, away from the object it touches
    or towards the one it is about to touch or has just let go, in random frames near each
    grasp and release (``changes``: (frame, object, a touch begins)).
    """
    out = boxes.copy()
    vis = visible.copy()
    cen = centres.copy()
    n_frames = vis.shape[0]
    if model.jitter > 0:
        face = rng.normal(0.0, model.jitter, size=out.shape)
        lo = out[..., :3] + face[..., :3]
        hi = out[..., 3:] + face[..., 3:]
        # Keep min <= max: a box never turns inside out.
        mid = 0.5 * (lo + hi)
        lo, hi = np.minimum(lo, mid), np.maximum(hi, mid)
        cen = cen + 0.5 * (face[..., :3] + face[..., 3:])
        out = np.concatenate((lo, hi), axis=-1)
    if model.flicker > 0 and model.flicker_frames > 0:
        for frame, obj, begins in changes:
            lo_f = max(0, frame - model.flicker_frames)
            hi_f = min(n_frames, frame + model.flicker_frames + 1)
            for f in range(lo_f, hi_f):
                if rng.random() >= model.flicker or not (vis[f, hand] and vis[f, obj]):
                    continue
                d = cen[f, hand] - cen[f, obj]
                axis = int(np.argmax(np.abs(d)))
                step = np.zeros(3)
                touching = f >= frame if begins else f < frame
                sign = 1.0 if touching else -1.0
                step[axis] = sign * np.sign(d[axis]) * FLICKER_SHIFT
                out[f, hand, :3] += step
                out[f, hand, 3:] += step
                cen[f, hand] += step
    if model.drop > 0:
        miss = rng.random(size=vis.shape) < model.drop
        miss[:, ground] = False
        vis &= ~miss
    out[~vis] = np.nan
    return out, vis, cen
