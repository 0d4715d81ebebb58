"""The thesis' results format (Fig. 5.6): parsing, names, path tails and bad input."""

from __future__ import annotations

from pathlib import Path

import pytest

from esec.errors import StudyError
from esec.study import SceneCatalogue, action_key, display_name, read_results_dir
from esec.study.results import format_line, parse_line
from study_helpers import write_scene


@pytest.fixture()
def catalogue(tmp_path: Path) -> SceneCatalogue:
    root = tmp_path / "scenes"
    write_scene(root, "chop/2018-07-06_15-46-16.recording.json", "chop", 3.0)
    write_scene(root, "put_on_top/a.json", "put_on_top", 3.0)
    write_scene(root, "push/a.json", "push", 3.0)
    return SceneCatalogue(root)


THESIS_LINE = ("ANSWER: correct: yes, time: 13.827798, guess: Chop, action: Chop, "
               "file: exp/chop/2018-07-06_15-46-16.recording.json")


def test_thesis_line_parses(catalogue: SceneCatalogue) -> None:
    t = parse_line(THESIS_LINE, catalogue, "p7", 0)
    assert (t.participant, t.scene, t.action, t.guess, t.time, t.correct) == (
        "p7", "chop/2018-07-06_15-46-16.recording.json", "chop", "chop", 13.827798, True)
    assert format_line(t) == THESIS_LINE.replace("exp/chop/", "chop/")


def test_names_compare_without_case_spaces_or_underscores(catalogue: SceneCatalogue) -> None:
    assert action_key("Put on top") == action_key("put_on_top") == action_key("PUT ON-TOP")
    assert display_name("put_on_top") == "Put on top"
    t = parse_line("ANSWER: correct: no, time: 1.5, guess: PUT ON TOP, action: push, "
                   "file: a/push/a.json", catalogue, "p", 3)
    assert (t.guess, t.action, t.scene, t.correct, t.index) == (
        "put_on_top", "push", "push/a.json", False, 3)


@pytest.mark.parametrize(("line", "message"), [
    ("ANSWER: correct: yes, time: fast, guess: Chop, action: Chop, file: chop/x.json",
     "time: expected seconds"),
    ("correct: yes, time: 1.0, guess: Chop, action: Chop", "expected 'ANSWER: correct"),
    ("ANSWER: correct: maybe, time: 1.0, guess: Chop, action: Chop, file: push/a.json",
     "correct: expected yes or no"),
    ("ANSWER: correct: yes, time: 1.0, guess: Stir, action: Chop, "
     "file: chop/2018-07-06_15-46-16.recording.json", "guess: unknown action 'Stir'"),
    ("ANSWER: correct: no, time: 1.0, guess: Chop, action: Fold, file: push/a.json",
     "action: unknown action 'Fold'"),
    ("ANSWER: correct: yes, time: 1.0, guess: Push, action: Push, file: exp/push/zzz.json",
     "not found under"),
    ("ANSWER: correct: yes, time: 1.0, guess: Push, action: Push, file: a.json",
     "matches 2 scenes"),
    ("ANSWER: correct: yes, time: 1.0, guess: Chop, action: Chop, file: push/a.json",
     "is a Push scene"),
    ("ANSWER: correct: yes, time: 1.0, guess: Chop, action: Push, file: push/a.json",
     "differ"),
    ("ANSWER: correct: yes, time: nan, guess: Push, action: Push, file: push/a.json",
     "time: expected seconds"),
])
def test_bad_line_names_file_and_line(
    catalogue: SceneCatalogue, tmp_path: Path, line: str, message: str
) -> None:
    folder = tmp_path / "results"
    folder.mkdir()
    good = THESIS_LINE
    (folder / "p1.txt").write_text(f"{good}\n\n{line}\n{good}\n")
    with pytest.raises(StudyError) as err:
        read_results_dir(folder, catalogue)
    text = str(err.value)
    assert text.startswith(f"{folder / 'p1.txt'}:3: ")
    assert message in text
    assert "\n" not in text


def test_bad_participant_file_name(catalogue: SceneCatalogue, tmp_path: Path) -> None:
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "-x.txt").write_text(THESIS_LINE + "\n")
    with pytest.raises(StudyError, match="participant id '-x'"):
        read_results_dir(folder, catalogue)


def test_empty_results_folder(catalogue: SceneCatalogue, tmp_path: Path) -> None:
    (tmp_path / "none").mkdir()
    with pytest.raises(StudyError, match="no results files"):
        read_results_dir(tmp_path / "none", catalogue)
