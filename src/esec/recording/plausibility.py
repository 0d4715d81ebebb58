"""Plausibility checks: recordings that are valid but probably not what their producer
meant. They give warnings, not errors (the format allows all of it); ``--strict`` on the
command line turns them into errors.

- **units**: the format's coordinates are metres; hands and objects of 20-200 mm written
  in millimetres are 20-200 "metres" across, which no table-top scene is.
- **up axis**: resting objects stand on a support (the ground, or each other), so their
  lowest points share a height along the true up axis; when they do along another axis
  and not along the declared one, ``up`` is probably wrong (every "on top" would become
  "touching around").
- **time**: the median step between frame times should be ``1/fps`` s; steps of about
  ``1000/fps`` say the times are milliseconds.
- **field names**: unknown fields are allowed, but one within a small edit distance of a
  known field ("rol", "lable") is probably a typo that silently drops the value.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from esec.geometry import box_gap
from esec.recording.model import Recording
from esec.recording.parse import read_document, recording_from_json

__all__ = [
    "PlausibilityWarning",
    "check_document",
    "check_recording",
    "read_recording_checked",
]

#: Objects whose median size exceeds this many "metres" are millimetres (hands and
#: objects are 0.02-0.2 m; a whole room is a few metres).
MILLIMETRE_SIZE: Final = 5.0
#: A table-top object's size in metres (the geometric middle of 0.02-0.2 m), what the units
#: warning's factor aims at.
TYPICAL_SIZE: Final = 0.07
#: Resting objects' lowest points agree within this share of their median size.
SUPPORT_TOLERANCE: Final = 0.15
#: Frame steps within this factor of 1/fps agree with fps (the median step: dropped or
#: duplicated frames do not move it; 1.5 let a 100 Hz label on a 120 Hz capture pass).
FPS_FACTOR: Final = 1.1

#: The default contact tolerance in metres (``Params.contact_tolerance``, tested equal):
#: a hand whose box never comes this close to an object's touches nothing.
CONTACT_TOLERANCE: Final = 0.005
#: An object the hand comes this close to without touching, while it moves, is carried by
#: a hand box that is too small (the contact warning), in metres.
NEAR_GAP: Final = 0.03
#: How far an object must move to count as moved (carried or pushed), in metres.
CARRIED_PATH: Final = 0.05

#: The known fields at each level of the format (docs/recording-format.md).
_FIELDS: Final[dict[str, tuple[str, ...]]] = {
    "": ("format", "fps", "units", "up", "label", "objects", "frames"),
    "objects[]": ("id", "role", "parent", "color"),
    "frames[]": ("t", "objects"),
    "geometry": ("box", "cube"),
    "cube": ("center", "size", "quat"),
}


@dataclass(frozen=True)
class PlausibilityWarning:
    """One finding: the file, the place in it (a JSON path, or a field) and the message."""

    source: str
    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.source}: {self.path}: {self.message}" if self.path else (
            f"{self.source}: {self.message}")


def _distance(a: str, b: str) -> int:
    """Edit distance with adjacent transpositions (optimal string alignment)."""
    d = [[0] * (len(b) + 1) for _ in range(len(a) + 1)]
    for i in range(len(a) + 1):
        d[i][0] = i
    for j in range(len(b) + 1):
        d[0][j] = j
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            cost = 0 if a[i - 1] == b[j - 1] else 1
            d[i][j] = min(d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                d[i][j] = min(d[i][j], d[i - 2][j - 2] + 1)
    return d[len(a)][len(b)]


def _near_miss(key: str, known: Sequence[str]) -> str | None:
    """The known field ``key`` is probably a typo of, or None."""
    if key in known or len(key) < 2:
        return None
    if len(key) > max(map(len, known)) + 2:
        return None  # the distance is at least the length difference: no near miss
    best = min(known, key=lambda k: (_distance(key.lower(), k), k))
    limit = 1 if len(best) <= 4 else 2
    return best if _distance(key.lower(), best) <= limit else None


def _keys(doc: Any) -> Iterator[tuple[str, str, str]]:
    """(level, JSON path of the object, key) for every key of the document's objects."""
    if not isinstance(doc, Mapping):
        return
    for k in doc:
        yield "", "", k
    for i, o in enumerate(doc.get("objects") or []):
        if isinstance(o, Mapping):
            for k in o:
                yield "objects[]", f"objects[{i}]", k
    for f, frame in enumerate(doc.get("frames") or []):
        if not isinstance(frame, Mapping):
            continue
        for k in frame:
            yield "frames[]", f"frames[{f}]", k
        objs = frame.get("objects")
        if not isinstance(objs, Mapping):
            continue
        for oid, geo in objs.items():
            if not isinstance(geo, Mapping):
                continue
            for k in geo:
                yield "geometry", f"frames[{f}].objects.{oid}", k
            cube = geo.get("cube")
            if isinstance(cube, Mapping):
                for k in cube:
                    yield "cube", f"frames[{f}].objects.{oid}.cube", k


def check_document(doc: Any, source: str) -> list[PlausibilityWarning]:
    """Unknown fields that are near misses of known ones, each (level, key) once with the
    first place it occurs and how often."""
    first: dict[tuple[str, str], str] = {}
    count: dict[tuple[str, str], int] = {}
    for level, path, key in _keys(doc):
        if key in _FIELDS[level]:
            continue
        first.setdefault((level, key), path)
        count[(level, key)] = count.get((level, key), 0) + 1
    out = []
    for (level, key), path in first.items():
        guess = _near_miss(key, _FIELDS[level])
        if guess is None:
            continue
        more = count[(level, key)] - 1
        also = f" (and {more} more time{'s' if more > 1 else ''})" if more else ""
        where = f"{path}.{key}" if path else key
        out.append(PlausibilityWarning(
            source, where, f"unknown field {key!r} is ignored; did you mean {guess!r}?{also}"))
    return out


def _first_frame_with(rec: Recording, n: int, mask: np.ndarray) -> int | None:
    counts = (rec.visible & mask[None, :]).sum(axis=1)
    hits = np.flatnonzero(counts >= n)
    return int(hits[0]) if hits.size else None


def _units(rec: Recording, objects: np.ndarray) -> list[PlausibilityWarning]:
    boxes = rec.boxes[:, objects]
    sizes = np.max(boxes[..., 3:] - boxes[..., :3], axis=-1)  # NaN where not visible
    seen = sizes[np.isfinite(sizes)]
    if not seen.size:
        return []
    size = float(np.median(seen))
    if rec.units == "m" and size > MILLIMETRE_SIZE:
        # The factor that makes the median a table-top object's size (TYPICAL_SIZE), on a
        # log scale: 7 "m" objects are centimetres, 70 "m" ones millimetres (newuser8).
        unit, factor = min((("centimetres", 100), ("millimetres", 1000)),
                           key=lambda u: abs(np.log10(size / u[1] / TYPICAL_SIZE)))
        return [PlausibilityWarning(
            rec.source, "units",
            f"objects are {size:g} m across (median); hands and objects are 0.02-0.2 m: "
            f"the coordinates look like {unit}; write them in metres (divide by {factor})")]
    return []


def _bottoms(boxes: np.ndarray, axis: int, sign: int) -> np.ndarray:
    """Lowest point of each box along ``sign * axis`` (as a height along it)."""
    return boxes[:, axis] if sign > 0 else -boxes[:, axis + 3]


def _tops(boxes: np.ndarray, axis: int, sign: int) -> np.ndarray:
    return boxes[:, axis + 3] if sign > 0 else -boxes[:, axis]


def _resting(boxes: np.ndarray, ground: np.ndarray | None, axis: int, sign: int,
             tol: float) -> int:
    """How many boxes stand on the ground's top (or, without a ground, on the lowest
    common height) along ``sign * axis``, or on another box."""
    bottoms = _bottoms(boxes, axis, sign)
    tops = _tops(boxes, axis, sign)
    support = [float(_tops(ground[None, :], axis, sign)[0])] if ground is not None else [
        float(np.min(bottoms))]
    n = 0
    for k, b in enumerate(bottoms):
        others = [t for j, t in enumerate(tops) if j != k]
        if any(abs(b - s) <= tol for s in [*support, *others]):
            n += 1
    return n


def _up(rec: Recording, objects: np.ndarray) -> list[PlausibilityWarning]:
    f = _first_frame_with(rec, 2, objects)
    if f is None:
        return []
    idx = np.flatnonzero(objects & rec.visible[f])
    boxes = rec.boxes[f, idx]
    ground = None
    for i, o in enumerate(rec.objects):
        if o.role == "ground" and rec.visible[f, i]:
            ground = rec.boxes[f, i]
    size = float(np.median(np.max(boxes[:, 3:] - boxes[:, :3], axis=1)))
    tol = SUPPORT_TOLERANCE * size
    axes = {f"{'+' if s > 0 else '-'}{'xyz'[a]}": (a, s) for a in range(3) for s in (1, -1)}
    score = {name: _resting(boxes, ground, a, s, tol) for name, (a, s) in axes.items()}
    declared = score[rec.up]
    best = max(score, key=lambda k: (score[k], k == rec.up))
    n = len(idx)
    if best != rec.up and score[best] == n and declared <= n // 2:
        return [PlausibilityWarning(
            rec.source, "up",
            f"declared {rec.up!r}, but at frame {f} {n - declared} of {n} objects float or "
            f"rest sideways along it, while along {best!r} all rest on a support; is up "
            f"{best!r}?")]
    return []


def _time(rec: Recording) -> list[PlausibilityWarning]:
    if rec.n_frames < 3:
        return []
    step = float(np.median(np.diff(rec.times)))
    expected = 1.0 / rec.fps
    ratio = step / expected
    if 1 / FPS_FACTOR <= ratio <= FPS_FACTOR:
        return []
    if 1000 / FPS_FACTOR <= ratio <= 1000 * FPS_FACTOR:
        return [PlausibilityWarning(
            rec.source, "frames[].t",
            f"frames are {step:g} apart (median) while fps {rec.fps:g} means "
            f"{expected:.4g} s: the times look like milliseconds; expected seconds")]
    return [PlausibilityWarning(
        rec.source, "fps",
        f"fps {rec.fps:g} means frames {expected:.4g} s apart, but frame times are "
        f"{step:.4g} s apart (median, about {1 / step:.3g} fps)")]


def _path(steps: np.ndarray, frames: np.ndarray) -> float:
    """How far an object's box centre moves over ``frames`` (and the frame after each), in
    metres, from its per-frame ``steps`` (NaN where it or the next frame is not seen)."""
    ok = frames[:-1] & np.isfinite(steps)
    return float(steps[ok].sum())


def _contact(rec: Recording, objects: np.ndarray,
             tolerance: float = CONTACT_TOLERANCE) -> list[PlausibilityWarning]:
    """A declared hand that never touches an object that moves (within ``tolerance``,
    the contact tolerance in use): a VR controller's collider or an attach point a held
    object hangs from is often a centimetre off the object (newuser8), which no chain
    shows. Said when the hand touches nothing at all, or touches only objects that keep
    still while another moves along with it a little further off (newuser9: a controller
    docked on a stand, carrying a cube 1 cm off)."""
    out: list[PlausibilityWarning] = []
    for h in (i for i, o in enumerate(rec.objects) if o.role == "hand"):
        closest: tuple[float, int, int] | None = None
        moved_touched = False
        carried: tuple[float, int, float] | None = None
        for m in (int(i) for i in np.flatnonzero(objects)):
            gap = box_gap(rec.boxes[:, h], rec.boxes[:, m])  # NaN: either not seen
            if not np.isfinite(gap).any():
                continue
            f = int(np.nanargmin(gap))
            if closest is None or gap[f] < closest[0]:
                closest = (float(gap[f]), f, m)
            centre = 0.5 * (rec.boxes[:, m, :3] + rec.boxes[:, m, 3:])
            steps = np.linalg.norm(np.diff(centre, axis=0), axis=-1)
            touching = gap <= tolerance
            if touching.any() and _path(steps, touching) > CARRIED_PATH:
                moved_touched = True
            path = _path(steps, (gap > tolerance) & (gap <= NEAR_GAP))
            if path > CARRIED_PATH and not touching.any() and (carried is None
                                                                or path > carried[0]):
                carried = (path, m, float(np.nanmin(gap)))
        if closest is None or moved_touched:
            continue
        hand = rec.objects[h].id
        fix = ("a hand box smaller than the hand (a VR controller's collider, an attach "
               "point) does not touch what it holds; give the hand's full extent, or raise "
               "--param contact_tolerance")
        if closest[0] > tolerance:
            least, f, m = closest
            out.append(PlausibilityWarning(
                rec.source, f"objects[{h}]",
                f"the hand {hand!r} touches no object in any frame (closest: "
                f"{rec.objects[m].id!r}, {1000 * least:.1f} mm at frame {f}; a touch is a gap "
                f"of {1000 * tolerance:g} mm at most), so no object gets a role: " + fix))
        elif carried is not None:
            path, m, least = carried
            out.append(PlausibilityWarning(
                rec.source, f"objects[{h}]",
                f"the hand {hand!r} touches only objects that keep still, while "
                f"{rec.objects[m].id!r} moves {path:.2f} m within {1000 * NEAR_GAP:g} mm of "
                f"it and never touches it (closest {1000 * least:.1f} mm; a touch is a gap of "
                f"{1000 * tolerance:g} mm at most): " + fix))
    return out


def _unseen_hands(rec: Recording) -> list[PlausibilityWarning]:
    """A declared hand that is in no frame: the chain can hold no manipulation."""
    return [PlausibilityWarning(
        rec.source, f"objects[{h}]",
        f"the hand {o.id!r} is in no frame: its chain holds no manipulation; is its id "
        "spelt as in the frames?")
        for h, o in enumerate(rec.objects) if o.role == "hand" and not rec.visible[:, h].any()]


def check_recording(rec: Recording, contact_tolerance: float = CONTACT_TOLERANCE
                    ) -> list[PlausibilityWarning]:
    """Units, up axis, frame times, the hand's presence and contacts of a valid recording
    (``contact_tolerance``: the one the chain will use, ``Params.contact_tolerance``)."""
    objects = np.array([o.role not in ("hand", "ground") for o in rec.objects], dtype=bool)
    if not objects.any():
        return [*_time(rec), *_unseen_hands(rec)]
    return [*_units(rec, objects), *_up(rec, objects), *_time(rec), *_unseen_hands(rec),
            *_contact(rec, objects, contact_tolerance)]


def read_recording_checked(path: str | Path, contact_tolerance: float = CONTACT_TOLERANCE
                           ) -> tuple[Recording, list[PlausibilityWarning]]:
    """Read a recording (errors as :func:`esec.recording.read_recording`) and check it:
    field names first, then units, up axis and times."""
    doc = read_document(path)
    rec = recording_from_json(doc, str(path))
    return rec, [*check_document(doc, str(path)), *check_recording(rec, contact_tolerance)]
