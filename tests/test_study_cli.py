"""``esec study`` and ``esec view`` on the command line: output, round trips, bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from esec.cli import main
from study_helpers import write_scene

LINE = "ANSWER: correct: {c}, time: {t}, guess: {g}, action: {a}, file: {f}"


@pytest.fixture()
def study(tmp_path: Path) -> Path:
    for rel, label, duration in (("chop/a.json", "chop", 10.0), ("put_on_top/b.json",
                                                                  "put_on_top", 20.0)):
        write_scene(tmp_path / "scenes", rel, label, duration)
    res = tmp_path / "results"
    res.mkdir()
    # p1: chop at 2.3 s -> 80, put on top at 5.3 s -> 75; p2: 1.3 s -> 90, wrong guess
    (res / "p1.txt").write_text(
        LINE.format(c="yes", t="2.300000", g="Chop", a="Chop", f="exp/chop/a.json") + "\n"
        + LINE.format(c="yes", t="5.300000", g="Put on top", a="Put on top",
                      f="exp/put_on_top/b.json") + "\n")
    (res / "p2.txt").write_text(
        LINE.format(c="yes", t="1.300000", g="chop", a="CHOP", f="chop/a.json") + "\n"
        + LINE.format(c="no", t="3.000000", g="Chop", a="put_on_top", f="b.json") + "\n")
    return tmp_path


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_analyse_json(study: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, "study", "analyse", str(study / "results"),
                        "--scenes", str(study / "scenes"), "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["participants"] == ["p1", "p2"] and doc["removed"] == []
    assert doc["motor_time_s"] == 0.3
    # --json gives predictability, like every share in esec's JSON, as a fraction
    chop = doc["per_action"]["chop"]
    assert chop == {"trials": 2, "accuracy": 1.0, "predictability_mean": pytest.approx(0.85),
                    "predictability_median": pytest.approx(0.85)}
    assert doc["per_action"]["put_on_top"]["accuracy"] == 0.5
    assert doc["predictability_mean"] == pytest.approx((0.80 + 0.75 + 0.90) / 3)
    # p1's median of 80 and 75 is 77.5, p2's 90: median 83.75
    assert doc["predictability_median"] == pytest.approx(0.8375)
    assert doc["person_medians"]["chop"] == {"p1": pytest.approx(0.8), "p2": pytest.approx(0.9)}
    assert doc["learning_effect"]["chop"][0] == {
        "trial": 1, "n": 2, "predictability_mean": pytest.approx(0.85),
        "predictability_std": pytest.approx(0.05)}
    assert doc["decision_columns"]["per_action"]["chop"]  # counts, not scaled
    code, out, _ = _run(capsys, "study", "analyse", str(study / "results"),
                        "--scenes", str(study / "scenes"), "--json", "--motor-time", "0")
    assert json.loads(out)["per_action"]["chop"]["predictability_mean"] == pytest.approx(0.82)


def test_import_export_round_trip_and_report(study: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    db = str(study / "s.sqlite")
    scenes = str(study / "scenes")
    assert _run(capsys, "study", "import", str(study / "results"), "--scenes", scenes,
                "--db", db)[0] == 0
    assert _run(capsys, "study", "export", "--db", db, "--out", str(study / "again"))[0] == 0
    assert sorted(p.name for p in (study / "again").iterdir()) == ["p1.txt", "p2.txt"]
    assert (study / "again" / "p1.txt").read_text().splitlines()[1] == LINE.format(
        c="yes", t="5.300000", g="Put on top", a="Put on top", f="put_on_top/b.json")
    a = json.loads(_run(capsys, "study", "analyse", "--db", db, "--scenes", scenes, "--json")[1])
    b = json.loads(_run(capsys, "study", "analyse", str(study / "again"), "--scenes", scenes,
                        "--json", "--report", str(study / "rep"))[1])
    assert a == b
    md = (study / "rep" / "study.md").read_text()
    assert "| Chop | 2 | 100.0% | 85.0 | 85.0 |" in md
    for name in ("speed_accuracy", "learning", "histograms", "human_vs_esec",
                 "decision_columns"):
        assert (study / "rep" / f"{name}.png").stat().st_size > 1000
    # the table on stdout
    code, out, _ = _run(capsys, "study", "analyse", "--db", db, "--scenes", scenes)
    assert code == 0 and "chop" in out and "83.8" in out


@pytest.mark.parametrize(("line", "message"), [
    ("ANSWER: correct: yes, time: 2.0, guess: Chop, action: Chop", "expected 'ANSWER"),
    (LINE.format(c="yes", t="2.0", g="Stir", a="Chop", f="chop/a.json"), "unknown action"),
    (LINE.format(c="yes", t="2.0", g="Chop", a="Chop", f="exp/chop/zz.json"), "not found"),
])
def test_bad_results_line_is_one_error(study: Path, capsys: pytest.CaptureFixture[str],
                                       line: str, message: str) -> None:
    bad = study / "results" / "p2.txt"
    bad.write_text(bad.read_text() + line + "\n")
    db = study / "s.sqlite"
    for args in (("analyse", str(study / "results")),
                 ("import", str(study / "results"), "--db", str(db))):
        code, out, err = _run(capsys, "study", *args, "--scenes", str(study / "scenes"))
        assert code == 2 and out == ""
        assert err.count("\n") == 1 and err.startswith(f"esec: error: {bad}:3: ")
        assert message in err
    assert not db.exists()  # every line is checked before anything is written


def test_option_errors(study: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenes = str(study / "scenes")
    code, _, err = _run(capsys, "study", "analyse", "--scenes", scenes)
    assert code == 2 and "expected --db FILE or RESULTS_DIR" in err
    code, _, err = _run(capsys, "study", "analyse", "--db", str(study / "none.sqlite"),
                        "--scenes", scenes)
    assert code == 2 and "no such file" in err
    code, _, err = _run(capsys, "study", "analyse", str(study / "results"), "--scenes", scenes,
                        "--motor-time", "-1")
    assert code == 2 and "--motor-time" in err
    code, _, err = _run(capsys, "study", "serve", "--scenes", scenes, "--db",
                        str(study / "s.sqlite"), "--port", "70000")
    assert code == 2 and "--port" in err
    code, _, err = _run(capsys, "study", "serve", "--scenes", str(study / "nothing"), "--db",
                        str(study / "s.sqlite"))
    assert code == 2 and err.count("\n") == 1


def test_view_writes_one_page(study: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rec = study / "scenes" / "chop" / "a.json"
    out = study / "page.html"
    code, stdout, _ = _run(capsys, "view", str(rec), "--out", str(out))
    assert code == 0 and str(out) in stdout
    html = out.read_text()
    assert html.startswith("<!DOCTYPE html>") and 'id="three-core"' in html
    code, _, err = _run(capsys, "view", str(study / "missing.json"), "--out", str(out))
    assert code == 2 and "missing.json" in err and err.count("\n") == 1
    code, _, err = _run(capsys, "view", str(rec), "--out", str(out / "x.html"))  # under a file
    assert code == 2 and err.count("\n") == 1
    code, _, err = _run(capsys, "view", str(rec), "--out", str(out), "--serve")
    assert code == 2 and "--serve" in err


def test_serve_listens_on_loopback(study: Path) -> None:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "esec", "study", "serve", "--scenes", str(study / "scenes"),
         "--db", str(study / "s.sqlite"), "--port", "0"],
        stderr=subprocess.PIPE, text=True, env=env)
    try:
        url = ""
        deadline = time.monotonic() + 60
        assert proc.stderr is not None
        while not url and time.monotonic() < deadline:  # bounded: one line per loop
            line = proc.stderr.readline()
            if not line:
                break
            if line.startswith("http://"):
                url = line.strip()
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url + "researcher", timeout=10) as r:
            assert b"Progress" in r.read()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
