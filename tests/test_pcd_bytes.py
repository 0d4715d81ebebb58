"""PCD files written byte by byte in the test (header text, ``struct.pack`` payload, a
hand-made LZF stream), not by esec's writer: the reader must follow the format, not just
agree with itself (PCD v0.7; LZF as liblzf writes it)."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from esec.errors import RecordingError
from esec.readers.pcd import read_pcd

POINTS = [(0.5, -1.25, 2.0, 7), (1.0, 0.0, -3.5, 255), (float("nan"), 4.0, 8.0, 0)]


def header(data: str, width: int = 3, height: int = 1) -> bytes:
    return (
        "# .PCD v0.7 - Point Cloud Data file format\n"
        "VERSION 0.7\n"
        "FIELDS x y z label\n"
        "SIZE 4 4 8 2\n"          # x, y float32, z float64, label uint16: mixed sizes
        "TYPE F F F U\n"
        "COUNT 1 1 1 1\n"
        f"WIDTH {width}\n"
        f"HEIGHT {height}\n"
        "VIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {width * height}\n"
        f"DATA {data}\n"
    ).encode("ascii")


def check(cloud_path: Path) -> None:
    cloud = read_pcd(cloud_path)
    assert cloud.fields == ("x", "y", "z", "label")
    assert (cloud.width, cloud.height, cloud.n_points) == (3, 1, 3)
    xyz = cloud.xyz()
    want = np.array([p[:3] for p in POINTS])
    np.testing.assert_array_equal(np.isnan(xyz), np.isnan(want))
    np.testing.assert_array_equal(xyz[~np.isnan(want)], want[~np.isnan(want)])
    assert cloud.data["z"].dtype == np.float64 and cloud.data["label"].dtype == np.uint16
    assert cloud.data["label"].tolist() == [7, 255, 0]


def test_binary_is_little_endian_records(tmp_path: Path) -> None:
    payload = b"".join(struct.pack("<ffdH", *p) for p in POINTS)
    assert len(payload) == 3 * 18
    path = tmp_path / "b.pcd"
    path.write_bytes(header("binary") + payload)
    check(path)


def _literal_runs(data: bytes) -> bytes:
    """LZF with no back references: control byte ``n - 1`` then ``n`` literal bytes (n<=32)."""
    out = bytearray()
    for k in range(0, len(data), 32):
        chunk = data[k:k + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)


def column_major() -> bytes:
    xs = struct.pack("<3f", *(p[0] for p in POINTS))
    ys = struct.pack("<3f", *(p[1] for p in POINTS))
    zs = struct.pack("<3d", *(p[2] for p in POINTS))
    labels = struct.pack("<3H", *(p[3] for p in POINTS))
    return xs + ys + zs + labels


def test_binary_compressed_is_column_major_lzf_of_literal_runs(tmp_path: Path) -> None:
    raw = column_major()
    assert len(raw) == 54
    stream = _literal_runs(raw)
    path = tmp_path / "c.pcd"
    path.write_bytes(header("binary_compressed") + struct.pack("<II", len(stream), len(raw))
                     + stream)
    check(path)


def test_binary_compressed_with_a_back_reference(tmp_path: Path) -> None:
    # Four points with the same x: the x column is one 4-byte literal, then a back
    # reference copying 12 bytes from 4 back (overlapping, so the value repeats). LZF
    # reference: length 12 = 7 + 3 + 2 (code 7, then the extra length byte 3), distance
    # 4 = 3 + 1 (high bits 0 in the control byte, low byte 3).
    value = struct.pack("<f", 1.5)
    xs = value * 4
    stream = bytes([3]) + value + bytes([7 << 5, 3, 3])
    ys = struct.pack("<4f", 0.0, 1.0, 2.0, 3.0)
    zs = struct.pack("<4d", -1.0, -2.0, -3.0, -4.0)
    labels = struct.pack("<4H", 1, 2, 3, 4)
    rest = ys + zs + labels
    stream += _literal_runs(rest)
    raw_size = len(xs) + len(rest)
    path = tmp_path / "r.pcd"
    path.write_bytes(header("binary_compressed", width=4) + struct.pack("<II", len(stream),
                                                                         raw_size) + stream)
    cloud = read_pcd(path)
    assert cloud.data["x"].tolist() == [1.5] * 4
    assert cloud.data["y"].tolist() == [0.0, 1.0, 2.0, 3.0]
    assert cloud.data["z"].tolist() == [-1.0, -2.0, -3.0, -4.0]
    assert cloud.data["label"].tolist() == [1, 2, 3, 4]


def test_a_short_binary_payload_names_the_file(tmp_path: Path) -> None:
    payload = b"".join(struct.pack("<ffdH", *p) for p in POINTS)[:-5]
    path = tmp_path / "short.pcd"
    path.write_bytes(header("binary") + payload)
    with pytest.raises(RecordingError, match=r"short\.pcd"):
        read_pcd(path)


def test_compressed_sizes_that_disagree_name_the_file(tmp_path: Path) -> None:
    raw = column_major()
    stream = _literal_runs(raw)
    path = tmp_path / "bad.pcd"
    path.write_bytes(header("binary_compressed") + struct.pack("<II", len(stream), len(raw) + 4)
                     + stream)
    with pytest.raises(RecordingError, match=r"bad\.pcd"):
        read_pcd(path)
