"""What a browser page needs to replay a recording: one JSON-ready dictionary.

Every object becomes a track of oriented boxes, one per frame (``None`` where it is not
visible): centre, full edge lengths and a unit quaternion ``w x y z`` in the recording's own
coordinates; the page turns its ``up`` axis to the screen's. A frame that gave only an
axis-aligned box gets the identity rotation. Times are seconds from the first frame, so a
page and the study's reaction times share one clock.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Final

import numpy as np

from esec.recording import Recording

__all__ = ["DEFAULT_COLOURS", "scene_duration", "scene_payload"]

#: Colours for objects a recording gives none (a colour-blind safe palette).
DEFAULT_COLOURS: Final = (
    "#4477aa", "#228833", "#ccbb44", "#66ccee", "#aa3377", "#bbbbbb", "#ee6677",
)
#: Decimals kept for positions and sizes (0.1 mm): enough to draw, a third of the bytes.
_DECIMALS: Final = 4
#: Smallest edge drawn, in the recording's units: a flat box still shows as a sheet.
_MIN_EDGE: Final = 1e-3


def scene_duration(rec: Recording) -> float:
    """The scene's length in seconds: from its first to its last frame."""
    return float(rec.times[-1] - rec.times[0])


def _tracks(rec: Recording) -> list[list[list[float] | None]]:
    boxes = np.asarray(rec.boxes, dtype=np.float64)
    centre = (boxes[..., :3] + boxes[..., 3:]) / 2
    size = np.maximum(boxes[..., 3:] - boxes[..., :3], _MIN_EDGE)
    quat = np.zeros((*boxes.shape[:2], 4))
    quat[..., 0] = 1.0
    if rec.cubes is not None:
        cubes = np.asarray(rec.cubes, dtype=np.float64)
        has = ~np.isnan(cubes[..., 0])
        centre = np.where(has[..., None], cubes[..., :3], centre)
        size = np.where(has[..., None], np.maximum(cubes[..., 3:6], _MIN_EDGE), size)
        quat = np.where(has[..., None], cubes[..., 6:10], quat)
    values = np.round(np.concatenate([centre, size, quat], axis=-1), _DECIMALS)
    tracks: list[list[list[float] | None]] = []
    for n in range(rec.n_objects):
        vis = rec.visible[:, n]
        tracks.append([values[f, n].tolist() if vis[f] else None for f in range(rec.n_frames)])
    return tracks


def scene_payload(
    rec: Recording, roles: Mapping[str, str | None] | None = None
) -> dict[str, Any]:
    """The replay data of ``rec``. ``roles`` maps role names ("hand", "ground", "1", "2",
    "3") to object ids, as a chain's ``roles`` does; without it the declared roles are
    used. Each object gets its role's thesis tag ("H", "G", "1", ...) or ``None``."""
    tag_of: dict[str, str] = {}
    if roles is not None:
        short = {"hand": "H", "ground": "G", "1": "1", "2": "2", "3": "3"}
        tag_of = {oid: short[r] for r, oid in roles.items() if oid is not None and r in short}
    objects = []
    for i, o in enumerate(rec.objects):
        role = o.role
        tag = tag_of.get(o.id) or {"hand": "H", "ground": "G"}.get(role or "")
        if tag == "H":
            role = "hand"
        elif tag == "G":
            role = "ground"
        objects.append({
            "id": o.id,
            "color": o.color or DEFAULT_COLOURS[i % len(DEFAULT_COLOURS)],
            "role": role,
            "tag": tag,
        })
    t0 = float(rec.times[0])
    return {
        "name": rec.source,
        "label": rec.label,
        "fps": rec.fps,
        "up": rec.up,
        "duration": scene_duration(rec),
        "times": [round(float(t) - t0, 6) for t in rec.times],
        "objects": objects,
        "tracks": _tracks(rec),
    }
