"""Reading the ``esec.recording/1`` JSON form (plain ``.json`` or gzip ``.json.gz``): every
bad-input rule of the format spec, the first violation in document order raised with its
JSON path (such as ``frames[17].objects.c2.box[3]``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import chain as _chain
from pathlib import Path
from typing import Any, Final, cast

import numpy as np

from esec.bounded import load_json, read_bytes
from esec.errors import LimitError, RecordingError
from esec.geometry import Up, aabb_from_cube
from esec.limits import Limits, current_limits, raise_hint, using_limits
from esec.recording.model import Recording
from esec.recording.objects import (
    _BIG,
    _BOX_NAMES,
    DECLARED_ROLES,
    FORMAT,
    BoolArray,
    FloatArray,
    ObjectInfo,
    Role,
)
from esec.recording.validate import (
    _check_header,
    _check_objects,
    _finite,
    _key,
    _kind,
    _normalise,
    _number_list,
    _quat_norm,
    _show,
)


def _loads(text: str, file: str) -> Any:
    """Parse recording text as the file reader does (NaN literals keep a path)."""
    return load_json(text.encode("utf-8", "surrogatepass"), file, None, "a JSON object")


def read_recording(path: str | Path, limits: Limits | None = None) -> Recording:
    """Read one recording file, ``.json`` or gzip-compressed ``.json.gz``, within
    ``limits`` (default :func:`~esec.limits.current_limits`: size after decompression,
    nesting, number length, coordinate and time magnitude)."""
    lim = limits if limits is not None else current_limits()
    with using_limits(lim):
        return recording_from_json(read_document(path, lim), str(path))


def read_document(path: str | Path, limits: Limits | None = None) -> Any:
    """The parsed JSON document of a recording file (``.json`` or ``.json.gz``), with the
    file-level errors of :func:`read_recording`; the document is not yet validated."""
    lim = limits if limits is not None else current_limits()
    file = str(path)
    if Path(path).is_dir():
        if (Path(path) / "GraphML.xml").is_file():  # a MANIAC key-frame demonstration
            raise RecordingError(
                file, "", "is a directory; expected a .json or .json.gz file (a MANIAC "
                "key-frame demonstration: esec extract DEMO --from maniac-graph --explain)")
        raise RecordingError(
            file, "", "is a directory; expected a .json or .json.gz file (a take folder of "
            "a data set is read by the commands with --from, e.g. esec extract TAKE --from "
            "kit-bimanual --explain, or converted first: esec convert)")
    return load_json(read_bytes(path, lim), file, lim, "a JSON object")


def _objects_from_json(value: object, file: str) -> tuple[ObjectInfo, ...]:
    if not isinstance(value, list):
        raise RecordingError(file, "objects", f"expected a list of objects, got {_kind(value)}")
    out: list[ObjectInfo] = []
    for i, entry in enumerate(value):
        where = f"objects[{i}]"
        if not isinstance(entry, Mapping):
            raise RecordingError(
                file, where, f'expected an object {{"id": ...}}, got {_kind(entry)}'
            )
        if "id" not in entry:
            raise RecordingError(file, f"{where}.id", "missing; expected a non-empty string")
        oid = entry["id"]
        if not isinstance(oid, str) or not oid:
            raise RecordingError(
                file, f"{where}.id", f"expected a non-empty string, got {_show(oid)}"
            )
        role = entry.get("role")
        if role is not None and role not in DECLARED_ROLES:
            raise RecordingError(
                file, f"{where}.role", f'expected "hand" or "ground", got {_show(role)}'
            )
        parent = entry.get("parent")
        if parent is not None and not isinstance(parent, str):
            raise RecordingError(
                file, f"{where}.parent", f"expected an object id, got {_show(parent)}"
            )
        color = entry.get("color")
        out.append(ObjectInfo(oid, cast("Role | None", role), parent, color))
    objects = tuple(out)
    _check_objects(objects, file)
    return objects


def recording_from_json(doc: Mapping[str, Any], source: str = "<json>") -> Recording:
    """Build a :class:`Recording` from a parsed ``esec.recording/1`` document.

    Every rule of the format spec ("What a reader must do with bad input") is checked; the
    first violation in document order raises :class:`RecordingError` with its JSON path.
    Unknown extra fields are ignored; ``null`` for an optional field means "not given".
    """
    file = source
    if not isinstance(doc, Mapping):
        raise RecordingError(file, "", f"expected a JSON object at the top level, got {_kind(doc)}")
    if "format" not in doc:
        raise RecordingError(file, "format", f'missing; expected "{FORMAT}"')
    if doc["format"] != FORMAT:
        raise RecordingError(file, "format", f'expected "{FORMAT}", got {_show(doc["format"])}')
    for name in ("fps", "units", "up", "objects", "frames"):
        if name not in doc:
            raise RecordingError(file, name, "missing; this field is required")
    _check_header(doc["fps"], doc["units"], doc["up"], doc.get("label"), file)
    objects = _objects_from_json(doc["objects"], file)
    index = {o.id: i for i, o in enumerate(objects)}
    frames = doc["frames"]
    if not isinstance(frames, list) or not frames:
        got = "an empty list" if isinstance(frames, list) else _kind(frames)
        raise RecordingError(file, "frames", f"expected a non-empty list of frames, got {got}")
    times, boxes, visible, cubes = _arrays_from_frames(frames, index, file)
    return Recording(
        objects=objects,
        times=times,
        boxes=boxes,
        visible=visible,
        cubes=cubes,
        points=None,
        fps=float(doc["fps"]),
        units="m",
        up=cast(Up, doc["up"]),
        label=doc.get("label"),
        source=file,
    )


_Collected = tuple[
    list[float], FloatArray, list[int], FloatArray, FloatArray, FloatArray, list[int]
]


def _arrays_from_frames(
    frames: list[Any], index: Mapping[str, int], file: str
) -> tuple[FloatArray, FloatArray, BoolArray, FloatArray | None]:
    """times (F,), boxes (F, N, 6), visible (F, N) and cubes (F, N, 10) | None of the frames.

    The fast path collects the geometry in one pass with cheap checks and converts it in
    bulk with numpy; any doubt sends the document through the precise checker, which
    raises at the first violation in document order with its JSON path (so the fast path
    never builds a path string).
    """
    n_frames, n = len(frames), len(index)
    got = _collect_fast(frames, index)
    if got is None:
        _check_frames(frames, index, file)
        # Valid, but not plain JSON types (numpy scalars, tuples in a document built in
        # Python): convert value by value.
        got = _collect_checked(frames, index)
    times, box_flat, box_at, center, size, quat, cube_at = got
    boxes = np.full((n_frames * n, 6), np.nan)
    visible = np.zeros(n_frames * n, dtype=np.bool_)
    at = np.asarray(box_at, dtype=np.intp)
    boxes[at] = box_flat
    visible[at] = True
    cubes: FloatArray | None = None
    if cube_at:
        quat = _normalise(quat)
        at = np.asarray(cube_at, dtype=np.intp)
        boxes[at] = aabb_from_cube(center, size, quat)
        visible[at] = True
        cubes = np.full((n_frames * n, 10), np.nan)
        cubes[at] = np.concatenate([center, size, quat], axis=-1)
        cubes = cubes.reshape(n_frames, n, 10)
    return (
        np.asarray(times, dtype=np.float64),
        boxes.reshape(n_frames, n, 6),
        visible.reshape(n_frames, n),
        cubes,
    )


def _collect_fast(frames: list[Any], index: Mapping[str, int]) -> _Collected | None:
    """The frames' values as arrays, or ``None`` at the first doubt (no message needed)."""
    n = len(index)
    lim = current_limits()
    t_max = lim.max_time
    times: list[float] = []
    box_vals: list[Any] = []
    box_at: list[int] = []
    cube_vals: list[Any] = []
    cube_at: list[int] = []
    prev = -math.inf
    for f, frame in enumerate(frames):
        if not isinstance(frame, dict):
            return None
        t = frame.get("t")
        if not (type(t) is float or type(t) is int) or not (prev < t <= t_max and t >= -t_max):
            return None
        prev = t
        times.append(t)
        objs = frame.get("objects")
        if not isinstance(objs, dict):
            return None
        base = f * n
        for key, geom in objs.items():
            i = index.get(key)
            if i is None or not isinstance(geom, dict):
                return None
            if "box" in geom:
                if "cube" in geom:
                    return None
                box_vals.append(geom["box"])
                box_at.append(base + i)
            elif "cube" in geom:
                cube_vals.append(geom["cube"])
                cube_at.append(base + i)
            else:
                return None
    c_max = lim.max_coordinate
    box_flat = _bulk(box_vals, 6, c_max)
    if box_flat is None or np.any(box_flat[:, 3:] < box_flat[:, :3]):
        return None
    if cube_vals and set(map(type, cube_vals)) != {dict}:
        return None
    try:
        center = _bulk([c["center"] for c in cube_vals], 3, c_max)
        size = _bulk([c["size"] for c in cube_vals], 3, c_max)
        quat = _bulk([c["quat"] for c in cube_vals], 4, _BIG)
    except KeyError:
        return None
    if center is None or size is None or quat is None or not _cube_values_ok(size, quat):
        return None
    return times, box_flat, box_at, center, size, quat, cube_at


def _collect_checked(frames: list[Any], index: Mapping[str, int]) -> _Collected:
    """The frames' values of a document that passed :func:`_check_frames`."""
    n = len(index)
    times: list[float] = []
    box_vals: list[list[float]] = []
    box_at: list[int] = []
    cube_vals: list[list[list[float]]] = []
    cube_at: list[int] = []
    for f, frame in enumerate(frames):
        times.append(float(frame["t"]))
        for key, geom in frame["objects"].items():
            if "box" in geom:
                box_vals.append([float(v) for v in geom["box"]])
                box_at.append(f * n + index[key])
            else:
                c = geom["cube"]
                cube_vals.append([[float(v) for v in c[k]] for k in ("center", "size", "quat")])
                cube_at.append(f * n + index[key])
    return (
        times,
        np.array(box_vals, dtype=np.float64).reshape(-1, 6),
        box_at,
        np.array([c[0] for c in cube_vals], dtype=np.float64).reshape(-1, 3),
        np.array([c[1] for c in cube_vals], dtype=np.float64).reshape(-1, 3),
        np.array([c[2] for c in cube_vals], dtype=np.float64).reshape(-1, 4),
        cube_at,
    )


_PLAIN_NUMBERS: Final = frozenset({int, float})


def _bulk(values: list[Any], width: int, bound: float) -> FloatArray | None:
    """``values`` as a (K, width) float array within ``±bound``, or ``None`` if anything
    is off."""
    if not values:
        return np.empty((0, width))
    if set(map(type, values)) != {list} or set(map(len, values)) != {width}:
        return None
    # bool is an int subclass: checking exact types keeps true/false out.
    if not set(map(type, _chain.from_iterable(values))) <= _PLAIN_NUMBERS:
        return None
    try:
        arr = np.array(values, dtype=np.float64)
    except (OverflowError, ValueError, TypeError):
        return None
    return arr if bool(np.all(np.abs(arr) <= bound)) else None  # NaN fails too


def _cube_values_ok(size: FloatArray, quat: FloatArray) -> bool:
    return bool(np.all(size > 0) and np.all(np.max(np.abs(quat), axis=-1) > 0))


def _coordinates(values: list[float], file: str, path: str) -> None:
    """Each value within ``max_coordinate``, refused at ``path[k]``."""
    lim = current_limits()
    for k, v in enumerate(values):
        if not -lim.max_coordinate <= v <= lim.max_coordinate:
            raise LimitError(file, f"{path}[{k}]", f"coordinate {v:.12g} m is beyond the "
                             f"{raise_hint('max_coordinate', lim)}")


def _check_frames(frames: list[Any], index: Mapping[str, int], file: str) -> None:
    """Walk every frame in document order and raise at the first violation."""
    prev: float | None = None
    for f, frame in enumerate(frames):
        where = f"frames[{f}]"
        if not isinstance(frame, Mapping):
            raise RecordingError(
                file, where, f'expected an object {{"t": ..., "objects": ...}}, got {_kind(frame)}'
            )
        if "t" not in frame:
            raise RecordingError(file, f"{where}.t", "missing; expected the time in seconds")
        t = _finite(frame["t"], file, f"{where}.t", "a finite time in seconds")
        lim = current_limits()
        if not -lim.max_time <= t <= lim.max_time:
            raise LimitError(file, f"{where}.t", f"time {t:.12g} s is beyond the "
                             f"{raise_hint('max_time', lim)}")
        if prev is not None and not t > prev:
            raise RecordingError(
                file,
                f"{where}.t",
                f"time {t!r} is not after frames[{f - 1}].t = {prev!r}; "
                "expected frames in strictly increasing t",
            )
        prev = t
        objs = frame.get("objects")
        if not isinstance(objs, Mapping):
            got = "missing" if "objects" not in frame else f"got {_kind(objs)}"
            raise RecordingError(
                file, f"{where}.objects", f"expected a map from object id to geometry, {got}"
            )
        for key, geom in objs.items():
            _check_geometry(key, geom, index, file, _key(f"{where}.objects", str(key)))


def _check_geometry(
    key: str, geom: object, index: Mapping[str, int], file: str, where: str
) -> None:
    if key not in index:
        raise RecordingError(file, where, f"unknown object id {_show(key)} (not listed in objects)")
    if not isinstance(geom, Mapping):
        raise RecordingError(
            file, where, f'expected {{"box": ...}} or {{"cube": ...}}, got {_kind(geom)}'
        )
    has_box, has_cube = "box" in geom, "cube" in geom
    if has_box == has_cube:
        got = "both" if has_box else "neither"
        raise RecordingError(file, where, f'expected exactly one of "box" or "cube", got {got}')
    if has_box:
        box = _number_list(
            geom["box"], 6, file, f"{where}.box", "[xmin, ymin, zmin, xmax, ymax, zmax]"
        )
        _coordinates(box, file, f"{where}.box")
        for a in range(3):
            if box[a + 3] < box[a]:
                raise RecordingError(
                    file,
                    f"{where}.box[{a + 3}]",
                    f"{_BOX_NAMES[a + 3]} {float(box[a + 3])!r} is below {_BOX_NAMES[a]} "
                    f"{float(box[a])!r}; "
                    "expected min <= max on each axis",
                )
        return
    cube = geom["cube"]
    cw = f"{where}.cube"
    if not isinstance(cube, Mapping):
        raise RecordingError(
            file,
            cw,
            'expected {"center": [x, y, z], "size": [sx, sy, sz], "quat": [w, x, y, z]}, '
            f"got {_kind(cube)}",
        )
    for name in ("center", "size", "quat"):
        if name not in cube:
            raise RecordingError(file, f"{cw}.{name}", "missing; a cube has center, size and quat")
    _coordinates(_number_list(cube["center"], 3, file, f"{cw}.center", "[x, y, z]"), file,
                 f"{cw}.center")
    size = _number_list(cube["size"], 3, file, f"{cw}.size", "[sx, sy, sz]")
    for k, s in enumerate(size):
        if not s > 0:
            raise RecordingError(
                file, f"{cw}.size[{k}]", f"expected a positive edge length, got {s!r}"
            )
    _coordinates(size, file, f"{cw}.size")
    quat = _number_list(cube["quat"], 4, file, f"{cw}.quat", "[w, x, y, z]")
    if not _quat_norm(np.asarray(quat))[0][0] > 0:
        raise RecordingError(file, f"{cw}.quat", "a zero quaternion is not a rotation")
