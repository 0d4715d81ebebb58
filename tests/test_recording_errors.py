"""Every bad-input rule of the recording format: the error names the file, the exact JSON
path and what was expected (format spec, "What a reader must do with bad input")."""

from __future__ import annotations

import gzip
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.errors import EsecError, RecordingError
from esec.recording import read_recording, recording_from_json

BOX = [0.0, 0.0, 0.0, 0.1, 0.1, 0.1]
CUBE = {"center": [0.6, 0.0, 0.3], "size": [0.08, 0.08, 0.08], "quat": [1, 0, 0, 0]}
BASE: dict[str, Any] = {
    "format": "esec.recording/1",
    "fps": 30.0,
    "units": "m",
    "up": "+z",
    "label": "put_on_top",
    "objects": [
        {"id": "hand", "role": "hand"},
        {"id": "table", "role": "ground"},
        {"id": "c1"},
        {"id": "c2", "color": "#2a7fff"},
        {"id": "c2a", "parent": "c2"},
    ],
    "frames": [
        {"t": 0.0, "objects": {"table": {"box": BOX}, "c1": {"box": BOX}, "hand": {"cube": CUBE}}},
        {"t": 0.1, "objects": {"table": {"box": BOX}, "c1": {"box": BOX}, "c2": {"box": BOX}}},
        {"t": 0.2, "objects": {"table": {"box": BOX}, "c2a": {"box": BOX}}},
    ],
}

Doc = dict[str, Any]


def base() -> Doc:
    # Through JSON, not deepcopy: deepcopy would keep the one BOX list shared by all objects.
    doc: Doc = json.loads(json.dumps(BASE))
    return doc


def put(path: list[str | int], value: Any) -> Callable[[Doc], None]:
    """A mutation that sets ``doc[path...] = value``."""

    def apply(doc: Doc) -> None:
        node: Any = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return apply


def drop(path: list[str | int]) -> Callable[[Doc], None]:
    def apply(doc: Doc) -> None:
        node: Any = doc
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    return apply


F0: list[str | int] = ["frames", 0, "objects"]
HAND_CUBE: list[str | int] = [*F0, "hand", "cube"]
NAN, INF = float("nan"), float("inf")

# (case id, mutation, exact JSON path, fragment of the message)
CASES: list[tuple[str, Callable[[Doc], None], str, str]] = [
    ("format-wrong", put(["format"], "esec.recording/2"), "format", 'expected "esec.recording/1"'),
    ("format-missing", drop(["format"]), "format", "missing"),
    ("fps-zero", put(["fps"], 0), "fps", "positive finite number, got 0"),
    ("fps-negative", put(["fps"], -30), "fps", "positive"),
    ("fps-string", put(["fps"], "30"), "fps", 'got "30"'),
    ("fps-bool", put(["fps"], True), "fps", "got true"),
    ("fps-nan", put(["fps"], NAN), "fps", "got NaN"),
    ("fps-infinite", put(["fps"], INF), "fps", "got Infinity"),
    ("fps-missing", drop(["fps"]), "fps", "missing"),
    ("units-mm", put(["units"], "mm"), "units", 'expected "m"'),
    ("units-missing", drop(["units"]), "units", "missing"),
    ("up-bad", put(["up"], "z"), "up", "one of +x -x +y -y +z -z"),
    ("up-missing", drop(["up"]), "up", "missing"),
    ("label-upper", put(["label"], "Put On Top"), "label", "lower-case identifier"),
    ("label-number", put(["label"], 3), "label", "lower-case identifier"),
    ("objects-not-list", put(["objects"], {"hand": {}}), "objects", "expected a list"),
    ("objects-missing", drop(["objects"]), "objects", "missing"),
    ("object-not-object", put(["objects", 2], "c1"), "objects[2]", "expected an object"),
    ("id-missing", drop(["objects", 2, "id"]), "objects[2].id", "missing"),
    ("id-empty", put(["objects", 2, "id"], ""), "objects[2].id", "non-empty string"),
    ("id-number", put(["objects", 2, "id"], 7), "objects[2].id", "non-empty string, got 7"),
    ("id-duplicate", put(["objects", 3, "id"], "c1"), "objects[3].id", "duplicate id"),
    ("role-bad", put(["objects", 2, "role"], "Hand"), "objects[2].role", '"hand" or "ground"'),
    ("two-hands", put(["objects", 2, "role"], "hand"), "objects[2].role", "a second hand"),
    ("two-grounds", put(["objects", 3, "role"], "ground"), "objects[3].role", "second ground"),
    ("parent-unknown", put(["objects", 4, "parent"], "c9"), "objects[4].parent", "unknown"),
    ("parent-self", put(["objects", 4, "parent"], "c2a"), "objects[4].parent", "own parent"),
    ("parent-cycle", put(["objects", 3, "parent"], "c2a"), "objects[3].parent", "parent cycle"),
    ("parent-number", put(["objects", 4, "parent"], 2), "objects[4].parent", "object id"),
    ("color-name", put(["objects", 3, "color"], "blue"), "objects[3].color", '"#rrggbb"'),
    ("color-short", put(["objects", 3, "color"], "#fff"), "objects[3].color", '"#rrggbb"'),
    ("frames-empty", put(["frames"], []), "frames", "non-empty list of frames, got an empty"),
    ("frames-not-list", put(["frames"], {}), "frames", "non-empty list"),
    ("frames-missing", drop(["frames"]), "frames", "missing"),
    ("frame-not-object", put(["frames", 1], [0.1]), "frames[1]", "expected an object"),
    ("t-missing", drop(["frames", 1, "t"]), "frames[1].t", "missing"),
    ("t-string", put(["frames", 1, "t"], "0.1"), "frames[1].t", "finite time"),
    ("t-bool", put(["frames", 0, "t"], False), "frames[0].t", "got false"),
    ("t-nan", put(["frames", 2, "t"], NAN), "frames[2].t", "finite number, got NaN"),
    ("t-equal", put(["frames", 2, "t"], 0.1), "frames[2].t", "strictly increasing"),
    ("t-backwards", put(["frames", 1, "t"], -1.0), "frames[1].t", "is not after frames[0].t"),
    ("frame-objects-missing", drop(["frames", 1, "objects"]), "frames[1].objects", "missing"),
    ("frame-objects-list", put(["frames", 1, "objects"], []), "frames[1].objects", "a map"),
    ("unknown-id", put([*F0, "c9"], {"box": BOX}), "frames[0].objects.c9", "unknown object id"),
    ("unknown-odd-id", put([*F0, "c 9"], {"box": BOX}), 'frames[0].objects["c 9"]', "unknown"),
    ("geometry-both", put([*F0, "c1", "cube"], CUBE), "frames[0].objects.c1", "got both"),
    ("geometry-neither", put([*F0, "c1"], {"mesh": 1}), "frames[0].objects.c1", "got neither"),
    ("geometry-list", put([*F0, "c1"], BOX), "frames[0].objects.c1", '{"box": ...}'),
    ("box-short", put([*F0, "c1", "box"], BOX[:5]), "frames[0].objects.c1.box", "got 5 values"),
    (
        "box-not-list",
        put([*F0, "c1", "box"], "0 0 0 1 1 1"),
        "frames[0].objects.c1.box",
        "list of 6 numbers",
    ),
    ("box-string", put([*F0, "c1", "box", 2], "0"), "frames[0].objects.c1.box[2]", "finite"),
    ("box-bool", put([*F0, "c1", "box", 4], True), "frames[0].objects.c1.box[4]", "got true"),
    ("box-null", put([*F0, "c1", "box", 0], None), "frames[0].objects.c1.box[0]", "got null"),
    (
        "box-nan",
        put(["frames", 1, "objects", "c2", "box", 3], NAN),
        "frames[1].objects.c2.box[3]",
        "got NaN",
    ),
    (
        "box-infinity",
        put(["frames", 2, "objects", "c2a", "box", 5], -INF),
        "frames[2].objects.c2a.box[5]",
        "got -Infinity",
    ),
    (
        "box-min-above-max",
        put(["frames", 1, "objects", "c2", "box", 1], 0.5),
        "frames[1].objects.c2.box[4]",
        "ymax 0.1 is below ymin 0.5",
    ),
    ("cube-not-object", put(HAND_CUBE, [1, 2, 3]), "frames[0].objects.hand.cube", '"center"'),
    (
        "cube-no-center",
        drop([*HAND_CUBE, "center"]),
        "frames[0].objects.hand.cube.center",
        "missing",
    ),
    ("cube-no-quat", drop([*HAND_CUBE, "quat"]), "frames[0].objects.hand.cube.quat", "missing"),
    (
        "cube-center-short",
        put([*HAND_CUBE, "center"], [0, 0]),
        "frames[0].objects.hand.cube.center",
        "list of 3 numbers",
    ),
    (
        "cube-size-zero",
        put([*HAND_CUBE, "size", 1], 0),
        "frames[0].objects.hand.cube.size[1]",
        "positive edge length",
    ),
    (
        "cube-size-negative",
        put([*HAND_CUBE, "size", 2], -0.1),
        "frames[0].objects.hand.cube.size[2]",
        "positive",
    ),
    (
        "cube-size-nan",
        put([*HAND_CUBE, "size", 0], NAN),
        "frames[0].objects.hand.cube.size[0]",
        "finite",
    ),
    (
        "cube-quat-three",
        put([*HAND_CUBE, "quat"], [1, 0, 0]),
        "frames[0].objects.hand.cube.quat",
        "list of 4 numbers [w, x, y, z]",
    ),
    (
        "cube-quat-zero",
        put([*HAND_CUBE, "quat"], [0, 0, 0, 0]),
        "frames[0].objects.hand.cube.quat",
        "zero quaternion",
    ),
    (
        "cube-quat-bool",
        put([*HAND_CUBE, "quat", 0], True),
        "frames[0].objects.hand.cube.quat[0]",
        "got true",
    ),
    (
        "nan-in-extra-field",
        put(["producer"], {"gain": [1.0, NAN]}),
        "producer.gain[1]",
        "not allowed in JSON",
    ),
    (
        "nan-in-extra-frame-field",
        put(["frames", 1, "quality"], INF),
        "frames[1].quality",
        "got Infinity",
    ),
]


@pytest.mark.parametrize(
    ("mutate", "path", "fragment"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_input_rule(
    tmp_path: Path, mutate: Callable[[Doc], None], path: str, fragment: str
) -> None:
    doc = base()
    mutate(doc)
    file = tmp_path / "bad.json"
    file.write_text(json.dumps(doc))  # NaN/Infinity become the (non-JSON) literals
    with pytest.raises(RecordingError) as err:
        read_recording(file)
    assert err.value.file == str(file)
    assert err.value.path == path
    assert fragment in err.value.message
    assert str(err.value).startswith(f"{file}: {path}: ")


def test_base_document_is_valid() -> None:
    """The documents above differ from a valid one in exactly the mutated place."""
    rec = recording_from_json(base(), "base")
    assert rec.n_frames == 3 and rec.n_objects == 5


def test_unknown_extra_fields_are_ignored() -> None:
    doc = base()
    doc["producer"] = {"name": "x", "version": [1, 2]}
    doc["objects"][0]["mesh"] = "hand.obj"
    doc["frames"][0]["quality"] = 0.9
    doc["frames"][0]["objects"]["c1"]["confidence"] = 0.5
    rec = recording_from_json(doc)
    assert rec.n_objects == 5 and bool(rec.visible[0, 2])


def test_null_optional_fields_mean_not_given() -> None:
    doc = base()
    doc["label"] = None
    doc["objects"][2].update(role=None, parent=None, color=None)
    rec = recording_from_json(doc)
    assert rec.label is None and rec.objects[2].role is None


def test_first_error_in_document_order_is_reported() -> None:
    doc = base()
    doc["frames"][1]["objects"]["c1"]["box"][0] = "x"  # earlier in the document
    doc["frames"][2]["objects"]["c9"] = {"box": BOX}  # later
    with pytest.raises(RecordingError) as err:
        recording_from_json(doc, "d.json")
    assert err.value.path == "frames[1].objects.c1.box[0]"


# --------------------------------------------------------------------------- text level


def _read_text(tmp_path: Path, text: str, name: str = "bad.json") -> RecordingError:
    file = tmp_path / name
    file.write_text(text)
    with pytest.raises(RecordingError) as err:
        read_recording(file)
    assert err.value.file == str(file)
    return err.value


def test_invalid_json_names_line_and_column(tmp_path: Path) -> None:
    err = _read_text(tmp_path, '{"format": "esec.recording/1",\n  "fps": 30 "units": "m"}')
    assert err.path == "line 2, column 13"
    assert "invalid JSON" in err.message


def test_invalid_json_fixture() -> None:
    file = Path(__file__).parent / "fixtures" / "broken_syntax.json"
    with pytest.raises(RecordingError) as err:
        read_recording(file)
    assert err.value.path == "line 2, column 15"


def test_nan_literal_fixture() -> None:
    file = Path(__file__).parent / "fixtures" / "nan_box.json"
    with pytest.raises(RecordingError) as err:
        read_recording(file)
    assert err.value.path == "frames[1].objects.c2.box[3]"


def test_number_beyond_float_range(tmp_path: Path) -> None:
    text = json.dumps(base()).replace('"fps": 30.0', '"fps": 1e400')
    assert _read_text(tmp_path, text).path == "fps"
    huge_int = "1" + "0" * 400
    text = json.dumps(base()).replace('"t": 0.2', f'"t": {huge_int}')
    err = _read_text(tmp_path, text)
    assert err.path == "frames[2].t" and len(str(err)) < 300


def test_duplicate_key_is_an_error(tmp_path: Path) -> None:
    text = json.dumps(base()).replace(
        '"c2a": {"box"', '"c2a": {"box": [0, 0, 0, 1, 1, 1]}, "c2a": {"box"'
    )
    err = _read_text(tmp_path, text)
    assert err.path == "frames[2].objects" and 'duplicate key "c2a"' in err.message


def test_top_level_not_an_object(tmp_path: Path) -> None:
    err = _read_text(tmp_path, "[1, 2]")
    assert err.path == "" and "JSON object at the top level" in err.message
    assert (
        str(err) == f"{tmp_path / 'bad.json'}: expected a JSON object at the top level, got a list"
    )


def test_empty_file(tmp_path: Path) -> None:
    assert "empty file" in _read_text(tmp_path, " \n").message


def test_utf8_bom_is_accepted(tmp_path: Path) -> None:
    file = tmp_path / "bom.json"
    file.write_bytes(b"\xef\xbb\xbf" + json.dumps(base()).encode())
    assert read_recording(file).n_frames == 3


# --------------------------------------------------------------------------- file level


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="no such file") as err:
        read_recording(tmp_path / "nope.json")
    assert err.value.file == str(tmp_path / "nope.json")


def test_directory(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="is a directory"):
        read_recording(tmp_path)


def test_gz_name_but_not_gzip(tmp_path: Path) -> None:
    file = tmp_path / "r.json.gz"
    file.write_text(json.dumps(base()))
    with pytest.raises(RecordingError, match="not a valid gzip file"):
        read_recording(file)


def test_truncated_gzip(tmp_path: Path) -> None:
    file = tmp_path / "r.json.gz"
    file.write_bytes(gzip.compress(json.dumps(base()).encode())[:-12])
    with pytest.raises(RecordingError, match="not a valid gzip file"):
        read_recording(file)


def test_gzip_named_json_gets_a_hint(tmp_path: Path) -> None:
    file = tmp_path / "r.json"
    file.write_bytes(gzip.compress(json.dumps(base()).encode()))
    with pytest.raises(RecordingError, match=r"not UTF-8 text; it looks gzip-compressed"):
        read_recording(file)


def test_gzip_round_trip_of_text(tmp_path: Path) -> None:
    file = tmp_path / "r.json.gz"
    file.write_bytes(gzip.compress(json.dumps(base()).encode()))
    assert read_recording(file).label == "put_on_top"


def test_errors_are_esec_errors() -> None:
    assert issubclass(RecordingError, EsecError)


# --------------------------------------------------------------------------- random places

BAD_VALUES = st.sampled_from(["1", True, None, NAN, INF, [1.0], {"x": 1}])


@settings(max_examples=80, deadline=None)
@given(
    n_frames=st.integers(1, 30),
    where=st.tuples(st.integers(0, 29), st.integers(0, 3), st.integers(0, 5)),
    bad=BAD_VALUES,
)
def test_a_bad_value_anywhere_is_found(
    n_frames: int, where: tuple[int, int, int], bad: Any
) -> None:
    """The bulk reader hands over to the precise checker, which names the right place."""
    f, n, k = where[0] % n_frames, where[1], where[2]
    ids = [f"o{i}" for i in range(4)]
    frames: list[dict[str, Any]] = [
        {"t": i / 10, "objects": {o: {"box": [0, 0, 0, 1 + i, 1, 1]} for o in ids}}
        for i in range(n_frames)
    ]
    frames[f]["objects"][ids[n]]["box"][k] = bad
    doc = {
        "format": "esec.recording/1",
        "fps": 10,
        "units": "m",
        "up": "-y",
        "objects": [{"id": o} for o in ids],
        "frames": frames,
    }
    text = json.dumps(doc)
    from esec.recording.parse import _loads  # the file reader's parser (NaN literals keep a path)

    with pytest.raises(RecordingError) as err:
        recording_from_json(_loads(text, "r.json"), "r.json")
    assert err.value.path == f"frames[{f}].objects.o{n}.box[{k}]"


def _all_paths(node: Any, prefix: tuple[str | int, ...] = ()) -> list[tuple[str | int, ...]]:
    paths = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            paths += _all_paths(v, (*prefix, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            paths += _all_paths(v, (*prefix, k))
    return paths


BASE_PATHS = _all_paths(BASE)
JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**400), 10**400)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=4), inner),
    max_leaves=8,
)


@settings(max_examples=300, deadline=None)
@given(where=st.sampled_from(BASE_PATHS), value=JSON_VALUES)
def test_any_value_anywhere_is_read_or_refused_cleanly(
    where: tuple[str | int, ...], value: Any
) -> None:
    """Whatever stands in any place, the reader either accepts the document or raises a
    RecordingError; it never fails with another exception."""
    doc = base()
    put(list(where), value)(doc)
    from esec.recording.parse import _loads

    try:
        recording_from_json(_loads(json.dumps(doc), "r.json"), "r.json")
    except RecordingError as err:
        assert err.file == "r.json" and err.message


def test_python_document_with_nan() -> None:
    """A document built in Python (no parser in between) gets the same checks."""
    doc = base()
    doc["frames"][1]["objects"]["c2"]["box"][2] = float("nan")
    with pytest.raises(RecordingError) as err:
        recording_from_json(doc, "api")
    assert err.value.path == "frames[1].objects.c2.box[2]" and "got NaN" in err.value.message


def test_python_api_mistakes_get_messages_in_the_users_terms() -> None:
    import numpy as np

    import esec
    from esec.errors import ParameterError

    boxes = np.zeros((3, 2, 6))
    boxes[..., 3:] = 1.0
    boxes[1, 1, 3] = -0.2
    with pytest.raises(RecordingError) as info:  # plain numbers, no numpy reprs
        esec.recording_from_boxes(["hand", "cup"], boxes)
    assert "xmax -0.2 is below xmin 0.0" in str(info.value)
    assert "np.float64" not in str(info.value)
    with pytest.raises(RecordingError) as info:
        esec.recording_from_boxes(["hand", "cup"], np.abs(boxes), times=[0.0, 0.2, 0.1])
    assert "time 0.1 is not after times[1] = 0.2" in str(info.value)
    # a typo in a role name is named as such, not read as the old {id: role} form
    with pytest.raises(RecordingError, match=r"roles\['hands'\]: unknown role 'hands'"):
        esec.recording_from_boxes(["hand", "cup"], np.abs(boxes), roles={"hands": "hand"})
    # a cloud under a wrong id names that id
    with pytest.raises(RecordingError, match=r"unknown object id 'hnd' \(and no clouds for "
                       r"'hand'\)"):
        esec.recording_from_points(["hand"], {"hnd": [np.zeros((3, 3))]})
    # plain id strings where objects are expected
    with pytest.raises(ParameterError, match=r"objects\[0\]: expected an object with an id.*"
                       r"got str 'hand'"):
        esec.ChainBuilder(["hand", "table"], 30.0, roles={"hand": "hand"})
