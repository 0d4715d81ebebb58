"""A put-on-top recording written by hand, as a new user would write one from
docs/recording-format.md: a hand cube lowers onto cube_a, lifts it off the table, carries
it over cube_b, sets it down on top and lets go."""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np

FPS = 10.0
TABLE = [-0.5, -0.5, -0.04, 0.5, 0.5, 0.0]
SIDE, HAND = 0.06, 0.08


def _box(centre: np.ndarray, size: float) -> list[float]:
    h = size / 2
    return [round(float(v), 6) for v in (*(centre - h), *(centre + h))]


def _up(z: float) -> np.ndarray:
    return np.array([0.0, 0.0, z])


def put_on_top_frames() -> list[dict[str, list[float]]]:
    """Per frame: the boxes of hand, cube_a and cube_b (metres, +z up)."""
    a = np.array([-0.2, 0.0, SIDE / 2])
    b = np.array([0.2, 0.0, SIDE / 2])
    grip = np.array([0.0, 0.0, SIDE / 2 + HAND / 2])  # hand centre above a's centre
    start = a + grip + _up(0.3)
    keys = [  # (hand centre, a centre)
        (start, a),
        (a + grip, a),                                   # touch a
        (a + grip, a),
        (a + grip + _up(0.15), a + _up(0.15)),      # lift a off the table
        (b + grip + _up(0.15 + SIDE), b + _up(0.15 + SIDE)),  # carry over b
        (b + grip + _up(SIDE), b + _up(SIDE)),      # set a down on b
        (b + grip + _up(SIDE), b + _up(SIDE)),
        (b + grip + _up(SIDE + 0.3), b + _up(SIDE)),  # let go, hand leaves
    ]
    frames = []
    for (h0, a0), (h1, a1) in itertools.pairwise(keys):
        for s in np.linspace(0.0, 1.0, 10, endpoint=False):
            frames.append({"hand": _box(h0 + s * (h1 - h0), HAND),
                           "cube_a": _box(a0 + s * (a1 - a0), SIDE),
                           "cube_b": _box(b, SIDE)})
    frames.append({"hand": _box(keys[-1][0], HAND), "cube_a": _box(keys[-1][1], SIDE),
                   "cube_b": _box(b, SIDE)})
    return frames


def put_on_top_doc(scale: float = 1.0, y_up: bool = False, fps: float = FPS,
                   time_scale: float = 1.0) -> dict[str, Any]:
    """The recording as JSON; ``scale`` multiplies every coordinate (1000: millimetres),
    ``y_up`` swaps y and z (a y-up scene), ``time_scale`` multiplies the times."""

    def geo(box: list[float]) -> dict[str, list[float]]:
        v = [c * scale for c in box]
        if y_up:
            v = [v[0], v[2], v[1], v[3], v[5], v[4]]
        return {"box": [round(c, 6) for c in v]}

    frames = []
    for k, boxes in enumerate(put_on_top_frames()):
        objs = {"table": geo(TABLE), **{oid: geo(b) for oid, b in boxes.items()}}
        frames.append({"t": round(k / FPS * time_scale, 6), "objects": objs})
    return {
        "format": "esec.recording/1", "fps": fps, "units": "m",
        "up": "+z", "label": "put_on_top",
        "objects": [{"id": "hand", "role": "hand"}, {"id": "table", "role": "ground"},
                    {"id": "cube_a"}, {"id": "cube_b"}],
        "frames": frames,
    }


def write_doc(doc: dict[str, Any], path: Path) -> Path:
    path.write_text(json.dumps(doc, indent=1))
    return path
