"""The README's library examples, run as they are printed: streaming equals batch on
recordings with boxes, with oriented cubes and with point clouds, and the live predictor
decides as the offline one does.

The code comes out of README.md itself; only the file names it reads are pointed at the
recordings below. The cube and cloud recordings are built so that their geometry matters:
dropping the cubes or the clouds changes the chain (checked), so a stream that lost them
could not pass."""

from __future__ import annotations

import dataclasses
import itertools
import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import esec
from esec.geometry import aabb_from_cube

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).parent / "fixtures"


def readme_library_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Library\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def _path(waypoints: list[tuple[float, float, float]], per_leg: int) -> np.ndarray:
    out = []
    for a, b in itertools.pairwise(waypoints):
        for k in range(per_leg):
            out.append(np.add(a, np.subtract(b, a) * k / per_leg))
    out.append(np.asarray(waypoints[-1], dtype=np.float64))
    return np.array(out)


def boxes_recording() -> esec.Recording:
    return esec.read_recording(FIXTURES / "put_on_top.json")


def cube_recording(dx: float = 0.0) -> esec.Recording:
    """A plank lying diagonally on the table (an oriented cube); the hand first comes down
    inside the plank's axis-aligned box but clear of the plank, then onto the plank."""
    hand = _path([(0.18, -0.18, 0.3), (0.18, -0.18, 0.025), (0.18, -0.18, 0.3),
                  (0.1 + dx, 0.1 + dx, 0.3), (0.1 + dx, 0.1 + dx, 0.025),
                  (0.1 + dx, 0.1 + dx, 0.3)], 6)
    n_frames = len(hand)
    boxes = np.full((n_frames, 3, 6), np.nan)
    boxes[:, 0] = [-1, -1, -0.02, 1, 1, 0]
    boxes[:, 1, :3], boxes[:, 1, 3:] = hand - 0.02, hand + 0.02
    cubes = np.full((n_frames, 3, 10), np.nan)
    quarter = [np.cos(np.pi / 8), 0, 0, np.sin(np.pi / 8)]  # 45 degrees about z
    cubes[:, 2] = [0, 0, 0.01, 0.6, 0.05, 0.02, *quarter]
    boxes[:, 2] = aabb_from_cube(cubes[:, 2, :3], cubes[:, 2, 3:6], cubes[:, 2, 6:])
    objects = (esec.ObjectInfo("table", "ground"), esec.ObjectInfo("hand", "hand"),
               esec.ObjectInfo("plank"))
    return esec.Recording(objects, np.arange(n_frames) / 10.0, boxes,
                          np.ones((n_frames, 3), bool), cubes, fps=10.0, label="touch_plank")


def cloud_recording(dx: float = 0.0) -> esec.Recording:
    """A bowl as a ring of points; the hand first comes down into the bowl's middle (inside
    its box, clear of its points), then onto its rim."""
    ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    ring = np.concatenate([np.stack([0.1 * np.cos(ang), 0.1 * np.sin(ang),
                                     np.full_like(ang, z)], axis=1) for z in (0.0, 0.04, 0.08)])
    grid = np.linspace(-0.5, 0.5, 11)
    table = np.stack(np.meshgrid(grid, grid, [-0.005]), axis=-1).reshape(-1, 3)
    cube = np.stack(np.meshgrid(*[np.linspace(-0.02, 0.02, 3)] * 3), axis=-1).reshape(-1, 3)
    hand = _path([(dx, 0, 0.3), (dx, 0, 0.06), (dx, 0, 0.3), (0.125, 0, 0.3), (0.125, 0, 0.06),
                  (0.125, 0, 0.3)], 6)
    n_frames = len(hand)
    return esec.recording_from_points(
        ["table", "hand", "bowl"], [[table] * n_frames, [cube + p for p in hand],
                                    [ring] * n_frames],
        fps=10.0, roles={"hand": "hand", "ground": "table"}, label="touch_bowl",
    )


RECORDINGS: dict[str, Callable[[], esec.Recording]] = {
    "boxes": boxes_recording, "cubes": cube_recording, "clouds": cloud_recording,
}


def run_block(code: str, recording: esec.Recording, monkeypatch: pytest.MonkeyPatch,
              **extra: Any) -> dict[str, Any]:
    monkeypatch.setattr(esec, "read_recording", lambda path: recording)
    namespace: dict[str, Any] = dict(extra)
    exec(compile(code, "README.md", "exec"), namespace)
    return namespace


def test_the_readme_has_the_two_library_examples_and_imports_only_esec() -> None:
    blocks = readme_library_blocks()
    assert len(blocks) == 2
    for code in blocks:
        imports = re.findall(r"^\s*(?:from\s+(\S+)\s+import|import\s+(\S+))", code, re.M)
        assert {a or b for a, b in imports} == {"esec"}
    assert "builder.push(frame)" in blocks[0] and "live.push(frame)" in blocks[1]


@pytest.mark.parametrize("kind", list(RECORDINGS))
def test_readme_streaming_equals_batch(kind: str, monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    rec = RECORDINGS[kind]()
    ns = run_block(readme_library_blocks()[0], rec, monkeypatch)
    batch, streamed = ns["chain"], ns["streamed"]
    assert batch.n_columns >= 3
    assert streamed.equals(batch)
    assert (streamed.frames, streamed.accepted_frames, streamed.roles) == (
        batch.frames, batch.accepted_frames, batch.roles)
    assert batch.equals(esec.chain_from_recording(rec))
    out = capsys.readouterr().out
    # The example prints the SEC's JSON text and each streamed column in the thesis'
    # spelling: "frame S1 S2 ... S30", never raw int8 codes.
    assert json.loads(out.split("\n")[-2 - streamed.n_columns])["format"] == "esec.chain/1"
    lines = out.splitlines()[-streamed.n_columns:]
    for line, c in zip(lines, range(streamed.n_columns), strict=True):
        frame, *symbols = line.split()
        assert int(frame) == streamed.frames[c]
        assert symbols == [esec.Symbol(int(x)).name for x in streamed.matrix[:, c]]


def test_the_cube_and_cloud_recordings_need_their_geometry() -> None:
    cubes = cube_recording()
    clouds = cloud_recording()
    assert cubes.cubes is not None and clouds.points is not None
    without_cubes = dataclasses.replace(cubes, cubes=None)
    without_clouds = dataclasses.replace(clouds, points=None)
    assert not esec.chain_from_recording(without_cubes).equals(esec.chain_from_recording(cubes))
    assert not esec.chain_from_recording(without_clouds).equals(
        esec.chain_from_recording(clouds))


def test_a_frame_carries_the_cubes_and_clouds() -> None:
    cubes, clouds = cube_recording(), cloud_recording()
    frame = cubes.frame(3)
    assert frame.time == cubes.times[3] and frame.cubes is not None
    np.testing.assert_array_equal(frame.cubes, cubes.cubes[3])  # type: ignore[index]
    np.testing.assert_array_equal(frame.boxes, cubes.boxes[3])
    cloud_frame = clouds.frame(5)
    assert cloud_frame.points is not None and clouds.points is not None
    assert cloud_frame.points[1] is clouds.points[1][5]
    assert len(list(clouds.frames())) == clouds.n_frames
    with pytest.raises(esec.RecordingError, match="no frame"):
        clouds.frame(clouds.n_frames)


@pytest.mark.parametrize("kind", ["cubes", "clouds"])
def test_readme_live_prediction_decides_as_offline(kind: str,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    # Trained on variants of the two scenes (the hand's second stop moved by 2 or 3 cm:
    # two per class, which the calibrated rule's cross-validation needs); queried on the
    # scenes themselves, which are not in the training set.
    train = [esec.sample_from_recording(make(dx=dx))
             for make in (cube_recording, cloud_recording) for dx in (0.02, 0.03)]
    monkeypatch.setattr(esec, "samples_from_dataset", lambda folder: train)
    rec = RECORDINGS[kind]()
    ns = run_block(readme_library_blocks()[1], rec, monkeypatch, rec=rec)
    offline = ns["method"].predict_early(esec.sample_from_recording(rec))
    belief = ns["belief"]
    if offline.rule in ("end", "floor"):  # decided only by the end of the recording
        assert belief.decision is None
    else:
        # the decision names the frame offline prediction names; the stream knows it once
        # that column has settled, at the same frame or a few later
        assert belief.decision is not None
        assert belief.decision.frame == offline.decision_frame
        assert offline.decision_frame <= belief.frame <= offline.decision_frame + round(
            rec.fps * (esec.default_params().dynamic_settling + 0.5))
        assert (belief.decision.label, belief.decision.column) == (
            offline.label, offline.decision_column)
    assert offline.label == rec.label


def test_readme_live_prediction_reports_an_undecided_recording(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    # The example's `else` branch: a recording cut before the hand reaches anything ends
    # undecided, and the line names the answer and the running best guess.
    train = [esec.sample_from_recording(make(dx=dx))
             for make in (cube_recording, cloud_recording) for dx in (0.02, 0.03)]
    monkeypatch.setattr(esec, "samples_from_dataset", lambda folder: train)
    full = cube_recording()
    k = 5
    rec = dataclasses.replace(full, times=full.times[:k], boxes=full.boxes[:k],
                              visible=full.visible[:k],
                              cubes=None if full.cubes is None else full.cubes[:k])
    ns = run_block(readme_library_blocks()[1], rec, monkeypatch, rec=rec)
    belief = ns["belief"]
    assert belief.decision is None and belief.answer == "not yet"
    line = capsys.readouterr().out.strip().splitlines()[-1]
    end = ns["p"]  # live.finish(): the answer at the end
    assert line.startswith(f"no decision while live; at the end: {end.label} ({end.rule})")
    assert end.rule in ("end", "floor") and end.label in ("touch_plank", "touch_bowl", "unknown")
    assert belief.label is None or f"best guess was {belief.label}" in line
