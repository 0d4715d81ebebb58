"""Fuzzing the take readers through the command line: KIT takes (generated frame files
with odd names, numbers and file names, and byte-level mutations of a valid frame file)
and MANIAC takes (PCD clouds written byte by byte here in all three encodings, their
headers, bodies and label images mutated). Every case must end in exit 0, or exit 2
with one error line, within the harness's bounds and without a numpy warning."""

from __future__ import annotations

import json
import struct
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from esec.readers.pcd import lzf_compress
from fuzz_harness import Sandbox
from fuzz_strategies import FUZZ, coordinates, mutations, odd_text


@pytest.fixture(scope="module")
def sandbox() -> Iterator[Sandbox]:
    box = Sandbox()
    yield box
    box.close()


def _judge(result: dict[str, Any]) -> None:
    assert result["outcome"] == "ok", json.dumps(result, indent=1)[:3000]


# --------------------------------------------------------------------------- KIT

NAMES = ["right hand_1", "left hand_2", "cup_1", "bowl_1", "RightHand_4", "bottle_1"]


def _kit_object(name: str, x: float, y: float) -> dict[str, Any]:
    return {"bounding_box": {"x0": x, "x1": x + 0.08, "y0": y, "y1": y + 0.1, "z0": 1.0,
                             "z1": 1.08},
            "certainty": 1, "class_index": 7, "class_name": "cup", "instance_name": name}


def _kit_frame(f: int) -> list[dict[str, Any]]:
    hand = 0.3 - 0.05 * min(f, 4)
    return [_kit_object("right hand_1", hand, 0.3), _kit_object("cup_1", 0.0, 0.4),
            _kit_object("bowl_1", -0.3, 0.4)]


@st.composite
def kit_frames(draw: st.DrawFn, f: int) -> list[Any]:
    """One frame file's objects with sometimes odd names, classes and coordinates."""
    objs: list[Any] = []
    for _ in range(draw(st.integers(0, 4))):
        obj = _kit_object(draw(st.sampled_from(NAMES) if draw(st.integers(0, 3)) else odd_text),
                          draw(st.floats(-1, 1)), draw(st.floats(-1, 1)))
        if draw(st.integers(0, 4)) == 4:
            key = draw(st.sampled_from(["x0", "x1", "y0", "y1", "z0", "z1"]))
            obj["bounding_box"][key] = draw(coordinates)
        if draw(st.integers(0, 6)) == 6:
            obj[draw(st.sampled_from(["class_index", "class_name", "certainty"]))] = draw(
                st.one_of(coordinates, odd_text))
        if draw(st.integers(0, 9)) == 9:
            del obj[draw(st.sampled_from(["bounding_box", "instance_name", "class_name"]))]
        objs.append(obj)
    return objs


FRAME_NAMES = ["frame_{}.json", "frame_{}.json", "frame_{}.json", "frame_0{}.json"]
ODD_FILES = ["frame_1000000000.json", "frame_\uff15.json", "frame_-1.json",
             "frame_99999999999999999999.json", "frame_100000000000000000.json", "frame_.json",
             "notes.txt", "frame_3.json.bak"]


@FUZZ
@given(data=st.data(), n=st.integers(1, 8), odd_files=st.lists(st.sampled_from(ODD_FILES),
                                                                 max_size=2),
       command=st.sampled_from([["extract"], ["episodes"], ["convert"]]))
def test_generated_kit_takes(sandbox: Sandbox, data: st.DataObject, n: int,
                             odd_files: list[str], command: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        sub = Path(tmp) / "take" / "3d_objects"
        sub.mkdir(parents=True)
        for f in range(n):
            frame = data.draw(kit_frames(f)) if data.draw(st.integers(0, 2)) == 2 \
                else _kit_frame(f)
            name = data.draw(st.sampled_from(FRAME_NAMES)).format(f)
            (sub / name).write_text(json.dumps(frame, allow_nan=True), "utf-8",
                                    errors="surrogatepass")
        for name in odd_files:
            (sub / name).write_text(json.dumps(_kit_frame(2)))
        argv = [*command, str(sub.parent)]
        if command != ["episodes"]:
            argv += ["--from", "kit-bimanual"]
        if command == ["convert"]:
            argv += ["--out", str(Path(tmp) / "out")]
        _judge(sandbox.run(argv))


@FUZZ
@given(data=st.data(), fps=st.sampled_from(["30", "30", "1e-300", "2e19", "1e6", "nan"]))
def test_mutated_kit_frame_files(sandbox: Sandbox, data: st.DataObject, fps: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        sub = Path(tmp) / "take" / "3d_objects"
        sub.mkdir(parents=True)
        for f in range(6):
            (sub / f"frame_{f}.json").write_text(json.dumps(_kit_frame(f), indent=2))
        victim = sub / f"frame_{data.draw(st.integers(0, 5))}.json"
        victim.write_bytes(data.draw(mutations(victim.read_bytes(), 2)))
        _judge(sandbox.run(["extract", str(sub.parent), "--from", "kit-bimanual",
                            f"--fps={fps}"]))


# --------------------------------------------------------------------------- MANIAC / PCD

W, H = 8, 3


def _cloud(f: int) -> tuple[np.ndarray, np.ndarray]:
    """A table (label 1), a cube (label 3) and a hand (label 2) coming down onto it."""
    xyz = np.full((H * W, 3), np.nan, dtype=np.float32)
    labels = np.zeros(H * W, dtype=np.int64)
    grid = np.linspace(-0.4, 0.4, W, dtype=np.float32)
    xyz[:W] = np.stack([grid, np.full(W, 0.5), np.full(W, 1.0)], axis=1)
    labels[:W] = 1
    xyz[W : W + 4] = [[0, 0.4, 1.0], [0.1, 0.4, 1.0], [0, 0.3, 1.0], [0.1, 0.3, 1.1]]
    labels[W : W + 4] = 3
    y = 0.3 - 0.1 * (3 - min(f, 3))
    xyz[W + 4 : W + 8] = [[0, y, 1.0], [0.1, y, 1.0], [0, y - 0.1, 1.0], [0.1, y - 0.1, 1.1]]
    labels[W + 4 : W + 8] = 2
    return xyz, labels


def _pcd(xyz: np.ndarray, encoding: str) -> bytes:
    """The cloud as PCL writes it (header by hand, body by struct/LZF: not esec's writer)."""
    head = (f"# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\n"
            f"SIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {W}\nHEIGHT {H}\n"
            f"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {W * H}\nDATA {encoding}\n").encode()
    if encoding == "ascii":
        return head + b"".join(b"%.8g %.8g %.8g\n" % tuple(p) for p in xyz.tolist())
    if encoding == "binary":
        return head + b"".join(struct.pack("<3f", *p) for p in xyz.tolist())
    plain = b"".join(struct.pack(f"<{H * W}f", *xyz[:, k].tolist()) for k in range(3))
    packed = lzf_compress(plain)
    return head + struct.pack("<II", len(packed), len(plain)) + packed


def _labels(labels: np.ndarray) -> bytes:
    rows = labels.reshape(H, W)
    return b"".join(b" ".join(b"%d" % v for v in row) + b"\n" for row in rows.tolist())


@FUZZ
@given(data=st.data(), encoding=st.sampled_from(["ascii", "binary", "binary_compressed"]),
       target=st.sampled_from(["cloud", "cloud", "header", "labels", "none"]),
       up=st.sampled_from(["-y", "auto"]))
def test_mutated_maniac_takes(sandbox: Sandbox, data: st.DataObject, encoding: str,
                              target: str, up: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        take = Path(tmp) / "maniac"
        take.mkdir()
        victim = data.draw(st.integers(0, 3))
        for f in range(4):
            xyz, labels = _cloud(f)
            cloud, label_text = _pcd(xyz, encoding), _labels(labels)
            if f == victim and target == "cloud":
                cloud = data.draw(mutations(cloud, 3))
            elif f == victim and target == "header":
                head, sep, body = cloud.partition(b"DATA " + encoding.encode() + b"\n")
                cloud = data.draw(mutations(head, 2)) + sep + body
            elif f == victim and target == "labels":
                label_text = data.draw(mutations(label_text, 2))
            (take / f"{f:05d}_pc.pcd").write_bytes(cloud)
            (take / f"{f:05d}_left-labels.dat").write_bytes(label_text)
        _judge(sandbox.run(["extract", str(take), "--from", "maniac", f"--up={up}"]))
