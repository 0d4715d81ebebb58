"""Data set folders as users keep them: notes and other programs' JSON beside the
recordings are skipped and named (never silently, --strict refuses them), a malformed
recording stays an error, and the per-file commands go on past a bad file."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import pytest

from esec.cli import main
from esec.errors import DatasetError, RecordingError, SkippedFileWarning
from esec.recording import dataset_files, dataset_paths, not_a_recording, read_dataset
from esec.sim import simulate_dataset

ACTIONS = ("push", "take_down")


@pytest.fixture(scope="module")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("sim")
    simulate_dataset(root, 2, seed=5, noise="none", actions=ACTIONS, show_progress=False)
    return root


@pytest.fixture
def cluttered(simulated: Path, tmp_path: Path) -> Path:
    """The simulated set with what a user's folder also holds: notes, a list, the JSON an
    esec command wrote."""
    root = tmp_path / "ds"
    shutil.copytree(simulated, root)
    (root / "notes.json").write_text(json.dumps({"camera": "zed", "takes": 4}))
    (root / "push" / "ids.json").write_text("[1, 2, 3]")
    (root / "take_down" / "chain.json").write_text(json.dumps({"format": "esec.chain/1"}))
    return root


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_plainly_foreign_json_is_skipped_with_its_reason(cluttered: Path) -> None:
    files = dataset_files(cluttered)
    assert {p.name for p, _ in files.skipped} == {"notes.json", "ids.json", "chain.json"}
    assert len(files.recordings) == 4 and all(p.parent.name in ACTIONS
                                              for p in files.recordings)
    why = dict((p.name, w) for p, w in files.skipped)
    assert "neither" in why["notes.json"] and "list" in why["ids.json"]
    assert "esec.chain/1" in why["chain.json"]
    note = files.skipped_note(cluttered)
    assert note.startswith(f"{cluttered}: skipped 3 files that are not recordings: ")
    assert "push/ids.json" in note


def test_dataset_paths_warns_of_every_skip(cluttered: Path) -> None:
    with pytest.warns(SkippedFileWarning, match="notes.json"):
        paths = dataset_paths(cluttered)
    assert len(paths) == 4
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (cluttered / "notes.json").unlink()
        (cluttered / "push" / "ids.json").unlink()
        (cluttered / "take_down" / "chain.json").unlink()
        assert dataset_paths(cluttered) == paths  # nothing skipped: no warning


def test_a_broken_recording_is_not_skipped(tmp_path: Path, simulated: Path) -> None:
    # Frames but no format, a wrong recording version, broken JSON: the user meant a
    # recording, so the reader reports what is wrong instead of passing over it.
    for text in ('{"frames": []}', '{"format": "esec.recording/9"}', '{"format": '):
        f = tmp_path / "r.json"
        f.write_text(text)
        assert not_a_recording(f) is None
    root = tmp_path / "ds"
    shutil.copytree(simulated, root)
    (root / "push" / "broken.json").write_text('{"frames": []}')
    with pytest.raises(RecordingError, match=r"broken\.json"):
        read_dataset(root)


def test_a_folder_of_only_foreign_json_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "a.json").write_text("{}")
    with pytest.raises(DatasetError, match=r"skipped 1 file that is not a recording: a.json"
                       r".*no recordings left"):
        dataset_files(tmp_path)


def test_training_goes_on_and_names_the_skipped_files_once(
        cluttered: Path, capsys: pytest.CaptureFixture[str]) -> None:
    query = sorted((cluttered / "push").glob("push_*.json"))[0]
    code, out, err = _run(capsys, "classify", str(query), "--train", str(cluttered),
                          "--workers", "1")
    assert code == 0 and out.startswith(f"{query}: push")
    lines = [ln for ln in err.splitlines() if "skipped" in ln]
    assert len(lines) == 1 and lines[0].startswith("esec: warning: ")
    code, out, err = _run(capsys, "classify", str(query), "--train", str(cluttered),
                          "--workers", "1", "--strict")
    assert code == 2 and out == ""
    assert err.strip().endswith("--strict refuses them") and len(err.splitlines()) == 1


def test_validate_takes_a_folder(cluttered: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _run(capsys, "validate", str(cluttered))
    assert code == 0
    assert len(out.splitlines()) == 4 and all(": ok (" in ln for ln in out.splitlines())
    assert "skipped 3 files" in err
    code, _, err = _run(capsys, "validate", "--strict", str(cluttered))
    assert code == 2 and "--strict refuses them" in err


def test_classify_and_predict_go_on_past_a_bad_file(
        simulated: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "esec.recording/1"}')
    good = sorted((simulated / "take_down").glob("*.json"))[0]
    code, out, err = _run(capsys, "classify", str(bad), str(good), "--train", str(simulated),
                          "--workers", "1")
    assert code == 2
    assert out.startswith(f"{good}: take_down") and str(bad) not in out
    assert err.count("esec: error:") == 1 and f"{bad}: fps: missing" in err
    code, out, _ = _run(capsys, "predict", str(good), str(bad), str(good), "--train",
                        str(simulated), "--workers", "1", "--rule", "thesis", "--json")
    doc = json.loads(out)
    assert code == 2 and [d["file"] for d in doc] == [str(good), str(bad), str(good)]
    assert set(doc[1]) == {"file", "error"} and "fps" in doc[1]["error"]
    assert doc[0]["label"] == doc[2]["label"] == "take_down"
    # Every file bad: the error lines are the whole answer, nothing on stdout.
    code, out, err = _run(capsys, "classify", str(bad), "--train", str(simulated),
                          "--workers", "1", "--json")
    assert code == 2 and out == "" and err.count("esec: error:") == 1
