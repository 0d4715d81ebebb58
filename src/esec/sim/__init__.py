"""Simulated recordings of the thesis' virtual-reality cube scenes (thesis ch. 5).

Chapter 5 evaluates ESEC on 300 VR recordings (30 of each of ten actions) in which every
object, the hand included, is a coloured cube. That data set is not available; this package
generates scenes of the same kind from physics alone: positions, speeds and contacts of a
hand that reaches, grasps, carries, sets down and retreats (:mod:`esec.sim.primitives`),
in one of two styles (:mod:`esec.sim.style`), seen by one of three tracker models
(:mod:`esec.sim.trackers`). It knows nothing of the extractor's thresholds.

>>> from esec.sim import simulate_action
>>> rec = simulate_action("put_on_top", seed=1)          # an esec.recording.Recording
>>> rec.label, rec.objects[0].id
('put_on_top', 'hand')

A scene is a function of ``(seed, action, index, style)`` alone: its random generator is
``numpy.random.default_rng([seed, action number, index, style number])`` (never the global
one), and the tracker and the noise have their own streams, so the same scene can be had
clean and noisy.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Final, cast

import numpy as np
import numpy.typing as npt

from esec.errors import ParameterError, RecordingError
from esec.fileio import Progress, ProgressCallback, atomic_write_bytes
from esec.geometry import aabb_from_cube
from esec.recording import ObjectInfo, Recording, Up, write_recording
from esec.sim.actions import ACTIONS
from esec.sim.model import Cast, Hold, Scene, SimObject
from esec.sim.motion import rotate
from esec.sim.noise import NOISE_LEVELS, NoiseLevel, NoiseModel, noise_model, noisy_boxes
from esec.sim.points import CAMERA, clouds_from_cubes
from esec.sim.scenes import FPS_CHOICES, UP_CHOICES, scene_from_action
from esec.sim.style import STYLES, Style, StyleName, style_named
from esec.sim.trackers import TRACKERS, TrackerModel, TrackerName, apply_tracker, tracker_named

__all__ = [
    "ACTIONS",
    "FPS_CHOICES",
    "NOISE_LEVELS",
    "STYLES",
    "TRACKERS",
    "UP_CHOICES",
    "Cast",
    "Hold",
    "NoiseLevel",
    "NoiseModel",
    "Scene",
    "SimObject",
    "Style",
    "StyleName",
    "TrackerModel",
    "TrackerName",
    "actions_from_text",
    "points_from_npz",
    "points_to_npz",
    "recording_from_scene",
    "scene_for",
    "simulate_action",
    "simulate_dataset",
]

FloatArray = npt.NDArray[np.float64]

_STYLE_NUMBER: Final = {StyleName.A: 0, StyleName.B: 1, StyleName.MIXED: 2}

#: Rotations (w x y z) that take the simulator's +z to each world up axis.
_H = float(np.sqrt(0.5))
_UP_QUATS: Final[dict[str, FloatArray]] = {
    "+z": np.array([1.0, 0.0, 0.0, 0.0]),
    "-z": np.array([0.0, 1.0, 0.0, 0.0]),
    "+y": np.array([_H, -_H, 0.0, 0.0]),
    "-y": np.array([_H, _H, 0.0, 0.0]),
    "+x": np.array([_H, 0.0, _H, 0.0]),
    "-x": np.array([_H, 0.0, -_H, 0.0]),
}


def _check_seed(seed: object, what: str = "seed") -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or int(seed) < 0:
        raise ParameterError(f"{what}: expected a whole number >= 0, got {seed!r}")
    return int(seed)


def _check_fps(fps: object) -> float | None:
    if fps is None:
        return None
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not 5 <= float(fps) <= 1000:
        raise ParameterError(f"fps: expected 5..1000 frames per second, got {fps!r}")
    return float(fps)


def _check_up(up: object) -> str | None:
    if up is None:
        return None
    if up not in _UP_QUATS:
        raise ParameterError(f"up: expected one of {', '.join(_UP_QUATS)}, got {up!r}")
    return str(up)


def actions_from_text(text: str) -> tuple[str, ...]:
    """Parse a comma-separated list of action names (``--actions chop,cut``)."""
    names = tuple(a.strip() for a in text.split(",") if a.strip())
    if not names:
        raise ParameterError("actions: expected a comma-separated list of action names")
    for a in names:
        if a not in ACTIONS:
            raise ParameterError(f"unknown action {a!r}; expected one of {', '.join(ACTIONS)}")
    return names


def _key(seed: int, action: str, index: int, style: StyleName) -> list[int]:
    return [
        _check_seed(seed),
        ACTIONS.index(action),
        _check_seed(index, "index"),
        _STYLE_NUMBER[style],
    ]


def scene_for(
    action: str,
    seed: int = 0,
    index: int = 0,
    style: str | StyleName = StyleName.MIXED,
    fps: float | None = None,
    up: str | None = None,
) -> Scene:
    """The clean scene number ``index`` of ``action`` for ``seed`` in ``style`` (``a``,
    ``b``, or ``mixed``: one of the two drawn per scene); ``fps`` (15, 30, 60 or 90) and
    ``up`` are drawn per scene unless given."""
    if action not in ACTIONS:
        raise ParameterError(f"unknown action {action!r}; expected one of {', '.join(ACTIONS)}")
    name = style_named(style)
    rng = np.random.default_rng(_key(seed, action, index, name))
    if name == StyleName.MIXED:
        chosen = STYLES[StyleName.A] if rng.random() < 0.5 else STYLES[StyleName.B]
    else:
        chosen = STYLES[name]
    return scene_from_action(action, rng, chosen, _check_fps(fps), _check_up(up))


def _contact_changes(scene: Scene) -> tuple[tuple[int, int, bool], ...]:
    """(frame, object, begins) where a hold of the hand begins or ends."""
    out: list[tuple[int, int, bool]] = []
    for h in scene.holds:
        for t, begins in ((h.start, True), (h.end, False)):
            f = int(np.searchsorted(scene.times, t - 1e-9))
            if f < scene.times.shape[0]:
                out.append((f, h.obj, begins))
    return tuple(sorted(out))


def _quat_mul(a: FloatArray, b: npt.NDArray[np.float64]) -> FloatArray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    out: FloatArray = np.stack(
        (
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ),
        axis=-1,
    )
    return out


def recording_from_scene(
    scene: Scene,
    noise: str | NoiseLevel | NoiseModel = "none",
    rng: np.random.Generator | None = None,
    points: bool = False,
    source: str | None = None,
    tracker: str | TrackerName | TrackerModel = TrackerName.VR,
    tracker_rng: np.random.Generator | None = None,
) -> Recording:
    """The recording of a scene as ``tracker`` sees it, plus ``noise`` drawn from ``rng``.

    Objects that rotate are written as oriented cubes, all others as boxes, in world
    axes with the scene's ``up``; coordinates are rounded to the micrometre. With
    ``points`` every object but the Ground also gets a point cloud per frame
    (:mod:`esec.sim.points`) and its box is the cloud's box, as a point-cloud tracker
    would give it; box jitter and contact flicker are then replaced by the clouds' depth
    noise.
    """
    model = noise_model(noise)
    track = tracker_named(tracker)
    gen = rng if rng is not None else np.random.default_rng(0)
    tgen = tracker_rng if tracker_rng is not None else np.random.default_rng(1)
    hand = scene.index(Cast.HAND)
    ground = scene.index(Cast.GROUND)
    camera = CAMERA + np.array([0.0, 0.0, scene.table_top])
    sizes = np.broadcast_to(scene.sizes, scene.centres.shape)
    boxes = aabb_from_cube(scene.centres, sizes, scene.quats)
    boxes[~scene.visible] = np.nan
    clouds: dict[int, list[FloatArray | None]] | None = None
    if points:
        clouds = clouds_from_cubes(
            scene.centres,
            scene.sizes,
            scene.quats,
            scene.visible,
            gen,
            depth_noise=model.depth_noise,
            skip=(ground,),
            camera=camera,
        )
        model = NoiseModel(drop=model.drop)
        for i, seq in clouds.items():
            for f, c in enumerate(seq):
                if c is not None:
                    boxes[f, i] = np.concatenate((c.min(axis=0), c.max(axis=0)))
    visible = scene.visible.copy()
    if not track.is_exact:
        boxes, visible, origin = apply_tracker(
            boxes, visible, scene.held(), track, tgen, camera, hand, ground
        )
        if clouds is not None:
            # A repeated sample or a switched identity carries its cloud along.
            was = clouds
            clouds = {
                i: [was[si][sf] if si in was else None for sf, si in origin[:, i].tolist()]
                for i in was
            }
    centres = 0.5 * (boxes[..., :3] + boxes[..., 3:])
    boxes, visible, centres = noisy_boxes(
        boxes, visible, centres, _contact_changes(scene), model, gen, hand=hand, ground=ground
    )
    q_up = _UP_QUATS[scene.up]
    world_q = _quat_mul(q_up, scene.quats)
    # Boxes to world axes: the rotation is a signed permutation, so a box stays a box.
    corners_lo = rotate(q_up, boxes[..., :3])
    corners_hi = rotate(q_up, boxes[..., 3:])
    boxes = np.concatenate(
        (np.minimum(corners_lo, corners_hi), np.maximum(corners_lo, corners_hi)), axis=-1
    )
    cubes: FloatArray | None = None
    if np.any(scene.oriented):
        cubes = np.full((*visible.shape, 10), np.nan)
        for i in (int(k) for k in np.flatnonzero(scene.oriented)):
            if clouds is not None and i in clouds:
                continue  # the cloud is the geometry
            # The cube keeps its own size and turns with the world; its centre is the
            # tracked (noisy) box's centre.
            c = rotate(q_up, centres[:, i])
            cubes[:, i] = np.concatenate(
                (c, np.broadcast_to(scene.sizes[i], c.shape), world_q[:, i]), axis=1
            )
            boxes[:, i] = aabb_from_cube(c, scene.sizes[i], world_q[:, i])
        cubes[~visible] = np.nan
        cubes[..., :6] = np.round(cubes[..., :6], 6)
        if np.all(np.isnan(cubes)):
            cubes = None
    boxes = np.round(boxes, 6) + 0.0
    boxes[~visible] = np.nan
    out_points: dict[int, tuple[FloatArray | None, ...]] | None = None
    if clouds is not None:
        out_points = {
            i: tuple(
                None if (c is None or not visible[f, i]) else rotate(q_up, c)
                for f, c in enumerate(seq)
            )
            for i, seq in clouds.items()
        }
    objects = tuple(
        ObjectInfo(
            o.id,
            "hand" if o.cast == Cast.HAND else "ground" if o.cast == Cast.GROUND else None,
            o.parent,
            o.color,
        )
        for o in scene.objects
    )
    return Recording(
        objects=objects,
        times=scene.times,
        boxes=boxes,
        visible=visible,
        cubes=cubes,
        points=out_points,
        fps=scene.fps,
        up=cast(Up, scene.up),
        label=scene.action,
        source=source or f"<simulated {scene.action}>",
    )


def simulate_action(
    action: str,
    seed: int = 0,
    noise: str | NoiseLevel | NoiseModel = "none",
    points: bool = False,
    *,
    index: int = 0,
    style: str | StyleName = StyleName.MIXED,
    tracker: str | TrackerName | TrackerModel = TrackerName.VR,
    fps: float | None = None,
    up: str | None = None,
) -> Recording:
    """Simulate recording ``index`` of ``action`` (one of :data:`ACTIONS`) for ``seed``.

    ``style``: ``a``, ``b`` or ``mixed``; ``tracker``: ``vr`` (exact), ``mocap`` or
    ``rgbd`` (:mod:`esec.sim.trackers`); ``noise``: a level (``none``, ``low``, ``high``)
    or a :class:`NoiseModel` applied on top; ``points`` adds point clouds (Python API; see
    :func:`points_to_npz` for files); ``fps`` and ``up`` are drawn per scene unless given.
    """
    name = style_named(style)
    scene = scene_for(action, seed, index, name, fps, up)
    key = _key(seed, action, index, name)
    return recording_from_scene(
        scene,
        noise,
        np.random.default_rng([*key, 1]),
        points,
        source=f"<simulated {action} #{index}, seed {seed}, style {name.value}>",
        tracker=tracker,
        tracker_rng=np.random.default_rng([*key, 2]),
    )


def points_to_npz(rec: Recording, path: str | os.PathLike[str]) -> None:
    """Write the clouds of ``rec`` to an ``.npz`` file atomically.

    Layout: ``ids`` (N,) object ids in recording order, ``times`` (F,), and for every object
    index ``i`` that has clouds, ``points_<i>`` (M, 3) float32 — all its frames' points one
    after the other — and ``offsets_<i>`` (F + 1,) int64: frame ``f``'s cloud is
    ``points_<i>[offsets_<i>[f]:offsets_<i>[f + 1]]``, empty where the object is not visible.
    """
    if rec.points is None:
        raise ParameterError(f"{rec.source}: the recording has no point clouds to write")
    arrays: dict[str, Any] = {"ids": np.array(rec.ids), "times": np.asarray(rec.times)}
    for i, seq in rec.points.items():
        sizes = [0 if c is None else int(c.shape[0]) for c in seq]
        offsets = np.concatenate(([0], np.cumsum(sizes))).astype(np.int64)
        parts = [c for c in seq if c is not None]
        pts = np.concatenate(parts) if parts else np.zeros((0, 3))
        arrays[f"points_{i}"] = pts.astype(np.float32)
        arrays[f"offsets_{i}"] = offsets
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def points_from_npz(path: str | os.PathLike[str]) -> dict[int, list[FloatArray | None]]:
    """Read the clouds written by :func:`points_to_npz` (``None`` where empty)."""
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise RecordingError(str(path), "", f"cannot read a points file: {exc}") from None
    out: dict[int, list[FloatArray | None]] = {}
    with data:
        for key in data.files:
            if not key.startswith("points_"):
                continue
            i = int(key.removeprefix("points_"))
            pts = data[key].astype(np.float64)
            off = data[f"offsets_{i}"]
            out[i] = [
                pts[off[f] : off[f + 1]] if off[f + 1] > off[f] else None
                for f in range(len(off) - 1)
            ]
    return out


def simulate_dataset(
    out_dir: str | os.PathLike[str],
    per_class: int,
    seed: int = 0,
    noise: str | NoiseLevel | NoiseModel = "none",
    actions: Sequence[str] | None = None,
    points: bool = False,
    show_progress: bool = True,
    *,
    style: str | StyleName = StyleName.MIXED,
    tracker: str | TrackerName | TrackerModel = TrackerName.VR,
    fps: float | None = None,
    up: str | None = None,
    progress: ProgressCallback | None = None,
) -> list[Path]:
    """Write ``per_class`` recordings of each action to ``out_dir/<action>/<action>_<k>.json``
    (``label`` set) and, with ``points``, a ``.npz`` sidecar beside each
    (:func:`points_to_npz`). Returns the paths written. Progress goes to ``progress``
    (``label, done, total``) or the ambient callback (:func:`esec.fileio.progress_to`)."""
    if isinstance(per_class, bool) or not isinstance(per_class, int) or per_class < 1:
        raise ParameterError(f"per-class: expected a whole number >= 1, got {per_class!r}")
    chosen = tuple(actions) if actions is not None else ACTIONS
    for a in chosen:
        if a not in ACTIONS:
            raise ParameterError(f"unknown action {a!r}; expected one of {', '.join(ACTIONS)}")
    model = noise_model(noise)
    track = tracker_named(tracker)
    name = style_named(style)
    _check_seed(seed)
    _check_fps(fps)
    _check_up(up)
    root = Path(out_dir)
    if root.exists() and not root.is_dir():
        raise ParameterError(f"{root}: expected a folder for the data set, found a file")
    paths: list[Path] = []
    total = len(chosen) * per_class
    bar = Progress(total, "simulate", progress) if show_progress else None
    try:
        for a in chosen:
            for k in range(per_class):
                rec = simulate_action(
                    a, seed, model, points, index=k, style=name, tracker=track, fps=fps, up=up
                )
                path = root / a / f"{a}_{k:03d}.json"
                write_recording(rec, path, drop_points=True)  # the clouds: beside it
                if points:
                    points_to_npz(rec, path.with_suffix(".npz"))
                paths.append(path)
                if bar is not None:
                    bar.advance()
    finally:
        if bar is not None:
            bar.close()
    return paths
