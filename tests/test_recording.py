"""Reading, writing and building recordings (format spec ``docs/recording-format.md``)."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.errors import DatasetError, RecordingError
from esec.recording import (
    FORMAT,
    ObjectInfo,
    Recording,
    dataset_paths,
    read_dataset,
    read_recording,
    recording_from_boxes,
    recording_from_json,
    recording_from_points,
    recording_to_json,
    write_recording,
)

FIXTURES = Path(__file__).parent / "fixtures"
SQRT_HALF = math.sqrt(0.5)


def assert_same(a: Recording, b: Recording) -> None:
    """Everything a recording carries (except its source) is equal, bit for bit."""
    assert a.objects == b.objects
    assert (a.fps, a.units, a.up, a.label) == (b.fps, b.units, b.up, b.label)
    np.testing.assert_array_equal(a.times, b.times)
    np.testing.assert_array_equal(a.boxes, b.boxes)  # NaN == NaN here
    np.testing.assert_array_equal(a.visible, b.visible)
    if a.cubes is None:
        assert b.cubes is None
    else:
        assert b.cubes is not None
        np.testing.assert_array_equal(a.cubes, b.cubes)


# --------------------------------------------------------------------------- the fixture


def test_fixture_reads_every_field() -> None:
    rec = read_recording(FIXTURES / "put_on_top.json")
    assert rec.ids == ("hand", "table", "c1", "c2", "c2a")
    assert rec.objects[0] == ObjectInfo("hand", "hand")
    assert rec.objects[3] == ObjectInfo("c2", None, None, "#2a7fff")
    assert rec.objects[4] == ObjectInfo("c2a", None, "c2", None)
    assert (rec.hand_index, rec.ground_index) == (0, 1)
    assert (rec.n_frames, rec.n_objects) == (3, 5)
    assert (rec.fps, rec.units, rec.up, rec.label) == (2.0, "m", "+z", "put_on_top")
    assert rec.source == str(FIXTURES / "put_on_top.json")
    np.testing.assert_array_equal(rec.times, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(rec.boxes[0, 1], [-0.8, -0.6, -0.04, 0.8, 0.6, 0.0])
    # c2 is gone in the last frame, its fragment c2a only appears there.
    np.testing.assert_array_equal(rec.visible[:, 3:], [[True, False], [True, False], [False, True]])
    assert np.all(np.isnan(rec.boxes[2, 3])) and np.all(np.isnan(rec.boxes[0, 4]))
    # The hand's unrotated 8 cm cube at (0.6, 0, 0.3).
    np.testing.assert_allclose(rec.boxes[0, 0], [0.56, -0.04, 0.26, 0.64, 0.04, 0.34])


def test_fixture_cubes_and_boxes() -> None:
    rec = read_recording(FIXTURES / "put_on_top.json")
    assert rec.cubes is not None and rec.cubes.shape == (3, 5, 10)
    np.testing.assert_array_equal(rec.cubes[0, 0], [0.6, 0, 0.3, 0.08, 0.08, 0.08, 1, 0, 0, 0])
    # Frame 1 gave the hand a box: no cube there; other objects never have one.
    assert np.all(np.isnan(rec.cubes[1, 0])) and np.all(np.isnan(rec.cubes[:, 1:]))
    # 45 degrees about z of a 0.1 x 0.2 x 0.3 box: half-widths (0.05 + 0.1) / sqrt(2) in x
    # and y, 0.15 in z (worked by hand: |cos| * 0.05 + |sin| * 0.1).
    h = 0.15 * SQRT_HALF
    np.testing.assert_allclose(
        rec.boxes[2, 0], [0.6 - h, -h, 0.15, 0.6 + h, h, 0.45], rtol=0, atol=1e-12
    )


def test_arrays_are_read_only() -> None:
    rec = read_recording(FIXTURES / "put_on_top.json")
    assert rec.cubes is not None
    for arr in (rec.times, rec.boxes, rec.visible, rec.cubes):
        with pytest.raises(ValueError):
            arr[0] = 0


def test_index_and_unknown_id() -> None:
    rec = read_recording(FIXTURES / "put_on_top.json")
    assert rec.index("c2a") == 4
    with pytest.raises(RecordingError, match="no object with id 'nope'"):
        rec.index("nope")


# --------------------------------------------------------------------------- cubes


def cube_doc(center: list[float], size: list[float], quat: list[float]) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "fps": 10,
        "units": "m",
        "up": "+z",
        "objects": [{"id": "c"}],
        "frames": [
            {"t": 0, "objects": {"c": {"cube": {"center": center, "size": size, "quat": quat}}}}
        ],
    }


def test_unit_cube_rotated_45_about_z() -> None:
    c, s = math.cos(math.pi / 8), math.sin(math.pi / 8)
    rec = recording_from_json(cube_doc([0, 0, 0], [1, 1, 1], [c, 0, 0, s]))
    np.testing.assert_allclose(
        rec.boxes[0, 0], [-SQRT_HALF, -SQRT_HALF, -0.5, SQRT_HALF, SQRT_HALF, 0.5], atol=1e-12
    )


def test_cube_rotated_90_about_x_swaps_y_and_z() -> None:
    rec = recording_from_json(cube_doc([1, 2, 3], [1, 2, 4], [SQRT_HALF, SQRT_HALF, 0, 0]))
    np.testing.assert_allclose(rec.boxes[0, 0], [0.5, 0, 2, 1.5, 4, 4], atol=1e-12)


def test_cube_quaternion_is_normalised() -> None:
    rec = recording_from_json(cube_doc([0, 0, 0], [2, 2, 2], [0, 0, 0, 3]))  # 180 deg about z
    assert rec.cubes is not None
    np.testing.assert_array_equal(rec.cubes[0, 0, 6:], [0, 0, 0, 1])
    np.testing.assert_allclose(rec.boxes[0, 0], [-1, -1, -1, 1, 1, 1], atol=1e-12)


# --------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("name", ["r.json", "r.json.gz"])
def test_round_trip_file(tmp_path: Path, name: str) -> None:
    rec = read_recording(FIXTURES / "put_on_top.json")
    out = tmp_path / name
    write_recording(rec, out)
    back = read_recording(out)
    assert_same(rec, back)
    assert back.source == str(out)
    assert (out.read_bytes()[:2] == b"\x1f\x8b") == name.endswith(".gz")
    assert [p.name for p in tmp_path.iterdir()] == [name]  # no temporary file left


def test_written_file_is_plain_json(tmp_path: Path) -> None:
    rec = read_recording(FIXTURES / "put_on_top.json")
    write_recording(rec, tmp_path / "r.json")
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["format"] == FORMAT and len(doc["frames"]) == 3
    assert doc["objects"][4] == {"id": "c2a", "parent": "c2"}
    assert "c2" not in doc["frames"][2]["objects"]
    assert set(doc["frames"][0]["objects"]["hand"]) == {"cube"}
    assert set(doc["frames"][1]["objects"]["hand"]) == {"box"}


def test_failed_write_keeps_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rec = read_recording(FIXTURES / "put_on_top.json")
    out = tmp_path / "r.json.gz"
    out.write_bytes(b"old")

    def boom(*_: object, **__: object) -> bytes:
        raise OSError("disk full")

    monkeypatch.setattr(gzip, "compress", boom)
    with pytest.raises(OSError):
        write_recording(rec, out)
    assert out.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["r.json.gz"]


@st.composite
def random_recordings(draw: st.DrawFn) -> Recording:
    n_frames = draw(st.integers(1, 6))
    n = draw(st.integers(0, 4))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    lo = rng.normal(size=(n_frames, n, 3))
    boxes = np.concatenate([lo, lo + rng.uniform(0, 1, size=lo.shape)], axis=-1)
    visible = rng.uniform(size=(n_frames, n)) < 0.7
    ids = [f"o{i}" for i in range(n)]
    roles = {"hand": ids[0]} if n and draw(st.booleans()) else None
    label = draw(st.sampled_from([None, "push", "put_on_top"]))
    up = draw(st.sampled_from(["+x", "-x", "+y", "-y", "+z", "-z"]))
    times = np.cumsum(rng.uniform(0.001, 1, size=n_frames)) - 0.5
    return recording_from_boxes(
        ids,
        boxes,
        visible,
        fps=draw(st.sampled_from([15.0, 29.97, 30.0])),
        up=up,
        roles=roles,
        label=label,
        times=times,
    )


@settings(max_examples=60, deadline=None)
@given(rec=random_recordings())
def test_round_trip_json_document(rec: Recording) -> None:
    doc = json.loads(json.dumps(recording_to_json(rec)))
    assert_same(rec, recording_from_json(doc))


@settings(max_examples=40, deadline=None)
@given(rec=random_recordings())
def test_fast_and_careful_paths_agree(rec: Recording) -> None:
    """A document holding numpy scalars takes the careful value-by-value path; it must
    build the same arrays as the bulk path for plain JSON numbers."""
    doc = recording_to_json(rec)
    for frame in doc["frames"]:
        frame["t"] = np.float64(frame["t"])
        for geom in frame["objects"].values():
            geom["box"] = tuple(np.float64(v) for v in geom["box"])
    assert_same(recording_from_json(recording_to_json(rec)), recording_from_json(doc))


# --------------------------------------------------------------------------- Python API


def test_from_boxes_defaults() -> None:
    boxes = np.zeros((3, 2, 6))
    boxes[..., 3:] = 1
    boxes[1, 1] = np.nan
    rec = recording_from_boxes(["a", "b"], boxes, fps=10)
    np.testing.assert_allclose(rec.times, [0, 0.1, 0.2])
    np.testing.assert_array_equal(rec.visible, [[True, True], [True, False], [True, True]])
    assert rec.cubes is None and rec.points is None and rec.label is None
    assert rec.hand_index is None and rec.ground_index is None
    boxes[0, 0, 0] = -5  # the recording holds its own copy
    assert rec.boxes[0, 0, 0] == 0


def test_from_boxes_explicit_visibility_blanks_hidden_boxes() -> None:
    boxes = np.tile([0.0, 0, 0, 1, 1, 1], (2, 2, 1))
    rec = recording_from_boxes(
        ["h", "g"],
        boxes,
        np.array([[True, False], [True, True]]),
        roles={"hand": "h", "ground": "g"},
        colors={"h": "#ff0000"},
    )
    assert np.all(np.isnan(rec.boxes[0, 1])) and not np.any(np.isnan(rec.boxes[1]))
    assert (rec.hand_index, rec.ground_index) == (0, 1)
    assert rec.objects[0].color == "#ff0000"


@pytest.mark.parametrize(
    ("kwargs", "path"),
    [
        ({"boxes": np.zeros((2, 3, 6))}, "boxes"),
        ({"visible": np.ones((2, 2))}, "visible"),
        ({"visible": np.ones((2, 3), dtype=bool)}, "visible"),
        ({"roles": {"hand": "zz"}}, "roles['hand']"),
        ({"roles": {"Hand": "a"}}, "roles['Hand']"),
        ({"roles": {"hand": "a", "ground": "a"}}, "roles"),
        ({"parents": {"a": "a"}}, "objects[0].parent"),
        ({"fps": 0.0}, "fps"),
        ({"up": "z"}, "up"),
        ({"label": "Push"}, "label"),
        ({"times": [0.0, 0.0]}, "times[1]"),
        ({"boxes": np.array([[[0, 0, 0, 1, 1, 1], [0, 0, 2, 1, 1, 1]]] * 2)}, "boxes[0, 1, 5]"),
        (
            {"boxes": np.array([[[0, 0, 0, 1, 1, np.inf], [0, 0, 0, 1, 1, 1]]] * 2)},
            "boxes[0, 0, 5]",
        ),
    ],
)
def test_from_boxes_bad_input(kwargs: dict[str, Any], path: str) -> None:
    args: dict[str, Any] = {"boxes": np.tile([0.0, 0, 0, 1, 1, 1], (2, 2, 1))}
    args.update(kwargs)
    with pytest.raises(RecordingError) as err:
        recording_from_boxes(["a", "b"], **args)
    assert err.value.path == path
    assert str(err.value).startswith("<python>: ")


def test_from_points_boxes_and_clouds() -> None:
    rng = np.random.default_rng(7)
    a0 = rng.uniform(0, 1, size=(50, 3))
    b1 = rng.uniform(2, 3, size=(20, 3))
    rec = recording_from_points(["a", "b"], [[a0, a0 + 1], [None, b1]], fps=5)
    np.testing.assert_array_equal(rec.boxes[0, 0], [*a0.min(axis=0), *a0.max(axis=0)])
    np.testing.assert_array_equal(rec.boxes[1, 1], [*b1.min(axis=0), *b1.max(axis=0)])
    np.testing.assert_array_equal(rec.visible, [[True, False], [True, True]])
    assert rec.points is not None and rec.points[1][0] is None
    cloud = rec.points[0][1]
    assert cloud is not None
    np.testing.assert_array_equal(cloud, a0 + 1)
    with pytest.raises(ValueError):
        cloud[0, 0] = 9.0
    by_id = recording_from_points(["a", "b"], {"b": [None, b1], "a": [a0, a0 + 1]}, fps=5)
    np.testing.assert_array_equal(by_id.boxes, rec.boxes)


@pytest.mark.parametrize(
    ("points", "path"),
    [
        ([[np.zeros((0, 3))], [None]], "points[0][0]"),
        ([[np.zeros((4, 2))], [None]], "points[0][0]"),
        ([[None], [np.array([[0, 0, np.nan]])]], "points[1][0]"),
        ([[None], [None, None]], "points[1]"),
        ([[None]], "points"),
        ({"a": [None]}, "points"),
    ],
)
def test_from_points_bad_input(points: Any, path: str) -> None:
    with pytest.raises(RecordingError) as err:
        recording_from_points(["a", "b"], points)
    assert err.value.path == path


def test_recording_direct_construction_checks_objects() -> None:
    with pytest.raises(RecordingError) as err:
        Recording(
            objects=(ObjectInfo("a", "hand"), ObjectInfo("b", "hand")),
            times=np.zeros(1),
            boxes=np.zeros((1, 2, 6)),
            visible=np.ones((1, 2), bool),
        )
    assert err.value.path == "objects[1].role"


# --------------------------------------------------------------------------- data sets


def _write(path: Path, label: str | None, n_frames: int = 2) -> None:
    boxes = np.tile([0.0, 0, 0, 1, 1, 1], (n_frames, 1, 1))
    write_recording(recording_from_boxes(["a"], boxes, label=label), path)


def test_read_dataset_labels(tmp_path: Path) -> None:
    _write(tmp_path / "push" / "p1.json", None)
    _write(tmp_path / "push" / "p2.json.gz", None, n_frames=3)
    _write(tmp_path / "push" / "odd.json", "pull")  # the label field wins
    _write(tmp_path / "loose.json", "put_on_top")
    (tmp_path / "push" / "notes.txt").write_text("not a recording")
    (tmp_path / "push" / ".hidden.json").write_text("{}")
    paths = dataset_paths(tmp_path)
    assert [p.relative_to(tmp_path).as_posix() for p in paths] == [
        "loose.json",
        "push/odd.json",
        "push/p1.json",
        "push/p2.json.gz",
    ]
    recs = read_dataset(tmp_path)
    assert [r.label for r in recs] == ["put_on_top", "pull", "push", "push"]
    assert [r.n_frames for r in recs] == [2, 2, 2, 3]
    assert recs[3].source == str(tmp_path / "push" / "p2.json.gz")


def test_read_dataset_unlabelled_top_level_file(tmp_path: Path) -> None:
    _write(tmp_path / "loose.json", None)
    with pytest.raises(DatasetError, match=r"loose\.json: no label"):
        read_dataset(tmp_path)


def test_read_dataset_folder_name_not_a_label(tmp_path: Path) -> None:
    _write(tmp_path / "Push It" / "a.json", None)
    with pytest.raises(DatasetError, match="'Push It' is not a lower-case identifier"):
        read_dataset(tmp_path)


def test_read_dataset_bad_folders(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="no recordings"):
        dataset_paths(tmp_path)
    with pytest.raises(DatasetError, match="no such folder"):
        dataset_paths(tmp_path / "missing")
    (tmp_path / "f.json").write_text("{}")
    with pytest.raises(DatasetError, match="not a folder"):
        dataset_paths(tmp_path / "f.json")


def test_read_dataset_reports_bad_recording(tmp_path: Path) -> None:
    _write(tmp_path / "push" / "a.json", None)
    (tmp_path / "push" / "b.json").write_text('{"format": "esec.recording/2"}')
    with pytest.raises(RecordingError) as err:
        read_dataset(tmp_path)
    assert err.value.file == str(tmp_path / "push" / "b.json") and err.value.path == "format"


# --------------------------------------------------------------------------- speed


@pytest.mark.slow
def test_10000_frames_of_20_objects_read_back_exactly(tmp_path: Path) -> None:
    # The bulk path of the reader on a large file (its speed is a benchmark's business).
    rng = np.random.default_rng(3)
    lo = rng.uniform(-1, 1, size=(10_000, 20, 3))
    boxes = np.concatenate([lo, lo + 0.05], axis=-1)
    ids = [f"o{i}" for i in range(20)]
    write_recording(recording_from_boxes(ids, boxes), tmp_path / "big.json")
    rec = read_recording(tmp_path / "big.json")
    np.testing.assert_array_equal(rec.boxes, boxes)
    assert rec.visible.all() and rec.n_frames == 10_000


def test_roles_map_a_role_to_an_object_id_and_the_old_form_warns() -> None:
    boxes = np.tile([0.0, 0, 0, 1, 1, 1], (2, 2, 1))
    new = recording_from_boxes(["h", "g"], boxes, roles={"hand": "h", "ground": "g"})
    with pytest.warns(DeprecationWarning, match="role to an object id"):
        old = recording_from_boxes(["h", "g"], boxes, roles={"h": "hand", "g": "ground"})
    assert new.objects == old.objects and (new.hand_index, new.ground_index) == (0, 1)


def test_a_recording_with_point_clouds_is_not_written_without_them_unasked(
        tmp_path: Path) -> None:
    from esec.errors import ParameterError
    from esec.sim import simulate_action

    rec = simulate_action("push", seed=1, points=True)
    assert rec.points is not None
    with pytest.raises(ParameterError, match=r"p\.json: the recording has point clouds.*"
                       r"drop_points=True"):
        write_recording(rec, tmp_path / "p.json")
    assert not (tmp_path / "p.json").exists()
    write_recording(rec, tmp_path / "p.json", drop_points=True)
    back = read_recording(tmp_path / "p.json")
    assert back.points is None and np.allclose(back.boxes, rec.boxes, equal_nan=True)


def test_recordings_and_chains_pickle_for_worker_processes() -> None:
    # They cross process boundaries (worker pools, a saved model): read-only, yet picklable.
    import pickle

    from esec.chain import chain_from_recording
    from esec.sim import simulate_action

    rec = simulate_action("put_on_top", seed=3, points=True)
    back = pickle.loads(pickle.dumps(rec))
    assert back.ids == rec.ids and back.index("cube01") == rec.index("cube01")
    assert np.array_equal(back.boxes, rec.boxes, equal_nan=True)
    assert back.points is not None and rec.points is not None
    cloud = rec.points[2][0]
    assert cloud is not None and cloud.shape[0] > 0
    assert np.array_equal(back.points[2][0], cloud)
    with pytest.raises(TypeError):
        back.points[0] = ()
    assert chain_from_recording(back).equals(chain_from_recording(rec))
