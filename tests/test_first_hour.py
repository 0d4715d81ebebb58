"""A new user's first hour: mistakes in a hand-written recording are caught (warnings,
errors with --strict) and the chain is told in words."""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

import pytest

from esec.cli import main
from esec.fileio import atomic_write_text
from esec.params import ROBUST, Params
from esec.recording.plausibility import CONTACT_TOLERANCE, read_recording_checked
from hand_built import put_on_top_doc, write_doc


def run(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _warnings(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("esec: warning: ")]


def test_a_correct_recording_raises_no_warning(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    path = write_doc(put_on_top_doc(), tmp_path / "ok.json")
    assert read_recording_checked(path)[1] == []
    code, out, err = run(capsys, "validate", "--strict", path)
    assert code == 0 and err == ""
    assert out == f"{path}: ok (71 frames, 4 objects, 10 fps)\n"


def _near_miss(doc: dict[str, Any]) -> dict[str, Any]:
    doc["objects"][0] = {"id": "hand", "rol": "hand"}
    doc["lable"] = doc.pop("label")
    return doc


def _small_hand(doc: dict[str, Any]) -> dict[str, Any]:
    """The hand's box 1 cm smaller on every side (a VR controller's collider, newuser8)."""
    for frame in doc["frames"]:
        box = frame["objects"]["hand"]["box"]
        frame["objects"]["hand"]["box"] = [*(c + 0.01 for c in box[:3]),
                                           *(c - 0.01 for c in box[3:])]
    return doc


def _docked_small_hand(doc: dict[str, Any]) -> dict[str, Any]:
    """The small hand resting on a still stand at the start (newuser9: one touch of a still
    object kept the warning silent while the carried cube stayed 1 cm off)."""
    doc = _small_hand(doc)
    h = doc["frames"][0]["objects"]["hand"]["box"]
    stand = [h[0], h[1], h[2] - 0.05, h[3], h[4], h[2]]  # just under the hand at frame 0
    doc["objects"].append({"id": "stand"})
    for frame in doc["frames"]:
        frame["objects"]["stand"] = {"box": stand}
    return doc


def _hand_unseen(doc: dict[str, Any]) -> dict[str, Any]:
    """The hand declared but written under another id in the frames (newuser8)."""
    for frame in doc["frames"]:
        frame["objects"]["Hand"] = frame["objects"].pop("hand")
    doc["objects"].append({"id": "Hand"})
    return doc


@pytest.mark.parametrize(("mistake", "doc", "needles"), [
    ("mm labelled m", put_on_top_doc(scale=1000.0),
     [("units", "look like millimetres; write them in metres (divide by 1000)")]),
    # A VR engine's centimetres (newuser8: the warning said divide by 1000).
    ("cm labelled m", put_on_top_doc(scale=100.0),
     [("units", "look like centimetres; write them in metres (divide by 100)")]),
    ("y-up declared +z", put_on_top_doc(y_up=True),
     [("up", "declared '+z'"), ("up", "is up '+y'?")]),
    ("fps 20, frames 1/10 s apart", put_on_top_doc(fps=20.0),
     [("fps", "fps 20 means frames 0.05 s apart, but frame times are 0.1 s apart")]),
    # A 12 Hz label on a 10 Hz capture (cf. 100 Hz on 120 Hz motion capture, newuser6).
    ("fps 12, frames 1/10 s apart", put_on_top_doc(fps=12.0),
     [("fps", "fps 12 means frames 0.08333 s apart, but frame times are 0.1 s apart")]),
    ("times in milliseconds", put_on_top_doc(time_scale=1000.0),
     [("frames[].t", "look like milliseconds")]),
    ("hand box 1 cm small", _small_hand(put_on_top_doc()),
     [("objects[0]", "the hand 'hand' touches no object in any frame (closest: 'cube_a', "
                     "10.0 mm")]),
    ("hand box 1 cm small, docked on a stand", _docked_small_hand(put_on_top_doc()),
     [("objects[0]", "the hand 'hand' touches only objects that keep still, while 'cube_a' "
                     "moves")]),
    ("hand in no frame", _hand_unseen(put_on_top_doc()),
     [("objects[0]", "the hand 'hand' is in no frame")]),
    ("near-miss field names", _near_miss(put_on_top_doc()),
     [("objects[0].rol", "did you mean 'role'?"), ("lable", "did you mean 'label'?")]),
])
def test_each_mistake_is_one_warning_line_and_strict_makes_it_exit_2(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], mistake: str,
        doc: dict[str, Any], needles: list[tuple[str, str]]) -> None:
    path = write_doc(doc, tmp_path / "r.json")
    code, out, err = run(capsys, "validate", path)
    assert code == 0 and out.startswith(f"{path}: ok (")
    lines = _warnings(err)
    places = {n[0] for n in needles}
    assert len(lines) == len(places), err
    for place, text in needles:
        assert any(line.startswith(f"esec: warning: {path}: {place}: ") and text in line
                   for line in lines), (mistake, err)
    # Shown once by every command that reads the file, not once per use.
    code, _, err = run(capsys, "extract", path, "--json")
    assert code == 0 and len(_warnings(err)) == len(places)
    # --strict: one error line naming the file and the place, exit status 2.
    for argv in (["validate", "--strict", path], ["extract", "--strict", path],
                 ["explain", "--strict", path]):
        code, out, err = run(capsys, *argv)
        assert code == 2 and out == "" and err.count("\n") == 1, argv
        assert err.startswith(f"esec: error: {path}: ") and "[--strict]" in err


def test_unknown_fields_far_from_known_ones_stay_silent(tmp_path: Path) -> None:
    doc = put_on_top_doc()
    doc["producer"] = {"name": "my tracker"}
    doc["objects"][2]["mass"] = 0.1
    doc["frames"][0]["confidence"] = 0.9
    assert read_recording_checked(write_doc(doc, tmp_path / "r.json"))[1] == []


def test_explain_tells_put_on_top_in_order(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    path = write_doc(put_on_top_doc(), tmp_path / "pot.json")
    code, out, _ = run(capsys, "explain", path)
    assert code == 0
    sentences = re.findall(r"^column \d+, frame (\d+): (.*)$", out, flags=re.M)
    events = ["the hand touches cube_a", "the hand lifts cube_a off table",
              "the hand puts cube_a on cube_b", "the hand releases cube_a"]
    where = [next(k for k, (_, s) in enumerate(sentences) if e in s) for e in events]
    assert where == sorted(where) and len(set(where)) == 4, out
    frames = [int(sentences[k][0]) for k in where]
    # touch at frame 10, lift once the cube moves (frame 20 on), placing at 50, release
    # once the hand rises (frame 60 on): the recording's own key frames.
    assert frames[0] == 10 and 20 <= frames[1] <= 25 and 50 <= frames[2] <= 52
    assert 60 <= frames[3] <= 65
    assert "legend:" in out and "T    touching" in out and "To   on top, touching" in out
    assert "tn 1,G T→N" in out  # the changed rows are listed under their sentence


def test_extract_json_carries_the_changed_rows(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    path = write_doc(put_on_top_doc(), tmp_path / "pot.json")
    code, out, _ = run(capsys, "extract", path, "--json")
    assert code == 0
    doc = json.loads(out)
    assert len(doc["changes"]) == len(doc["columns"])
    assert doc["changes"][0]["rows"] == []
    lift = next(c for c in doc["changes"] if "lifts" in c["sentence"])
    assert {"row": "tn:1,G", "from": "T", "to": "N"} in lift["rows"]
    assert lift["frame"] == doc["frames"][lift["column"] - 1]
    _, text, _ = run(capsys, "extract", path, "--explain")
    assert "the hand puts cube_a on cube_b" in text
    _, plain, _ = run(capsys, "extract", path)
    assert "legend:" in plain and "puts" not in plain


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o077, 0o600)])
def test_written_files_follow_the_umask(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                        umask: int, mode: int) -> None:
    old = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
        assert main(["simulate", "--out", str(tmp_path / "ds"), "--per-class", "1",
                     "--actions", "push"]) == 0
        assert main(["theory", "--out", str(tmp_path / "theory.md")]) == 0
        assert main(["cluster", "--plot", str(tmp_path / "tree.svg")]) == 0
    finally:
        os.umask(old)
    capsys.readouterr()
    files = [tmp_path / "a.txt", tmp_path / "ds" / "push" / "push_000.json",
             tmp_path / "theory.md", tmp_path / "tree.svg"]
    for f in files:
        assert stat.S_IMODE(f.stat().st_mode) == mode, f


@pytest.mark.parametrize(("name", "magic"), [("t.png", b"\x89PNG"), ("t.pdf", b"%PDF"),
                                             ("t.svg", b"<?xml")])
def test_plot_format_follows_the_extension(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                           name: str, magic: bytes) -> None:
    assert main(["cluster", "--plot", str(tmp_path / name)]) == 0
    assert (tmp_path / name).read_bytes().startswith(magic)


def test_an_unknown_plot_extension_is_refused_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "cluster", "--plot", tmp_path / "t.jpg")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "--plot" in err and "'.jpg'" in err and ".png, .pdf, .svg" in err
    assert not (tmp_path / "t.jpg").exists()


def test_view_shows_the_warnings_once_and_strict_writes_nothing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_doc(put_on_top_doc(scale=1000.0), tmp_path / "mm.json")
    page = tmp_path / "page.html"
    code, out, err = run(capsys, "view", path, "--out", page)
    assert code == 0 and page.exists() and out == f"wrote {page}\n"
    lines = _warnings(err)
    assert len(lines) == 1 and lines[0].startswith(f"esec: warning: {path}: units: ")
    page.unlink()
    code, out, err = run(capsys, "view", "--strict", path, "--out", page)
    assert code == 2 and out == "" and not page.exists()
    assert err.startswith(f"esec: error: {path}: units: ") and err.count("\n") == 1


def test_a_truncated_file_is_called_truncated(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    whole = write_doc(put_on_top_doc(), tmp_path / "whole.json").read_text()
    for cut, name in ((whole.index('"label"') + 4, "in_a_string.json"),
                      (whole.rindex("]") - 1, "after_a_number.json")):
        path = tmp_path / name
        path.write_text(whole[:cut])
        code, out, err = run(capsys, "validate", path)
        assert code == 2 and out == "" and err.count("\n") == 1
        assert err.startswith(f"esec: error: {path}: line ") and "truncated?" in err
        # The sentence is whole (json's own "Unterminated string starting at" is not).
        assert not err.rstrip().endswith(" at"), err
        if name == "in_a_string.json":
            assert err.rstrip().endswith("a string that begins here is never closed")
    # A file that is no JSON at all (a CSV export, say) is told where other layouts go.
    csv = tmp_path / "boxes.csv"
    csv.write_text("frame,id,x0,y0,z0,x1,y1,z1\n0,hand,0,0,0,1,1,1\n")
    code, _, err = run(capsys, "validate", csv)
    assert code == 2 and err.count("\n") == 1
    assert "invalid JSON" in err and "not a JSON document" in err and "--from" in err
    # An error in the middle of a file is not called a truncation.
    broken = tmp_path / "broken.json"
    broken.write_text(whole.replace('"fps"', '"fps" "', 1))
    code, _, err = run(capsys, "validate", broken)
    assert code == 2 and "invalid JSON" in err and "(truncated?)" not in err


def test_json_numbers_carry_no_binary_noise(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    path = write_doc(put_on_top_doc(), tmp_path / "r.json")
    code, out, _ = run(capsys, "classify", path, "--library", "--json")
    assert code == 0
    numbers = re.findall(r"\d+\.\d+(?:e-?\d+)?", out)
    assert numbers and all(len(n.split(".")[1].split("e")[0]) <= 12 for n in numbers)


def test_workers_must_be_positive_and_a_fraction_threshold_warns(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "evaluate", tmp_path, "--workers", "0")
    assert code == 2 and out == "" and "--workers" in err
    code, out, err = run(capsys, "cluster", "--online", "--threshold", "0.5", "--json")
    assert code == 0 and json.loads(out)["clusters"]
    assert _warnings(err) == ["esec: warning: --threshold 0.5 is read as 0.5 % similarity; "
                              "for 50 % write --threshold 50"]


def test_the_contact_warning_uses_the_default_contact_tolerance() -> None:
    assert CONTACT_TOLERANCE == Params().contact_tolerance == ROBUST.contact_tolerance


def test_the_contact_warning_follows_the_contact_tolerance_given(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # newuser9: with the tolerance the warning itself suggests, it still warned.
    path = write_doc(_small_hand(put_on_top_doc()), tmp_path / "r.json")
    code, _, err = run(capsys, "validate", path)
    assert code == 0 and "touches no object" in err
    for argv in (["validate", path], ["extract", path, "--json"]):
        code, _, err = run(capsys, *argv, "--param", "contact_tolerance=0.015")
        assert code == 0 and "touches" not in err, (argv, err)
