"""The MANIAC reader on a tiny synthetic take: organised clouds with segment label images."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from esec.chain import extraction_from_recording, row_index
from esec.episodes import episodes_from_take, hands_of_take
from esec.errors import RecordingError
from esec.readers.maniac import read_maniac_take
from esec.readers.pcd import write_pcd
from esec.symbols import Aspect, Symbol

W, H = 121, 4
N_FRAMES = 16
FPS = 10.0


def _boxes(f: int) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Camera frame (y down), metres: a table top at y = 0.5 (label 1), a cube on it
    (label 3), a hand (label 2) that comes down onto the cube (touch from frame 5 to 10),
    lifts it 10 cm and goes away."""
    lift = 0.1 if 7 <= f <= 9 else 0.0
    cube_lo = np.array([0.0, 0.4 - lift, 1.0])
    hand_y = {0: -0.3, 1: -0.2, 2: -0.1, 3: 0.1, 4: 0.2}.get(f, 0.3 - lift)
    if f >= 11:
        hand_y = 0.3 - 0.15 * (f - 10)
    hand_lo = np.array([0.0, hand_y, 1.0])
    table = (np.array([-0.5, 0.5, 0.6]), np.array([0.5, 0.52, 1.6]))
    return {1: table, 2: (hand_lo, hand_lo + 0.1), 3: (cube_lo, cube_lo + 0.1)}


def _faces(lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """Points on the top and bottom faces (y = lo, y = hi) of a box: a k x k grid each, so
    that faces resting on each other share points (the clouds touch, as sensed surfaces)."""
    x, z = np.meshgrid(np.linspace(lo[0], hi[0], k), np.linspace(lo[2], hi[2], k))
    top = np.stack([x.ravel(), np.full(k * k, lo[1]), z.ravel()], axis=1)
    bottom = np.stack([x.ravel(), np.full(k * k, hi[1]), z.ravel()], axis=1)
    return np.concatenate([top, bottom])


def write_take(folder: Path, encoding: str = "binary", skip: tuple[int, ...] = ()) -> Path:
    """Rows 0-1: the table's two faces (11 x 11 each); row 2: the hand's and the cube's
    faces (4 x 4 each); row 3: background, unlabelled points and pixels without depth."""
    rng = np.random.default_rng(0)
    folder.mkdir(parents=True, exist_ok=True)
    for f in range(N_FRAMES):
        if f in skip:
            continue
        xyz = np.full((H * W, 3), np.nan, dtype=np.float32)
        labels = np.zeros(H * W, dtype=np.int64)
        boxes = _boxes(f)
        xyz[: 2 * W] = _faces(*boxes[1], 11)
        labels[: 2 * W] = 1
        xyz[2 * W : 2 * W + 32] = _faces(*boxes[2], 4)
        labels[2 * W : 2 * W + 32] = 2
        xyz[2 * W + 32 : 2 * W + 64] = _faces(*boxes[3], 4)
        labels[2 * W + 32 : 2 * W + 64] = 3
        xyz[3 * W : 3 * W + 20] = rng.uniform(-2, 2, size=(20, 3))  # background: label 0
        write_pcd(folder / f"{f:05d}_pc.pcd", {"x": xyz[:, 0], "y": xyz[:, 1],
                                                 "z": xyz[:, 2]}, W, H, encoding)
        (folder / f"{f:05d}_left-labels.dat").write_text(
            "\n".join(" ".join(str(v) for v in row) for row in labels.reshape(H, W)) + "\n"
        )
    return folder


@pytest.mark.parametrize("encoding", ["ascii", "binary_compressed"])
def test_reads_segments_as_objects_with_clouds(tmp_path: Path, encoding: str) -> None:
    take = read_maniac_take(write_take(tmp_path / "t", encoding), fps=FPS)
    rec = take.recording
    assert rec.ids == ("segment_1", "segment_2", "segment_3")
    assert rec.n_frames == N_FRAMES and rec.up == "-y" and take.units == "m"
    assert rec.points is not None
    lo, hi = _boxes(8)[3]
    np.testing.assert_allclose(rec.boxes[8, 2], np.concatenate([lo, hi]), atol=1e-6)
    cube = rec.points[2][8]
    assert cube is not None and cube.shape == (32, 3)  # its two 4 x 4 faces
    assert take.hands == {} and take.ground is None


def test_hand_is_inferred_and_its_episode_found(tmp_path: Path) -> None:
    take = read_maniac_take(write_take(tmp_path / "t"), fps=FPS)
    assert hands_of_take(take) == {"hand": "segment_2"}
    eps = episodes_from_take(take)
    assert len(eps) == 1
    assert eps[0].objects == ("segment_3",) and 4 <= eps[0].touch <= 5
    # contact is the clouds' (kd-tree) test: the cube rests on the table segment
    ex = extraction_from_recording(take.recording)
    assert ex.roles.as_ids()["ground"] == "segment_1"
    assert ex.roles.as_ids()["1"] == "segment_3"
    row = ex.chain.matrix[row_index(Aspect.TOUCH, ("1", "G"))]
    assert Symbol.T in row.tolist() and Symbol.N in row.tolist()


def test_millimetres_missing_frames_and_inferred_ground(tmp_path: Path) -> None:
    folder = write_take(tmp_path / "t", skip=(3,))
    take = read_maniac_take(folder, fps=FPS, units="mm", infer_ground=True)
    assert take.units == "mm" and take.recording.n_frames == N_FRAMES - 1
    assert take.recording.objects[-1].role == "ground"
    assert any("missing" in n and "3" in n for n in take.notes)
    assert float(np.nanmax(np.abs(take.recording.boxes[:, :3]))) < 0.01  # scaled by 1/1000


def test_broken_label_files(tmp_path: Path) -> None:
    folder = write_take(tmp_path / "t")
    bad = folder / "00002_left-labels.dat"
    bad.write_text("1 2\n")
    with pytest.raises(RecordingError) as info:
        read_maniac_take(folder)
    assert str(bad) in str(info.value) and "rows" in str(info.value)
    rows = ["0 " * W] * H
    rows[2] = "0 " * (W - 1) + "x"
    bad.write_text("\n".join(rows))
    with pytest.raises(RecordingError, match="line 3"):
        read_maniac_take(folder)
    (folder / "00004_left-labels.dat").unlink()
    with pytest.raises(RecordingError, match=r"no label file 00004_left-labels\.dat"):
        read_maniac_take(folder)
    with pytest.raises(RecordingError, match=r"no NNNNN_pc\.pcd"):
        read_maniac_take(tmp_path)


def test_convert_writes_a_clouds_take_as_boxes_and_says_so(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from esec.cli import main
    from esec.recording import read_recording

    take = write_take(tmp_path / "t")
    assert main(["convert", str(take), "--from", "maniac", "--fps", str(FPS),
                 "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "point clouds written as their boxes" in out
    rec = read_recording(tmp_path / "out" / "t.json")
    assert rec.points is None
    want = read_maniac_take(take, fps=FPS).recording.boxes[8, 2]
    np.testing.assert_allclose(rec.boxes[8, 2], want, atol=1e-6)
