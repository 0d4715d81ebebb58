"""The data model: a :class:`Recording` (every object's geometry in every frame) and a
:class:`Frame` (all of one frame's geometry, what the streaming classes take).

The thesis tracks objects as point clouds segmented in each frame and reduces each to its
axis-aligned bounding box for the spatial relations (thesis ch. 2 §III-C, ch. 3 §IV-A,
§4.4); the format's ``box`` is that box, its ``cube`` the oriented box the thesis proposes as
the better model (ch. 6 §6.0.2), and ``points`` keeps the clouds themselves for the kd-tree
contact test (ch. 2 §III-C, §4.5). Choices the format leaves open are in
``docs/spec-notes.md``, section "Recording format".
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from esec.errors import RecordingError
from esec.frozen import FrozenMap
from esec.geometry import Up
from esec.recording.objects import _PYTHON, BoolArray, FloatArray, ObjectInfo, Role
from esec.recording.validate import (
    _check_box_values,
    _check_cube_values,
    _check_header,
    _check_objects,
    _check_time_values,
    _float_array,
    _freeze_points,
    cube_rows,
)


@dataclass(frozen=True, eq=False)
class Frame:
    """All the geometry of one frame: what :meth:`ChainBuilder.push
    <esec.chain.stream.ChainBuilder.push>` and ``FramePredictor.push`` take, so that a
    stream carries exactly what the batch path reads from a :class:`Recording`.

    ``time`` in seconds; ``boxes (N, 6)`` axis-aligned boxes in the recording's coordinates
    (NaN where not visible); ``visible (N,)``; ``cubes (N, 10)`` oriented boxes (centre,
    size, unit quaternion w x y z, within 1e-5 of unit length as a float32 engine gives
    it; NaN rows for box-only objects) or ``None``; ``points``
    the (M, 3) cloud of each object index that has clouds (``None`` where not visible), or
    ``None``. :meth:`Recording.frame` gives one; a live tracker builds its own. Arrays are
    read-only copies.

    An object with ``visible`` False is absent in this frame and its box is not read; a
    visible object's box must be six finite numbers, or pushing the frame is an error
    naming the frame, the object and the coordinate (the rule of
    :func:`~esec.recording.recording_from_boxes`; ``docs/spec-notes.md``, "Absent objects
    and non-finite boxes"), unless the object has a cube: a stream (``ChainBuilder``,
    ``FramePredictor``) then takes a NaN box row as the box around the cube, as the file
    reader does.
    """

    time: float
    boxes: FloatArray
    visible: BoolArray
    cubes: FloatArray | None = None
    points: Mapping[int, FloatArray | None] | None = None

    def __post_init__(self) -> None:
        where = f"frame at t={self.time!r}"
        try:
            boxes = np.array(self.boxes, dtype=np.float64, copy=True)
            visible = np.array(self.visible, dtype=np.bool_, copy=True)
            cubes = None if self.cubes is None else np.array(
                self.cubes, dtype=np.float64, copy=True
            )
        except (TypeError, ValueError) as exc:
            raise RecordingError(_PYTHON, where, f"not numeric arrays ({exc})") from None
        n = visible.shape[0] if visible.ndim == 1 else -1
        if boxes.shape != (n, 6) or (cubes is not None and cubes.shape != (n, 10)):
            raise RecordingError(
                _PYTHON,
                where,
                f"expected boxes (N, 6), visible (N,), cubes (N, 10) or None; got "
                f"{boxes.shape}, {visible.shape}, {None if cubes is None else cubes.shape}",
            )
        for arr in (boxes, visible, cubes):
            if arr is not None:
                arr.setflags(write=False)
        object.__setattr__(self, "time", float(self.time))
        object.__setattr__(self, "boxes", boxes)
        object.__setattr__(self, "visible", visible)
        object.__setattr__(self, "cubes", cubes)
        if self.points is not None:
            object.__setattr__(self, "points", FrozenMap(dict(self.points)))

    @property
    def n_objects(self) -> int:
        return int(self.visible.shape[0])


@dataclass(frozen=True, eq=False)
class Recording:
    """One observed manipulation (architecture: module contract ``recording``).

    ``boxes[f, n]`` is the axis-aligned box ``[xmin, ymin, zmin, xmax, ymax, zmax]`` of
    object ``n`` in frame ``f`` in the file's coordinates (NaN where not visible);
    ``visible[f, n]`` says whether it was seen; ``cubes[f, n]`` is the oriented box
    (centre 3, size 3, unit quaternion w x y z 4) where the frame gave one, NaN elsewhere,
    and ``cubes`` is ``None`` when no frame gave a cube. ``points[n][f]`` is the (M, 3)
    point cloud of object ``n`` in frame ``f`` (``None`` when not visible); only the
    Python API fills it. All arrays are read-only copies.
    """

    objects: tuple[ObjectInfo, ...]
    times: FloatArray
    boxes: FloatArray
    visible: BoolArray
    cubes: FloatArray | None = None
    points: Mapping[int, Sequence[FloatArray | None]] | None = None
    fps: float = 30.0
    units: str = "m"
    up: Up = "+z"
    label: str | None = None
    source: str = _PYTHON
    _index: Mapping[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        src = self.source
        objects = tuple(self.objects)
        _check_objects(objects, src)
        object.__setattr__(self, "objects", objects)
        object.__setattr__(
            self, "_index", FrozenMap({o.id: i for i, o in enumerate(objects)})
        )
        n = len(objects)
        _check_header(self.fps, self.units, self.up, self.label, src)
        object.__setattr__(self, "fps", float(self.fps))

        times = _float_array(self.times, "times", src)
        if times.ndim != 1 or times.shape[0] < 1:
            raise RecordingError(
                src, "times", f"expected shape (F,) with F >= 1, got {times.shape}"
            )
        if not np.all(np.isfinite(times)):
            bad = int(np.flatnonzero(~np.isfinite(times))[0])
            raise RecordingError(src, f"times[{bad}]", f"expected a finite time, got {times[bad]}")
        _check_time_values(times, src)
        back = np.flatnonzero(np.diff(times) <= 0)
        if back.size:
            f = int(back[0]) + 1
            raise RecordingError(
                src,
                f"times[{f}]",
                f"time {float(times[f])!r} is not after times[{f - 1}] = {float(times[f - 1])!r}; "
                "expected strictly increasing times",
            )
        n_frames = times.shape[0]

        boxes = _float_array(self.boxes, "boxes", src)
        if boxes.shape != (n_frames, n, 6):
            raise RecordingError(
                src, "boxes", f"expected shape {(n_frames, n, 6)}, got {boxes.shape}"
            )
        visible = np.array(self.visible, dtype=np.bool_, copy=True)
        if visible.shape != (n_frames, n):
            raise RecordingError(
                src, "visible", f"expected shape {(n_frames, n)}, got {visible.shape}"
            )
        _check_box_values(boxes, visible, src, [o.id for o in objects])
        boxes[~visible] = np.nan

        cubes: FloatArray | None = None
        if self.cubes is not None:
            cubes = _float_array(self.cubes, "cubes", src)
            if cubes.shape != (n_frames, n, 10):
                raise RecordingError(
                    src, "cubes", f"expected shape {(n_frames, n, 10)} or None, got {cubes.shape}"
                )
            has = cube_rows(cubes)
            if np.any(has & ~visible):
                f, i = (int(v) for v in np.argwhere(has & ~visible)[0])
                raise RecordingError(
                    src, f"cubes[{f}, {i}]", "a cube for an object that is not visible"
                )
            cubes[~has] = np.nan
            _check_cube_values(cubes, has, src, None, [o.id for o in objects])
            cubes.setflags(write=False)
        points = None if self.points is None else _freeze_points(self.points, visible, src)

        for arr in (times, boxes, visible):
            arr.setflags(write=False)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "boxes", boxes)
        object.__setattr__(self, "visible", visible)
        object.__setattr__(self, "cubes", cubes)
        object.__setattr__(self, "points", points)

    @property
    def n_frames(self) -> int:
        return int(self.times.shape[0])

    @property
    def n_objects(self) -> int:
        return len(self.objects)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(o.id for o in self.objects)

    def __repr__(self) -> str:
        # A summary: the default repr prints every array (kilobytes per recording).
        ids = ", ".join(self.ids[:6]) + (", ..." if len(self.ids) > 6 else "")
        return (f"Recording({self.source!r}: {self.n_frames} frames at {self.fps:g} fps, "
                f"{len(self.ids)} objects ({ids}), units {self.units}, up {self.up}, "
                f"label {self.label!r})")

    def index(self, id: str) -> int:
        """Position of the object ``id`` in :attr:`objects`; an unknown id is an error."""
        try:
            return self._index[id]
        except KeyError:
            raise RecordingError(
                self.source,
                "objects",
                f"no object with id {id!r}; known ids: {', '.join(self.ids)}",
            ) from None

    def frame(self, f: int) -> Frame:
        """All the geometry of frame ``f`` (``0 <= f < n_frames``) as one :class:`Frame`."""
        if not isinstance(f, int | np.integer) or not 0 <= f < self.n_frames:
            raise RecordingError(
                self.source, "frames", f"no frame {f!r}; expected 0 <= f < {self.n_frames}"
            )
        k = int(f)
        return Frame(
            float(self.times[k]),
            self.boxes[k],
            self.visible[k],
            None if self.cubes is None else self.cubes[k],
            None if self.points is None else {i: seq[k] for i, seq in self.points.items()},
        )

    def frames(self) -> Iterator[Frame]:
        """Every frame in order (what a live tracker would push)."""
        for f in range(self.n_frames):
            yield self.frame(f)

    @property
    def hand_index(self) -> int | None:
        """Index of the object declared ``role: hand``, or ``None`` (roles infers it)."""
        return self._role_index("hand")

    @property
    def ground_index(self) -> int | None:
        """Index of the object declared ``role: ground``, or ``None``."""
        return self._role_index("ground")

    def _role_index(self, role: Role) -> int | None:
        for i, o in enumerate(self.objects):
            if o.role == role:
                return i
        return None
