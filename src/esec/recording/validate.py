"""Checks shared by every way of building a recording: each violation raises
:class:`~esec.errors.RecordingError` naming the file, the path and what was expected."""

from __future__ import annotations

import json
import math
import numbers
import re
from collections.abc import Mapping, Sequence
from typing import Final, cast

import numpy as np

from esec.bounded import NonFinite as _NonFinite
from esec.errors import LimitError, ParameterError, RecordingError
from esec.frozen import FrozenMap
from esec.geometry import UP_AXES
from esec.limits import current_limits, raise_hint
from esec.recording.objects import (
    _BIG,
    _BOX_NAMES,
    _COLOR,
    _LABEL,
    _PLAIN_KEY,
    DECLARED_ROLES,
    FORMAT,
    BoolArray,
    FloatArray,
    ObjectInfo,
)

_SURROGATE: Final = re.compile("[\ud800-\udfff]")


def _kind(value: object) -> str:
    """How a JSON value is named in messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "an object"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, _NonFinite):
        return value.text
    return type(value).__name__


def _show(value: object) -> str:
    """A short rendering of a bad value for a message."""
    if isinstance(value, str):
        text = json.dumps(value)
        return text if len(text) <= 40 else text[:37] + '..."'
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    if isinstance(value, int | float | _NonFinite):
        text = value.text if isinstance(value, _NonFinite) else json.dumps(value)  # NaN, not nan
        return text if len(text) <= 40 else text[:20] + "..." + text[-8:]
    return _kind(value)


def _key(base: str, key: str) -> str:
    """JSON path of ``base``'s member ``key``: ``a.b`` or ``a["odd key"]``."""
    if _PLAIN_KEY.match(key):
        return f"{base}.{key}" if base else key
    return f"{base}[{json.dumps(key)}]"


def _is_number(value: object) -> bool:
    # bool is an int subclass in Python but not a number in JSON.
    return isinstance(value, int | float) and not isinstance(value, bool)


def _finite(value: object, file: str, path: str, what: str = "a finite number") -> float:
    if not _is_number(value):
        raise RecordingError(file, path, f"expected {what}, got {_show(value)}")
    x = cast(float, value)
    if not -_BIG <= x <= _BIG:  # NaN fails both comparisons; huge ints fail without overflow
        raise RecordingError(file, path, f"expected {what}, got {_show(value)}")
    return float(x)


def _number_list(value: object, n: int, file: str, path: str, layout: str) -> list[float]:
    if not isinstance(value, list | tuple):
        raise RecordingError(
            file, path, f"expected a list of {n} numbers {layout}, got {_kind(value)}"
        )
    if len(value) != n:
        raise RecordingError(
            file, path, f"expected a list of {n} numbers {layout}, got {len(value)} values"
        )
    return [_finite(v, file, f"{path}[{k}]") for k, v in enumerate(value)]


def positive_fps(fps: object, where: str) -> float:
    """``fps`` given in Python (a stream, a trajectory) as a float: a positive finite
    number, not a string from a config file (the windows are seconds long, counted in
    frames). A file's ``fps`` is checked with its place by :func:`_check_header`."""
    if (isinstance(fps, bool) or not isinstance(fps, numbers.Real)
            or not math.isfinite(float(fps)) or float(fps) <= 0):
        raise ParameterError(f"{where}: fps: expected a positive finite number, got {fps!r}")
    return float(fps)


def _check_header(fps: object, units: object, up: object, label: object, file: str) -> None:
    """The recording-level fields (format spec, table "Shape")."""
    if not _is_number(fps) or not 0 < cast(float, fps) <= _BIG:
        raise RecordingError(file, "fps", f"expected a positive finite number, got {_show(fps)}")
    lim = current_limits()
    if cast(float, fps) > lim.max_fps:
        # 2e19 fps would overflow the frame counts of the 0.5 s window in extraction.
        raise LimitError(file, "fps", f"{_show(fps)} is beyond the {raise_hint('max_fps', lim)}")
    if units != "m":
        raise RecordingError(
            file, "units", f'expected "m" (metres, the only unit of {FORMAT}), got {_show(units)}'
        )
    if up not in UP_AXES:
        raise RecordingError(file, "up", f"expected one of {' '.join(UP_AXES)}, got {_show(up)}")
    if label is not None and not (isinstance(label, str) and _LABEL.match(label)):
        raise RecordingError(
            file,
            "label",
            f'expected a lower-case identifier such as "put_on_top", got {_show(label)}',
        )


def _check_objects(objects: Sequence[ObjectInfo], file: str) -> None:
    """Ids unique and non-empty, at most one hand and one ground, parents known and acyclic."""
    first: dict[str, int] = {}
    role_of: dict[str, int] = {}
    for i, o in enumerate(objects):
        where = f"objects[{i}]"
        if not isinstance(o, ObjectInfo):
            raise RecordingError(file, where, f"expected an ObjectInfo, got {type(o).__name__}")
        if not isinstance(o.id, str) or not o.id:
            raise RecordingError(
                file, f"{where}.id", f"expected a non-empty string, got {_show(o.id)}"
            )
        if _SURROGATE.search(o.id):
            raise RecordingError(
                file, f"{where}.id", "a lone surrogate in the id; expected valid Unicode text"
            )
        if o.id in first:
            raise RecordingError(
                file, f"{where}.id", f"duplicate id {_show(o.id)} (also objects[{first[o.id]}])"
            )
        first[o.id] = i
        if o.role is not None:
            if o.role not in DECLARED_ROLES:
                raise RecordingError(
                    file, f"{where}.role", f'expected "hand" or "ground", got {_show(o.role)}'
                )
            if o.role in role_of:
                raise RecordingError(
                    file,
                    f"{where}.role",
                    f"a second {o.role} (objects[{role_of[o.role]}] is already the {o.role}); "
                    f'at most one object has role "{o.role}"',
                )
            role_of[o.role] = i
        if o.color is not None and not (isinstance(o.color, str) and _COLOR.match(o.color)):
            raise RecordingError(
                file, f"{where}.color", f'expected "#rrggbb", got {_show(o.color)}'
            )
    parent_of: dict[str, str] = {}
    for i, o in enumerate(objects):
        if o.parent is None:
            continue
        where = f"objects[{i}].parent"
        if not isinstance(o.parent, str):
            raise RecordingError(file, where, f"expected an object id, got {_show(o.parent)}")
        if o.parent == o.id:
            raise RecordingError(file, where, f"object {_show(o.id)} cannot be its own parent")
        if o.parent not in first:
            raise RecordingError(file, where, f"unknown object id {_show(o.parent)}")
        parent_of[o.id] = o.parent
    _check_parent_cycles(objects, parent_of, first, file)


def _check_parent_cycles(objects: Sequence[ObjectInfo], parent_of: Mapping[str, str],
                         first: Mapping[str, int], file: str) -> None:
    """Parent chains must not loop. One traversal (each object is walked once): reported
    at the first object in order that lies on a loop, the loop written from there."""
    state: dict[str, int] = {}  # 1: on the walk being followed, 2: finished
    best: list[str] | None = None
    for o in objects:
        walk: list[str] = []
        cur: str | None = o.id
        while cur is not None and cur not in state:
            state[cur] = 1
            walk.append(cur)
            cur = parent_of.get(cur)
        if cur is not None and state[cur] == 1:  # came back into this walk: a loop
            loop = walk[walk.index(cur):]
            start = min(range(len(loop)), key=lambda k: first[loop[k]])
            loop = loop[start:] + loop[:start]
            if best is None or first[loop[0]] < first[best[0]]:
                best = loop
        for w in walk:
            state[w] = 2
    if best is not None:
        text = " -> ".join(_show(x).strip('"') for x in [*best, best[0]])
        raise RecordingError(file, f"objects[{first[best[0]]}].parent", f"parent cycle {text}")


def _float_array(value: object, name: str, file: str) -> FloatArray:
    try:
        return np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError, OverflowError):
        raise RecordingError(file, name, "expected an array of numbers") from None


def visible_from_boxes(boxes: FloatArray) -> BoolArray:
    """Where no visibility is given: an object is absent in a frame whose box is NaN in all
    six numbers (the array form of "not in the frame's map", format ``frames[].objects``).
    A box that is NaN only in part is not absent: it stays visible, and
    :func:`check_finite_boxes` refuses it."""
    return np.asarray(~np.all(np.isnan(boxes), axis=-1), dtype=np.bool_)


def check_finite_boxes(boxes: FloatArray, visible: BoolArray, ids: Sequence[str], file: str,
                       frame: int | None = None) -> None:
    """The one rule for boxes given as arrays (``recording_from_boxes``, :class:`Recording`,
    and every :class:`Frame` pushed into ``ChainBuilder`` or ``FramePredictor``): a visible
    object's box is six finite numbers; NaN or ±inf in it is an error naming the frame,
    the object and the coordinate (format spec: "NaN or infinite numbers ... are errors").
    Absent objects' boxes are not read. ``boxes (F, N, 6)`` and ``visible (F, N)`` for a
    recording; ``(N, 6)``, ``(N,)`` and its index ``frame`` for one frame of a stream."""
    finite = np.isfinite(boxes)
    if np.count_nonzero(finite) == finite.size:  # the common case, in one pass
        return
    bad = visible & ~np.all(finite, axis=-1)
    if not np.any(bad):
        return
    *lead, n = (int(v) for v in np.argwhere(bad)[0])
    k = int(np.flatnonzero(~finite[(*lead, n)])[0])
    value = boxes[(*lead, n, k)]
    f = lead[0] if frame is None else frame
    # The array index is the place (as for every array given in Python); the frame, the
    # object and the coordinate are said in words, the same on both paths.
    place = f"boxes[{f}, {n}, {k}]" if frame is None else f"frame {f}: boxes[{n}, {k}]"
    raise RecordingError(
        file, place,
        f"object {ids[n]!r} in frame {f}, {_BOX_NAMES[k]}: expected a finite number for a "
        f"visible object, got {value} (an object absent in this frame is marked not "
        "visible)",
    )


def _check_box_values(boxes: FloatArray, visible: BoolArray, file: str,
                      ids: Sequence[str]) -> None:
    """Visible boxes finite with min <= max per axis (format spec, geometry ``box``)."""
    check_finite_boxes(boxes, visible, ids, file)
    _check_magnitude(boxes, visible[..., None], file, "boxes")
    inverted = visible[..., None] & (boxes[..., 3:] < boxes[..., :3])
    if np.any(inverted):
        f, n, a = (int(v) for v in np.argwhere(inverted)[0])
        raise RecordingError(
            file,
            f"boxes[{f}, {n}, {a + 3}]",
            f"{_BOX_NAMES[a + 3]} {float(boxes[f, n, a + 3])!r} is below {_BOX_NAMES[a]} "
            f"{float(boxes[f, n, a])!r}; expected min <= max on each axis",
        )


def _check_magnitude(values: FloatArray, where: BoolArray, file: str, name: str) -> None:
    """Finite values of ``values[where]`` within ``max_coordinate``, refused at
    ``name[f, n, k]``: beyond it squared distances overflow."""
    lim = current_limits()
    with np.errstate(invalid="ignore"):
        big = where & (np.abs(values) > lim.max_coordinate) & np.isfinite(values)
    if np.any(big):
        idx = tuple(int(v) for v in np.argwhere(big)[0])
        raise LimitError(
            file, f"{name}[{', '.join(map(str, idx))}]",
            f"coordinate {values[idx]:.12g} m is beyond the {raise_hint('max_coordinate', lim)}",
        )


def _check_time_values(times: FloatArray, file: str) -> None:
    """|t| within ``max_time`` (finite times are checked before)."""
    lim = current_limits()
    big = np.abs(times) > lim.max_time
    if np.any(big):
        f = int(np.flatnonzero(big)[0])
        raise LimitError(
            file, f"times[{f}]", f"time {times[f]:.12g} s is beyond the "
            f"{raise_hint('max_time', lim)}"
        )


def _quat_norm(quat: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(scale, norm of quat / scale)`` along the last axis, scale the largest |component|:
    no overflow for [1e200, 0, 0, 0], no underflow to zero for [1e-170, 0, 0, 0]."""
    scale = np.max(np.abs(quat), axis=-1, keepdims=True)
    safe = np.where(scale > 0, scale, 1.0)
    return scale, np.linalg.norm(quat / safe, axis=-1, keepdims=True)


def cube_rows(cubes: FloatArray) -> BoolArray:
    """Where an object has a cube: a row with any number in it (a row of NaN only is a
    box-only object or an absent one; a row NaN in part is a broken cube, an error)."""
    out: BoolArray = ~np.all(np.isnan(cubes), axis=-1)
    return out


def check_frame_cubes(cubes: FloatArray | None, visible: BoolArray, file: str,
                      frame: int, ids: Sequence[str] | None = None) -> None:
    """The cubes of one streamed frame ``(N, 10)`` under the rule of a recording's: each
    visible object's cube has a finite centre, a positive size and a unit quaternion
    (a tracker's NaN quaternion for a lost rigid body is an error, not a cube ignored)."""
    if cubes is None:
        return
    has = cube_rows(cubes) & visible
    if np.any(has):
        _check_cube_values(cubes[None], has[None], file, frame, ids)


#: How far from 1 a given quaternion's norm may be (it is normalised where it is used,
#: ``esec.geometry``): an engine's float32 unit quaternion is within about 1e-6 of unit
#: length, a wrong one far from it.
UNIT_QUATERNION_TOLERANCE = 1e-5


def _check_cube_values(cubes: FloatArray, has: BoolArray, file: str,
                       frame: int | None = None, ids: Sequence[str] | None = None) -> None:
    """Finite cubes with positive sizes and unit quaternions, within
    :data:`UNIT_QUATERNION_TOLERANCE` (``frame``: the index of a streamed frame,
    ``cubes (1, N, 10)``; ``ids``: the objects, named in the error as the box rule names
    them)."""
    c = cubes[has]
    where = np.argwhere(has)
    _check_magnitude(cubes[..., :6], has[..., None], file, "cubes")
    bad = ~np.all(np.isfinite(c), axis=-1) | np.any(c[:, 3:6] <= 0, axis=-1)
    what = "expected finite centre, positive size and a unit quaternion, got "
    if c.size and not np.any(bad):
        scale, norm = _quat_norm(c[:, 6:])
        # scale above 2 is no unit quaternion; clipping keeps scale * norm from overflowing
        length = (np.minimum(scale, 2.0) * norm)[:, 0]
        bad |= np.abs(length - 1.0) > UNIT_QUATERNION_TOLERANCE
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            shown = f"{length[i]:.9g}" if scale[i, 0] <= 2.0 else "above 2"
            what = (f"expected a unit quaternion (w, x, y, z; norm within "
                    f"{UNIT_QUATERNION_TOLERANCE:g} of 1), got norm {shown}: normalise it; "
                    "the cube is ")
    if np.any(bad):
        f, n = (int(v) for v in where[int(np.flatnonzero(bad)[0])])
        raise RecordingError(
            file,
            f"cubes[{f}, {n}]" if frame is None else f"frame {frame}: cubes[{n}]",
            ("" if ids is None else f"object {ids[n]!r}: ") + what + f"{cubes[f, n].tolist()}",
        )


def _freeze_points(
    points: Mapping[int, Sequence[object]], visible: BoolArray, file: str
) -> Mapping[int, Sequence[FloatArray | None]]:
    """Read-only clouds per object index; a cloud exactly where the object is visible."""
    n_frames, n = visible.shape
    frozen: dict[int, tuple[FloatArray | None, ...]] = {}
    for i, seq in points.items():
        if not isinstance(i, int) or not 0 <= i < n:
            raise RecordingError(file, f"points[{i!r}]", f"expected an object index 0..{n - 1}")
        if len(seq) != n_frames:
            raise RecordingError(
                file, f"points[{i}]", f"expected {n_frames} frames, got {len(seq)}"
            )
        clouds: list[FloatArray | None] = []
        for f, cloud in enumerate(seq):
            if (cloud is not None) != bool(visible[f, i]):
                state = "visible" if visible[f, i] else "not visible"
                raise RecordingError(
                    file,
                    f"points[{i}][{f}]",
                    f"the object is {state} in this frame; expected "
                    + ("a cloud" if visible[f, i] else "None"),
                )
            clouds.append(None if cloud is None else _cloud(cloud, file, f"points[{i}][{f}]"))
        frozen[i] = tuple(clouds)
    return FrozenMap(frozen)


def _cloud(value: object, file: str, path: str) -> FloatArray:
    if (
        isinstance(value, np.ndarray)
        and value.dtype == np.float64
        and value.ndim == 2
        and value.shape[1] == 3
        and not value.flags.writeable
        and value.flags.owndata
    ):
        return value  # already one of our frozen clouds: nobody can change it
    arr = _float_array(value, path, file)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise RecordingError(
            file,
            path,
            f"expected an (M, 3) array with M >= 1 (None when not visible), got {arr.shape}",
        )
    if not np.all(np.isfinite(arr)):
        raise RecordingError(file, path, "expected finite coordinates")
    arr.setflags(write=False)
    return arr


# --------------------------------------------------------------------------- geometry


def _normalise(quat: FloatArray) -> FloatArray:
    """Unit quaternions (non-zero input); already-unit ones are kept bit for bit so that
    writing and reading again gives the same numbers. Scaled by the largest component
    first, so that [1e200, 0, 0, 0] and [1e-170, 0, 0, 0] are the identity rotation."""
    scale, norm = _quat_norm(quat)
    unit = np.abs(np.minimum(scale, 2.0) * norm - 1.0) <= 4 * np.finfo(np.float64).eps
    safe = np.where(scale > 0, scale, 1.0)
    return np.where(unit, quat, quat / safe / norm)





