"""Recordings that are hostile or merely odd: huge literals, deep nesting, gzip bombs,
huge but finite numbers, extreme but valid quaternions, lone surrogates, giant keys, long
parent chains. Each is read correctly or refused with one line naming file and place."""

from __future__ import annotations

import gzip
import json
import tracemalloc
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from esec.chain import ChainBuilder
from esec.cli import main
from esec.errors import LimitError, ParameterError, RecordingError
from esec.limits import Limits, limits_from_text, using_limits
from esec.recording import Frame, ObjectInfo, Recording, read_recording, recording_from_boxes
from esec.recording.validate import _check_objects

BOX = [0.0, 0.0, 0.0, 0.1, 0.1, 0.1]


def _doc(**extra: Any) -> dict[str, Any]:
    doc = {"format": "esec.recording/1", "fps": 30.0, "units": "m", "up": "+z",
           "objects": [{"id": "hand", "role": "hand"}, {"id": "c1"}],
           "frames": [{"t": 0.0, "objects": {"hand": {"box": BOX}, "c1": {"box": BOX}}},
                      {"t": 0.1, "objects": {"c1": {"box": BOX}}}], **extra}
    copy: dict[str, Any] = json.loads(json.dumps(doc))  # no list shared between frames
    return copy


def _write(tmp_path: Path, text: str, name: str = "r.json") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _one_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


def test_a_5000_digit_integer_in_an_ignored_field(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    text = json.dumps(_doc(meta={"serial": 1})).replace('"serial": 1', '"serial": ' + "8" * 5000)
    path = _write(tmp_path, text)
    err = _one_line(capsys, ["validate", str(path)])
    assert f"{path}: meta.serial: a number literal of 5000 characters" in err
    assert "max_number_chars" in err
    # raising the digit limit past Python's own: still a clean error, never a ValueError
    with using_limits(max_number_chars=10_000), pytest.raises(LimitError, match=r"meta\.serial"):
        read_recording(path)


def test_a_400_digit_box_value(tmp_path: Path) -> None:
    text = json.dumps(_doc()).replace("0.1, 0.1, 0.1]", "0.1, 0.1, " + "9" * 400 + "]", 1)
    path = _write(tmp_path, text)
    with pytest.raises(LimitError, match=r"frames\[0\]\.objects\.hand\.box\[5\]: a number"):
        read_recording(path)


def test_fps_of_2e19_is_refused_at_validate(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, json.dumps(_doc(fps=2e19)))
    err = _one_line(capsys, ["validate", str(path)])
    assert f"{path}: fps: 2e+19 is beyond the limit max_fps = 2000" in err
    with pytest.raises(LimitError, match="fps"):
        recording_from_boxes(["a"], np.zeros((2, 1, 6)), fps=2e19)
    with using_limits(max_fps=1e20):
        assert read_recording(path).fps == 2e19


@pytest.mark.parametrize("depth", [101, 995, 5000])
def test_deep_nesting_in_an_ignored_field_names_its_place(tmp_path: Path, depth: int) -> None:
    text = json.dumps(_doc(meta="DEEP")).replace('"DEEP"', "[" * depth + "]" * depth)
    path = _write(tmp_path, text)
    column = text.index("[" * depth) + 100  # the document is level 1: bracket 100 is 101
    with pytest.raises(LimitError) as info:
        read_recording(path)
    assert str(info.value).startswith(f"{path}: line 1, column {column}: nested deeper than")
    with using_limits(max_depth=200):
        if depth < 200:
            assert read_recording(path).n_frames == 2


def test_brackets_inside_strings_do_not_count_as_nesting(tmp_path: Path) -> None:
    tricky = '\\"' + "[" * 300 + '\\\\'
    path = _write(tmp_path, json.dumps(_doc(meta=tricky)).replace("\\\\\\\\", "\\\\"))
    assert read_recording(path).n_frames == 2


@pytest.mark.parametrize(("place", "value"), [
    (("frames", 1, "objects", "c1", "box", 4), 1.7976931348623157e308),
    (("frames", 0, "objects", "hand", "box", 0), -1e300),
    (("frames", 1, "objects", "c1", "box", 3), 2e6),
])
def test_huge_finite_coordinates_are_refused_where_they_stand(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], place: tuple[Any, ...], value: float
) -> None:
    doc = _doc()
    node: Any = doc
    for key in place[:-1]:
        node = node[key]
    node[place[-1]] = value
    if place[-1] < 3:
        node[place[-1] + 3] = max(value, node[place[-1] + 3])
    path = _write(tmp_path, json.dumps(doc))
    where = f"frames[{place[1]}].objects.{place[3]}.box[{place[5]}]"
    for cmd in ("validate", "extract"):
        err = _one_line(capsys, [cmd, str(path)])
        assert f"{path}: {where}: coordinate" in err and "max_coordinate = 1e+06" in err


def test_huge_cube_values_and_times_are_refused(tmp_path: Path) -> None:
    cube = {"center": [1e307, 0, 0], "size": [1, 1, 1], "quat": [1, 0, 0, 0]}
    doc = _doc()
    doc["frames"][0]["objects"]["hand"] = {"cube": cube}
    with pytest.raises(LimitError, match=r"frames\[0\]\.objects\.hand\.cube\.center\[0\]"):
        read_recording(_write(tmp_path, json.dumps(doc)))
    doc = _doc()
    doc["frames"][1]["t"] = 1.7e308
    with pytest.raises(LimitError, match=r"frames\[1\]\.t: time 1\.7e\+308 s is beyond"):
        read_recording(_write(tmp_path, json.dumps(doc)))
    with pytest.raises(LimitError, match=r"boxes\[1, 0, 2\]: coordinate -30000000 m"):
        recording_from_boxes(["a"], np.array([[BOX], [[0, 0, -3e7, 1, 1, 1]]]))
    with pytest.raises(LimitError, match=r"times\[1\]"):
        recording_from_boxes(["a"], np.array([[BOX], [BOX]]), times=[0.0, 1e300])


@pytest.mark.parametrize("quat", [[1e200, 0, 0, 0], [1e-170, 0, 0, 0], [0, 0, -5e-324, 0],
                                  [1e308, 1e308, 0, 0]])
def test_extreme_but_valid_quaternions_are_rotations(tmp_path: Path, quat: list[float]) -> None:
    doc = _doc()
    doc["frames"][0]["objects"]["hand"] = {
        "cube": {"center": [0.5, 0.0, 0.2], "size": [0.2, 0.1, 0.4], "quat": quat}}
    rec = read_recording(_write(tmp_path, json.dumps(doc)))
    q = rec.cubes[0, 0, 6:]
    assert np.isclose(np.linalg.norm(q), 1.0)
    expected = np.array(quat) / np.max(np.abs(quat))
    np.testing.assert_allclose(q, expected / np.linalg.norm(expected))
    if np.count_nonzero(quat) == 1 and quat[0]:  # the identity: the AABB is the cube itself
        np.testing.assert_allclose(rec.boxes[0, 0], [0.4, -0.05, 0.0, 0.6, 0.05, 0.4])


def test_a_lone_surrogate_id_is_refused(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    text = json.dumps(_doc()).replace('"c1"', '"c\\ud800"')
    path = _write(tmp_path, text)
    for cmd in ("validate", "extract"):
        err = _one_line(capsys, [cmd, str(path)])
        assert f"{path}: objects[1].id: a lone surrogate \\ud800" in err
    with pytest.raises(RecordingError, match=r"objects\[0\]\.id: a lone surrogate"):
        recording_from_boxes(["x\udfff"], np.zeros((1, 1, 6)))
    pair = json.dumps(_doc()).replace('"c1"', '"c\\ud83d\\ude00"')  # a valid pair: fine
    assert read_recording(_write(tmp_path, pair, "ok.json")).ids == ("hand", "c\U0001f600")


def test_error_lines_are_cut_with_an_ellipsis(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    doc = _doc()
    doc["frames"][0]["objects"]["k" * 1_000_000 + "\nline two"] = {"box": BOX}
    path = _write(tmp_path, json.dumps(doc))
    err = _one_line(capsys, ["validate", str(path)])
    assert len(err) < 1100 and "kkk...kkk" in err and "unknown object id" in err
    with using_limits(max_message_chars=40):
        with pytest.raises(RecordingError) as info:
            read_recording(path)
        assert len(str(info.value)) <= 8 * 40


def _bomb(path: Path, gib: float = 1.0) -> Path:
    """A gzip file of about 1 MB that decompresses to ``gib`` GiB of spaces: 16 members of
    64 MiB each (members may be concatenated; a reader must read them all)."""
    member = zlib.compressobj(9, zlib.DEFLATED, 31)
    block = member.compress(b" " * (64 << 20)) + member.flush()
    path.write_bytes(block * int(16 * gib))
    return path


def test_a_gzip_bomb_stops_at_the_size_limit_in_bounded_memory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    path = _bomb(tmp_path / "bomb.json.gz")
    assert path.stat().st_size < 2**20
    small = Limits(max_bytes=8 << 20)
    tracemalloc.start()
    try:
        with pytest.raises(LimitError) as info:
            read_recording(path, limits=small)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert f"{path}: decompresses to more than the limit max_bytes = 8388608" in str(info.value)
    assert peak < 24 << 20  # the 8 MiB limit plus one 1 MiB piece, never the whole GiB
    monkeypatch.setenv("ESEC_LIMITS", "max_bytes=8e6")
    err = _one_line(capsys, ["validate", str(path)])
    assert "max_bytes = 8000000 (raise it with ESEC_LIMITS=max_bytes=N)" in err


def test_gzip_members_and_padding_are_read_whole(tmp_path: Path) -> None:
    text = json.dumps(_doc()).encode()
    path = tmp_path / "two.json.gz"
    path.write_bytes(gzip.compress(text[:50]) + gzip.compress(text[50:]) + b"\0" * 16)
    assert read_recording(path).n_frames == 2
    path.write_bytes(gzip.compress(text) + b"junk")
    with pytest.raises(RecordingError, match="not a valid gzip file"):
        read_recording(path)
    big = tmp_path / "big.json"
    big.write_text(json.dumps(_doc()))
    with pytest.raises(LimitError, match=r"big\.json: larger than the limit max_bytes = 100"):
        read_recording(big, limits=Limits(max_bytes=100))


def test_a_2000_deep_parent_chain_is_checked_in_one_pass() -> None:
    n = 2000
    objects = [ObjectInfo(f"o{i}", parent=f"o{i + 1}" if i + 1 < n else None) for i in range(n)]
    calls = 0
    real_get = dict.get

    class Counting(dict[str, str]):
        def get(self, key: Any, default: Any = None) -> Any:
            nonlocal calls
            calls += 1
            return real_get(self, key, default)

    from esec.recording import validate

    parent_of = Counting({o.id: o.parent for o in objects if o.parent is not None})
    first = {o.id: i for i, o in enumerate(objects)}
    validate._check_parent_cycles(objects, parent_of, first, "chain.json")
    assert calls <= 2 * n  # each object followed once (the cubic check made ~n**2 steps)
    _check_objects(objects, "chain.json")  # and the whole check accepts the chain
    ring = [*objects[:-1], ObjectInfo(f"o{n - 1}", parent="o1500")]
    with pytest.raises(RecordingError) as info:
        _check_objects(ring, "ring.json")
    assert str(info.value).startswith("ring.json: objects[1500].parent: parent cycle o1500 -> ")
    assert str(info.value).endswith("o1999 -> o1500")


def test_a_cycle_is_reported_at_its_first_object_even_behind_a_tail() -> None:
    objs = [ObjectInfo("t", parent="x"), ObjectInfo("a", parent="b"), ObjectInfo("b", parent="a"),
            ObjectInfo("x", parent="y"), ObjectInfo("y", parent="x")]
    with pytest.raises(RecordingError, match=r"objects\[1\]\.parent: parent cycle a -> b -> a"):
        _check_objects(objs, "f")


def test_limits_from_text_and_bad_values() -> None:
    lim = limits_from_text("max_bytes=2e9, max_coordinate=1e7")
    assert lim.max_bytes == 2_000_000_000 and lim.max_coordinate == 1e7
    for bad in ("max_bites=3", "max_depth=x", "max_depth=1.5", "max_depth=-1"):
        with pytest.raises(ParameterError, match=r"limit|ESEC_LIMITS"):
            limits_from_text(bad)


def test_a_bad_environment_limit_is_one_error_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, json.dumps(_doc()))
    monkeypatch.setenv("ESEC_LIMITS", "max_depth=deep")
    err = _one_line(capsys, ["validate", str(path)])
    assert "ESEC_LIMITS: max_depth: expected a number, got 'deep'" in err


def test_recording_built_in_python_with_1e200_quaternion() -> None:
    cubes = np.full((1, 1, 10), np.nan)
    cubes[0, 0] = [0, 0, 0, 1, 1, 1, 1e200, 0, 0, 0]
    with pytest.raises(RecordingError, match="unit quaternion"):
        Recording(objects=(ObjectInfo("a"),), times=np.zeros(1), boxes=np.zeros((1, 1, 6)),
                  visible=np.ones((1, 1), bool), cubes=cubes)


def test_a_window_longer_than_the_recording_costs_no_more_and_changes_nothing() -> None:
    # At an absurd frame rate the 0.5 s windows are far longer than the recording: the
    # batch path clips them at its length, with the results of the unclipped loops.
    from esec.evidence import _extremes, _ranges, dwell

    rng = np.random.default_rng(3)
    cen = rng.normal(size=(12, 3, 3))
    cen[4:6, 1] = np.nan
    starts = np.zeros((12, 3), dtype=np.intp)
    starts[6:, 1] = 6
    frames = np.arange(12)[:, None]
    out, want = np.zeros((12, 3)), {}
    for lag in range(1, 41):  # the plain loop, lag by lag
        ref = np.maximum(np.maximum(frames - lag, 0), starts)
        np.fmax(out, np.linalg.norm(cen - cen[ref, np.arange(3)[None, :]], axis=-1), out=out)
        want[lag] = np.where(np.isnan(cen[..., 0]), np.nan, out)
    got = _ranges(cen, starts, [3, 12, 40])
    for lag, g in zip([3, 12, 40], got, strict=True):
        np.testing.assert_array_equal(g, want[lag])
    seen = rng.normal(size=(12, 4))
    for a, b in zip(_extremes(seen, 40, 12), _extremes(seen, 12, 12), strict=True):
        np.testing.assert_array_equal(a, b)
    codes = rng.integers(0, 2, size=(12, 5)).astype(np.int16)
    np.testing.assert_array_equal(dwell(codes, 40), dwell(codes, 13))


def test_a_stream_beyond_max_fps_is_refused_before_it_allocates() -> None:
    from esec import ChainBuilder

    objects = [ObjectInfo("hand", "hand"), ObjectInfo("table", "ground")]
    with pytest.raises(ParameterError, match=r"fps: 1e\+06 is beyond the limit max_fps"):
        ChainBuilder(objects, 1e6)
    with using_limits(max_fps=1e4):
        ChainBuilder(objects, 5000.0)  # raised by the user: accepted


def test_an_engines_float32_unit_quaternion_is_accepted_live_and_in_python() -> None:
    # Unity's quaternions are float32: about 2e-7 off unit length (newuser8). The file
    # reader normalises them; Recording and the stream must take them too, and a quaternion
    # that is no rotation is still refused, saying what to do.
    q = np.array([0.7071068, 0.0, 0.7071068, 0.0], dtype=np.float32).astype(np.float64)
    assert abs(np.linalg.norm(q) - 1.0) > 1e-9
    boxes = np.array([[[-1.0, -1.0, -0.1, 1.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.1, 0.1, 0.1]]])
    cube = np.concatenate([[0.05, 0.05, 0.05], [0.1, 0.1, 0.1], q])
    cubes = np.full((1, 2, 10), np.nan)
    cubes[0, 1] = cube
    objs = (ObjectInfo("table"), ObjectInfo("hand"))
    Recording(objects=objs, times=np.zeros(1), boxes=boxes, visible=np.ones((1, 2), bool),
              cubes=cubes)
    builder = ChainBuilder(objs, 30.0, roles={"hand": "hand", "ground": "table"})
    builder.push(Frame(0.0, boxes[0], np.ones(2, bool), cubes[0]))
    cubes[0, 1, 6:] = [1.0, 0.0, 0.0, 0.01]  # norm 1.00005
    with pytest.raises(RecordingError, match=r"got norm 1\.00005.*: normalise it") as err:
        ChainBuilder(objs, 30.0, roles={"hand": "hand", "ground": "table"}).push(
            Frame(0.0, boxes[0], np.ones(2, bool), cubes[0]))
    assert err.value.path == "frame 0: cubes[1]" and "object 'hand'" in str(err.value)
