"""The PCD reader: ascii, binary and binary_compressed (LZF), with errors that name the
file and the place."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.errors import RecordingError
from esec.readers.pcd import (
    ENCODINGS,
    lzf_compress,
    lzf_decompress,
    pcd_bytes,
    pcd_from_bytes,
    read_pcd,
    write_pcd,
)


def _columns(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=n).astype(np.float32)
    x[::5] = np.nan  # organised clouds have NaN where the sensor saw nothing
    return {"x": x, "y": rng.normal(size=n).astype(np.float32),
            "z": np.linspace(0.5, 2.0, n, dtype=np.float32),
            "rgb": (np.arange(n) * 7919 % 2**24).astype(np.uint32)}


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_round_trip(tmp_path: Path, encoding: str) -> None:
    cols = _columns(48)
    path = tmp_path / f"c_{encoding}.pcd"
    write_pcd(path, cols, width=8, height=6, encoding=encoding)
    cloud = read_pcd(path)
    assert cloud.fields == ("x", "y", "z", "rgb")
    assert (cloud.width, cloud.height, cloud.n_points) == (8, 6, 48)
    xyz = cloud.xyz()
    expected = np.stack([cols[a].astype(np.float64) for a in "xyz"], axis=1)
    np.testing.assert_allclose(xyz, expected, rtol=1e-6, equal_nan=True)
    assert np.array_equal(cloud.data["rgb"], cols["rgb"])


def test_hand_written_ascii_with_counts_and_comments() -> None:
    text = (
        "# a comment\nVERSION .7\nFIELDS x y z normal\nSIZE 4 4 4 4\nTYPE F F F F\n"
        "COUNT 1 1 1 3\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n"
        "1 2 3 0 0 1\nnan nan nan 0 1 0\n"
    )
    cloud = pcd_from_bytes(text.encode(), "hand.pcd")
    assert cloud.data["normal"].shape == (2, 3)
    np.testing.assert_array_equal(cloud.xyz()[0], [1, 2, 3])
    assert np.isnan(cloud.xyz()[1]).all()


def test_lzf_known_stream() -> None:
    # literal "abc" (ctrl 2), then a back reference of length 5 at distance 3 (overlapping)
    stream = bytes([2]) + b"abc" + bytes([(3 << 5) | 0, 2])
    assert lzf_decompress(stream, 8) == b"abcabcab"
    # a long reference: length byte after ctrl 7<<5
    long = bytes([0]) + b"z" + bytes([(7 << 5), 20 - 7 - 2 + 2 - 2, 0])
    assert lzf_decompress(long, 1 + 20 - 2 + 2) == b"z" * (1 + 20)


@settings(max_examples=40, deadline=None)
@given(st.binary(max_size=3000), st.integers(1, 8))
def test_lzf_round_trip(data: bytes, period: int) -> None:
    repeated = (data[:period] * 50) + data  # also long matches
    for blob in (data, repeated):
        assert lzf_decompress(lzf_compress(blob), len(blob)) == blob


@pytest.mark.parametrize(("mutate", "place"), [
    (lambda b: b.replace(b"FIELDS", b"FIELDZ"), "FIELDS: missing"),  # FIELDZ: ignored key
    (lambda b: b.replace(b"TYPE F F F U", b"TYPE F F F"), "TYPE"),
    (lambda b: b.replace(b"WIDTH 4", b"WIDTH 5"), "POINTS"),
    (lambda b: b.replace(b"DATA binary", b"DATA zipped"), "DATA"),
    (lambda b: b[:-7], "DATA"),
    (lambda b: b.split(b"DATA")[0], "header ends without DATA"),
])
def test_broken_files(tmp_path: Path, mutate: object, place: str) -> None:
    raw = pcd_bytes(_columns(4), width=4, encoding="binary")
    path = tmp_path / "bad.pcd"
    path.write_bytes(mutate(raw))  # type: ignore[operator]
    with pytest.raises(RecordingError) as info:
        read_pcd(path)
    assert str(path) in str(info.value) and place in str(info.value)


def test_broken_compressed_and_ascii(tmp_path: Path) -> None:
    raw = pcd_bytes(_columns(16), width=16, encoding="binary_compressed")
    head, body = raw.split(b"DATA binary_compressed\n")
    csize, usize = struct.unpack("<II", body[:8])
    bad = head + b"DATA binary_compressed\n" + struct.pack("<II", csize, usize) + b"\xff" * csize
    with pytest.raises(RecordingError, match="LZF"):
        pcd_from_bytes(bad, "c.pcd")
    short = head + b"DATA binary_compressed\n" + body[: 8 + csize // 2]
    with pytest.raises(RecordingError, match="compressed data has"):
        pcd_from_bytes(short, "c.pcd")
    lines = pcd_bytes(_columns(3), width=3, encoding="ascii").split(b"\n")
    lines[-2] = b"banana 1 2 3"
    text = b"\n".join(lines)
    with pytest.raises(RecordingError, match="DATA row"):
        pcd_from_bytes(text, "a.pcd")
    with pytest.raises(RecordingError, match="no such file"):
        read_pcd(tmp_path / "missing.pcd")
