"""Outputs of the command line: every output path is checked before the work (one error
line, exit status 2, nothing written), a missing folder above an output is an error for
every command, several files land all or none, and nothing is replaced without --force."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from esec.cli import main
from esec.fileio import all_or_nothing, atomic_write_text
from test_kit_synth import entries, write_take, write_truth


def _one_error(capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("esec: error: "), err
    for needle in needles:
        assert needle in lines[0], err
    return lines[0]


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three recordings of each of two actions (enough for --cv with 2 per class)."""
    out = tmp_path_factory.mktemp("outputs") / "data"
    assert main(["simulate", "--out", str(out), "--per-class", "3", "--seed", "0",
                 "--actions", "push,chop"]) == 0
    return out


def test_a_report_path_that_is_a_folder_is_refused_before_the_run(
        small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "rep").mkdir()
    (tmp_path / "f.json").write_text("{}")
    before = _files(tmp_path)
    capsys.readouterr()
    assert main(["evaluate", str(small), "--cv", "2", "--workers", "1",
                 "--report", str(tmp_path / "rep")]) == 2
    _one_error(capsys, "--report", "rep: is a folder")
    assert main(["evaluate", str(small), "--cv", "2", "--workers", "1",
                 "--report", str(tmp_path / "f.json" / "r.md")]) == 2
    _one_error(capsys, "--report", "f.json is a file, not a folder")
    assert _files(tmp_path) == before  # no figures without their report


@pytest.mark.parametrize(("args", "needle"), [
    (["convert", "TAKE", "--from", "kit-bimanual", "--out", "f.json"],
     "--out f.json: is a file; expected a folder"),
    (["simulate", "--out", "f.json/sub", "--per-class", "1"],
     "--out f.json/sub: f.json is a file, not a folder"),
    (["cluster", "--plot", "f.json/x.png"], "--plot f.json/x.png: f.json is a file"),
    (["theory", "--out", "f.json/t.md"], "--out f.json/t.md: f.json is a file"),
    (["view", "REC", "--out", "f.json/v.html"], "--out f.json/v.html: f.json is a file"),
])
def test_an_output_under_a_file_is_one_error_line(
        args: list[str], needle: str, small: Path, tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    Path("f.json").write_text("{}")
    take = write_take(tmp_path / "takes" / "take_a")
    rec = small / "push" / "push_000.json"
    before = _files(tmp_path)
    capsys.readouterr()
    argv = [str(take) if a == "TAKE" else str(rec) if a == "REC" else a for a in args]
    assert main(argv) == 2
    _one_error(capsys, needle)
    assert _files(tmp_path) == before


def test_a_theory_page_that_cannot_be_written_is_refused_first(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):  # root writes anywhere: /proc refuses everyone
            locked = Path("/proc")
        assert main(["theory", "--out", str(locked / "t.md")]) == 2
        _one_error(capsys, f"--out {locked / 't.md'}: cannot write in {locked}")
    finally:
        (tmp_path / "locked").chmod(0o700)


def test_a_full_standard_output_is_one_error_line() -> None:
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "esec", "library", "show", "push",
                               "--esec"], stdout=full, stderr=subprocess.PIPE, text=True,
                              timeout=120, stdin=subprocess.DEVNULL)
    assert proc.returncode == 2
    assert proc.stderr == ("esec: error: cannot write to standard output: No space left on "
                           "device\n")


def test_a_missing_folder_above_an_output_is_an_error_for_every_command(
        small: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "no" / "such"
    rec = small / "push" / "push_000.json"
    assert main(["view", str(rec), "--out", str(missing / "v.html")]) == 2
    _one_error(capsys, f"no such folder {missing}")
    assert main(["simulate", "--out", str(missing / "data"), "--per-class", "1"]) == 2
    _one_error(capsys, f"no such folder {missing}")
    assert main(["cluster", "--plot", str(missing / "tree.png")]) == 2
    _one_error(capsys, f"no such folder {missing}")
    assert not (tmp_path / "no").exists()
    # The output folder itself is made: the folder above it exists.
    assert main(["simulate", "--out", str(tmp_path / "new"), "--per-class", "1",
                 "--actions", "push"]) == 0
    assert (tmp_path / "new" / "push" / "push_000.json").is_file()


def test_convert_writes_nothing_when_one_take_is_bad(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    takes = tmp_path / "fake"
    write_take(takes / "take_a")
    frames = entries()
    write_take(takes / "take_b", frames)
    bad = takes / "take_b" / "3d_objects" / "frame_3.json"
    bad.write_text(bad.read_text().replace('"x0": ', '"x0": NaN, "xx": ', 1))
    out = tmp_path / "conv_fake"
    assert main(["convert", str(takes), "--from", "kit-bimanual", "--out", str(out)]) == 2
    _one_error(capsys, str(bad), "bounding_box.x0", "NaN")
    assert not out.exists() or _files(out) == set()


def _kit(root: Path, subject: int) -> Path:
    take = write_take(root / f"subject_{subject}" / "task_1_k_cooking" / "take_0")
    write_truth(root.parent / "gt" / f"subject_{subject}" / "task_1_k_cooking" / "take_0.json")
    return take


def test_converted_names_are_the_takes_own_and_never_replace_silently(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    data = tmp_path / "data"
    take2 = _kit(data, 2)
    _kit(data, 3)
    gt = tmp_path / "gt"
    merged = tmp_path / "ep_merge"
    for subject in ("subject_2", "subject_3"):  # one subject at a time into one folder
        assert main(["convert", str(data / subject), "--from", "kit-bimanual", "--episodes",
                     "--ground-truth", str(gt), "--out", str(merged)]) == 0
    capsys.readouterr()
    pour = sorted(p.name for p in (merged / "pour").iterdir())
    assert pour == ["subject_2_task_1_k_cooking_take_0_right_0.json",
                    "subject_3_task_1_k_cooking_take_0_right_0.json"]
    # Both subjects in one run: the same names, no collision.
    once = tmp_path / "once"
    assert main(["convert", str(data), "--from", "kit-bimanual", "--episodes",
                 "--ground-truth", str(gt), "--out", str(once)]) == 0
    assert _files(once) == _files(merged)
    capsys.readouterr()  # its notes of the reader's repairs
    # Again into the same folder: refused, untouched; --force replaces.
    stamp = {p: p.stat().st_mtime_ns for p in merged.rglob("*.json")}
    assert main(["convert", str(data / "subject_3"), "--from", "kit-bimanual", "--episodes",
                 "--ground-truth", str(gt), "--out", str(merged)]) == 2
    _one_error(capsys, f"--out {merged}: would replace", "subject_3", "--force")
    assert {p: p.stat().st_mtime_ns for p in merged.rglob("*.json")} == stamp
    assert main(["convert", str(data / "subject_3"), "--from", "kit-bimanual", "--episodes",
                 "--ground-truth", str(gt), "--out", str(merged), "--force"]) == 0
    # One take, given by a relative path: the working folder is not in the name.
    monkeypatch.chdir(take2.parent)
    assert main(["convert", "take_0", "--from", "kit-bimanual", "--out", str(tmp_path / "o")]
                ) == 0
    assert _files(tmp_path / "o") == {"subject_2_task_1_k_cooking_take_0.json"}
    # Outside the KIT layout: the take's own folder name, as a single take or in a folder.
    fake = tmp_path / "u" / "fake"
    write_take(fake / "take_a")
    monkeypatch.chdir(tmp_path / "u")
    assert main(["convert", "fake/take_a", "--from", "kit-bimanual", "--out", "one"]) == 0
    assert main(["convert", "fake", "--from", "kit-bimanual", "--out", "all"]) == 0
    assert _files(Path("one")) == _files(Path("all")) == {"take_a.json"}


def test_simulate_refuses_a_folder_that_holds_a_data_set(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "my_data"
    assert main(["simulate", "--out", str(out), "--per-class", "2", "--seed", "0",
                 "--actions", "push"]) == 0
    first = {p: p.read_bytes() for p in out.rglob("*.json")}
    capsys.readouterr()
    assert main(["simulate", "--out", str(out), "--per-class", "1", "--seed", "9",
                 "--actions", "push"]) == 2
    _one_error(capsys, f"--out {out}: folder is not empty", "--force")
    assert {p: p.read_bytes() for p in out.rglob("*.json")} == first
    assert main(["simulate", "--out", str(out), "--per-class", "1", "--seed", "9",
                 "--actions", "push", "--force"]) == 0
    assert (out / "push" / "push_000.json").read_bytes() != first[out / "push" / "push_000.json"]


def test_all_or_nothing_lands_every_file_or_none(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError), all_or_nothing():
        atomic_write_text(tmp_path / "a.txt", "a")
        atomic_write_text(tmp_path / "sub" / "deeper" / "b.txt", "b")
        assert not (tmp_path / "a.txt").exists()  # not in place before the end
        raise RuntimeError("half-way")
    assert _files(tmp_path) == set()  # no file, no temporary, no folder made for them
    with all_or_nothing():
        atomic_write_text(tmp_path / "a.txt", "a")
        atomic_write_text(tmp_path / "sub" / "b.txt", "b")
    assert _files(tmp_path) == {"a.txt", "sub", "sub/b.txt"}
    assert (tmp_path / "sub" / "b.txt").read_text() == "b"
