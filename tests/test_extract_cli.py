"""``esec extract``: the table, the JSON form, the SEC, and one-line errors with status 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from esec.chain import ROW_LABELS, extraction_from_recording
from esec.cli import main
from esec.params import Params
from esec.recording import read_recording

EXAMPLES = Path(__file__).resolve().parents[1] / "src" / "esec" / "data" / "examples"
EXAMPLE = EXAMPLES / "put_on_top.json"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    # The example's known answers are those of the printed rules (the thesis profile).
    code = main([*argv, "--profile", "thesis"])
    out, err = capsys.readouterr()
    return code, out, err


def test_table_has_rows_columns_and_roles(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "extract", str(EXAMPLE))
    assert code == 0 and err == ""
    assert "ESEC of" in out and "8 columns" in out
    assert "tn H,1" in out and "dsr 3,G" in out
    lines = out.splitlines()
    first_row = next(line for line in lines if line.startswith("tn H,1"))
    assert first_row.split()[2:] == ["U", "U", "T", "T", "T", "N", "N", "A"]
    assert any(line.split() == [str(k) for k in range(1, 9)] for line in lines)
    assert "1: cube (from frame 12; touches the hand" in out
    assert "2: board (from frame 17; touches cube (role 1)" in out
    assert "ground: table (from frame 0; declared in the recording)" in out


def test_json_is_the_chain_form(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "extract", str(EXAMPLE), "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["format"] == "esec.chain/1"
    assert doc["rows"] == list(ROW_LABELS)
    assert len(doc["columns"]) == 8 and all(len(c) == 30 for c in doc["columns"])
    assert doc["columns"][2][ROW_LABELS.index("ssr:H,1")] == "ArT"
    assert doc["roles"] == {"hand": "hand", "ground": "table", "1": "cube", "2": "board",
                            "3": None}
    want = extraction_from_recording(read_recording(EXAMPLE), Params()).chain
    assert doc["frames"] == list(want.frames)
    assert doc["how"]["2"].startswith("touches cube")


def test_sec_has_ten_rows_and_its_own_columns(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "extract", str(EXAMPLE), "--json", "--sec")
    doc = json.loads(out)
    assert code == 0 and doc["sec"] is True and len(doc["rows"]) == 10
    # Touch rows of Fig. 5.23 change in columns 1, 3, 4, 5, 6, 8 -> 6 SEC columns.
    assert len(doc["columns"]) == 6
    code, out, _ = run(capsys, "extract", str(EXAMPLE), "--sec")
    assert code == 0 and "SEC of" in out and "ssr " not in out


def test_filter_option_and_role_override(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "extract", str(EXAMPLE), "--json", "--min-hold", "2")
    doc = json.loads(out)
    assert code == 0 and doc["accepted_frames"][1:] == [f + 1 for f in doc["frames"][1:]]
    code, out, _ = run(capsys, "extract", str(EXAMPLE), "--json", "--ground", "board")
    assert code == 0 and json.loads(out)["roles"]["ground"] == "board"


@pytest.mark.parametrize(
    ("content", "argv_extra", "needle"),
    [
        (None, [], "no such file"),
        ("{not json", [], "bad.json"),
        ('{"format": "esec.recording/2"}', [], "format"),
        (None, ["--hand", "nobody"], "unknown object id 'nobody'"),
        (None, ["--min-hold", "0"], "--min-hold"),
        (None, ["--min-hold", "x"], "is not a valid integer"),
    ],
)
def test_bad_input_is_one_line_and_status_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, content: str | None,
    argv_extra: list[str], needle: str,
) -> None:
    path = tmp_path / "bad.json"
    if content is not None:
        path.write_text(content)
    target = str(path) if content is not None or not argv_extra else str(EXAMPLE)
    if content is None and not argv_extra:
        target = str(tmp_path / "missing.json")
    code = main(["extract", target, *argv_extra])  # usage errors too return 2
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err
    assert "Traceback" not in err


def test_no_traceback_from_the_real_command(tmp_path: Path) -> None:
    bad = tmp_path / "nan.json"
    doc = json.loads(EXAMPLE.read_text())
    doc["frames"][3]["objects"]["cube"]["box"][2] = "NaN"
    bad.write_text(json.dumps(doc).replace('"NaN"', "NaN"))
    proc = subprocess.run(
        [sys.executable, "-m", "esec", "extract", str(bad)],
        capture_output=True, text=True, timeout=60, check=False,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "nan.json" in proc.stderr
    assert "frames[3]" in proc.stderr


def test_undeclared_roles_are_inferred_and_reported(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    doc = json.loads(EXAMPLE.read_text())
    for obj in doc["objects"]:
        obj.pop("role", None)
    path = tmp_path / "anon.json"
    path.write_text(json.dumps(doc))
    code, out, _ = run(capsys, "extract", str(path), "--json")
    got = json.loads(out)
    code0, out0, _ = run(capsys, "extract", str(EXAMPLE), "--json")
    assert code == code0 == 0
    assert got["columns"] == json.loads(out0)["columns"]
    assert got["roles"]["hand"] == "hand" and got["roles"]["ground"] == "table"
    assert got["how"]["hand"].startswith("inferred") and got["how"]["ground"].startswith(
        "inferred")


def test_esec_writes_a_library_file_of_the_extracted_chain(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from esec.library import read_action, read_library

    code, out, err = run(capsys, "extract", str(EXAMPLE), "--esec")
    assert code == 0 and err == ""
    lib = tmp_path / "mine"
    lib.mkdir()
    (lib / "put_on_top.esec").write_text(out)
    act = read_action(lib / "put_on_top.esec")
    want = extraction_from_recording(read_recording(EXAMPLE), Params()).chain
    assert act.name == "put_on_top" and act.chain.equals(want)
    assert act.number == 0 and act.group == "" and "put_on_top.json" in act.source
    assert len(act.events) == want.n_columns and act.events[0] == "the scene at the start"
    # A second action of one's own, named on the command line: both load, numbered after
    # any numbered action, and classify against them.
    code, out, _ = run(capsys, "extract", str(EXAMPLE), "--esec", "--name", "my_stack")
    (lib / "my_stack.esec").write_text(out)
    assert [(a.name, a.number) for a in read_library(lib).values()] == [
        ("my_stack", 1), ("put_on_top", 2)]
    code, out, _ = run(capsys, "classify", str(EXAMPLE), "--library-dir", str(lib))
    assert code == 0 and "100.0% similar" in out


def test_esec_refuses_what_it_cannot_write(capsys: pytest.CaptureFixture[str],
                                           tmp_path: Path) -> None:
    for extra in (["--json"], ["--sec"]):
        code, out, err = run(capsys, "extract", str(EXAMPLE), "--esec", *extra)
        assert code == 2 and out == "" and "--esec" in err and len(err.splitlines()) == 1
    code, out, err = run(capsys, "extract", str(EXAMPLE), "--name", "x")
    assert code == 2 and "--name" in err
    code, out, err = run(capsys, "extract", str(EXAMPLE), "--esec", "--name", "Not Valid")
    assert code == 2 and out == "" and "lower-case identifier" in err
    # The JSON form saved as .esec is named for what it is.
    code, out, _ = run(capsys, "extract", str(EXAMPLE), "--json")
    (tmp_path / "x.esec").write_text(out)
    code, _, err = run(capsys, "classify", str(EXAMPLE), "--library-dir", str(tmp_path))
    assert code == 2 and "esec extract RECORDING --esec" in err and len(err) < 300
