"""Writing the ``esec.recording/1`` JSON form, atomically."""

from __future__ import annotations

import gzip
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from esec.errors import ParameterError
from esec.fileio import atomic_write_bytes
from esec.recording.model import Recording
from esec.recording.objects import (
    FORMAT,
)


def recording_to_json(rec: Recording) -> dict[str, Any]:
    """The ``esec.recording/1`` document of ``rec``: a ``cube`` geometry where the recording
    has one, a ``box`` elsewhere. Point clouds have no JSON form in version 1 and are left
    out (their boxes are written)."""
    doc: dict[str, Any] = {"format": FORMAT, "fps": rec.fps, "units": rec.units, "up": rec.up}
    if rec.label is not None:
        doc["label"] = rec.label
    objects: list[dict[str, Any]] = []
    for o in rec.objects:
        entry: dict[str, Any] = {"id": o.id}
        for name in ("role", "parent", "color"):
            if getattr(o, name) is not None:
                entry[name] = getattr(o, name)
        objects.append(entry)
    doc["objects"] = objects
    ids = rec.ids
    boxes = rec.boxes.tolist()
    visible = rec.visible.tolist()
    if rec.cubes is not None:
        has_cube = (~np.isnan(rec.cubes[..., 0])).tolist()
        cubes = rec.cubes.tolist()
    frames: list[dict[str, Any]] = []
    for f, t in enumerate(rec.times.tolist()):
        geo: dict[str, Any] = {}
        for i, seen in enumerate(visible[f]):
            if not seen:
                continue
            if rec.cubes is not None and has_cube[f][i]:
                c = cubes[f][i]
                geo[ids[i]] = {"cube": {"center": c[0:3], "size": c[3:6], "quat": c[6:10]}}
            else:
                geo[ids[i]] = {"box": boxes[f][i]}
        frames.append({"t": t, "objects": geo})
    doc["frames"] = frames
    return doc


def _dumps(doc: Mapping[str, Any]) -> str:
    """JSON text with one object and one frame per line: diff-friendly and compact."""
    dump = json.dumps
    lines = ["{"]
    for k, v in doc.items():
        if k in ("objects", "frames") and isinstance(v, list):
            inner = ",\n".join(f"  {dump(x, allow_nan=False)}" for x in v)
            lines.append(f"{dump(k)}: [\n{inner}\n],")
        else:
            lines.append(f"{dump(k)}: {dump(v, allow_nan=False)},")
    lines[-1] = lines[-1].rstrip(",")
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_recording(rec: Recording, path: str | Path, *, drop_points: bool = False) -> None:
    """Write ``rec`` atomically (never a half-written file); gzip when the name ends in
    ``.gz``. The JSON form carries boxes and cubes, not point clouds: a recording with
    ``points`` is refused unless ``drop_points=True`` says they may stay behind (their
    boxes are written; ``esec.sim.points_to_npz`` writes the clouds beside the file and
    ``esec.sim.points_from_npz`` reads them back)."""
    if rec.points is not None and not drop_points:
        raise ParameterError(
            f"{path}: the recording has point clouds, which the JSON form does not carry; "
            "write_recording(..., drop_points=True) writes their boxes alone "
            "(esec.sim.points_to_npz keeps the clouds beside the file)"
        )
    data = _dumps(recording_to_json(rec)).encode("utf-8")
    if str(path).endswith(".gz"):
        # Level 1: float text compresses poorly anyway; 5x faster than 6 for ~10% more bytes.
        data = gzip.compress(data, compresslevel=1, mtime=0)
    atomic_write_bytes(path, data)
