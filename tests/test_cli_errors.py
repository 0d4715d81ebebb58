"""The command line on bad input: exit status 2, one line on stderr naming the file and the
place, never a traceback (`esec validate`, run as a real process)."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from esec.errors import (
    ChainError,
    DatasetError,
    LimitError,
    ParameterError,
    RecordingError,
    StudyError,
)

FIXTURES = Path(__file__).parent / "fixtures"
GOOD = FIXTURES / "put_on_top.json"


def esec(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "esec", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=60,
        stdin=subprocess.DEVNULL,
    )


def assert_one_error_line(proc: subprocess.CompletedProcess[str], *fragments: str) -> str:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in lines[0]
    return lines[0]


def test_validate_good_file() -> None:
    proc = esec("validate", GOOD)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == f"{GOOD}: ok (3 frames, 5 objects, 2 fps)\n"
    assert proc.stderr == ""


@pytest.mark.parametrize(
    ("name", "path"),
    [("nan_box.json", "frames[1].objects.c2.box[3]"), ("broken_syntax.json", "line 2, column 15")],
)
def test_validate_bad_fixture(name: str, path: str) -> None:
    line = assert_one_error_line(esec("validate", FIXTURES / name), str(FIXTURES / name), path)
    assert line.startswith("esec: error: ")
    assert esec("validate", FIXTURES / name).stdout == ""


def test_validate_bad_path_in_frames(tmp_path: Path) -> None:
    doc = json.loads(GOOD.read_text())
    doc["frames"][2]["objects"]["c2a"]["box"][3] = 0.0  # xmax below xmin
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    assert_one_error_line(
        esec("validate", bad),
        f"{bad}: frames[2].objects.c2a.box[3]: ",
        "xmax 0.0 is below xmin 0.1",
    )


def test_validate_many_files_reports_each(tmp_path: Path) -> None:
    missing = tmp_path / "missing.json"
    proc = esec("validate", GOOD, missing, GOOD)
    line = assert_one_error_line(proc, str(missing), "no such file")
    assert line == f"esec: error: {missing}: no such file"
    assert proc.stdout.splitlines() == [f"{GOOD}: ok (3 frames, 5 objects, 2 fps)"] * 2


def test_validate_directory_and_not_gzip(tmp_path: Path) -> None:
    # A folder is a data set: an empty one has no recordings to check.
    assert_one_error_line(esec("validate", tmp_path), str(tmp_path), "no recordings")
    fake = tmp_path / "r.json.gz"
    fake.write_text(GOOD.read_text())
    assert_one_error_line(esec("validate", fake), str(fake), "not a valid gzip file")


def test_validate_without_files_is_a_usage_error() -> None:
    assert_one_error_line(esec("validate"), "error:", "RECORDING")


def test_unknown_option_is_one_line() -> None:
    assert_one_error_line(esec("validate", "--frobnicate", GOOD), "--frobnicate")


def test_a_bad_file_in_a_training_folder_read_by_worker_processes_is_one_line(
    tmp_path: Path,
) -> None:
    # A data set of more than a few recordings is read by worker processes; the error a
    # worker raises must cross back intact (it used to end in a pickling traceback).
    train = tmp_path / "train" / "put_on_top"
    train.mkdir(parents=True)
    for k in range(5):
        (train / f"good_{k}.json").write_text(GOOD.read_text())
    (train / "zz_nan.json").write_text((FIXTURES / "nan_box.json").read_text())
    proc = esec("classify", GOOD, "--train", tmp_path / "train", "--workers", "2")
    assert_one_error_line(proc, "zz_nan.json", "NaN")


def test_errors_survive_pickling() -> None:
    for err in (RecordingError("a.json", "frames[3].t", "expected a number"),
                LimitError("b.json", "", "too deep"), StudyError("s.csv", 4, "bad row"),
                ParameterError("x: bad"), ChainError("c: bad"), DatasetError("d: bad")):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err)
        assert vars(back) == vars(err)
