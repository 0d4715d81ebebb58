"""The maniac-graph layout through the command line: extract, classify, evaluate (the
thesis' Monte Carlo cross-validation on a data set of demonstrations), convert, and one
clear error line for a malformed GraphML."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from maniac_graphs import chop, put_on_top, write_demo
from test_cli_errors import assert_one_error_line, esec


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("maniac")
    for k in range(3):
        shift = 0.05 * k
        write_demo(root / "training" / "PUT_ON_TOP_SECs" / f"Put_{k:02d}",
                   *put_on_top(shift=shift, vanish=k == 2))
        write_demo(root / "training" / "CHOPPING_SECs" / f"Chop_{k:02d}",
                   *chop("Slice" if k != 1 else "Cucumber"))
    return root


def test_evaluate_cross_validates_per_method_and_denoiser(dataset: Path) -> None:
    proc = esec("evaluate", dataset, "--from", "maniac-graph", "--cv", "3", "--method",
                "sec,esec", "--denoise", "none,greedy,viterbi", "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert set(doc["methods"]) == {"sec", "sec+greedy", "sec+viterbi", "esec",
                                   "esec+greedy", "esec+viterbi"}
    # 2 of 3 demonstrations per class train, 1 tests, 3 repetitions, 2 classes
    for m in doc["methods"].values():
        assert m["tests"] == 6
        assert set(m["per_class"]) == {"chopping", "put_on_top"}
    assert doc["setup"]["from"] == "maniac-graph"
    # the two actions differ in their touch rows: the SEC tells them apart
    assert doc["methods"]["sec"]["accuracy"] == 1.0


def test_extract_reports_the_roles_and_notes(dataset: Path) -> None:
    demo = dataset / "training" / "PUT_ON_TOP_SECs" / "Put_00"
    proc = esec("extract", demo, "--from", "maniac-graph", "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["static_rows"] is False
    assert doc["roles"]["ground"] == "3"
    assert "merged" in doc["how"]["hand"]
    assert any("Arm, Body" in n for n in doc["notes"])


def test_classify_a_demonstration(dataset: Path) -> None:
    demo = dataset / "training" / "CHOPPING_SECs" / "Chop_01"
    proc = esec("classify", demo, "--from", "maniac-graph", "--train", dataset, "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)[0]["label"] == "chopping"


def test_convert_writes_chains(dataset: Path, tmp_path: Path) -> None:
    proc = esec("convert", dataset, "--from", "maniac-graph", "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    files = sorted(p.relative_to(tmp_path / "out").as_posix()
                   for p in (tmp_path / "out").rglob("*.chain.json"))
    assert len(files) == 6 and files[0] == "chopping/training_Chop_00.chain.json"
    doc = json.loads((tmp_path / "out" / files[0]).read_text())
    assert doc["format"] == "esec.chain/1" and doc["static_rows"] is False


def test_malformed_graph_is_one_error_line(tmp_path: Path) -> None:
    demo = tmp_path / "CUTTING_SECs" / "D_1"
    demo.mkdir(parents=True)
    (demo / "GraphML.xml").write_text(
        "<GraphML><ReplaceObject/><KeyFrame ID='3'><Node id='4' pos_X='a' pos_Y='0' "
        "pos_Z='1'/></KeyFrame></GraphML>", encoding="utf-8")
    assert_one_error_line(esec("extract", demo, "--from", "maniac-graph"),
                          str(demo / "GraphML.xml"), "line 1", "pos_X: expected a number")
    assert_one_error_line(esec("evaluate", tmp_path, "--from", "maniac-graph"),
                          "pos_X: expected a number")
    out = tmp_path / "out"
    assert_one_error_line(esec("convert", tmp_path, "--from", "maniac-graph", "--out", out),
                          "GraphML.xml")
    assert not out.exists()  # nothing half written
