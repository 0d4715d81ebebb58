"""The KIT Bimanual Actions reader on small synthetic takes with known answers."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from esec.errors import EsecError, ParameterError, RecordingError
from esec.readers.kit import (
    KIT_CLASSES,
    TruthSegment,
    class_from_name,
    hand_side_from_name,
    main_action_from_segments,
    read_kit_ground_truth,
    read_kit_take,
    truth_episodes,
    units_from_magnitude,
)
from test_kit_synth import (
    FPS,
    LEFT_TRUTH,
    N_FRAMES,
    RIGHT_TRUTH,
    centres,
    entries,
    write_take,
    write_truth,
)


@pytest.fixture(scope="module")
def take_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_take(tmp_path_factory.mktemp("kit") / "take_0")


def test_reads_every_frame_object_and_hand(take_dir: Path) -> None:
    take = read_kit_take(take_dir)
    rec = take.recording
    assert rec.n_frames == N_FRAMES
    assert rec.up == "-y" and rec.fps == FPS
    assert take.hands == {"right": "right_hand", "left": "left_hand"}
    assert set(rec.ids) == {"right_hand", "left_hand", "bowl_1", "bottle_1", "sponge_1",
                            "inferred_table"}
    assert rec.objects[rec.index("inferred_table")].role == "ground"
    assert all(o.role != "hand" for o in rec.objects)
    # the bottle's box in frame 60 is the generator's, in x0 y0 z0 x1 y1 z1 order
    c = centres()["bottle_1"][60]
    box = rec.boxes[60, rec.index("bottle_1")]
    np.testing.assert_allclose(box, [c[0] - 0.03, c[1] - 0.1, c[2] - 0.03,
                                     c[0] + 0.03, c[1] + 0.1, c[2] + 0.03])
    np.testing.assert_allclose(rec.times[:3], [0, 1 / FPS, 2 / FPS])
    assert take.classes["bottle_1"] == "bottle" and take.units == "m"


@pytest.mark.parametrize(("name", "side"), [
    ("right hand_1", "right"), ("RightHand_4", "right"), ("left hand_1", "left"),
    ("LEFT_HAND", "left"), ("hand_right", "right"), ("Right Hand", "right"),
    ("handle", None), ("righthanded", None), ("bottle_1", None), ("", None),
])
def test_hand_names(name: str, side: str | None) -> None:
    assert hand_side_from_name(name) == side


def test_class_names_tolerate_misspelling_and_flag_unknown() -> None:
    assert class_from_name("bottle") == ("bottle", "")
    assert class_from_name("Cutting_Board") == ("cutting board", "")
    cls, note = class_from_name("bottel")
    assert cls == "bottle" and "bottel" in note
    cls, note = class_from_name("teapot")
    assert cls is None and "unknown" in note


def test_millimetres_are_detected_and_converted(tmp_path: Path) -> None:
    mm = read_kit_take(write_take(tmp_path / "mm", entries(scale=1000.0)))
    m = read_kit_take(write_take(tmp_path / "m"))
    assert mm.units == "mm" and m.units == "m"
    np.testing.assert_allclose(mm.recording.boxes, m.recording.boxes, atol=1e-12)
    given_m = read_kit_take(tmp_path / "mm", units="m")
    assert given_m.units == "m"
    assert np.nanmax(given_m.recording.boxes) > 100  # not converted when told "m"


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=5, max_size=50),
       st.floats(0.05, 3.0))
def test_units_by_magnitude(values: list[float], scale: float) -> None:
    arr = np.array(values) * scale / 3.0 + 0.5  # a scene within a few metres
    assert units_from_magnitude(arr) == "m"
    assert units_from_magnitude(arr * 1000.0 + np.sign(arr) * 30.0) == "mm"


def test_missing_frames_are_gaps_in_time(tmp_path: Path) -> None:
    take = read_kit_take(write_take(tmp_path / "t", skip=(70, 71, 90)))
    assert take.recording.n_frames == N_FRAMES - 3
    assert 70 not in take.frame_numbers.tolist()
    f = int(np.flatnonzero(take.frame_numbers == 72)[0])
    assert f == 70 and take.recording.times[f] == pytest.approx(72 / FPS)
    assert any("70-71, 90" in n for n in take.notes)


def test_objects_missing_from_frames_are_not_visible(tmp_path: Path) -> None:
    frames = entries()
    for f in range(10, 21):
        frames[f] = [o for o in frames[f] if o["instance_name"] != "bottle_1"]
    frames[5] = []  # a frame with nothing detected
    take = read_kit_take(write_take(tmp_path / "t", frames))
    rec = take.recording
    b = rec.index("bottle_1")
    assert not rec.visible[10:21, b].any() and rec.visible[9, b] and rec.visible[21, b]
    assert not rec.visible[5, : rec.index("inferred_table")].any()


def test_unknown_and_misspelled_classes_and_hand_by_class(tmp_path: Path) -> None:
    frames = entries(class_names={"bottle_1": "bottel", "sponge_1": "teapot"},
                     names={"right hand_1": "obj_7"})
    for frame in frames:
        for o in frame:
            if o["instance_name"] == "obj_7":
                o["class_name"] = "RightHand"
            if o["instance_name"] == "sponge_1":
                o["class_index"] = 99  # neither the name nor the index is known
    take = read_kit_take(write_take(tmp_path / "t", frames))
    assert take.classes["bottle_1"] == "bottle"
    assert take.classes["sponge_1"] is None
    assert take.hands["right"] == "right_hand"
    assert any("bottel" in n for n in take.notes) and any("teapot" in n for n in take.notes)
    assert any("class index 99" in n for n in take.notes)


def test_class_index_mapping_is_configurable(tmp_path: Path) -> None:
    frames = entries()
    for frame in frames:
        for o in frame:
            del o["class_name"]
    variant = ("knife",) * 6 + ("flask",) + ("cup",) * 9  # index 6 is "flask" here
    take = read_kit_take(write_take(tmp_path / "t", frames), classes=variant)
    assert take.classes["bottle_1"] == "flask"
    assert read_kit_take(tmp_path / "t").classes["bottle_1"] == KIT_CLASSES[6]


def test_options_are_checked(take_dir: Path) -> None:
    with pytest.raises(ParameterError, match="fps"):
        read_kit_take(take_dir, fps=0)
    with pytest.raises(ParameterError, match="units"):
        read_kit_take(take_dir, units="inch")
    with pytest.raises(ParameterError, match="up"):
        read_kit_take(take_dir, up="z")


def test_up_auto_finds_the_camera_convention(take_dir: Path) -> None:
    take = read_kit_take(take_dir, up="auto")
    assert take.recording.up == "-y"
    assert any("detected -y" in n for n in take.notes)


def _broken(tmp_path: Path, content: str, frame: int = 3) -> tuple[Path, Path]:
    folder = write_take(tmp_path / "t")
    bad = folder / "3d_objects" / f"frame_{frame}.json"
    bad.write_text(content)
    return folder, bad


def _box_frame(**changes: object) -> str:
    obj = entries()[3][0]
    obj["bounding_box"] = {**obj["bounding_box"], **changes}
    return json.dumps([obj])


@pytest.mark.parametrize(("content", "place"), [
    ('[{"bounding_box": ', "line 1, column"),
    ("{}", "(top level)"),
    ("", "empty file"),
    ('[{"instance_name": "a"}]', "[0].bounding_box"),
    ('[{"bounding_box": {}}]', "[0].instance_name"),
    ("BOX_NAN", "[0].bounding_box.x0: expected a finite number, got NaN"),
    ("BOX_INVERTED", "[0].bounding_box.x1"),
    ("BOX_MISSING", "[0].bounding_box.z1"),
    ("BOX_BOOL", "[0].bounding_box.x0"),
    ("DUPLICATE", "[1].instance_name"),
])
def test_broken_frame_files_name_file_and_place(tmp_path: Path, content: str, place: str
                                                ) -> None:
    if content == "BOX_NAN":
        content = _box_frame().replace('"x0": ', '"x0": NaN, "xx": ', 1)
    elif content == "BOX_INVERTED":
        content = _box_frame(x1=-5.0)
    elif content == "BOX_MISSING":
        obj = entries()[3][0]
        del obj["bounding_box"]["z1"]
        content = json.dumps([obj])
    elif content == "BOX_BOOL":
        content = _box_frame(x0=True)
    elif content == "DUPLICATE":
        content = json.dumps([entries()[3][0], entries()[3][0]])
    folder, bad = _broken(tmp_path, content)
    with pytest.raises(RecordingError) as info:
        # Strict: duplicated detections are refused (else merged, test_kit_quirks.py).
        read_kit_take(folder, strict=True)
    msg = str(info.value)
    assert str(bad) in msg and place in msg and "\n" not in msg


def test_folder_errors(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="no such folder"):
        read_kit_take(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(RecordingError, match="no frame_"):
        read_kit_take(tmp_path / "empty")
    folder = write_take(tmp_path / "dup")
    (folder / "3d_objects" / "frame_007.json").write_text("[]")
    with pytest.raises(RecordingError, match="frame number 7"):
        read_kit_take(folder)


def test_ground_truth_segments(tmp_path: Path) -> None:
    truth = read_kit_ground_truth(write_truth(tmp_path / "gt.json"))
    right = truth["right"]
    assert len(right) == (len(RIGHT_TRUTH) - 1) // 2
    assert right[3] == TruthSegment(55, 80, "pour", 6, 6, "bottle_1")
    assert right[0].object_index is None and right[-1].end == 200
    assert [s.action for s in truth["left"]] == ["idle", "approach", "hold", "retreat", "idle"]
    assert truth_episodes(right) == [(15, 125, "pour"), (130, 180, "pick_and_place")]
    assert truth_episodes(truth["left"]) == [(30, 105, "hold")]
    assert len(LEFT_TRUTH) == 11


def test_main_action_rules() -> None:
    def seg(a: str, s: int, e: int) -> TruthSegment:
        return TruthSegment(s, e, a, 0, None, None)

    segs = [seg("approach", 0, 10), seg("lift", 10, 20), seg("stir", 20, 60),
            seg("cut", 60, 70), seg("place", 70, 80)]
    assert main_action_from_segments(segs, 0, 80) == "stir"
    assert main_action_from_segments(segs, 58, 80) == "cut"
    assert main_action_from_segments(segs, 0, 20) == "pick_and_place"
    assert main_action_from_segments([seg("hold", 0, 9)], 0, 9) == "hold"
    assert main_action_from_segments([seg("approach", 0, 9)], 0, 9) is None
    # a retreat followed by a new approach starts a new episode even without idle
    assert truth_episodes([seg("approach", 0, 5), seg("lift", 5, 9), seg("retreat", 9, 12),
                           seg("approach", 12, 15), seg("hold", 15, 30)]) == [
        (0, 12, "pick_and_place"), (12, 30, "hold")]


@pytest.mark.parametrize(("doc", "place"), [
    ({"right_hand": [0, [0, None, None]]}, "right_hand"),
    ({"right_hand": [0, [0, None, None], 0]}, "right_hand[2]"),
    ({"right_hand": [0, [99, None, None], 5]}, "right_hand[1][0]"),
    ({"right_hand": [0, [1, "x", None], 5]}, "right_hand[1][1]"),
    ({"right_hand": [0, [1, 2], 5]}, "right_hand[1]"),
    ({"head": [0, [1, 2, None], 5]}, "(top level)"),
    ([1, 2], "(top level)"),
])
def test_broken_ground_truth(tmp_path: Path, doc: object, place: str) -> None:
    path = tmp_path / "gt.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(EsecError) as info:
        read_kit_ground_truth(path)
    assert str(path) in str(info.value) and place in str(info.value)
