"""The ``maniac-graph`` layout: the published keyframe graphs of the MANIAC data set.

A demonstration is a folder with ``GraphML.xml`` (and sometimes ``SEC.dat``); a data set is
any folder holding ``<ACTION>_SECs/`` folders at any depth, the label being the action
folder's name without ``_SECs`` in lower case (``docs/maniac-graph`` in the shared spec:
``maniac-graph-format.md``). ``GraphML.xml`` is not GraphML-the-standard: a
``ReplaceObject`` list names each segment id's class, then one ``KeyFrame`` per key frame
holds a ``Node`` (3-D centroid) per visible segment and an ``Edge`` (``Touching`` or
``NoConnection``) per pair of Nodes.

:func:`read_keyframe_graph` reads one demonstration into a :class:`KeyframeGraph`: the
segments, their classes, per key frame their centroids (NaN where a segment has no Node)
and the touching pairs. Every malformed input is one :class:`~esec.errors.RecordingError`
naming the file, the line and the element. Turning the graph into a chain (hand, ground,
fragments, dynamic rows) is :mod:`esec.keyframes`.
"""

from __future__ import annotations

import math
import re
import xml.parsers.expat
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt

from esec.bounded import read_bytes
from esec.errors import DatasetError, LimitError, RecordingError
from esec.limits import current_limits, raise_hint

__all__ = [
    "GRAPH_FILE",
    "MANIAC_ACTIONS",
    "RELATIONS",
    "SEC_FILE",
    "KeyframeGraph",
    "demonstration_folders",
    "incomplete_folders",
    "label_from_folder",
    "read_keyframe_graph",
    "sec_dat_from_file",
]

GRAPH_FILE: Final = "GraphML.xml"
SEC_FILE: Final = "SEC.dat"
#: The action folders of the published release (others are accepted as they are named).
MANIAC_ACTIONS: Final = ("CHOPPING", "CUTTING", "HIDING", "PUSHING", "PUT_ON_TOP",
                         "STIRRING", "TAKE_DOWN", "UNCOVER")
#: The relation words of an Edge and whether they mean touching.
RELATIONS: Final[Mapping[str, bool]] = {"Touching": True, "NoConnection": False}
_ACTION_DIR: Final = re.compile(r"(.+)_SECs\Z")

Floats = npt.NDArray[np.float64]
Bools = npt.NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class KeyframeGraph:
    """One demonstration's keyframe graph.

    ``ids[n]`` is segment ``n``'s id in the file and ``classes[n]`` its class (``"null"``
    for no class); ``frames[k]`` the video frame number of key frame ``k``;
    ``positions (K, N, 3)`` the centroids in metres (camera frame: x right, y down, z
    depth), NaN where the segment has no Node; ``present (K, N)``; ``touching (K, N, N)``
    symmetric. ``sec_dat`` is the ``SEC.dat`` beside the graph when there is one
    (``{(id1, id2): values}``, 0/1/9 per key frame); ``notes`` say what was tolerated;
    ``unseen`` the classes of the segments never visible.
    """

    source: str
    label: str | None
    ids: tuple[str, ...]
    classes: tuple[str, ...]
    frames: tuple[int, ...]
    positions: Floats
    present: Bools
    touching: Bools
    sec_dat: Mapping[tuple[str, str], tuple[int, ...]] | None = None
    notes: tuple[str, ...] = field(default=())
    #: Segments named in ReplaceObject but never visible (left out): id -> class.
    unseen: Mapping[str, str] = field(default_factory=dict)

    @property
    def n_keyframes(self) -> int:
        return len(self.frames)

    @property
    def n_segments(self) -> int:
        return len(self.ids)

    def index(self, segment: str) -> int:
        return self.ids.index(segment)


# --------------------------------------------------------------------------- parsing


@dataclass(frozen=True)
class _Element:
    tag: str
    attrs: Mapping[str, str]
    line: int
    depth: int


def _elements(path: Path, data: bytes) -> list[_Element]:
    """Every element of the document with its line and depth (expat keeps line numbers,
    which the error messages need)."""
    out: list[_Element] = []
    depth = [0]
    parser = xml.parsers.expat.ParserCreate()

    def start(tag: str, attrs: dict[str, str]) -> None:
        out.append(_Element(tag, attrs, parser.CurrentLineNumber, depth[0]))
        depth[0] += 1

    def end(tag: str) -> None:
        depth[0] -= 1

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        raise RecordingError(
            str(path), f"line {exc.lineno}, column {exc.offset + 1}",
            f"not XML: {xml.parsers.expat.ErrorString(exc.code)}",
        ) from None
    return out


def _where(e: _Element, frame: str | None = None) -> str:
    inside = f" (KeyFrame {frame})" if frame is not None else ""
    return f"line {e.line}{inside}: <{e.tag}>"


def _number(path: Path, e: _Element, frame: str, key: str) -> float:
    text = e.attrs.get(key)
    if text is None:
        raise RecordingError(str(path), _where(e, frame), f"no {key} attribute")
    try:
        value = float(text)
    except ValueError:
        raise RecordingError(
            str(path), _where(e, frame), f"{key}: expected a number, got {text!r}"
        ) from None
    if not math.isfinite(value):
        raise RecordingError(
            str(path), _where(e, frame), f"{key}: expected a finite number, got {text!r}"
        )
    lim = current_limits()
    if abs(value) > lim.max_coordinate:
        raise LimitError(
            str(path), _where(e, frame),
            f"{key}: coordinate {value:.12g} m is beyond the "
            f"{raise_hint('max_coordinate', lim)}",
        )
    return value


def label_from_folder(folder: Path) -> str | None:
    """The label of a demonstration folder: its parent's name without ``_SECs``, lower
    case (``PUT_ON_TOP_SECs`` gives ``put_on_top``); ``None`` outside an action folder."""
    m = _ACTION_DIR.match(folder.parent.name)
    return m.group(1).lower() if m else None


def read_keyframe_graph(folder: str | Path, label: str | None = None) -> KeyframeGraph:
    """Read the demonstration in ``folder`` (``folder/GraphML.xml``, and ``SEC.dat`` when
    present). ``label`` defaults to the action folder's (:func:`label_from_folder`)."""
    root = Path(folder)
    path = root / GRAPH_FILE if root.is_dir() else root
    if root.is_file() and root.name == GRAPH_FILE:
        root = root.parent
    if not path.exists() and not path.is_symlink():
        raise RecordingError(str(root), "", f"no {GRAPH_FILE} in it; expected a MANIAC "
                             "demonstration folder")
    data = read_bytes(path, gzip=False)  # within the limit max_bytes
    elements = _elements(path, data)
    if not elements or elements[0].tag != "GraphML":
        got = elements[0].tag if elements else "nothing"
        raise RecordingError(str(path), "line 1", f"expected a <GraphML> document, got <{got}>")
    notes: list[str] = []
    classes: dict[str, str] = {}
    order: list[str] = []
    frames: list[int] = []
    nodes: list[dict[str, tuple[float, float, float]]] = []
    edges: list[dict[frozenset[str], bool]] = []
    frame_text: str | None = None
    in_replace = False
    for e in elements[1:]:
        if e.depth == 1:
            in_replace = e.tag == "ReplaceObject"
            if e.tag == "KeyFrame":
                fid = e.attrs.get("ID")
                if fid is None:
                    raise RecordingError(str(path), _where(e), "no ID attribute")
                try:
                    number = int(fid)
                except ValueError:
                    raise RecordingError(
                        str(path), _where(e), f"ID: expected a frame number, got {fid!r}"
                    ) from None
                if frames and number <= frames[-1]:
                    raise RecordingError(
                        str(path), _where(e, fid),
                        f"ID {number} does not follow key frame {frames[-1]}; expected "
                        "increasing frame numbers",
                    )
                frames.append(number)
                nodes.append({})
                edges.append({})
                frame_text = fid
            else:
                frame_text = None
            continue
        if in_replace and e.tag == "Object":
            oid, cls = e.attrs.get("id"), e.attrs.get("obj")
            if oid is None:
                raise RecordingError(str(path), _where(e), "no id attribute")
            if oid in classes and classes[oid] != (cls or "null"):
                raise RecordingError(
                    str(path), _where(e),
                    f"segment {oid} named twice ({classes[oid]!r} and {cls!r})",
                )
            if oid not in classes:
                order.append(oid)
            classes[oid] = cls or "null"
            continue
        if frame_text is None or e.depth != 2:
            continue
        if e.tag == "Node":
            oid = e.attrs.get("id")
            if oid is None:
                raise RecordingError(str(path), _where(e, frame_text), "no id attribute")
            if oid in nodes[-1]:
                raise RecordingError(str(path), _where(e, frame_text),
                                     f"a second Node of segment {oid}")
            nodes[-1][oid] = (_number(path, e, frame_text, "pos_X"),
                              _number(path, e, frame_text, "pos_Y"),
                              _number(path, e, frame_text, "pos_Z"))
        elif e.tag == "Edge":
            ends = []
            for key in ("source", "target"):
                oid = e.attrs.get(key)
                if oid is None:
                    raise RecordingError(str(path), _where(e, frame_text), f"no {key} attribute")
                if oid not in nodes[-1]:
                    raise RecordingError(
                        str(path), _where(e, frame_text),
                        f"{key} {oid!r} is not a Node of this key frame",
                    )
                ends.append(oid)
            word = e.attrs.get("relation")
            if word is None:
                raise RecordingError(str(path), _where(e, frame_text), "no relation attribute")
            if word not in RELATIONS:
                raise RecordingError(
                    str(path), _where(e, frame_text),
                    f"relation: expected {' or '.join(RELATIONS)}, got {e.attrs.get('relation')!r}",
                )
            if ends[0] == ends[1]:
                raise RecordingError(str(path), _where(e, frame_text),
                                     f"an Edge from segment {ends[0]} to itself")
            key2 = frozenset(ends)
            if key2 in edges[-1] and edges[-1][key2] != RELATIONS[word]:
                raise RecordingError(
                    str(path), _where(e, frame_text),
                    f"segments {ends[0]} and {ends[1]} are both touching and not touching",
                )
            edges[-1][key2] = RELATIONS[word]
    if not frames:
        raise RecordingError(str(path), "", "no <KeyFrame> in it")
    undeclared = sorted({o for ns in nodes for o in ns if o not in classes}, key=_id_key)
    if undeclared:
        notes.append(f"segments without a class in ReplaceObject (taken as null): "
                     f"{', '.join(undeclared)}")
        for o in undeclared:
            classes[o] = "null"
            order.append(o)
    seen = {o for ns in nodes for o in ns}
    ids = tuple(sorted((o for o in order if o in seen), key=_id_key))
    never = [o for o in order if o not in seen]
    if never:
        notes.append(f"segments never visible (left out): {', '.join(never)}")
    index = {o: n for n, o in enumerate(ids)}
    k, n = len(frames), len(ids)
    positions = np.full((k, n, 3), np.nan)
    present = np.zeros((k, n), dtype=np.bool_)
    touching = np.zeros((k, n, n), dtype=np.bool_)
    missing: dict[int, int] = {}
    for f, (ns, es) in enumerate(zip(nodes, edges, strict=True)):
        for oid, xyz in ns.items():
            positions[f, index[oid]] = xyz
            present[f, index[oid]] = True
        lacking = len(ns) * (len(ns) - 1) // 2 - len(es)
        if lacking:
            missing[frames[f]] = lacking
        for pair, touch in es.items():
            if touch:
                a, b = (index[o] for o in pair)
                touching[f, a, b] = touching[f, b, a] = True
    if missing:
        where = ", ".join(f"KeyFrame {fid}" + (f" ({m})" if len(missing) > 1 else "")
                          for fid, m in list(missing.items())[:10])
        more = f" and {len(missing) - 10} more" if len(missing) > 10 else ""
        notes.append(f"{sum(missing.values())} pair(s) of Nodes without an Edge (taken as "
                     f"NoConnection) in {where}{more}")
    sec_dat = None
    sec_path = root / SEC_FILE
    if sec_path.is_file():
        sec_dat = sec_dat_from_file(sec_path)
        notes.extend(_sec_dat_notes(sec_dat, ids, frames, touching, present))
    return KeyframeGraph(
        str(root), label if label is not None else label_from_folder(root), ids,
        tuple(classes[o] for o in ids), tuple(frames), positions, present, touching,
        sec_dat, tuple(notes), {o: classes[o] for o in never},
    )


def _id_key(oid: str) -> tuple[int, int | str]:
    return (0, int(oid)) if oid.isdigit() else (1, oid)


def sec_dat_from_file(path: str | Path) -> dict[tuple[str, str], tuple[int, ...]]:
    """``SEC.dat``: tab-separated ``id1 id2 v1 .. vK`` rows (0 not touching, 1 touching,
    9 one of the two absent), each ending with a tab."""
    p = Path(path)
    try:
        text = p.read_text(encoding="ascii")
    except OSError as exc:
        raise RecordingError(str(p), "", f"cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise RecordingError(str(p), "", "not text; expected tab-separated integers") from None
    out: dict[tuple[str, str], tuple[int, ...]] = {}
    for k, line in enumerate(text.splitlines(), start=1):
        cells = line.split()
        if not cells:
            continue
        if len(cells) < 3:
            raise RecordingError(str(p), f"line {k}", "expected id1 id2 and a value per key frame")
        bad_cell = next((c for c, v in enumerate(cells[2:], start=3)
                         if not v.lstrip("+-").isdigit()), None)
        if bad_cell is not None:
            raise RecordingError(str(p), f"line {k}, column {bad_cell}",
                                 f"expected an integer value 0, 1 or 9, got "
                                 f"{cells[bad_cell - 1][:20]!r}")
        values = tuple(int(v) for v in cells[2:])
        bad = [c for c, v in enumerate(values, start=3) if v not in (0, 1, 9)]
        if bad:
            raise RecordingError(str(p), f"line {k}, column {bad[0]}",
                                 f"expected values 0, 1 or 9, got {values[bad[0] - 3]}")
        out[(cells[0], cells[1])] = values
    return out


def _sec_dat_notes(
    sec: Mapping[tuple[str, str], tuple[int, ...]], ids: tuple[str, ...], frames: list[int],
    touching: Bools, present: Bools,
) -> list[str]:
    """How ``SEC.dat`` compares with the edges (which esec uses): its column count and the
    cells of the common columns that disagree."""
    notes: list[str] = []
    widths = sorted({len(v) for v in sec.values()})
    k = len(frames)
    if widths and widths != [k]:
        notes.append(f"SEC.dat has {'/'.join(map(str, widths))} columns for {k} key frames; "
                     "the GraphML edges are used")
    index = {o: n for n, o in enumerate(ids)}
    differ = compared = 0
    strangers = sorted({o for pair in sec for o in pair if o not in index}, key=_id_key)
    if strangers:
        notes.append(f"SEC.dat names segment(s) in no key frame, ignored: "
                     f"{', '.join(strangers[:10])}"
                     + (f" and {len(strangers) - 10} more" if len(strangers) > 10 else ""))
    for (a, b), values in sec.items():
        if a not in index or b not in index:
            continue
        i, j = index[a], index[b]
        for f in range(min(k, len(values))):
            ours = 9 if not (present[f, i] and present[f, j]) else int(touching[f, i, j])
            compared += 1
            differ += ours != values[f]
    if differ:
        notes.append(f"SEC.dat disagrees with the GraphML edges in {differ} of {compared} "
                     "cells; the GraphML edges are used")
    return notes


# --------------------------------------------------------------------------- data sets


def demonstration_folders(root: str | Path) -> list[Path]:
    """The demonstration folders of a data set: every folder holding ``GraphML.xml``
    inside an ``<ACTION>_SECs/`` folder at any depth below ``root`` (``root`` itself
    when it is a demonstration), sorted."""
    r = Path(root)
    if not r.is_dir():
        what = "no such folder" if not r.exists() else "not a folder"
        raise DatasetError(f"{r}: {what}; expected a MANIAC demonstration or data set folder")
    if (r / GRAPH_FILE).is_file():
        return [r]
    found = sorted(p.parent for p in r.rglob(GRAPH_FILE)
                   if p.is_file() and _ACTION_DIR.match(p.parent.parent.name))
    if not found:
        raise DatasetError(f"{r}: no <ACTION>_SECs/<demonstration>/{GRAPH_FILE} below it")
    return found


def incomplete_folders(root: str | Path) -> list[Path]:
    """The folders of a data set that look like demonstrations or actions but hold none:
    a folder inside an ``<ACTION>_SECs/`` folder without ``GraphML.xml``, and an
    ``<ACTION>_SECs/`` folder without a demonstration (a half-unpacked download)."""
    r = Path(root)
    if not r.is_dir() or (r / GRAPH_FILE).is_file():
        return []
    out: list[Path] = []
    for action in sorted(p for p in r.rglob("*_SECs") if p.is_dir()):
        if not _ACTION_DIR.match(action.name):
            continue
        demos = sorted(p for p in action.iterdir() if p.is_dir())
        holes = [d for d in demos if not (d / GRAPH_FILE).is_file()]
        out.extend([action] if len(holes) == len(demos) else holes)
    return out
