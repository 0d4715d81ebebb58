"""The MANIAC reader on odd clouds, through the command line: a VIEWPOINT that is not a
number, a huge but finite point, unknown header keys, fullwidth frame numbers."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from esec.cli import main
from esec.readers.maniac import read_maniac_take
from test_maniac import FPS, N_FRAMES, W, write_take


def _edit(path: Path, old: bytes, new: bytes) -> None:
    raw = path.read_bytes()
    assert old in raw
    path.write_bytes(raw.replace(old, new, 1))


def _one_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


def test_a_viewpoint_that_is_no_number_through_from_maniac(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = write_take(tmp_path / "t")
    bad = folder / "00003_pc.pcd"
    _edit(bad, b"VIEWPOINT 0 0 0 1 0 0 0", b"VIEWPOINT 0 0 zero 1 0 0 0")
    err = _one_line(capsys, ["extract", str(folder), "--from", "maniac"])
    assert f"{bad}: VIEWPOINT[2]: expected a finite number, got 'zero'" in err


def test_a_huge_finite_point_is_refused_at_its_pixel(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = write_take(tmp_path / "t")
    bad = folder / "00005_pc.pcd"
    head, sep, body = bad.read_bytes().partition(b"DATA binary\n")
    # point 2 * W + 1 is a labelled hand point (row 2, column 1); set its z to 3e38
    k = 2 * W + 1
    body = body[: k * 12 + 8] + struct.pack("<f", 3e38) + body[k * 12 + 12 :]
    bad.write_bytes(head + sep + body)
    err = _one_line(capsys, ["extract", str(folder), "--from", "maniac"])
    assert f"{bad}: point {k} (row 2, column 1) z: coordinate" in err
    assert "max_coordinate = 1e+06" in err


def test_unknown_header_keys_become_notes_of_the_take(tmp_path: Path) -> None:
    folder = write_take(tmp_path / "t")
    _edit(folder / "00001_pc.pcd", b"POINTS", b"SENSOR kinect v1\nPOINTS")
    take = read_maniac_take(folder, fps=FPS)
    assert take.recording.n_frames == N_FRAMES
    assert "00001_pc.pcd: unknown header field 'SENSOR' on line 10 ignored" in take.notes


def test_fullwidth_frame_numbers_are_not_frames(tmp_path: Path) -> None:
    folder = write_take(tmp_path / "t")
    (folder / "00001_pc.pcd").rename(folder / "0000\uff11_pc.pcd")
    take = read_maniac_take(folder, fps=FPS)
    assert 1 not in take.frame_numbers.tolist()
    assert take.recording.n_frames == N_FRAMES - 1
