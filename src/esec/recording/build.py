"""Recordings built from arrays in Python: boxes, or point clouds (kept for the kd-tree
contact test, thesis §4.5)."""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import cast

import numpy as np
import numpy.typing as npt

from esec.errors import RecordingError
from esec.geometry import Up, aabb_from_points
from esec.recording.model import Recording
from esec.recording.objects import _BIG, _PYTHON, DECLARED_ROLES, FloatArray, ObjectInfo, Role
from esec.recording.validate import (
    _cloud,
    _float_array,
    _is_number,
    visible_from_boxes,
)


def _objects_from_args(
    ids: Sequence[str],
    roles: Mapping[str, str] | None,
    parents: Mapping[str, str] | None,
    colors: Mapping[str, str] | None,
    file: str,
) -> tuple[ObjectInfo, ...]:
    known = set(ids)
    for name, mapping in (("parents", parents), ("colors", colors)):
        for key in mapping or {}:
            if key not in known:
                raise RecordingError(file, f"{name}[{key!r}]", f"unknown object id {key!r}")
    role_of = _role_of_id(roles, known, file)
    return tuple(
        ObjectInfo(
            i,
            cast("Role | None", role_of.get(i)),
            (parents or {}).get(i),
            (colors or {}).get(i),
        )
        for i in ids
    )


def _role_of_id(roles: Mapping[str, str] | None, known: set[str], file: str) -> dict[str, str]:
    """Object id -> declared role, from ``roles`` (role -> object id, as everywhere in esec:
    ``{"hand": "h", "ground": "table"}``). The earlier id -> role form is still read, with a
    :class:`DeprecationWarning`, when no key is a role name."""
    if not roles:
        return {}
    if not set(roles) <= set(DECLARED_ROLES):
        values = list(roles.values())
        # The old form only where every key is an object id: {"hands": "hand"} is a typo.
        if (set(values) <= set(DECLARED_ROLES) and len(set(values)) == len(values)
                and set(roles) <= known):
            warnings.warn(
                "roles maps a role to an object id, such as {'hand': 'h', 'ground': 'table'}; "
                "the object id -> role form is deprecated",
                DeprecationWarning,
                stacklevel=4,
            )
            roles = {role: oid for oid, role in roles.items()}
        else:
            bad = next(k for k in roles if k not in DECLARED_ROLES)
            raise RecordingError(
                file,
                f"roles[{bad!r}]",
                f"unknown role {bad!r}; roles maps hand and ground to object ids",
            )
    if len(set(roles.values())) < len(roles):
        raise RecordingError(file, "roles", "the hand and the ground are the same object")
    for role, oid in roles.items():
        if oid not in known:
            raise RecordingError(file, f"roles[{role!r}]", f"unknown object id {oid!r}")
    return {oid: role for role, oid in roles.items()}


def _default_times(times: npt.ArrayLike | None, n_frames: int, fps: float) -> npt.ArrayLike:
    if times is not None:
        return times
    if not _is_number(fps) or not 0 < fps <= _BIG:
        return np.zeros(n_frames)  # the Recording check reports the bad fps
    return np.arange(n_frames, dtype=np.float64) / float(fps)


def recording_from_boxes(
    ids: Sequence[str],
    boxes: npt.ArrayLike,
    visible: npt.ArrayLike | None = None,
    fps: float = 30.0,
    up: Up = "+z",
    roles: Mapping[str, str] | None = None,
    parents: Mapping[str, str] | None = None,
    label: str | None = None,
    colors: Mapping[str, str] | None = None,
    *,
    times: npt.ArrayLike | None = None,
    source: str = _PYTHON,
) -> Recording:
    """A recording from an (F, N, 6) array of boxes in the order of ``ids``.

    Absent objects: ``visible`` (F, N) says which object is seen in which frame; without it,
    an object is absent in a frame where its box is NaN in all six numbers. A visible
    object's box must be six finite numbers: NaN (in part of a box) or ±inf is an error
    naming the frame, the object and the coordinate, exactly as when the same frame is
    pushed into :class:`~esec.chain.ChainBuilder` (``docs/spec-notes.md``, "Absent objects
    and non-finite boxes"). ``times`` defaults to ``f / fps``; ``roles``
    maps a role to an object id (``{"hand": "h", "ground": "table"}``, as in
    :class:`~esec.chain.ChainBuilder`); ``parents`` and ``colors`` map ids to the
    ``objects[]`` fields of the format.
    """
    arr = _float_array(boxes, "boxes", source)
    if arr.ndim != 3 or arr.shape[1:] != (len(ids), 6):
        raise RecordingError(source, "boxes", f"expected shape (F, {len(ids)}, 6), got {arr.shape}")
    vis = visible_from_boxes(arr) if visible is None else np.asarray(visible)
    if vis.dtype != np.bool_:
        raise RecordingError(source, "visible", f"expected a boolean array, got dtype {vis.dtype}")
    return Recording(
        objects=_objects_from_args(ids, roles, parents, colors, source),
        times=_default_times(times, arr.shape[0], fps),  # type: ignore[arg-type]
        boxes=arr,
        visible=vis,
        fps=fps,
        up=up,
        label=label,
        source=source,
    )


def recording_from_points(
    ids: Sequence[str],
    points: Sequence[Sequence[npt.ArrayLike | None]] | Mapping[str, Sequence[npt.ArrayLike | None]],
    fps: float = 30.0,
    up: Up = "+z",
    roles: Mapping[str, str] | None = None,
    parents: Mapping[str, str] | None = None,
    label: str | None = None,
    colors: Mapping[str, str] | None = None,
    *,
    times: npt.ArrayLike | None = None,
    source: str = _PYTHON,
) -> Recording:
    """A recording from point clouds: ``points[obj][frame]`` is an (M, 3) array, or ``None``
    where the object is not visible; ``obj`` is a position in ``ids`` or, for a mapping, an
    id. Boxes are the clouds' AABBs; the clouds are kept in :attr:`Recording.points` for the
    kd-tree contact test (thesis §4.5: collisions between point clouds). ``roles``,
    ``parents``, ``colors`` as in :func:`recording_from_boxes`."""
    if isinstance(points, Mapping):
        missing = [i for i in ids if i not in points]
        extra = [k for k in points if k not in set(ids)]
        if missing or extra:
            what = (f"no clouds for {missing[0]!r}" if not extra else
                    f"unknown object id {extra[0]!r}"
                    + (f" (and no clouds for {missing[0]!r})" if missing else ""))
            raise RecordingError(source, "points", what)
        per_object = [points[i] for i in ids]
    else:
        per_object = list(points)
    if len(per_object) != len(ids):
        raise RecordingError(
            source, "points", f"expected {len(ids)} objects, got {len(per_object)}"
        )
    n_frames = len(per_object[0]) if per_object else 0
    boxes = np.full((n_frames, len(ids), 6), np.nan)
    clouds: dict[int, tuple[FloatArray | None, ...]] = {}
    for i, seq in enumerate(per_object):
        if len(seq) != n_frames:
            raise RecordingError(
                source, f"points[{i}]", f"expected {n_frames} frames, got {len(seq)}"
            )
        frozen: list[FloatArray | None] = []
        for f, cloud in enumerate(seq):
            if cloud is None:
                frozen.append(None)
                continue
            c = _cloud(cloud, source, f"points[{i}][{f}]")
            boxes[f, i] = aabb_from_points(c)
            frozen.append(c)
        clouds[i] = tuple(frozen)
    return Recording(
        objects=_objects_from_args(ids, roles, parents, colors, source),
        times=_default_times(times, n_frames, fps),  # type: ignore[arg-type]
        boxes=boxes,
        visible=~np.isnan(boxes[..., 0]),
        points=clouds,
        fps=fps,
        up=up,
        label=label,
        source=source,
    )
