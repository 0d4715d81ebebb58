"""The KIT reader on hostile and odd takes: every case reads correctly or ends in one
clear error naming the frame file and the place, within bounded time and memory."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from esec.cli import main
from esec.errors import LimitError, ParameterError, RecordingError
from esec.limits import using_limits
from esec.readers.kit import read_kit_take


def _obj(name: str, x: float, cls: str = "cup") -> dict[str, Any]:
    return {"bounding_box": {"x0": x, "x1": x + 0.1, "y0": 0.4, "y1": 0.5, "z0": 1.0,
                             "z1": 1.1},
            "certainty": 1, "class_index": 7, "class_name": cls, "instance_name": name}


def _frame(n: int) -> list[dict[str, Any]]:
    return [_obj("right hand_1", 0.3 - 0.01 * (n % 7), "right hand"), _obj("cup_1", 0.0),
            _obj("bowl_1", -0.4, "bowl")]


def _take(folder: Path, numbers: range | list[int] = range(5),
          texts: dict[int, str] | None = None) -> Path:
    sub = folder / "3d_objects"
    sub.mkdir(parents=True)
    for n in numbers:
        (sub / f"frame_{n}.json").write_text(json.dumps(_frame(n)))
    for n, text in (texts or {}).items():
        (sub / f"frame_{n}.json").write_text(text)
    return folder


def _frame_text(n: int = 2, **box: str) -> str:
    """Frame n as text with some bounding_box values replaced by raw literals."""
    text = json.dumps(_frame(n))
    for key, literal in box.items():
        text = text.replace(f'"{key}": ', f'"{key}": {literal}, "old_{key}": ', 1)
    return text


def test_a_400_digit_box_value_is_a_clean_error_at_its_place(tmp_path: Path) -> None:
    take = _take(tmp_path / "t", texts={2: _frame_text(x1="9" * 400)})
    bad = take / "3d_objects" / "frame_2.json"
    with pytest.raises(LimitError) as info:
        read_kit_take(take)
    assert str(info.value).startswith(f"{bad}: [0].bounding_box.x1: a number literal of 400")
    # with the digit limit raised it is the magnitude that refuses it, at the same place
    with using_limits(max_number_chars=500), pytest.raises(LimitError) as info:
        read_kit_take(take)
    assert f"{bad}: [0].bounding_box.x1: coordinate 1e+400" not in str(info.value)
    assert "[0].bounding_box.x1: coordinate an integer of more than 300 digits is beyond the " \
           "limit max_coordinate" in str(info.value)


def test_a_5000_digit_integer_in_an_ignored_field(tmp_path: Path) -> None:
    text = json.dumps(_frame(1)).replace('"certainty": 1', '"certainty": ' + "7" * 5000, 1)
    take = _take(tmp_path / "t", texts={1: text})
    with pytest.raises(LimitError, match=r"frame_1\.json: \[0\]\.certainty: a number literal"):
        read_kit_take(take)
    # raised past Python's own 4300-digit int limit: still no ValueError traceback
    with using_limits(max_number_chars=6000), pytest.raises(LimitError, match="certainty"):
        read_kit_take(take)


@pytest.mark.parametrize("literal", ["1.7e308", "-1e300", "2e6", "10000000000000000000000"])
def test_huge_finite_coordinates_are_refused_where_they_stand(tmp_path: Path,
                                                               literal: str) -> None:
    take = _take(tmp_path / "t", texts={3: _frame_text(3, z0="-5", z1=literal)})
    with pytest.raises(LimitError, match=r"frame_3\.json: \[0\]\.bounding_box\.z1: "
                                         r"coordinate .* max_coordinate"):
        read_kit_take(take)


def test_a_far_frame_number_is_one_gap_not_a_billion(tmp_path: Path) -> None:
    take = _take(tmp_path / "t", [0, 1, 2, 3, 4, 1_000_000_000])
    tracemalloc.start()
    try:
        result = read_kit_take(take, infer_ground=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20 * 2**20  # listing every missing number took 2.8 GB
    assert result.frame_numbers.tolist() == [0, 1, 2, 3, 4, 1_000_000_000]
    assert "frames missing from the folder: 5-999999999 (gaps in time)" in result.notes


def test_many_gaps_are_listed_up_to_a_limit(tmp_path: Path) -> None:
    take = _take(tmp_path / "t", list(range(0, 60, 2)))
    notes = read_kit_take(take, infer_ground=False).notes
    assert "frames missing from the folder: 1, 3, 5, 7, 9, 11, 13, 15, 17, 19, and 19 more " \
           "(gaps in time)" in notes


def test_frame_numbers_beyond_int64_or_time_are_refused(tmp_path: Path) -> None:
    take = _take(tmp_path / "t", [0, 1, 10**19])
    with pytest.raises(RecordingError, match=r"frame number of 20 digits"):
        read_kit_take(take)
    take = _take(tmp_path / "u", [0, 1, 10**15])
    with pytest.raises(LimitError, match=r"max_time"):
        read_kit_take(take)


def test_fullwidth_digits_are_not_frame_numbers(tmp_path: Path) -> None:
    take = _take(tmp_path / "t", [0, 1, 2])
    (take / "3d_objects" / "frame_\uff15.json").write_text(json.dumps(_frame(5)))
    result = read_kit_take(take, infer_ground=False)
    assert result.frame_numbers.tolist() == [0, 1, 2]


@pytest.mark.parametrize("depth", [150, 5000])
def test_deep_nesting_is_a_clean_error_with_its_line(tmp_path: Path, depth: int) -> None:
    deep = "[" * depth + "]" * depth
    text = json.dumps(_frame(0)).replace('"certainty": 1', f'"certainty": {deep}', 1)
    take = _take(tmp_path / "t", [1, 2], {0: text})
    with pytest.raises(LimitError) as info:
        read_kit_take(take)
    # the list and the object are levels 1 and 2: the 99th bracket opens level 101
    column = text.index("[" * 99) + 98 + 1
    assert f"frame_0.json: line 1, column {column}: nested deeper than the limit " \
           "max_depth = 100" in str(info.value)


def test_duplicate_keys_are_reported_not_silently_last(tmp_path: Path) -> None:
    text = json.dumps(_frame(0)).replace('"x0": 0.0,', '"x0": 0.0, "x0": 0.7,', 1)
    take = _take(tmp_path / "t", [1, 2], {0: text})
    with pytest.raises(RecordingError, match=r'frame_0\.json: \[1\]\.bounding_box: '
                                             r'duplicate key "x0"'):
        read_kit_take(take)


def test_a_utf8_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    take = _take(tmp_path / "t", [1, 2])
    (take / "3d_objects" / "frame_0.json").write_bytes(
        b"\xef\xbb\xbf" + json.dumps(_frame(0)).encode())
    result = read_kit_take(take, infer_ground=False)
    assert result.recording.n_frames == 3
    np.testing.assert_allclose(result.recording.boxes[0, result.recording.index("cup_1"), 0], 0)


def test_a_lone_surrogate_in_a_name_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                               ) -> None:
    text = json.dumps(_frame(0)).replace('"cup_1"', '"cup\\ud800"')
    take = _take(tmp_path / "t", [1, 2], {0: text})
    with pytest.raises(RecordingError, match=r"\[1\]\.instance_name: a lone surrogate \\ud800"):
        read_kit_take(take)
    assert main(["extract", str(take), "--from", "kit-bimanual"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "lone surrogate" in err


def test_fps_beyond_the_limit_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"fps: 2e\+19 is beyond the limit max_fps"):
        read_kit_take("/nonexistent", fps=2e19)


def test_error_lines_are_cut_with_an_ellipsis(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    key = "k" * 1_000_000
    text = json.dumps(_frame(0)).replace('"certainty": 1', f'"{key}": NaN', 1)
    take = _take(tmp_path / "t", [1, 2], {0: text})
    assert main(["extract", str(take), "--from", "kit-bimanual"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and len(err) < 600
    assert "kkk...kkk" in err and "expected a finite number, got NaN" in err
