"""Reading the ``esec.recording/1`` JSON form (plain ``.json`` or gzip ``.json.gz``): every
bad-input rule of the format spec, the first violation in document order raised with its
JSON path (such as ``frames[17].objects.c2.box[3]``)."""

from __future__ import annotations

import gzip
import json
import math
import zlib
from collections.abc import Mapping
from itertools import chain as _chain
from pathlib import Path
from typing import Any, Final, cast

import numpy as np

from esec.errors import RecordingError
from esec.geometry import aabb_from_cube
from esec.recording.model import Recording
from esec.recording.objects import (
    _BIG,
    _BOX_NAMES,
    _GZIP_MAGIC,
    FORMAT,
    ROLES,
    BoolArray,
    FloatArray,
    ObjectInfo,
    Role,
    Up,
)
from esec.recording.validate import (
    _check_header,
    _check_objects,
    _finite,
    _key,
    _kind,
    _NonFinite,
    _normalise,
    _number_list,
    _show,
)


class _DupDict(dict[str, Any]):
    """A JSON object that had a repeated key (the parser would keep only the last)."""

    dup: str = ""


def _loads(text: str, file: str) -> Any:
    flags: list[str] = []

    def constant(name: str) -> _NonFinite:
        flags.append("nonfinite")
        return _NonFinite(name)

    def pairs_hook(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        d = dict(pairs)
        if len(d) == len(pairs):
            return d
        dd = _DupDict(d)
        seen: set[str] = set()
        for k, _ in pairs:
            if k in seen:
                dd.dup = k
                break
            seen.add(k)
        flags.append("dup")
        return dd

    if not text.strip():
        raise RecordingError(file, "", "empty file; expected a JSON object")
    try:
        doc = json.loads(text, parse_constant=constant, object_pairs_hook=pairs_hook)
    except json.JSONDecodeError as exc:
        raise RecordingError(
            file, f"line {exc.lineno}, column {exc.colno}", f"invalid JSON: {exc.msg}"
        ) from None
    except RecursionError:
        raise RecordingError(file, "", "invalid JSON: nested too deeply") from None
    if flags:
        _raise_first_oddity(doc, "", file)
    return doc


def _raise_first_oddity(value: Any, path: str, file: str) -> None:
    """Find, in document order, the first NaN/Infinity literal or repeated key and raise."""
    if isinstance(value, _NonFinite):
        raise RecordingError(
            file,
            path or "(top level)",
            f"expected a finite number, got {value.text} (not allowed in JSON)",
        )
    if isinstance(value, _DupDict):
        raise RecordingError(
            file, path or "(top level)", f"duplicate key {_show(value.dup)} in one JSON object"
        )
    if isinstance(value, dict):
        for k, v in value.items():
            _raise_first_oddity(v, _key(path, k), file)
    elif isinstance(value, list):
        for k, v in enumerate(value):
            _raise_first_oddity(v, f"{path}[{k}]", file)


def read_recording(path: str | Path) -> Recording:
    """Read one recording file, ``.json`` or gzip-compressed ``.json.gz``."""
    file = str(path)
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise RecordingError(file, "", "no such file") from None
    except IsADirectoryError:
        raise RecordingError(
            file, "", "is a directory; expected a .json or .json.gz file"
        ) from None
    except PermissionError:
        raise RecordingError(file, "", "permission denied") from None
    except OSError as exc:
        raise RecordingError(file, "", f"cannot read: {exc.strerror or exc}") from None
    if p.name.endswith(".gz"):
        try:
            raw = gzip.decompress(raw)
        except (gzip.BadGzipFile, EOFError, zlib.error) as exc:
            raise RecordingError(
                file, "", f"not a valid gzip file (the name ends in .gz): {exc}"
            ) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        hint = "; it looks gzip-compressed: name it .json.gz" if raw[:2] == _GZIP_MAGIC else ""
        raise RecordingError(file, f"byte {exc.start}", f"not UTF-8 text{hint}") from None
    return recording_from_json(_loads(text, file), file)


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
        if role is not None and role not in ROLES:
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
        if not (type(t) is float or type(t) is int) or not (prev < t <= _BIG and t >= -_BIG):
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
    box_flat = _bulk(box_vals, 6)
    if box_flat is None or np.any(box_flat[:, 3:] < box_flat[:, :3]):
        return None
    if cube_vals and set(map(type, cube_vals)) != {dict}:
        return None
    try:
        center = _bulk([c["center"] for c in cube_vals], 3)
        size = _bulk([c["size"] for c in cube_vals], 3)
        quat = _bulk([c["quat"] for c in cube_vals], 4)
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


def _bulk(values: list[Any], width: int) -> FloatArray | None:
    """``values`` as a (K, width) finite float array, or ``None`` if anything is off."""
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
    return arr if bool(np.all(np.isfinite(arr))) else None


def _cube_values_ok(size: FloatArray, quat: FloatArray) -> bool:
    return bool(np.all(size > 0) and np.all(np.linalg.norm(quat, axis=-1) > 0))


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
        for a in range(3):
            if box[a + 3] < box[a]:
                raise RecordingError(
                    file,
                    f"{where}.box[{a + 3}]",
                    f"{_BOX_NAMES[a + 3]} {box[a + 3]!r} is below {_BOX_NAMES[a]} {box[a]!r}; "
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
    _number_list(cube["center"], 3, file, f"{cw}.center", "[x, y, z]")
    size = _number_list(cube["size"], 3, file, f"{cw}.size", "[sx, sy, sz]")
    for k, s in enumerate(size):
        if not s > 0:
            raise RecordingError(
                file, f"{cw}.size[{k}]", f"expected a positive edge length, got {s!r}"
            )
    quat = _number_list(cube["quat"], 4, file, f"{cw}.quat", "[w, x, y, z]")
    if not np.linalg.norm(np.asarray(quat)) > 0:
        raise RecordingError(file, f"{cw}.quat", "a zero quaternion is not a rotation")
