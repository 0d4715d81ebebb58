"""The KIT Bimanual Actions derived-data layout ("bimacs"): 3-D boxes per frame, and the
data set's ground-truth files.

A take is a folder with ``3d_objects/frame_<N>.json``, each a JSON list of the objects seen
in frame N (``bounding_box`` with ``x0 x1 y0 y1 z0 z1``, ``class_index``, ``class_name``,
``instance_name``, ...). Facts of the data: boxes are in a camera frame (depth on
z, up is −y), in metres (RGB-D trackers) or millimetres (motion capture); hands are named
like ``right hand_1`` or ``RightHand_4``; class names may be misspelled (``bottel``); there
is no table; frames may lack objects. The thesis' own recordings are camera data with y
down too (thesis ch. 2 §III-C), so ``up: -y`` is kept and the canonical frame does the rest.

A ground-truth file maps ``right_hand``/``left_hand`` to alternating start frames and
``[action id, object index, object name]``, closed by the end frame.
"""

from __future__ import annotations

import difflib
import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, cast

import numpy as np
import numpy.typing as npt

from esec.bounded import frame_gaps, load_json, read_bytes
from esec.errors import DatasetError, LimitError, ParameterError, RecordingError
from esec.fileio import progress
from esec.ground import ground_from_boxes, recording_with_ground, up_from_boxes
from esec.limits import Limits, current_limits, raise_hint
from esec.params import Params, default_params
from esec.readers.take import Take
from esec.recording import UP_AXES, ObjectInfo, Recording, Up

__all__ = [
    "KIT_ACTIONS",
    "KIT_CLASSES",
    "PHASE_ACTIONS",
    "TruthSegment",
    "check_truth_fits",
    "class_from_name",
    "frame_files",
    "hand_side_from_name",
    "kit_ground_truth_file",
    "kit_take_folders",
    "main_action_from_segments",
    "merge_duplicates",
    "read_kit_ground_truth",
    "read_kit_take",
    "repair_identity_switches",
    "truth_episodes",
    "units_from_magnitude",
]

#: Class index → name in the published data set; re-recorded variants number them
#: differently, so every reader function takes its own mapping.
KIT_CLASSES: Final[tuple[str, ...]] = (
    "bowl", "knife", "screwdriver", "cutting board", "whisk", "hammer", "bottle", "cup",
    "banana", "cereals", "sponge", "wood", "saw", "hard drive", "left hand", "right hand",
)
#: Action id → name in the ground truth.
KIT_ACTIONS: Final[tuple[str, ...]] = (
    "idle", "approach", "retreat", "lift", "place", "hold", "pour", "cut", "hammer", "saw",
    "stir", "screw", "drink", "wipe",
)
#: Actions that are phases of every manipulation, not its main action.
PHASE_ACTIONS: Final = frozenset({"idle", "approach", "retreat", "lift", "place", "hold"})

# ASCII digits only: \d would read "frame_\uff15.json" (a fullwidth 5) as frame 5.
_FRAME_FILE: Final = re.compile(r"frame_([0-9]+)\.json\Z")
#: Frame numbers stay below 10**18: they are int64 in a Take.
_FRAME_DIGITS: Final = 18
_BOX_KEYS: Final = ("x0", "y0", "z0", "x1", "y1", "z1")
_HAND: Final = re.compile(r"(?:(right|left)hand|hand(right|left))\Z")
#: Similarity (difflib ratio) from which a class name is taken as a misspelling.
_CLOSE: Final = 0.8
#: No tracked hand or object moves faster (m/s); a faster jump is a tracker error.
_MAX_SPEED: Final = 5.0


def _letters(name: str) -> str:
    return re.sub(r"[^a-z]", "", name.lower())


def hand_side_from_name(name: str) -> str | None:
    """``"right"`` or ``"left"`` for a hand's name (``right hand_1``, ``RightHand_4``,
    ``left_hand``: case, spaces, underscores and digits do not matter), else ``None``."""
    m = _HAND.match(_letters(name))
    if m is None:
        return None
    return m.group(1) or m.group(2)


def class_from_name(name: str, classes: Sequence[str] = KIT_CLASSES) -> tuple[str | None, str]:
    """The class of ``classes`` that ``name`` names, and a note when it was not exact:
    exact after ignoring case, spaces, underscores and digits; else the closest name at
    difflib similarity >= 0.8 (a misspelling such as ``bottel``); else ``None``."""
    key = _letters(name)
    keys = {_letters(c): c for c in classes}
    if key in keys:
        return keys[key], ""
    close = difflib.get_close_matches(key, list(keys), n=1, cutoff=_CLOSE)
    if close:
        return keys[close[0]], f"class name {name!r} read as {keys[close[0]]!r}"
    return None, f"unknown class {name!r} (kept as an ordinary object)"


def units_from_magnitude(values: npt.ArrayLike, params: Params | None = None) -> str:
    """``"mm"`` when the median absolute coordinate exceeds
    ``Params.millimetre_magnitude``, else ``"m"`` (a table-top scene in metres lies within a
    few metres of the sensor; in millimetres its coordinates are hundreds)."""
    p = params if params is not None else default_params()
    v = np.abs(np.asarray(values, dtype=np.float64))
    v = v[np.isfinite(v)]
    if v.size == 0:
        return "m"
    return "mm" if float(np.median(v)) > p.millimetre_magnitude else "m"


def frame_files(folder: str | Path) -> list[tuple[int, Path]]:
    """``(N, path)`` of every ``frame_<N>.json`` of a take (in ``3d_objects/`` or in the
    folder itself), sorted by N."""
    root = Path(folder)
    if not root.is_dir():
        what = "no such folder" if not root.exists() else "not a folder"
        raise RecordingError(str(root), "", f"{what}; expected a take folder with 3d_objects/")
    sub = root / "3d_objects"
    base = sub if sub.is_dir() else root
    found: dict[int, Path] = {}
    for p in base.iterdir():
        m = _FRAME_FILE.match(p.name)
        if m is None:
            continue
        n = _frame_number(p, m.group(1))
        if n in found:
            raise RecordingError(
                str(p), "", f"frame number {n} also in {found[n].name}; expected one file per frame"
            )
        found[n] = p
    if not found:
        raise RecordingError(
            str(root), "", "no frame_<N>.json files in it or in its 3d_objects/ folder"
        )
    return sorted(found.items())


def _frame_number(path: Path, digits: str) -> int:
    """The N of ``frame_<N>.json``; more than 18 digits is refused (not an int64)."""
    if len(digits.lstrip("0")) > _FRAME_DIGITS:
        raise RecordingError(
            str(path), "", f"frame number of {len(digits)} digits; expected at most "
            f"{_FRAME_DIGITS}"
        )
    return int(digits)


def _load_json(path: Path, limits: Limits | None = None) -> Any:
    """A KIT JSON file through the bounded reader (size, depth, number length, NaN,
    repeated keys and lone surrogates refused with their place; a BOM accepted)."""
    lim = limits if limits is not None else current_limits()
    return load_json(read_bytes(path, lim, gzip=False), str(path), lim, "JSON")


def _number(value: object, file: str, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RecordingError(file, path, f"expected a number, got {json.dumps(value)[:40]}")
    if isinstance(value, float) and not math.isfinite(value):
        raise RecordingError(file, path, f"expected a finite number, got {value}")
    _check_coordinate(value, file, path)
    return float(value)


def _check_coordinate(value: int | float, file: str, path: str) -> None:
    """|value| within ``max_coordinate`` (in the file's units), compared before float():
    float() of a 400-digit integer raises OverflowError."""
    lim = current_limits()
    if -lim.max_coordinate <= value <= lim.max_coordinate:
        return
    if isinstance(value, float) or abs(value) < 10**300:
        shown = f"{float(value):.12g}"
    else:
        shown = "an integer of more than 300 digits"
    raise LimitError(file, path, f"coordinate {shown} is beyond the "
                     f"{raise_hint('max_coordinate', lim)}")


@dataclass(frozen=True)
class _Entry:
    id: str
    side: str | None
    cls: str | None
    box: tuple[float, ...]
    certainty: float = 1.0


def _certainty(obj: Mapping[str, Any]) -> float:
    c = obj.get("certainty")
    if isinstance(c, bool) or not isinstance(c, int | float) or not math.isfinite(c):
        return 1.0
    return float(c)


# ----------------------------------------------------------------- repairs of real data
# Each repair is reported through ``notes`` (one line per kind, with counts), never silent.


def merge_duplicates(entries: Sequence[_Entry], file: str, notes: dict[str, str]) -> list[_Entry]:
    """One entry per object of a frame: of detections of the same object (real OptiTrack
    takes list objects twice in some frames) the most certain is kept, the first on a tie.
    Counted in ``notes["duplicates"]``."""
    best: dict[str, _Entry] = {}
    dropped = 0
    for e in entries:
        held = best.get(e.id)
        if held is None:
            best[e.id] = e
            continue
        dropped += 1
        if e.certainty > held.certainty:
            best[e.id] = e
    if dropped:
        count = int(notes.get("_duplicates", "0")) + dropped
        frames = int(notes.get("_duplicate_frames", "0")) + 1
        notes["_duplicates"] = str(count)
        notes["_duplicate_frames"] = str(frames)
        notes["duplicates"] = (
            f"duplicated detections: {count} in {frames} frame(s) (first {file}); the most "
            "certain of each object kept (--strict refuses)"
        )
    return list(best.values())


def repair_identity_switches(
    boxes: npt.NDArray[np.float64], visible: npt.NDArray[np.bool_], ids: Sequence[str],
    fps: float, max_speed: float = _MAX_SPEED,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_], list[str]]:
    """Identity switches and teleports of a tracker: a box whose centre jumps faster than
    ``max_speed`` (m/s) from its last plausible position. Where two objects' jumps match
    each other's positions (the tracker swapped their names), they are swapped back; any
    other implausible jump is dropped (invisible) until the box returns near its last
    plausible position or has stayed at the new one for a second (then it is taken as
    real). Returns the repaired boxes, visibility and one note per repaired object."""
    b = boxes.copy()
    v = visible.copy()
    n_frames, n = v.shape
    limit = max_speed / fps
    centres = 0.5 * (b[..., :3] + b[..., 3:])
    notes: list[str] = []
    swaps = 0
    for f in range(1, n_frames):
        for o in range(n):
            if not v[f, o] or not v[f - 1, o]:
                continue
            jump = float(np.linalg.norm(centres[f, o] - centres[f - 1, o]))
            if jump <= max(limit, 0.05):
                continue
            # A swap: some other object is now where o was, and o where it was.
            for q in range(o + 1, n):
                if not (v[f, q] and v[f - 1, q]):
                    continue
                if (np.linalg.norm(centres[f, q] - centres[f - 1, o]) <= limit
                        and np.linalg.norm(centres[f, o] - centres[f - 1, q]) <= limit):
                    b[f:, [o, q]] = b[f:, [q, o]]
                    v[f:, [o, q]] = v[f:, [q, o]]
                    centres[f:, [o, q]] = centres[f:, [q, o]]
                    swaps += 1
                    break
    dropped = np.zeros(n, dtype=np.int64)
    second = max(1, round(fps))
    for o in range(n):
        anchor: int | None = None
        f = 0
        while f < n_frames:
            if not v[f, o]:
                f += 1
                continue
            if anchor is None:
                anchor = f
                f += 1
                continue
            gap = f - anchor
            jump = float(np.linalg.norm(centres[f, o] - centres[anchor, o]))
            if jump <= max(limit * gap, 0.05):
                anchor = f
                f += 1
                continue
            # Implausible: does the box stay there for a second? Then it really moved.
            stay = f
            while (stay + 1 < n_frames and stay - f < second and v[stay + 1, o]
                   and np.linalg.norm(centres[stay + 1, o] - centres[f, o]) <= limit * 3):
                stay += 1
            if stay - f >= second:
                anchor = f
                f += 1
                continue
            v[f : stay + 1, o] = False
            b[f : stay + 1, o] = np.nan
            dropped[o] += stay - f + 1
            f = stay + 1
    if swaps:
        notes.append(f"identity switches: {swaps} swap(s) of two objects' names undone")
    for k in np.flatnonzero(dropped):
        notes.append(
            f"{ids[int(k)]}: {int(dropped[k])} frame(s) whose box jumped faster than "
            f"{max_speed:g} m/s and back dropped (tracker identity switch)"
        )
    return b, v, notes


def _entries(
    path: Path, classes: Sequence[str], notes: dict[str, str], strict: bool = False
) -> list[_Entry]:
    """The objects of one frame file, checked; ``notes`` collects tolerated oddities."""
    file = str(path)
    doc = _load_json(path)
    if not isinstance(doc, list):
        raise RecordingError(file, "(top level)", "expected a list of detected objects")
    out: list[_Entry] = []
    seen: dict[str, int] = {}
    for k, obj in enumerate(doc):
        where = f"[{k}]"
        if not isinstance(obj, Mapping):
            raise RecordingError(file, where, "expected an object with a bounding_box")
        name = obj.get("instance_name")
        cname = obj.get("class_name")
        if not isinstance(name, str) or not name.strip():
            raise RecordingError(
                file, f"{where}.instance_name", "missing or empty; expected the object's name"
            )
        cls: str | None = None
        if isinstance(cname, str) and cname.strip():
            cls, note = class_from_name(cname, classes)
            if note:
                notes.setdefault(cname, note)
        idx = obj.get("class_index")
        if cls is None and isinstance(idx, int) and not isinstance(idx, bool):
            # An unknown or missing name: the data set's index, through the given mapping.
            if 0 <= idx < len(classes):
                cls = classes[idx]
            else:
                notes.setdefault(f"#{idx}", f"class index {idx} not in the class mapping")
        side = hand_side_from_name(name)
        if side is None and cls is not None:
            side = hand_side_from_name(cls)
        oid = f"{side}_hand" if side else name
        bb = obj.get("bounding_box")
        if not isinstance(bb, Mapping):
            raise RecordingError(
                file, f"{where}.bounding_box", "missing; expected {x0, x1, y0, y1, z0, z1}"
            )
        box = tuple(
            _number(bb.get(key), file, f"{where}.bounding_box.{key}") if key in bb else
            _missing(file, f"{where}.bounding_box.{key}")
            for key in _BOX_KEYS
        )
        for a in range(3):
            if box[a + 3] < box[a]:
                raise RecordingError(
                    file, f"{where}.bounding_box.{_BOX_KEYS[a + 3]}",
                    f"{box[a + 3]!r} is below {_BOX_KEYS[a]} = {box[a]!r}; expected min <= max",
                )
        if oid in seen and strict:
            raise RecordingError(
                file, f"{where}.instance_name",
                f"{name!r} is the same object as [{seen[oid]}] ({oid}); expected each object "
                "once (without --strict the most certain detection is kept)",
            )
        seen.setdefault(oid, k)
        out.append(_Entry(oid, side, cls, box, _certainty(obj)))
    return merge_duplicates(out, file, notes)


def _missing(file: str, path: str) -> float:
    raise RecordingError(file, path, "missing; expected a number")


def _gaps(numbers: Sequence[int]) -> str:
    """``"5-7, 12"`` for the frame numbers missing between the first and the last (from
    neighbouring numbers: frames 0-4 and 10**9 never expand to a billion numbers)."""
    return frame_gaps(numbers, current_limits().max_listed)


def _check_options(fps: float, units: str, up: str) -> None:
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not (
        math.isfinite(fps) and fps > 0
    ):
        raise ParameterError(f"fps: expected a positive number, got {fps!r}")
    lim = current_limits()
    if fps > lim.max_fps:
        raise ParameterError(f"fps: {fps:g} is beyond the {raise_hint('max_fps', lim)}")
    if units not in ("auto", "m", "mm"):
        raise ParameterError(f"units: expected auto, m or mm, got {units!r}")
    if up != "auto" and up not in UP_AXES:
        raise ParameterError(f"up: expected auto or one of {' '.join(UP_AXES)}, got {up!r}")


def _check_time_span(numbers: Sequence[int], fps: float, source: str) -> None:
    """``t = N / fps`` within ``max_time`` (frame_10**17 at 1 fps is no time stamp)."""
    lim = current_limits()
    last = max(abs(numbers[0]), abs(numbers[-1])) / float(fps)
    if last > lim.max_time:
        raise LimitError(source, "", f"frame number {numbers[-1]} at {fps:g} fps is "
                         f"{last:.3g} s, beyond the {raise_hint('max_time', lim)}")


def read_kit_take(
    folder: str | Path,
    *,
    fps: float = 30.0,
    units: str = "auto",
    up: str = "-y",
    classes: Sequence[str] = KIT_CLASSES,
    infer_ground: bool = True,
    params: Params | None = None,
    strict: bool = False,
) -> Take:
    """Read a bimacs take folder into a :class:`Take` (metres, the file's axes).

    ``units`` is ``auto`` (millimetres detected by magnitude), ``m`` or ``mm``; ``up`` is
    an axis such as ``-y`` (the data set's camera frame, the default) or ``auto``
    (:func:`esec.ground.up_from_boxes`). Objects are identified by ``instance_name``;
    hands become ``right_hand``/``left_hand``. A frame number missing from the folder is a
    gap in time (``t = N / fps``), not a frame. With ``infer_ground`` the support plane is
    added as the Ground (the data has no table). Real data is taken as it comes, and
    every repair is a note: duplicated detections (the most certain kept; ``strict``
    refuses them) and identity switches (:func:`repair_identity_switches`).
    """
    _check_options(fps, units, up)
    p = params if params is not None else default_params()
    files = frame_files(folder)
    notes: dict[str, str] = {}
    per_frame: list[list[_Entry]] = []
    order: dict[str, int] = {}
    sides: dict[str, str] = {}
    cls_of: dict[str, str | None] = {}
    for _, path in progress(files, len(files), f"reading {folder}"):
        entries = _entries(path, classes, notes, strict)
        per_frame.append(entries)
        for e in entries:
            if e.id not in order:
                order[e.id] = len(order)
                cls_of[e.id] = e.cls
                if e.side:
                    sides[e.side] = e.id
    ids = sorted(order, key=lambda i: (i not in sides.values(), i != "right_hand", order[i]))
    index = {oid: k for k, oid in enumerate(ids)}
    n_frames, n = len(files), len(ids)
    boxes = np.full((n_frames, n, 6), np.nan)
    for f, entries in enumerate(per_frame):
        if entries:
            boxes[f, [index[e.id] for e in entries]] = [e.box for e in entries]
    visible = ~np.isnan(boxes[..., 0])
    numbers = [num for num, _ in files]
    _check_time_span(numbers, fps, str(folder))
    unit = units_from_magnitude(boxes[visible], p) if units == "auto" else units
    how_units = "detected by magnitude" if units == "auto" else "given"
    if unit == "mm":
        boxes = boxes / 1000.0
    boxes, visible, switch_notes = repair_identity_switches(boxes, visible, ids, float(fps))
    note_list = [f"units {unit} ({how_units})"]
    hand_idx = [index[h] for h in sides.values()]
    if up == "auto":
        up_axis, how_up = up_from_boxes(boxes, visible, hand_idx)
        note_list.append(f"up {how_up}")
    else:
        up_axis = cast(Up, up)
    if len(numbers) != numbers[-1] - numbers[0] + 1:
        note_list.append(f"frames missing from the folder: {_gaps(numbers)} (gaps in time)")
    note_list.extend(v for k, v in notes.items() if not k.startswith("_"))
    note_list.extend(switch_notes)
    rec = Recording(
        objects=tuple(ObjectInfo(i) for i in ids),
        times=np.asarray(numbers, dtype=np.float64) / float(fps),
        boxes=boxes,
        visible=visible,
        fps=float(fps),
        up=up_axis,
        source=str(folder),
    )
    ground = None
    if infer_ground:
        ground = ground_from_boxes(boxes, visible, up_axis, ids, hand_idx, p, str(folder))
        rec = recording_with_ground(rec, ground)
    return Take(
        recording=rec,
        frame_numbers=np.asarray(numbers, dtype=np.int64),
        hands={s: sides[s] for s in ("right", "left") if s in sides},
        classes=cls_of,
        ground=ground,
        units=unit,
        notes=tuple(note_list),
    )


# --------------------------------------------------------------------- finding takes


def _is_take(p: Path) -> bool:
    sub = p / "3d_objects"
    if sub.is_dir():
        return any(_FRAME_FILE.match(q.name) for q in sub.iterdir())
    return any(_FRAME_FILE.match(q.name) for q in p.iterdir())


def kit_take_folders(src: str | Path) -> list[Path]:
    """The take folders under ``src`` (``src`` itself when it is one), following symbolic
    links (each real folder once). A take has ``3d_objects/frame_<N>.json`` or frame files
    of its own; the folders *inside* a take (``3d_objects``, ``spatial_relations`` and the
    like, which hold frame files too) are not takes."""
    root = Path(src)
    if not root.is_dir():
        what = "no such folder" if not root.exists() else "not a folder"
        raise DatasetError(f"{root}: {what}; expected a take folder or a folder of takes")
    if _is_take(root):
        return [root]
    found: list[Path] = []
    seen: set[str] = set()
    for dirpath, dirnames, _ in os.walk(root, followlinks=True):
        here = Path(dirpath)
        real = os.path.realpath(here)
        if real in seen:
            dirnames[:] = []
            continue
        seen.add(real)
        if here != root and _is_take(here):
            found.append(here)
            dirnames[:] = []  # its sub-folders belong to it
        dirnames.sort()
    if not found:
        raise DatasetError(f"{root}: no kit-bimanual take folders in it")
    return sorted(found)


def kit_ground_truth_file(gt: str | Path, take: str | Path) -> Path:
    """The ground-truth file of ``take``: ``gt`` itself when it is a file, else
    ``gt/<tail of the take's path>.json`` for the longest tail that exists (the data set
    mirrors ``subject_1/task_1_k_cooking/take_0`` in both trees). The take's path is tried
    as given and with symbolic links resolved; the error lists the files looked for."""
    g = Path(gt)
    if g.is_file():
        return g
    if not g.is_dir():
        raise DatasetError(f"{g}: no such file or folder; expected a ground-truth file or folder")
    t = Path(take)
    tried: list[Path] = []
    for parts in (Path(os.path.abspath(t)).parts[1:], t.resolve().parts[1:]):
        for k in range(len(parts), 0, -1):
            cand = g.joinpath(*parts[-k:-1], parts[-1] + ".json")
            if cand.is_file():
                return cand
            if cand not in tried:
                tried.append(cand)
    longest = sorted(tried, key=lambda c: -len(c.relative_to(g).parts))[:2]
    raise DatasetError(
        f"{t}: no ground-truth file for this take in {g}; looked for "
        f"{', '.join(str(c.relative_to(g)) for c in longest)} and shorter tails"
    )


# --------------------------------------------------------------------------- ground truth


@dataclass(frozen=True)
class TruthSegment:
    """One ground-truth segment of one hand: frames ``start`` to ``end`` (exclusive)."""

    start: int
    end: int
    action: str
    action_id: int
    object_index: int | None
    object_name: str | None


def _int(value: object, file: str, path: str, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise RecordingError(file, path, f"expected {what}, got {json.dumps(value)[:40]}")
    return value


def read_kit_ground_truth(
    path: str | Path, actions: Sequence[str] = KIT_ACTIONS
) -> dict[str, tuple[TruthSegment, ...]]:
    """Segments per hand side (``"right"``, ``"left"``) of a ground-truth file: alternating
    start frames and ``[action id, object index, object name]``, closed by the end frame.
    Keys other than hands are ignored; errors name the file and the place."""
    file = str(path)
    doc = _load_json(Path(path))
    if not isinstance(doc, Mapping):
        raise RecordingError(file, "(top level)", 'expected {"right_hand": [...], ...}')
    out: dict[str, tuple[TruthSegment, ...]] = {}
    for key, seq in doc.items():
        side = hand_side_from_name(str(key))
        if side is None:
            continue
        if side in out:
            raise RecordingError(file, str(key), f"a second entry for the {side} hand")
        if not isinstance(seq, list) or len(seq) < 3 or len(seq) % 2 == 0:
            raise RecordingError(
                file, str(key),
                "expected [frame, [action id, object index, object name], frame, ..., frame]",
            )
        segs: list[TruthSegment] = []
        prev = -1
        frames = [
            _int(seq[k], file, f"{key}[{k}]", "a frame number") for k in range(0, len(seq), 2)
        ]
        for k, fr in enumerate(frames):
            if fr <= prev:
                raise RecordingError(
                    file, f"{key}[{2 * k}]", f"frame {fr} is not after {prev}; expected increasing"
                )
            prev = fr
        for k in range(1, len(seq), 2):
            where = f"{key}[{k}]"
            item = seq[k]
            if not isinstance(item, list) or len(item) != 3:
                raise RecordingError(file, where, "expected [action id, object index, object name]")
            aid = _int(item[0], file, f"{where}[0]", "an action id")
            if not 0 <= aid < len(actions):
                raise RecordingError(
                    file, f"{where}[0]", f"action id {aid} not in 0..{len(actions) - 1}"
                )
            oidx = None if item[1] is None else _int(item[1], file, f"{where}[1]", "an index")
            oname = item[2]
            if oname is not None and not isinstance(oname, str):
                raise RecordingError(file, f"{where}[2]", "expected an object name or null")
            segs.append(TruthSegment(frames[k // 2], frames[k // 2 + 1], actions[aid], aid,
                                     oidx, oname))
        out[side] = tuple(segs)
    if not out:
        raise RecordingError(file, "(top level)", "no right_hand or left_hand entry")
    return out


def check_truth_fits(truth: Mapping[str, Sequence[TruthSegment]],
                     frame_numbers: Sequence[int] | npt.ArrayLike, file: str, take: str,
                     fps: float) -> str | None:
    """Whether the ground truth ``file`` can be the take's: an error when its segments run
    past the take's last frame (the published files close at the take's last frame, or
    one past it: another take's file), a warning text when they end more than a second
    before it (else None)."""
    numbers = np.asarray(frame_numbers)
    if numbers.size == 0:
        return None
    last = int(numbers[-1])
    ends = [s.end for segs in truth.values() for s in segs]
    if not ends:
        return None
    end = max(ends)
    if end > last + 1:  # the closing frame is the last one, or one past it
        raise DatasetError(f"{file}: the ground truth runs to frame {end}, but the take "
                           f"{take} ends at frame {last}: is it this take's file?")
    if last - end > fps:
        return (f"{file}: the ground truth ends at frame {end}, {(last - end) / fps:.1f} s "
                f"before the take {take} (frame {last}): is it this take's file?")
    return None


def main_action_from_segments(
    segments: Sequence[TruthSegment], start: int, end: int
) -> str | None:
    """The class of the frames ``start``..``end`` (exclusive) of one hand: the main action
    overlapping most (pour, stir, cut, ...); else ``pick_and_place`` where lift or place
    occur; else ``hold``; else ``None`` (only idle, approach, retreat)."""
    overlap: dict[str, int] = {}
    for s in segments:
        o = min(end, s.end) - max(start, s.start)
        if o > 0:
            overlap[s.action] = overlap.get(s.action, 0) + o
    main = {a: o for a, o in overlap.items() if a not in PHASE_ACTIONS}
    if main:
        return max(sorted(main), key=lambda a: main[a])
    if "lift" in overlap or "place" in overlap:
        return "pick_and_place"
    if "hold" in overlap:
        return "hold"
    return None


def truth_episodes(segments: Sequence[TruthSegment]) -> list[tuple[int, int, str]]:
    """The manipulations of one hand in its ground truth: ``(start, end exclusive, class)``
    for every run of segments between idle ones (an approach after a retreat starts a new
    run); runs of approach/retreat alone are left out."""
    runs: list[list[TruthSegment]] = []
    for s in segments:
        if s.action == "idle":
            if runs and runs[-1]:
                runs.append([])
            continue
        if not runs or (s.action == "approach" and runs[-1] and runs[-1][-1].action == "retreat"):
            runs.append([])
        runs[-1].append(s)
    out: list[tuple[int, int, str]] = []
    for run in runs:
        if not run:
            continue
        label = main_action_from_segments(run, run[0].start, run[-1].end)
        if label is not None:
            out.append((run[0].start, run[-1].end, label))
    return out
