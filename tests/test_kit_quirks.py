"""Real KIT-layout data as it comes: duplicated detections, sibling folders of frame files,
symbolic links, identity switches, ground truth found through links, and a hand resting
beside a bowl on a camera-like tracker. Every fixture is synthetic, written here."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from esec.episodes import episodes_from_take
from esec.errors import DatasetError, RecordingError
from esec.params import ROBUST, Params
from esec.readers.kit import (
    kit_ground_truth_file,
    kit_take_folders,
    read_kit_take,
    repair_identity_switches,
)
from test_kit_synth import entries, write_take, write_truth


def _with_duplicates(every: int = 10) -> list[list[dict[str, object]]]:
    frames = entries()
    for f in range(0, len(frames), every):
        twin = copy.deepcopy(frames[f][3])  # the bottle, listed a second time
        twin["certainty"] = 0.4
        twin["bounding_box"] = {k: v + 0.5 for k, v in twin["bounding_box"].items()}
        frames[f].append(twin)
    return frames


def test_duplicates_keep_the_most_certain_and_are_reported_once(tmp_path: Path) -> None:
    plain = read_kit_take(write_take(tmp_path / "plain"))
    take = read_kit_take(write_take(tmp_path / "dup", _with_duplicates()))
    np.testing.assert_array_equal(take.recording.boxes, plain.recording.boxes)
    dup_notes = [n for n in take.notes if "duplicated" in n]
    assert len(dup_notes) == 1 and "20 in 20 frame(s)" in dup_notes[0]
    with pytest.raises(RecordingError, match="expected each object once"):
        read_kit_take(tmp_path / "dup", strict=True)


def test_sibling_folders_of_frame_files_are_not_takes(tmp_path: Path) -> None:
    root = tmp_path / "subject_1" / "task_1"
    for k in range(2):
        take = write_take(root / f"take_{k}")
        rel = take / "spatial_relations"
        rel.mkdir()
        (rel / "frame_0.json").write_text(json.dumps([{"relation_name": "above"}]))
    assert kit_take_folders(tmp_path) == [root / "take_0", root / "take_1"]


def test_symbolic_links_are_followed_and_matched_to_ground_truth(tmp_path: Path) -> None:
    real = write_take(tmp_path / "data" / "subject_1" / "task_1_k_cooking" / "take_3")
    gt_root = tmp_path / "gt"
    write_truth(gt_root / "subject_1" / "task_1_k_cooking" / "take_3.json")
    linked = tmp_path / "mine"
    linked.mkdir()
    (linked / "favourite").symlink_to(real, target_is_directory=True)
    (linked / "again").symlink_to(real, target_is_directory=True)
    found = kit_take_folders(linked)
    assert len(found) == 1  # one real folder, reached twice
    assert kit_ground_truth_file(gt_root, found[0]) == (
        gt_root / "subject_1" / "task_1_k_cooking" / "take_3.json"
    )


def test_missing_ground_truth_names_the_files_looked_for(tmp_path: Path) -> None:
    take = write_take(tmp_path / "data" / "subject_9" / "take_1")
    gt = tmp_path / "gt"
    write_truth(gt / "subject_1" / "take_1.json")
    with pytest.raises(DatasetError) as info:
        kit_ground_truth_file(gt, take)
    msg = str(info.value)
    assert "subject_9/take_1.json" in msg and "\n" not in msg
    assert "subject_1" not in msg  # the file that exists is not named as missing


def test_identity_switch_swapped_back_and_teleport_dropped() -> None:
    n = 60
    a = np.tile([0.0, 0, 0, 0.1, 0.1, 0.1], (n, 1))
    b = np.tile([1.0, 0, 0, 1.1, 0.1, 0.1], (n, 1))
    boxes = np.stack([a, b], axis=1)
    boxes[20:, [0, 1]] = boxes[20:, [1, 0]]  # the tracker swaps the two names at frame 20
    boxes[40:43, 1] += 0.9  # a (listed second since the swap) jumps 0.9 m and back
    vis = np.ones((n, 2), dtype=bool)
    fixed, v, notes = repair_identity_switches(boxes, vis, ["a", "b"], 30.0)
    np.testing.assert_allclose(fixed[:40, 0], a[:40])
    np.testing.assert_allclose(fixed[:, 1], b)
    assert not v[40:43, 0].any() and v[43:, 0].all()
    assert any("swap" in s for s in notes) and any("a: 3 frame(s)" in s for s in notes)


def _camera_frames(seed: int = 5) -> list[list[dict[str, object]]]:
    """The synthetic take with camera-like boxes: 8 mm face jitter and the idle right hand's
    box resting beside the bowl, overlapping it by 2 cm (frames 0-14 and 181-199)."""
    rng = np.random.default_rng(seed)
    frames = entries()
    for f, objs in enumerate(frames):
        for o in objs:
            bb = o["bounding_box"]
            assert isinstance(bb, dict)
            if o["instance_name"] == "right hand_1" and (f < 15 or f > 180):
                # idle beside the bowl: the bowl spans x -0.08..0.08
                bb.update(x0=0.06, x1=0.14, y0=0.38, y1=0.46, z0=0.96, z1=1.04)
            for k in bb:
                bb[k] = float(bb[k]) + float(rng.normal(0, 0.008))
            if bb["x1"] < bb["x0"] or bb["y1"] < bb["y0"] or bb["z1"] < bb["z0"]:
                raise AssertionError("fixture: jitter inverted a box")
    return frames


def test_hand_resting_beside_a_bowl_is_idle(tmp_path: Path) -> None:
    take = read_kit_take(write_take(tmp_path / "cam", _camera_frames()), params=ROBUST)
    robust = [e for e in episodes_from_take(take, ROBUST) if e.hand == "right_hand"]
    assert robust, "the bottle and the sponge episodes are found"
    assert all(e.touch >= 15 for e in robust)  # idle beside the bowl: no episode
    assert not any("bowl_1" in e.objects for e in robust)
    thesis = [e for e in episodes_from_take(take, Params()) if e.hand == "right_hand"]
    assert any("bowl_1" in e.objects for e in thesis)  # one overlap was a touch before
