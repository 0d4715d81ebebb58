"""The MANIAC layout: per frame ``NNNNN_pc.pcd`` (an organised Kinect point cloud) and
``NNNNN_left-labels.dat`` (a whitespace-separated integer segment label per pixel, aligned
with the cloud: pixel ``(row, col)`` is point ``row * WIDTH + col``).

Each segment label is one object (``segment_<label>``) whose cloud in a frame is its
finite points; the thesis tracks exactly such segments and tests contact between their
clouds with a kd-tree (thesis ch. 2 §III-C, §4.5), which
:func:`esec.recording.recording_from_points` keeps. Segments carry no names, so the Hand
is inferred (thesis Table 1); the table is usually a segment of its own, hence no inferred
Ground by default.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Final, cast

import numpy as np
import numpy.typing as npt

from esec.bounded import check_magnitude, read_bytes
from esec.errors import RecordingError
from esec.fileio import progress
from esec.ground import ground_from_boxes, recording_with_ground, up_from_boxes
from esec.limits import current_limits
from esec.params import Params, default_params
from esec.readers.kit import _check_options, _check_time_span, _gaps, units_from_magnitude
from esec.readers.pcd import read_pcd
from esec.readers.take import Take
from esec.recording import Up, recording_from_points

__all__ = ["labels_from_file", "maniac_frames", "read_maniac_take"]

# ASCII digits only (\d would take fullwidth digits); 18 at most: int64 frame numbers.
_PCD: Final = re.compile(r"([0-9]{1,18})_pc\.pcd\Z")
_LABEL_TOKEN: Final = re.compile(r"[-+]?[0-9]{1,18}\Z")
_LABELS: Final = "{}_left-labels.dat"


def maniac_frames(folder: str | Path) -> list[tuple[int, Path, Path]]:
    """``(N, cloud, labels)`` of every frame of a MANIAC take, sorted by N."""
    root = Path(folder)
    if not root.is_dir():
        what = "no such folder" if not root.exists() else "not a folder"
        raise RecordingError(str(root), "", f"{what}; expected a MANIAC take folder")
    out: list[tuple[int, Path, Path]] = []
    for p in sorted(root.iterdir()):
        m = _PCD.match(p.name)
        if m is None:
            continue
        labels = root / _LABELS.format(m.group(1))
        if not labels.is_file():
            raise RecordingError(str(p), "", f"no label file {labels.name} beside it")
        out.append((int(m.group(1)), p, labels))
    if not out:
        hint = (" (it has 3d_objects/: a KIT bimanual take, --from kit-bimanual)"
                if (root / "3d_objects").is_dir() else "")
        raise RecordingError(str(root), "", f"no NNNNN_pc.pcd files in it{hint}")
    numbers = [n for n, _, _ in out]
    if len(set(numbers)) != len(numbers):
        raise RecordingError(str(root), "", "two cloud files with the same frame number")
    return sorted(out)


def labels_from_file(path: str | Path, width: int, height: int) -> npt.NDArray[np.int64]:
    """The ``(height * width,)`` segment labels of a label image file."""
    p = Path(path)
    try:
        text = read_bytes(p, gzip=False).decode("ascii")
    except UnicodeDecodeError:
        raise RecordingError(str(p), "", "not text; expected integers") from None
    rows = [r for r in text.splitlines() if r.strip()]
    if len(rows) != height:
        raise RecordingError(str(p), "", f"{len(rows)} rows; the cloud is {height} high")
    for k, row in enumerate(rows):
        n = len(row.split())
        if n != width:
            raise RecordingError(str(p), f"line {k + 1}", f"{n} labels; the cloud is {width} wide")
    tokens = text.split()
    if not all(_LABEL_TOKEN.match(v) for v in tokens):
        bad = next(k for k, r in enumerate(rows)
                   if not all(_LABEL_TOKEN.match(v) for v in r.split()))
        raise RecordingError(str(p), f"line {bad + 1}",
                             "expected integer labels (at most 18 digits)")
    return np.array([int(v) for v in tokens], dtype=np.int64)


def _point_place(width: int) -> Callable[[tuple[int, ...]], str]:
    """``point 7 (row 0, column 7) z``: where a value of an organised cloud is."""
    w = max(width, 1)
    return lambda idx: f"point {idx[0]} (row {idx[0] // w}, column {idx[0] % w}) {'xyz'[idx[1]]}"


def read_maniac_take(
    folder: str | Path,
    *,
    fps: float = 30.0,
    units: str = "auto",
    up: str = "-y",
    background: Sequence[int] = (0,),
    infer_ground: bool = False,
    params: Params | None = None,
) -> Take:
    """Read a MANIAC take into a :class:`Take` with the segments' clouds kept.

    ``background`` labels are not objects (unlabelled pixels). ``units``/``up`` as for
    :func:`esec.readers.kit.read_kit_take`; Kinect clouds are metres in a camera frame.
    """
    _check_options(fps, units, up)
    p = params if params is not None else default_params()
    frames = maniac_frames(folder)
    per_frame: list[dict[int, npt.NDArray[np.float64]]] = []
    pcd_notes: dict[str, None] = {}
    lim = current_limits()
    for _, cloud_path, label_path in progress(frames, len(frames), f"reading {folder}"):
        cloud = read_pcd(cloud_path)
        pcd_notes.update((f"{cloud_path.name}: {n}", None) for n in cloud.notes)
        xyz = cloud.xyz()
        labels = labels_from_file(label_path, cloud.width, cloud.height)
        ok = np.all(np.isfinite(xyz), axis=1) & ~np.isin(labels, list(background))
        # Finite but huge points would overflow in squared distances: refuse them here.
        check_magnitude(np.where(ok[:, None], xyz, 0.0), str(cloud_path),
                        _point_place(cloud.width), lim)
        lab, pts = labels[ok], xyz[ok]
        order = np.argsort(lab, kind="stable")
        lab, pts = lab[order], pts[order]
        keys, first = np.unique(lab, return_index=True)
        # one sort, then split: the clouds of every segment without a loop over pixels
        per_frame.append(dict(zip(keys.tolist(), np.split(pts, first[1:]), strict=True)))
    segments = sorted({k for f in per_frame for k in f})
    if not segments:
        raise RecordingError(str(folder), "", "no labelled points in any frame")
    all_pts = np.concatenate([c for f in per_frame for c in f.values()])
    unit = units_from_magnitude(all_pts, p) if units == "auto" else units
    scale = 0.001 if unit == "mm" else 1.0
    ids = [f"segment_{k}" for k in segments]
    clouds = [[(f[k] * scale if k in f else None) for f in per_frame] for k in segments]
    numbers = [n for n, _, _ in frames]
    _check_time_span(numbers, fps, str(folder))
    notes = [f"units {unit} ({'detected by magnitude' if units == 'auto' else 'given'})"]
    rec = recording_from_points(
        ids, clouds, fps=float(fps), up="-y",
        times=np.asarray(numbers, dtype=np.float64) / float(fps), source=str(folder),
    )
    up_axis = cast(Up, up)
    if up == "auto":
        up_axis, how = up_from_boxes(rec.boxes, rec.visible)
        notes.append(f"up {how}")
    if up_axis != rec.up:
        from dataclasses import replace

        rec = replace(rec, up=up_axis)
    if len(numbers) != numbers[-1] - numbers[0] + 1:
        notes.append(f"frames missing from the folder: {_gaps(numbers)} (gaps in time)")
    notes.extend(list(pcd_notes)[: lim.max_listed])
    ground = None
    if infer_ground:
        ground = ground_from_boxes(rec.boxes, rec.visible, rec.up, rec.ids, (), p, str(folder))
        rec = recording_with_ground(rec, ground)
    return Take(rec, np.asarray(numbers, dtype=np.int64), {}, {}, ground, unit, tuple(notes))
