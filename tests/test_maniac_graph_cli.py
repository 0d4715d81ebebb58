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


def test_evaluate_sets_the_thesis_maniac_figures_beside_its_own(dataset: Path) -> None:
    from esec import thesis

    proc = esec("evaluate", dataset, "--from", "maniac-graph", "--cv", "2", "--method",
                "sec,esec,hmm", "--denoise", "none,greedy", "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    rows = {r["method"]: r for r in doc["beside_thesis_maniac"]}
    assert set(rows) == set(doc["methods"]) == {"sec", "sec+greedy", "esec", "esec+greedy",
                                                "hmm"}
    for name, row in rows.items():
        m = doc["methods"][name]
        # ours: the evaluation's own figures, the accuracy being the confusion's diagonal
        conf = m["confusion"]["matrix"]
        diagonal = sum(conf[i][i] for i in range(len(conf)))
        assert row["ours"]["accuracy"] == pytest.approx(diagonal / sum(map(sum, conf)))
        assert row["ours"]["prediction_power_mean"] == m["prediction_power_mean"]
        assert row["ours"]["predicted_correctly"] == m["predicted_correctly"]
        # the thesis': esec.thesis, noisy beside "esec", noise-reduced beside "+greedy"
        base, _, denoiser = name.partition("+")
        pf, share = thesis.PREDICTION["MANIAC"][base]
        assert row["thesis"]["prediction_power_mean"] == pytest.approx(pf / 100)
        assert row["thesis"]["predicted_correctly"] == pytest.approx(share / 100)
        if base == "hmm":
            assert row["thesis"]["accuracy"] is None
        else:
            noisy, denoised = thesis.CLASSIFICATION[base]
            assert row["thesis"]["accuracy"] == pytest.approx(
                (denoised if denoiser else noisy) / 100)
    # on these two well-separated actions esec is right where the thesis was not
    assert rows["esec"]["ours"]["accuracy"] == 1.0 != rows["esec"]["thesis"]["accuracy"]


def test_evaluate_prints_the_thesis_maniac_figures(dataset: Path) -> None:
    proc = esec("evaluate", dataset, "--from", "maniac-graph", "--cv", "2", "--method",
                "esec", "--denoise", "none,greedy")
    assert proc.returncode == 0, proc.stderr
    lines = {ln.split()[0]: ln for ln in proc.stdout.splitlines()[-3:]}
    assert "86.00% (noisy)" in lines["esec"] and "62.69%" in lines["esec"]
    assert "91.62% (denoised)" in lines["esec+greedy"]


def test_thesis_side_is_read_from_esec_thesis(monkeypatch: pytest.MonkeyPatch) -> None:
    from types import MappingProxyType

    from esec import thesis
    from esec.report.maniac import beside_thesis_maniac

    monkeypatch.setattr(thesis, "CLASSIFICATION", MappingProxyType({"esec": (10.0, 20.0)}))
    monkeypatch.setattr(thesis, "PREDICTION", MappingProxyType(
        {"MANIAC": {"esec": (30.0, 40.0)}, "KIT": {}}))
    ours = {"accuracy": 0.5, "predicted_correctly": 0.25, "prediction_power_mean": 12.5}
    rows = beside_thesis_maniac({"esec": ours, "esec+viterbi": ours, "sec": ours})
    assert [r["thesis"]["accuracy"] for r in rows] == [0.1, 0.2, None]
    assert rows[1]["thesis"]["prediction_power_mean"] == 30.0
    assert rows[2]["thesis"]["prediction_power_mean"] is None
    assert all(r["ours"] == ours for r in rows)
