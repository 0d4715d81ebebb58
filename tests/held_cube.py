"""A hand holding a cube over a table, for the tests of the trend rule's back-and-forth
and shaking tests: lifted 15 cm (0.5-1.5 s) and put back (4.5-5.5 s), with an extra
height profile in between (a shake, a strike)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from esec.params import Params
from esec.recording import Recording, recording_from_boxes
from esec.relations import relations_from_recording
from esec.roles import pair_lookup

Floats = npt.NDArray[np.float64]


def times(fps: float) -> Floats:
    return np.arange(0, 6.5, 1 / fps)


def ramp(t: Floats, t0: float, t1: float) -> Floats:
    """A minimum-jerk step from 0 at ``t0`` to 1 at ``t1``."""
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    out: Floats = 10 * s**3 - 15 * s**4 + 6 * s**5
    return out


def _box(c: Floats, size: float) -> Floats:
    return np.concatenate([c - size / 2, c + size / 2], axis=-1)


def held_cube(fps: float, extra: Floats | None = None, noise: float = 0.0) -> Recording:
    """The lift and the put-down, ``extra(t)`` added to the cube's height; ``noise``: box
    jitter (m) of the hand and the cube."""
    t = times(fps)
    height = 0.15 * (ramp(t, 0.5, 1.5) - ramp(t, 4.5, 5.5))
    if extra is not None:
        height = height + extra
    cube = np.stack([np.zeros_like(t), np.zeros_like(t), 0.025 + height], axis=1)
    hand = cube + np.array([0.0, 0.0, 0.045])
    table = np.tile([-0.5, -0.5, -0.02, 0.5, 0.5, 0.0], (t.size, 1))
    boxes = np.stack([_box(hand, 0.04), table, _box(cube, 0.05)], axis=1)
    if noise:
        rng = np.random.default_rng(5)
        boxes[:, [0, 2]] += rng.normal(0, noise, (t.size, 2, 6))
    return recording_from_boxes(["hand", "table", "cube"], boxes, fps=fps,
                                roles={"hand": "hand", "ground": "table"})


def shake(fps: float, amplitude: float = 0.03, freq: float = 1.5, noise: float = 0.0
          ) -> Recording:
    """Shaken up and down by ``amplitude`` either way at ``freq`` Hz from 2 to 4 s."""
    t = times(fps)
    up_down = np.where((t >= 2.0) & (t < 4.0),
                       amplitude * np.sin(2 * np.pi * freq * (t - 2.0)), 0.0)
    return held_cube(fps, up_down, noise)


def cube_table(rec: Recording, params: Params) -> npt.NDArray[np.int8]:
    """The dynamic codes of the pair cube, table."""
    rel = relations_from_recording(rec, params)
    return np.asarray(rel.dynamic[:, pair_lookup(rec.n_objects)[2, 1]])
